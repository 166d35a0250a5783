// Browser test of the omote web client (TAP output): starts the server on
// port 0, opens the URL with the token it prints in Debian's chromium driven
// by playwright-core, checks that the head is drawn with skin colour, moves
// the happiness slider and checks that the mouth region changes and that a
// frame with the new seq arrived.
//   node web.test.mjs OUTDIR SERVER [SERVER-ARGS...]
import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync, writeFileSync, mkdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';

const [outDir, serverExe, ...serverArgs] = process.argv.slice(2);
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

// Statistics of a PNG screenshot, computed in the page (no PNG library here).
async function analyse(page, png, box) {
  return page.evaluate(async ({ b64, box }) => {
    const img = new Image();
    img.src = 'data:image/png;base64,' + b64;
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.width; c.height = img.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(img, 0, 0);
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    const bg = [d[0], d[1], d[2]];   // the corner is background
    let x0 = 1e9, y0 = 1e9, x1 = -1, y1 = -1, fg = 0;
    for (let y = 0; y < c.height; y++) {
      for (let x = 0; x < box.maxX; x++) {
        const i = (y * c.width + x) * 4;
        if (Math.abs(d[i] - bg[0]) + Math.abs(d[i + 1] - bg[1]) + Math.abs(d[i + 2] - bg[2]) > 30) {
          fg++;
          if (x < x0) x0 = x; if (x > x1) x1 = x;
          if (y < y0) y0 = y; if (y > y1) y1 = y;
        }
      }
    }
    return { w: c.width, h: c.height, fg, bbox: [x0, y0, x1, y1], pixels: Array.from(d) };
  }, { b64: png.toString('base64'), box });
}

// Mean colour and mean absolute difference over a fractional box of bbox.
function region(a, bbox, fx0, fy0, fx1, fy1, b = null) {
  const [x0, y0, x1, y1] = bbox;
  const X0 = Math.round(x0 + fx0 * (x1 - x0)), X1 = Math.round(x0 + fx1 * (x1 - x0));
  const Y0 = Math.round(y0 + fy0 * (y1 - y0)), Y1 = Math.round(y0 + fy1 * (y1 - y0));
  let r = 0, g = 0, bl = 0, diff = 0, cnt = 0;
  for (let y = Y0; y <= Y1; y++) {
    for (let x = X0; x <= X1; x++) {
      const i = (y * a.w + x) * 4;
      r += a.pixels[i]; g += a.pixels[i + 1]; bl += a.pixels[i + 2];
      if (b) diff += Math.abs(a.pixels[i] - b.pixels[i]) + Math.abs(a.pixels[i + 1] - b.pixels[i + 1]) +
        Math.abs(a.pixels[i + 2] - b.pixels[i + 2]);
      cnt++;
    }
  }
  return { r: r / cnt, g: g / cnt, b: bl / cnt, diff: diff / cnt / 3 };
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
  const box = { maxX: 1000 - 300 };  // left of the control panel
  const before = await page.screenshot({ path: join(outDir, 'before.png') });
  const a = await analyse(page, before, box);
  ok(a.fg > 0.02 * box.maxX * a.h, 'screenshot is not blank', `${a.fg} foreground pixels`);
  const face = region(a, a.bbox, 0.35, 0.3, 0.65, 0.5);
  ok(face.r > 90 && face.r > face.g && face.g > face.b && face.r - face.b > 25,
    'face region has skin colour', `mean rgb ${face.r.toFixed(0)} ${face.g.toFixed(0)} ${face.b.toFixed(0)}`);

  const seqBefore = await page.evaluate(() => window.omote.sentSeq);
  await page.locator('#w-happiness').fill('1.8');
  await page.waitForFunction((s) => window.omote.sentSeq > s, seqBefore, { timeout: 5000 }).catch(() => {});
  const sent = await page.evaluate(() => window.omote.sentSeq);
  ok(sent > seqBefore, 'moving the slider publishes an emotion', `seq ${sent}`);
  let arrived = true;
  await page.waitForFunction((s) => window.omote.lastFrameSeq >= s, sent, { timeout: 15000 })
    .catch(() => { arrived = false; });
  ok(arrived, 'a frame with the new seq arrived',
    `last frame seq ${await page.evaluate(() => window.omote.lastFrameSeq)}`);
  await page.waitForTimeout(500);
  const after = await page.screenshot({ path: join(outDir, 'after.png') });
  const b = await analyse(page, after, box);
  const mouth = region(b, a.bbox, 0.3, 0.55, 0.7, 0.85, a);
  const brow = region(b, a.bbox, 0.3, 0.05, 0.7, 0.25, a);
  ok(mouth.diff > 0.5 && mouth.diff > 2 * brow.diff, 'the mouth region changes',
    `mean abs diff mouth ${mouth.diff.toFixed(2)}, forehead ${brow.diff.toFixed(2)}`);
  const lat = await page.evaluate(() => window.omote.latencyMs);
  ok(lat !== null && lat > 0, 'latency is shown', `${lat} ms`);
  writeFileSync(join(outDir, 'console.log'), logs.join('\n'));
} catch (e) {
  ok(false, `unexpected: ${e.stack}`);
} finally {
  if (browser) await browser.close();
  if (server) server.proc.kill('SIGTERM');
  rmSync(profile, { recursive: true, force: true });
}
console.log(`1..${n}`);
process.exit(failed ? 1 : 0);
