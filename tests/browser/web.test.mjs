// Browser test of the omote web client (TAP output): starts the server on
// port 0, opens the URL with the token it prints in Debian's chromium driven
// by playwright-core, checks that the head is drawn with skin colour, moves
// the happiness slider and checks that the mouth region changes and that a
// frame with the new seq arrived.
//   node web.test.mjs OUTDIR LANDMARKS.tsv SERVER [SERVER-ARGS...]
// LANDMARKS.tsv: the demo avatar's image landmarks (to find its mouth).
import { spawn, spawnSync } from 'node:child_process';
import { mkdtempSync, rmSync, writeFileSync, mkdirSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';

const [outDir, landmarks, serverExe, ...serverArgs] = process.argv.slice(2);
let n = 0, failed = 0;
function ok(cond, name, detail = '') {
  n++;
  if (!cond) failed++;
  console.log(`${cond ? '' : 'not '}ok ${n} - ${name}${detail ? ' # ' + detail : ''}`);
  return cond;
}
function bail(msg) {
  console.log(`not ok ${++n} - ${msg}`);
  console.log(`1..${n}`);
  process.exit(1);
}

// Starts the server; resolves with the page URL it prints (with a token).
function startServer() {
  return new Promise((resolve, reject) => {
    const proc = spawn(serverExe, serverArgs, { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '', base = null;
    const timer = setTimeout(() => reject(new Error(`server printed no URL: ${out}`)), 20000);
    const scan = (chunk) => {
      out += chunk;
      const m = out.match(/listening on (http:\/\/[0-9.:[\]a-z]+\/)/);
      if (m) base = m[1];
      const t = out.match(/(http:\/\/\S+\?\S*token=[0-9a-f]+\S*)/);
      if (base && t) {
        clearTimeout(timer);
        resolve({ proc, url: t[1] });
      }
    };
    proc.stdout.on('data', scan);
    proc.stderr.on('data', scan);
    proc.on('exit', (code) => reject(new Error(`server exited (${code}): ${out}`)));
  });
}

// Statistics of PNG screenshots, computed in the page (no PNG library
// here): foreground pixel count left of `maxX`, and per region (CSS px
// boxes) the mean colour of `a` and the mean absolute difference to `b`.
async function stats(page, a, b, regions, maxX) {
  return page.evaluate(async ({ a64, b64, regions, maxX }) => {
    async function pixels(src) {
      const img = new Image();
      img.src = 'data:image/png;base64,' + src;
      await img.decode();
      const c = document.createElement('canvas');
      c.width = img.width; c.height = img.height;
      const ctx = c.getContext('2d');
      ctx.drawImage(img, 0, 0);
      return { w: c.width, h: c.height, d: ctx.getImageData(0, 0, c.width, c.height).data };
    }
    const A = await pixels(a64), B = b64 ? await pixels(b64) : null;
    const bg = [A.d[0], A.d[1], A.d[2]];   // the corner is background
    let fg = 0;
    for (let y = 0; y < A.h; y++) {
      for (let x = 0; x < maxX; x++) {
        const i = (y * A.w + x) * 4;
        if (Math.abs(A.d[i] - bg[0]) + Math.abs(A.d[i + 1] - bg[1]) + Math.abs(A.d[i + 2] - bg[2]) > 30) fg++;
      }
    }
    const out = regions.map(([x0, y0, x1, y1]) => {
      let r = 0, g = 0, bl = 0, diff = 0, n = 0;
      for (let y = Math.max(0, Math.round(y0)); y <= Math.min(A.h - 1, Math.round(y1)); y++) {
        for (let x = Math.max(0, Math.round(x0)); x <= Math.min(A.w - 1, Math.round(x1)); x++) {
          const i = (y * A.w + x) * 4;
          r += A.d[i]; g += A.d[i + 1]; bl += A.d[i + 2];
          if (B) for (let k = 0; k < 3; k++) diff += Math.abs(A.d[i + k] - B.d[i + k]);
          n++;
        }
      }
      n = Math.max(n, 1);
      return { r: r / n, g: g / n, b: bl / n, diff: diff / n / 3, n };
    });
    return { fg, regions: out };
  }, { a64: a.toString('base64'), b64: b ? b.toString('base64') : null, regions, maxX });
}

// Screen boxes of the mouth (points 43-52), the cheeks-and-nose skin and
// the forehead (points 7, 8) from the scan's image landmarks.
async function regionsFromLandmarks(page, tsv) {
  const pts = {};
  for (const line of readFileSync(tsv, 'utf8').split('\n')) {
    const f = line.split('\t');
    if (f.length >= 4 && /^\d+$/.test(f[0])) pts[Number(f[0])] = [Number(f[2]), Number(f[3])];
  }
  const scr = {};
  for (const k of [7, 8, 30, 43, 44, 45, 46, 47, 48, 49, 50, 51, 52, 16, 17]) {
    if (!pts[k]) continue;
    scr[k] = await page.evaluate(([c, r]) => window.omote.gridToScreen(c, r), pts[k]);
  }
  const box = (ks, pad) => {
    const xs = ks.filter((k) => scr[k]).map((k) => scr[k].x), ys = ks.filter((k) => scr[k]).map((k) => scr[k].y);
    return [Math.min(...xs) - pad, Math.min(...ys) - pad, Math.max(...xs) + pad, Math.max(...ys) + pad];
  };
  const mouth = box([43, 44, 45, 46, 47, 48, 49, 50, 51, 52], 6);
  const forehead = box([7, 8], 4);
  const cheeks = box([16, 17], 3);
  return { mouth, forehead, cheeks };
}

// The vendored libraries must be what package-lock.json pins.
if (process.env.OMOTE_WEB_DIR) {
  const r = spawnSync(process.execPath, [join(process.env.OMOTE_WEB_DIR, 'vendor.mjs'), '--check'],
    { encoding: 'utf8' });
  ok(r.status === 0, 'clients/web/vendor matches package-lock.json', (r.stderr || '').trim());
}

const profile = mkdtempSync(join(tmpdir(), 'omote-chromium-'));
mkdirSync(outDir, { recursive: true });
let server = null, browser = null;
try {
  try {
    server = await startServer();
  } catch (e) {
    bail(`server starts and prints the page URL: ${e.message}`);
  }
  ok(true, 'server prints the page URL', server.url);
  // --enable-unsafe-swiftshader: with --disable-gpu, WebGL needs Chromium's
  // software GL, which recent versions enable only with this flag.
  // a fresh --user-data-dir: playwright passes `profile` as that flag
  browser = await chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium',
    headless: true,
    viewport: { width: 1000, height: 700 },
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
      '--disable-component-update', '--no-first-run',
      '--enable-unsafe-swiftshader', '--use-angle=swiftshader'],
  });
  const page = browser.pages()[0] || await browser.newPage();
  const logs = [];
  page.on('console', (m) => logs.push(`${m.type()}: ${m.text()}`));
  page.on('pageerror', (e) => logs.push(`pageerror: ${e.message}`));
  await page.goto(server.url);
  try {
    await page.waitForFunction(() => window.omote && window.omote.frames > 0 && window.omote.canPublish,
      null, { timeout: 30000 });
  } catch (e) {
    writeFileSync(join(outDir, 'console.log'), logs.join('\n'));
    await page.screenshot({ path: join(outDir, 'timeout.png') });
    bail(`a frame arrives and the publisher is accepted (console: ${logs.slice(-5).join(' | ')})`);
  }
  ok(true, 'viewer received a frame, publisher accepted');
  await page.waitForTimeout(500);   // a few animation frames
  const maxX = 1000 - 300;  // left of the control panel
  const R = await regionsFromLandmarks(page, landmarks);
  const regions = [R.cheeks, R.mouth, R.forehead];
  const before = await page.screenshot({ path: join(outDir, 'before.png') });
  const a = await stats(page, before, null, regions, maxX);
  ok(a.fg > 0.02 * maxX * 700, 'screenshot is not blank', `${a.fg} foreground pixels`);
  const face = a.regions[0];
  ok(face.r > 90 && face.r > face.g && face.g > face.b && face.r - face.b > 25,
    'face region has skin colour', `mean rgb ${face.r.toFixed(0)} ${face.g.toFixed(0)} ${face.b.toFixed(0)}` +
    ` in box ${R.cheeks.map((v) => v.toFixed(0))}`);

  const seqBefore = await page.evaluate(() => window.omote.sentSeq);
  await page.locator('#w-happiness').fill('1.8');
  await page.waitForFunction((s) => window.omote.sentSeq > s, seqBefore, { timeout: 5000 }).catch(() => {});
  const sent = await page.evaluate(() => window.omote.sentSeq);
  ok(sent > seqBefore, 'moving the slider publishes an emotion', `seq ${sent}`);
  let arrived = true;
  await page.waitForFunction((s) => window.omote.lastFrameSeq >= s, sent, { timeout: 20000 })
    .catch(() => { arrived = false; });
  ok(arrived, 'a frame with the new seq arrived',
    `last frame seq ${await page.evaluate(() => window.omote.lastFrameSeq)}`);
  await page.waitForTimeout(1000);   // let it draw
  const after = await page.screenshot({ path: join(outDir, 'after.png') });
  const b = await stats(page, before, after, regions, maxX);
  const mouth = b.regions[1], brow = b.regions[2];
  ok(mouth.diff > 1 && mouth.diff > 2 * brow.diff, 'the mouth region changes',
    `mean abs diff mouth ${mouth.diff.toFixed(2)} (box ${R.mouth.map((v) => v.toFixed(0))}), ` +
    `forehead ${brow.diff.toFixed(2)}`);
  const lat = await page.evaluate(() => window.omote.latencyMs);
  ok(lat !== null && lat > 0, 'latency is shown', `${lat} ms`);
  writeFileSync(join(outDir, 'console.log'), logs.join('\n'));

  // FRAME mode, FRAME_PACKED (the default) against FRAME_RAW: view-only
  // pages, so the avatar keeps its state; the same frame must give the
  // same range (lossless) and nearly the same colour (JPEG).
  const view = server.url.replace('token=', 'view=') + '&mode=frame';
  const pages = [];
  for (const codec of ['packed', 'raw']) {
    const p = await browser.newPage();
    p.on('pageerror', (e) => logs.push(`pageerror (${codec}): ${e.message}`));
    await p.goto(view + (codec === 'raw' ? '&codec=raw' : ''));
    await p.waitForFunction(() => window.omote && window.omote.picture, null, { timeout: 30000 })
      .catch(() => {});
    pages.push(p);
  }
  // a change after both joined: the packed page decodes a delta
  const joined = await pages[0].evaluate(() => window.omote.picture && window.omote.picture.frameNo);
  await page.locator('#w-happiness').fill('0.4');
  await pages[0].waitForFunction((f) => window.omote.picture.frameNo > f, joined, { timeout: 20000 })
    .catch(() => {});
  await page.waitForTimeout(1500);
  const pics = [];
  for (const p of pages) pics.push(await p.evaluate(() => ({ pic: window.omote.picture, errors: window.omote.errors })));
  const [pk, rw] = pics;
  ok(pk.pic && rw.pic && pk.errors.length === 0 && pk.pic.frameNo === rw.pic.frameNo && pk.pic.frameNo > joined && pk.pic.packedDeltas > 0 &&
    pk.pic.rangeSum === rw.pic.rangeSum && Math.abs(pk.pic.rgbSum - rw.pic.rgbSum) < 0.01 * rw.pic.rgbSum,
  'FRAME_PACKED decodes in the browser to the FRAME_RAW picture (range exact, colour within 1 %)',
  `joined at frame ${joined}: ${JSON.stringify(pics)}`);
} catch (e) {
  ok(false, `unexpected: ${e.stack}`);
} finally {
  if (browser) await browser.close();
  if (server) server.proc.kill('SIGTERM');
  rmSync(profile, { recursive: true, force: true });
}
console.log(`1..${n}`);
process.exit(failed ? 1 : 0);
