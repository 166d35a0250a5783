// Browser test of the omote web client (TAP output), against the real
// omote-server on loopback in Debian's chromium driven by playwright-core.
// Screenshots (look at them) and measured figures go to OUTDIR.
//   node web.test.mjs OUTDIR SOURCE-ROOT OMOTE-SERVER OMOTE-CLI
// What it checks, in order: the demo page draws and publishes; the Share
// link carries the view token only (and is on the clipboard) and opens a
// read-only viewer whose sliders follow; a second publisher (another browser, then another tab)
// is told by the server that one is active, asks before taking over and
// sends nothing by itself, and a waiting or taken-over page publishes once
// the other leaves; mode switches keep the camera and go into the URL; the
// mesh mode's mouth is dark when open and has no bright sliver when closed
// (COEFFS, BASIS, MESH), from behind its cavity never shows on the skin,
// its ears' and jaw's outline follows FRAME's without saw-teeth and its
// open cavity FRAME's outline; a FRAME drag draws coarse, then full detail; FRAME_PACKED decodes as
// FRAME_RAW with sub-rectangle texture updates; a restart under the open
// page (it reconnects with backoff, says when it tries next, and its
// weights come back); NOT_READY is retried (--load-on-demand); the phone
// layout, folding, fullscreen and keyboard; a 9-tile meeting with its frame
// rate and CPU per tile, your tile's sliders and presets, join and leave;
// the camera switch driven by a fake camera playing omote renders.
import { spawn, spawnSync } from 'node:child_process';
import { mkdtempSync, rmSync, writeFileSync, mkdirSync, readFileSync, cpSync, readdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';
import { cameraCase } from './camera.mjs';
import { bail, done, installPixels, ok } from './lib.mjs';
import { placeCamera, ears, reversals, distance, shoulder, cavity, roughness, backShows, jaw } from './silhouette.mjs';
import { dragFigures, renderCost } from './drag.mjs';

const [outDir, src, serverExe, cliExe] = process.argv.slice(2);
const landmarks = join(src, 'core/data/demo/landmarks.tsv');
function note(text) { console.log(`# ${text}`); }
const figures = [];
function figure(text) { figures.push(text); note(text); }
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

const tmp = mkdtempSync(join(tmpdir(), 'omote-browser-'));
const store = join(tmp, 'store'), web = join(tmp, 'web'), profile = join(tmp, 'chromium');
mkdirSync(store);
mkdirSync(outDir, { recursive: true });
// a copy of the web root, so that the test can add a meeting file
cpSync(join(src, 'clients/web'), web, { recursive: true, filter: (p) => !p.includes('node_modules') });

// Starts the server; resolves with its links once it prints them.
function startServer(port = 0, extra = []) {
  return new Promise((resolve, reject) => {
    const proc = spawn(serverExe, ['--port', String(port), '--store', store, '--web-root', web, ...extra],
      { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '';
    const timer = setTimeout(() => reject(new Error(`server printed no links: ${out}`)), 20000);
    const scan = (chunk) => {
      out += chunk;
      const pub = out.match(/web client (http:\/\/\S+)/), view = out.match(/view-only link (http:\/\/\S+)/);
      const only = extra.includes('--no-demo') && out.match(/listening on (http:\/\/\S+)/);
      if ((pub && view) || only) {
        clearTimeout(timer);
        const base = new URL((pub || only)[1]);
        const u = pub ? new URL(pub[1]) : null;
        resolve({ proc, out: () => out, url: pub && pub[1], viewUrl: view && view[1], port: Number(base.port),
          origin: base.origin, pub: u && u.searchParams.get('token'), view: u && u.searchParams.get('view') });
      }
    };
    proc.stdout.on('data', scan);
    proc.stderr.on('data', scan);
    proc.on('exit', (code) => { clearTimeout(timer); reject(new Error(`server exited (${code}): ${out}`)); });
  });
}
function stopServer(s) {
  return new Promise((resolve) => {
    s.proc.removeAllListeners('exit');
    s.proc.on('exit', resolve);
    s.proc.kill('SIGTERM');
  });
}

// Pixel statistics of a PNG screenshot, computed in a page (no PNG library
// here): per region (CSS px boxes) the mean colour, the mean absolute
// difference to `b`, and how many pixels are bright (luma > 190) or dark
// (luma < 60); `fg` counts non-background pixels left of maxX.
async function stats(page, a, b, regions, maxX = 0) {
  await installPixels(page);
  return page.evaluate(async ({ a64, b64, regions, maxX }) => {
    const A = await window.omotePixels(a64), B = b64 ? await window.omotePixels(b64) : null;
    const bg = [A.d[(A.w * (A.h - 1)) * 4], A.d[(A.w * (A.h - 1)) * 4 + 1], A.d[(A.w * (A.h - 1)) * 4 + 2]];
    let fg = 0;
    for (let y = 0; y < A.h; y++) {
      for (let x = 0; x < maxX; x++) {
        const i = (y * A.w + x) * 4;
        if (Math.abs(A.d[i] - bg[0]) + Math.abs(A.d[i + 1] - bg[1]) + Math.abs(A.d[i + 2] - bg[2]) > 30) fg++;
      }
    }
    const out = regions.map(([x0, y0, x1, y1]) => {
      let r = 0, g = 0, bl = 0, diff = 0, n = 0, bright = 0, dark = 0;
      for (let y = Math.max(0, Math.round(y0)); y <= Math.min(A.h - 1, Math.round(y1)); y++) {
        for (let x = Math.max(0, Math.round(x0)); x <= Math.min(A.w - 1, Math.round(x1)); x++) {
          const i = (y * A.w + x) * 4, l = 0.3 * A.d[i] + 0.59 * A.d[i + 1] + 0.11 * A.d[i + 2];
          r += A.d[i]; g += A.d[i + 1]; bl += A.d[i + 2];
          if (l > 190) bright++;
          if (l < 60) dark++;
          if (B) for (let k = 0; k < 3; k++) diff += Math.abs(A.d[i + k] - B.d[i + k]);
          n++;
        }
      }
      n = Math.max(n, 1);
      return { r: r / n, g: g / n, b: bl / n, diff: diff / n / 3, n, bright, dark };
    });
    return { fg, regions: out };
  }, { a64: a.toString('base64'), b64: b ? b.toString('base64') : null, regions, maxX });
}

// Screen boxes of the mouth (points 43-52), the cheeks (16, 17) and the
// forehead (7, 8) from the scan's image landmarks.
const lmPts = {};
for (const line of readFileSync(landmarks, 'utf8').split('\n')) {
  const f = line.split('\t');
  if (f.length >= 4 && /^\d+$/.test(f[0])) lmPts[Number(f[0])] = [Number(f[2]), Number(f[3])];
}
async function regions(page) {
  const scr = {};
  for (const k of [7, 8, 16, 17, 43, 44, 45, 46, 47, 48, 49, 50, 51, 52]) {
    if (lmPts[k]) scr[k] = await page.evaluate(([c, r]) => window.omote.gridToScreen(c, r), lmPts[k]);
  }
  const box = (ks, pad) => {
    const p = ks.filter((k) => scr[k]), xs = p.map((k) => scr[k].x), ys = p.map((k) => scr[k].y);
    return [Math.min(...xs) - pad, Math.min(...ys) - pad, Math.max(...xs) + pad, Math.max(...ys) + pad];
  };
  // the mouth's middle: between the corners (43, 44), inner half
  const m = box([43, 44, 45, 46, 47, 48, 49, 50, 51, 52], 0), mw = m[2] - m[0];
  return { mouth: box([43, 44, 45, 46, 47, 48, 49, 50, 51, 52], 6), mouthMid: [m[0] + mw * 0.3, m[1], m[2] - mw * 0.3, m[3]],
    forehead: box([7, 8], 4), cheeks: box([16, 17], 3) };
}

const shot = (page, name) => page.screenshot({ path: join(outDir, name + '.png') });
const wait = (page, fn, arg, ms = 20000) => page.waitForFunction(fn, arg, { timeout: ms }).then(() => true, () => false);
const om = (page, fn, arg) => page.evaluate(fn, arg);
// Runs fn in the page (if given), then waits until the view has drawn again.
async function drawn(page, fn) {
  const r0 = await om(page, () => window.omote.view.renders);
  if (fn) await om(page, fn);
  await om(page, () => { window.omote.view.redraw = true; });
  return wait(page, (r) => window.omote.view.renders > r, r0);
}
const logs = [];
function watch(page, name) {
  page.on('console', (m) => { if (!/GL Driver|GPU stall/.test(m.text())) logs.push(`${name} ${m.type()}: ${m.text()}`); });
  page.on('pageerror', (e) => logs.push(`${name} pageerror: ${e.message}`));
  return page;
}

// CPU seconds (user + system) of every process of this chromium profile.
function chromiumCpu() {
  const hz = 100;   // USER_HZ on Linux
  let t = 0;
  for (const pid of readdirSync('/proc').filter((d) => /^\d+$/.test(d))) {
    try {
      const cmd = readFileSync(`/proc/${pid}/cmdline`, 'utf8');
      if (!cmd.includes(profile)) continue;
      const st = readFileSync(`/proc/${pid}/stat`, 'utf8'), f = st.slice(st.lastIndexOf(')') + 2).split(' ');
      t += (Number(f[11]) + Number(f[12])) / hz;
    } catch { /* gone */ }
  }
  return t;
}

if (process.env.OMOTE_WEB_DIR) {
  const r = spawnSync(process.execPath, [join(process.env.OMOTE_WEB_DIR, 'vendor.mjs'), '--check'], { encoding: 'utf8' });
  ok(r.status === 0, 'clients/web/vendor matches package-lock.json', (r.stderr || '').trim());
}

// issue 22's last bullet: the README shows the meeting page and the camera
// switch (the pictures it names are there, PNGs from this test's screenshots)
{
  const readme = readFileSync(join(src, 'README.md'), 'utf8');
  const png = (f) => { try { return readFileSync(join(src, f)).subarray(0, 8).toString('hex') === '89504e470d0a1a0a'; } catch { return false; } };
  const shown = ['deploy/docs/web-meeting.png', 'deploy/docs/camera.png'].filter((f) => readme.includes(`](${f})`) && png(f));
  ok(shown.length === 2 && /meeting\.html/.test(readme) && /Use my camera/.test(readme),
    'README shows the meeting page and the camera switch (deploy/docs/web-meeting.png, camera.png)', shown.join(' '));
}

// --enable-unsafe-swiftshader: with --disable-gpu, WebGL needs Chromium's
// software GL, which recent versions enable only with this flag.
const chromiumArgs = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
  '--disable-component-update', '--no-first-run', '--enable-unsafe-swiftshader', '--use-angle=swiftshader'];
let server = null, browser = null;
try {
  try {
    server = await startServer();
  } catch (e) {
    bail(`server starts and prints the page links: ${e.message}`);
  }
  ok(server.pub && server.view && server.pub !== server.view && server.viewUrl.includes(`view=${server.view}`) &&
    !server.viewUrl.includes(server.pub), 'the server prints the publish link and a view-only link', `${server.url} ${server.viewUrl}`);
  browser = await chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium', headless: true, viewport: { width: 1000, height: 700 },
    args: chromiumArgs,
  });
  await browser.grantPermissions(['clipboard-read', 'clipboard-write'], { origin: server.origin }).catch(() => {});
  const page = watch(browser.pages()[0] || await browser.newPage(), 'main');

  // ---- the demo page: draws, publishes, truthful status ----
  await page.goto(server.url);
  if (!await wait(page, () => window.omote && window.omote.frames > 0 && window.omote.canPublish, null, 30000)) {
    writeFileSync(join(outDir, 'console.log'), logs.join('\n'));
    await shot(page, 'timeout');
    bail(`a frame arrives and the publisher is accepted (${logs.slice(-5).join(' | ')})`);
  }
  ok(true, 'viewer received a frame, publisher accepted');
  ok(await om(page, () => window.omote.status) === 'publishing demo (coeffs)', 'status says publishing',
    await om(page, () => window.omote.status));
  ok(await om(page, () => window.omote.sentSeq) === 0, 'opening the page sends no weights');
  await sleep(500);
  let R = await regions(page);
  const before = await shot(page, 'main-neutral');
  const a = await stats(page, before, null, [R.cheeks, R.mouth, R.forehead], 700);
  ok(a.fg > 0.02 * 700 * 700, 'screenshot is not blank', `${a.fg} foreground pixels`);
  const face = a.regions[0];
  ok(face.r > 90 && face.r > face.g && face.g > face.b && face.r - face.b > 25, 'face region has skin colour',
    `mean rgb ${face.r.toFixed(0)} ${face.g.toFixed(0)} ${face.b.toFixed(0)}`);
  ok(a.regions[1].bright === 0, 'the default mode (COEFFS, the MESH surface: coeffs.test.mjs), mouth closed: no bright sliver between the lips',
    `${a.regions[1].bright} bright pixels of ${a.regions[1].n} in the mouth box ${R.mouth.map(Math.round)}`);
  const rendersIdle = await om(page, () => window.omote.renders);

  await page.locator('#w-happiness').fill('1.2');
  ok(await wait(page, () => window.omote.sentSeq > 0, null, 5000), 'moving a slider publishes an emotion');
  const sent = await om(page, () => window.omote.sentSeq);
  ok(await wait(page, (s) => window.omote.lastFrameSeq >= s, sent), 'an output with the new seq arrives',
    `last ${await om(page, () => window.omote.lastFrameSeq)}`);
  await sleep(1000);
  const after = await shot(page, 'main-happy');
  const b = await stats(page, before, after, [R.mouth, R.forehead]);
  ok(b.regions[0].diff > 1 && b.regions[0].diff > 2 * b.regions[1].diff, 'the mouth region changes',
    `mouth ${b.regions[0].diff.toFixed(2)}, forehead ${b.regions[1].diff.toFixed(2)}`);
  const lat = await om(page, () => window.omote.latencyMs);
  ok(lat !== null && lat > 0, 'latency is shown', `${lat} ms`);
  const rendersNow = await om(page, () => window.omote.renders);
  ok(rendersNow > rendersIdle, 'fps counts renders (they grow when the face moves)', `${rendersIdle} -> ${rendersNow}`);
  ok(/\d/.test(await page.locator('#fps').textContent()), 'the fps figure is shown');

  // ---- share: a view-only link, a read-only viewer that follows ----
  await page.click('#share');
  await wait(page, () => !!window.omote.shared, null, 5000);
  const shared = await om(page, () => window.omote.shared);
  const clip = await om(page, () => navigator.clipboard.readText().catch((e) => `(clipboard: ${e.message})`));
  ok(clip === shared && /copied/.test(await page.locator('#share-note').textContent()),
    'Share copies the view-only link to the clipboard and says so', `${clip}; ${await page.locator('#share-note').textContent()}`);
  const su = new URL(shared);
  ok(su.searchParams.get('view') === server.view && !shared.includes(server.pub),
    'Share gives a link with the view token and never the publish token', shared);
  const viewer = watch(await browser.newPage(), 'viewer');
  await viewer.goto(shared);
  await wait(viewer, () => window.omote.frames > 0 && window.omote.weights);
  await sleep(1500);
  ok(await om(viewer, () => window.omote.status) === 'viewer of demo (coeffs): view-only', 'the shared link opens a viewer',
    await om(viewer, () => window.omote.status));
  ok(await viewer.locator('#w-happiness').isDisabled() && await om(viewer, () => !window.omote.canPublish),
    "the viewer's sliders are read-only");
  ok(await viewer.locator('#w-happiness').inputValue() === '1.2', "the viewer's sliders show the weights the outputs carry",
    `happiness ${await viewer.locator('#w-happiness').inputValue()}`);
  await page.locator('#w-surprise').fill('0.5');
  ok(await wait(viewer, () => document.getElementById('w-surprise').value === '0.5', null, 10000), "the viewer's sliders follow");
  // a second move: two outputs on the viewer's connection give it an
  // interval at least (a busy host may have made it reconnect meanwhile)
  await page.locator('#w-surprise').fill('0.45');
  await wait(viewer, () => document.getElementById('w-surprise').value === '0.45', null, 10000);
  await page.locator('#w-surprise').fill('0.5');
  await wait(viewer, () => document.getElementById('w-surprise').value === '0.5', null, 10000);
  await wait(viewer, () => /\d+ ms/.test(document.getElementById('latency').textContent) && document.getElementById('fresh').textContent !== '–', null, 5000);
  const vlat = (await viewer.locator('#latency').textContent()).trim(), vfresh = (await viewer.locator('#fresh').textContent()).trim();
  ok(/\d+ ms/.test(vlat) && vfresh !== '–', 'the viewer shows a latency (or interval) and the age of what it shows', `${vlat}, ${vfresh}`);
  await shot(viewer, 'viewer');

  // ---- a second publisher on another device (its own browser): the
  // server says one is active, it asks before taking over, sends nothing
  // it did not set; then a tab of the same browser, told the same way ----
  const device2 = await chromium.launchPersistentContext(join(tmp, 'device2'), {
    executablePath: '/usr/bin/chromium', headless: true, viewport: { width: 1000, height: 700 }, args: chromiumArgs });
  const tab2 = watch(device2.pages()[0] || await device2.newPage(), 'device2');
  await tab2.goto(server.url);
  const otherRe = /another publisher drives it \(omote-web\/[\d.]+ from 127\.0\.0\.1\)/;
  ok(await wait(tab2, () => window.omote.publisher === 'standby', null, 10000), 'a publisher on a second device waits: the server says one is active',
    await om(tab2, () => window.omote.status));
  ok(otherRe.test(await om(tab2, () => window.omote.status)) && await tab2.locator('#take-over').isVisible(),
    'it says which (client, address) and offers to take over', await om(tab2, () => window.omote.status));
  await sleep(1000);
  ok(await om(page, () => window.omote.canPublish), 'the first device keeps publishing');
  await shot(tab2, 'device2-standby');
  await tab2.click('#take-over');
  ok(await wait(tab2, () => window.omote.canPublish, null, 10000), 'take over: the second device publishes');
  ok(await wait(page, () => window.omote.publisher === 'taken', null, 10000) &&
    /^taken over by another publisher \(omote-web\/[\d.]+ from 127\.0\.0\.1\)/.test(await om(page, () => window.omote.status)),
  'the first device says it was taken over, and by whom', await om(page, () => window.omote.status));
  ok(await page.locator('#w-happiness').isDisabled() && await page.locator('#take-over').isVisible(),
    'the first device is read-only and offers to take back');
  await sleep(1500);
  ok(await om(tab2, () => window.omote.sentSeq) === 0 && await viewer.locator('#w-happiness').inputValue() === '1.2' &&
    await tab2.locator('#w-happiness').inputValue() === '1.2',
  'taking over resets nothing: no emotion sent, the face keeps its weights, the new device shows them',
  `device2 sent ${await om(tab2, () => window.omote.sentSeq)}, viewer happiness ${await viewer.locator('#w-happiness').inputValue()}`);
  await shot(page, 'tab1-taken-over');
  // the second device leaves: the page taken over notices (it asks again
  // every few seconds) and publishes again by itself, sending nothing
  const seqTaken = await om(page, () => window.omote.sentSeq);
  await device2.close();
  ok(await wait(page, () => window.omote.canPublish && /^publishing demo/.test(window.omote.status), null, 20000),
    'the taker leaves: the first device notices and publishes again by itself', await om(page, () => window.omote.status));
  await sleep(1000);
  ok(await om(page, () => window.omote.sentSeq) === seqTaken && await viewer.locator('#w-happiness').inputValue() === '1.2',
    'and sends nothing by itself (the face keeps its weights)', `sent ${seqTaken} -> ${await om(page, () => window.omote.sentSeq)}`);
  const tab3 = watch(await browser.newPage(), 'tab3');
  await tab3.goto(server.url);
  ok(await wait(tab3, () => window.omote.publisher === 'standby', null, 10000) && otherRe.test(await om(tab3, () => window.omote.status)) &&
    await om(page, () => window.omote.canPublish), 'a second tab of the same browser is told the same way; the first keeps publishing',
  await om(tab3, () => window.omote.status));
  // the waiting tab asks again while the first publishes (refused, still
  // waiting), and publishes once the first leaves
  const asked = await om(tab3, () => window.omote.publisherObj.rechecks || 0);
  ok(await wait(tab3, (n) => window.omote.publisherObj.rechecks > n && window.omote.publisher === 'standby' &&
    window.omote.publisherObj.link.state.state === 'stopped', asked, 15000) && await om(page, () => window.omote.canPublish),
  'the waiting tab asks again, is refused and keeps waiting; the first keeps publishing', await om(tab3, () => window.omote.status));
  await shot(tab3, 'tab3-waiting');
  await om(page, () => window.omote.publisherObj.stop());
  ok(await wait(tab3, () => window.omote.canPublish && /^publishing demo/.test(window.omote.status), null, 20000),
    'the first tab stops publishing: the waiting tab notices and publishes', await om(tab3, () => window.omote.status));
  await sleep(1000);
  ok(await om(tab3, () => window.omote.sentSeq) === 0 && await viewer.locator('#w-happiness').inputValue() === '1.2',
    'the tab that took over sends nothing by itself', `sent ${await om(tab3, () => window.omote.sentSeq)}`);
  await shot(tab3, 'tab3-took-over');
  await om(page, () => window.omote.publisherObj.takeOver());
  ok(await wait(page, () => window.omote.canPublish, null, 10000) && await wait(tab3, () => window.omote.publisher === 'taken', null, 10000),
    'the first tab takes over again; the second says so', await om(tab3, () => window.omote.status));
  await tab3.close();

  // ---- modes: camera kept, mode in the URL, dark mouth in every mode ----
  const box = await page.locator('#view canvas').boundingBox();
  await page.mouse.move(box.x + 350, box.y + 350);
  await page.mouse.down();
  await page.mouse.move(box.x + 300, box.y + 330, { steps: 5 });
  await page.mouse.up();
  await page.mouse.move(box.x + 350, box.y + 350);
  await page.mouse.wheel(0, -200);
  const cam = () => om(page, () => window.omote.view.camera.position.toArray().map((v) => Math.round(v)));
  await sleep(1500);
  // the camera at the moment of the switch (a drag's momentum may still run)
  const cam0 = await om(page, () => {
    const c = window.omote.view.camera.position.toArray().map((v) => Math.round(v)), sel = document.getElementById('mode');
    sel.value = 'frame';
    sel.dispatchEvent(new Event('change'));
    return c;
  });
  ok(await wait(page, () => window.omote.view.grid && window.omote.view.grid.framed, null, 30000), 'frame mode draws');
  await sleep(800);
  ok(new URL(page.url()).searchParams.get('mode') === 'frame', 'the mode goes into the URL', page.url());
  const cam1 = await cam();
  ok(JSON.stringify(cam0) === JSON.stringify(cam1), 'the camera is kept across the mode switch', `${cam0} -> ${cam1}`);
  await shot(page, 'frame-moved-camera');
  await page.click('#reset-view');
  await sleep(800);
  ok(JSON.stringify(await cam()) !== JSON.stringify(cam1), 'reset view puts the camera back', String(await cam()));
  // mouth open in FRAME and MESH: the middle of the mouth is dark in both
  await page.locator('#w-happiness').fill('0.8');
  await page.locator('#w-surprise').fill('1');
  await sleep(2500);
  await wait(page, () => window.omote.weights && window.omote.weights[5] === 1);
  await sleep(1500);
  R = await regions(page);
  const fOpen = await shot(page, 'frame-mouth-open');
  const fo = (await stats(page, fOpen, null, [R.mouthMid])).regions[0];
  await page.selectOption('#mode', 'mesh');
  await wait(page, () => window.omote.view.geo && !window.omote.view.grid && window.omote.frames > 0, null, 30000);
  await sleep(2000);
  R = await regions(page);
  const mOpen = await shot(page, 'mesh-mouth-open');
  const mo = (await stats(page, mOpen, null, [R.mouthMid])).regions[0];
  ok(fo.dark > 0.15 * fo.n && mo.dark > 0.5 * fo.dark, 'mouth open: mesh mode shows the dark cavity FRAME shows',
    `dark pixels in the mouth's middle: frame ${fo.dark}/${fo.n}, mesh ${mo.dark}/${mo.n}`);
  // the ears' outline from the front, MESH against FRAME (silhouette.mjs)
  await placeCamera(page);
  await sleep(1000);
  const mEars = await shot(page, 'mesh-ears');
  const meshTris = await om(page, () => (window.omote.view.refined ? window.omote.view.refined.idx.length / 3 : 0));
  // from behind on either side: the cavity (the mesh's back faces, drawn
  // unlit) never shows on the skin; where the surface turns away (the
  // shoulders' back, the neck, behind the ears) a back face lies just
  // behind the front one, and without the cavity's polygon offset it showed
  // through at their shared edge as a dotted dark line (the demo's: 320 and
  // 216 pixels from these cameras); screenshots with and without it
  const panelW = (await page.locator('#panel').boundingBox()).x - 2;
  for (const [side, x] of [['left', 500], ['right', -500]]) {
    await placeCamera(page, { pos: [x, 60, -600], target: [0, 0, 0] });
    await drawn(page);
    const withBack = await shot(page, `mesh-behind-${side}`);
    await drawn(page, () => { window.omote.view.group.children[0].visible = false; });
    const noBack = await shot(page, `mesh-behind-${side}-no-cavity`);
    await drawn(page, () => { window.omote.view.group.children[0].visible = true; });
    const bs = await backShows(page, withBack, noBack, panelW);
    figure(`MESH from behind ${side}: the cavity's pixels on the skin ${bs.inside}, on the outline ${bs.outline}`);
    ok(bs.inside <= 10, `MESH from behind ${side}: no dark dotted line on the skin (the cavity shows at most 10 pixels inside the outline)`,
      `${bs.inside} pixels, first at ${JSON.stringify(bs.where.slice(0, 8))}`);
  }
  await placeCamera(page);
  await drawn(page);
  await page.selectOption('#mode', 'frame');
  await wait(page, () => window.omote.view.grid && window.omote.view.grid.framed && window.omote.frames > 0, null, 30000);
  await placeCamera(page);
  await sleep(2000);
  const fEars = await shot(page, 'frame-ears');
  const eScr = await om(page, (p) => p.map(([c, r]) => window.omote.gridToScreen(c, r)), [lmPts[58], lmPts[59]]);
  const panelX = (await page.locator('#panel').boundingBox()).x - 2;
  const fe = await ears(page, fEars, eScr[0], eScr[1], panelX), me = await ears(page, mEars, eScr[0], eScr[1], panelX);
  const rev = (e) => [reversals(e.left), reversals(e.right)], far = [distance(me.left, fe.left), distance(me.right, fe.right)];
  const rgh = (e) => [roughness(e.left), roughness(e.right)].map((v) => v.toFixed(2)).join('/');
  figure(`ear outlines from the front (rows E_r/E_l +- 75 px, reversals of 2 px or more, left/right): frame ${rev(fe).join('/')}, mesh ${rev(me).join('/')}; mesh outline to frame's ${far.map((v) => v.toFixed(2)).join('/')} px; roughness (mean |second difference|, px) frame ${rgh(fe)}, mesh ${rgh(me)}`);
  // the view mesh's ears rows where their outline jumps (core/export/
  // basis.c ear_rows): every 7th row only, the tops were spikes 2.9 and
  // 3.3 px from FRAME's outline, turning back 3 times a side
  ok(fe.left.filter((x) => x >= 0).length > 100 && rev(me).every((v, i) => v <= rev(fe)[i] + 1) && far.every((v) => v < 1.5),
    "mesh mode's ears without saw-teeth: their outline turns back at most once more than FRAME's and stays within 1.5 px of it",
    `reversals mesh ${rev(me)}, frame ${rev(fe)}; distance ${far.map((v) => v.toFixed(2))}`);
  // the jaw's outline under the ears, from the same camera (silhouette.mjs)
  const fj = await jaw(page, fEars, eScr[0], eScr[1], panelX), mj = await jaw(page, mEars, eScr[0], eScr[1], panelX);
  const jrev = (e) => [reversals(e.left), reversals(e.right)], jfar = [distance(mj.left, fj.left), distance(mj.right, fj.right)];
  figure(`jaw outlines from the front (70 rows under the ears' rows, left/right): reversals frame ${jrev(fj).join('/')}, mesh ${jrev(mj).join('/')}; mesh outline to frame's ${jfar.map((v) => v.toFixed(2)).join('/')} px`);
  ok(fj.left.filter((x) => x >= 0).length > 60 && fj.right.filter((x) => x >= 0).length > 60 &&
    jrev(mj).every((v, i) => v <= jrev(fj)[i] + 1) && jfar.every((v) => v < 1.5),
  "mesh mode's jaw without saw-teeth: its outline turns back at most once more than FRAME's and stays within 1.5 px of it",
  `reversals mesh ${jrev(mj)}, frame ${jrev(fj)}; distance ${jfar.map((v) => v.toFixed(2))}`);
  // the open mouth's cavity from the same camera (surprise 1, happiness
  // 0.8): the lips' rows keep every column around the slit, so the dark
  // edge follows the lips (7-px steps before: IoU 0.88, edges 1.4 and
  // 1.8 px from FRAME's)
  const mPts = await om(page, (p) => p.map(([c, r]) => window.omote.gridToScreen(c, r)), [43, 44, 51, 52].map((k) => lmPts[k]));
  const mx = mPts.map((p) => p.x), my = mPts.map((p) => p.y);
  const mBox = [Math.min(...mx) - 8, Math.min(...my) - 12, Math.max(...mx) + 8, Math.max(...my) + 30];
  const cav = await cavity(page, mEars, fEars, mBox);
  figure(`open mouth's cavity from the front (box ${mBox.map(Math.round)}): dark pixels mesh ${cav.darkA}, frame ${cav.darkB}, overlap/union ${cav.iou.toFixed(3)}; mesh edges to frame's: top ${cav.top.toFixed(2)} px, bottom ${cav.bottom.toFixed(2)} px; roughness top/bottom mesh ${cav.roughA.map((v) => v.toFixed(2)).join('/')}, frame ${cav.roughB.map((v) => v.toFixed(2)).join('/')}`);
  // FRAME draws both rows of teeth with per-pixel shading (core/warp/
  // teeth.c), the mesh modes both rows too (the lower one from
  // MeshInit.chin) but per vertex (lib/lipgap.js), so the two insides
  // differ by the teeth's blended edges: overlap 0.848, top edge 1.88 px,
  // bottom 1.51 px (the upper row alone: 0.824-0.843, 1.88 and 1.62 px; the
  // dark cavity alone matched at 0.9 and 1.2 px before the teeth, bounds
  // these do not meet); the staircase this guards against shows in the
  // edges' roughness (a 7-px step's corners: ~2 against FRAME's 0.75)
  const rougher = cav.roughA.some((v, i) => v > cav.roughB[i] + 0.5);
  ok(cav.darkB > 500 && cav.iou >= 0.82 && cav.top < 2 && cav.bottom < 2 && !rougher,
    "mouth open: mesh mode's inside of the mouth has FRAME's outline (overlap/union >= 0.82, both edges within 2 px of FRAME's, neither rougher than FRAME's by 0.5)", JSON.stringify(cav));
  // the shoulder's top outline, MESH (its coarse parts refined in the page)
  // against FRAME: a polygon of the back's 28-pixel step lies 6.6 px from
  // FRAME's curve on the demo, the refined curve 5.1
  const fSh = await shoulder(page, fEars, eScr[0], eScr[1], 699), mSh = await shoulder(page, mEars, eScr[0], eScr[1], 699);
  const shFar = distance(mSh, fSh);
  figure(`shoulder outline from the front (the left one on the screen, ${fSh.filter((y) => y >= 0).length} columns): mesh to frame's ${shFar.toFixed(1)} px, reversals mesh ${reversals(mSh)}, frame ${reversals(fSh)}; the refined view mesh has ${meshTris} triangles`);
  ok(fSh.filter((y) => y >= 0).length > 100 && shFar < 5.6 && reversals(mSh) <= reversals(fSh) + 1,
    "mesh mode's shoulders follow FRAME's curve (refined in the page: within 5.6 px, no more turns than FRAME's + 1)",
    `distance ${shFar.toFixed(2)}, reversals ${reversals(mSh)} / ${reversals(fSh)}`);
  await page.click('#reset-view');
  await page.selectOption('#mode', 'basis');
  await wait(page, () => window.omote.view.basis && window.omote.frames > 0, null, 30000);
  await sleep(2000);
  R = await regions(page);
  const bOpen = await shot(page, 'basis-mouth-open');
  const bo = (await stats(page, bOpen, null, [R.mouthMid])).regions[0];
  ok(bo.dark > 0.5 * fo.dark, 'mouth open: basis mode shows the dark cavity too', `${bo.dark}/${bo.n}`);
  await page.selectOption('#mode', 'mesh');
  await wait(page, () => window.omote.view.geo && !window.omote.view.basis && window.omote.frames > 0, null, 30000);
  // the raised upper lip's strip (lib/lipgap.js) stands on the server's
  // slit (MeshInit.slit): its columns and rows, FRAME's lip colours; a
  // page told to ignore it (?slit=0, as with an older server) guesses the
  // slit from the mesh outline and samples the colour from the texture
  const lipOf = (p) => om(p, () => { const l = window.omote.view.lipgap; return l && { source: l.source, server: l.server, columns: l.columns, rows: l.slitRows, lip: Array.from(l.lip) }; });
  const lg = await lipOf(page);
  const guessPage = watch(await browser.newPage(), 'slit-0');
  await guessPage.goto(`${server.viewUrl}&mode=mesh&slit=0`);
  await wait(guessPage, () => window.omote.view.geo && window.omote.frames > 0, null, 30000);
  const lo = await lipOf(guessPage);
  await guessPage.close();
  const sv = lg && lg.server, at = (c) => c - sv.firstColumn;
  const own = lg && sv ? lg.columns.filter((c, i) => at(c) >= 0 && at(c) < sv.rows.length && lg.rows[i] === sv.rows[at(c)] &&
    [0, 1, 2].every((k) => Math.abs(lg.lip[i * 3 + k] - sv.lipRgb[at(c) * 3 + k]) < 1e-6)).length : 0;
  const both = lo && lg ? lo.columns.filter((c) => lg.columns.includes(c)) : [];
  const dLip = both.length ? Math.max(...both.map((c) => Math.max(...[0, 1, 2].map((k) =>
    Math.abs(lo.lip[lo.columns.indexOf(c) * 3 + k] - lg.lip[lg.columns.indexOf(c) * 3 + k]))))) : NaN;
  figure(`the lip strip: ${lg && lg.columns.length} columns on the server's slit (${sv && sv.rows.length} sent, ${own} with its row and colour); ` +
    `?slit=0 guesses ${lo && lo.columns.length} columns from the outline (${both.length} shared), its texture colours within ${dLip.toFixed(3)} of the server's`);
  ok(lg && lg.source === 'server' && sv && own === lg.columns.length && own >= 0.8 * sv.rows.length && lo && lo.source === 'outline' && both.length >= 0.8 * lo.columns.length,
    "the page's lip strip uses the server's slit (MeshInit.slit: every strip column has the server's row and colour; ?slit=0 falls back to the outline's guess)",
    JSON.stringify({ lg: lg && { source: lg.source, n: lg.columns.length, own }, lo: lo && { source: lo.source, n: lo.columns.length } }));

  // ---- FRAME: packed = raw, sub-rectangle updates, a worker decodes ----
  const fpages = [];
  for (const codec of ['packed', 'raw']) {
    const p = watch(await browser.newPage(), codec);
    await p.goto(`${server.viewUrl}&mode=frame` + (codec === 'raw' ? '&codec=raw' : ''));
    await wait(p, () => window.omote.picture && window.omote.picture(), null, 30000);
    fpages.push(p);
  }
  const joined = await om(fpages[0], () => window.omote.picture().frameNo);
  for (let v = 0; v <= 1; v += 0.25) { await page.locator('#w-happiness').fill(v.toFixed(2)); await sleep(200); }
  await wait(fpages[0], (f) => window.omote.picture().frameNo > f, joined);
  // both viewers at the avatar's last frame (no more changes coming)
  for (let i = 0; i < 60; i++) {
    await sleep(500);
    const f = [];
    for (const p of fpages) f.push(await om(p, () => window.omote.picture().frameNo));
    if (f[0] === f[1] && i > 2) break;
  }
  const pk = await om(fpages[0], () => ({ pic: window.omote.picture(), errors: window.omote.errors, g: [window.omote.view.grid.cols, window.omote.view.grid.rows] }));
  const rw = await om(fpages[1], () => ({ pic: window.omote.picture(), errors: window.omote.errors }));
  ok(pk.pic && rw.pic && pk.errors.length === 0 && pk.pic.frameNo === rw.pic.frameNo && pk.pic.frameNo > joined &&
    pk.pic.packedDeltas > 0 && pk.pic.rangeSum === rw.pic.rangeSum && Math.abs(pk.pic.rgbSum - rw.pic.rgbSum) < 0.01 * rw.pic.rgbSum,
  'FRAME_PACKED decodes in the worker to the FRAME_RAW picture (range exact, colour within 1 %)', JSON.stringify([pk.pic, rw.pic]));
  const frames = pk.pic.frames, whole = pk.g[0] * pk.g[1];
  const perFrame = (v) => `${(v / frames / whole * 100).toFixed(1)} %`;
  figure(`FRAME texture updates: ${frames} frames (${pk.pic.keys} key), rectangles of ${perFrame(pk.pic.rectPixels)} of the grid per frame, uploaded ${perFrame(pk.pic.updatedPixels)}`);
  ok(pk.pic.keys === 1 && frames > 1 && pk.pic.updatedPixels - whole <= pk.pic.rectPixels - whole && pk.pic.updatedPixels < frames * whole,
    'FRAME uploads the whole textures only for the key frame, then only the box of changed texels of each rectangle (one sub-image per texture)',
    `${pk.pic.updatedPixels} texels uploaded, ${pk.pic.rectPixels} in rectangles, ${frames} frames`);
  // from behind: the quads across the cylinder grid's seam are drawn (no
  // dark line down the back of the head)
  const fb = fpages[0];
  await placeCamera(fb, { pos: [0, 40, -800], target: [0, 40, 0] });
  await sleep(1500);
  const seam = await om(fb, () => [60, 300].map((r) => window.omote.gridToScreen(0, r)));
  const backShot = await shot(fb, 'frame-back');
  const sb = (await stats(fb, backShot, null, [[Math.min(seam[0].x, seam[1].x) - 2, seam[0].y, Math.max(seam[0].x, seam[1].x) + 2, seam[1].y]])).regions[0];
  ok(sb.n > 100 && sb.dark < 0.05 * sb.n, 'FRAME from behind: no dark line along the grid\'s seam', `${sb.dark} dark of ${sb.n} pixels in the strip`);
  for (const p of fpages) await p.close();
  // a 3 s drag of the happiness slider on the publishing page in FRAME
  // (Envelopes parsed on the main thread as before, ?decode=main, then in
  // the worker) and in MESH mode: pointer moves the page handled, its
  // renders per second (drag.mjs; figures, not assertions: the host's load
  // decides them); what can be checked: the worker parsed every Frame of
  // the worker run and none of the other, and the picture is right after
  for (const [mode, decode] of [['frame', 'main'], ['frame', 'worker'], ['mesh', 'worker']]) {
    await om(page, (d) => { window.omote.view.opts.decode = d; }, decode);
    await page.selectOption('#mode', mode);
    await wait(page, (m) => window.omote.frames > 0 && (m === 'frame' ? window.omote.view.grid && window.omote.view.grid.framed : window.omote.view.geo && !window.omote.view.grid), mode, 30000);
    await sleep(1500);
    const pic0 = mode === 'frame' ? await om(page, () => window.omote.picture()) : null;
    const d = await dragFigures(page), rc = await renderCost(page);
    // this drag's frames (the same FRAME connection may have had the other's)
    const pic1 = mode === 'frame' ? await wait(page, (f) => window.omote.picture().frames > f, pic0.frames, 20000) && await om(page, () => window.omote.picture()) : null;
    const pic = pic1 && { ...pic1, frames: pic1.frames - pic0.frames, skipped: pic1.skipped - pic0.skipped, parsedInWorker: pic1.parsedInWorker - pic0.parsedInWorker,
      uploadMs: pic1.uploadMs - pic0.uploadMs, indexMs: pic1.indexMs - pic0.indexMs, indexBuilds: pic1.indexBuilds - pic0.indexBuilds, coarseRenders: pic1.coarseRenders - pic0.coarseRenders };
    const cost = (c) => `${c.ms.toFixed(0)} ms (${c.vertexMs.toFixed(0)} of it the ${c.triangles} triangles, the rest ${(c.pixels / 1e3).toFixed(0)} k pixels' fragments)`;
    const name = mode === 'frame' ? `FRAME mode (Envelopes parsed ${decode === 'main' ? 'on the main thread' : 'in the worker'})` : 'MESH mode';
    figure(`${name}, a ${d.seconds.toFixed(1)} s slider drag: ${d.sent} pointer moves taken, ${d.moves} handled, ${d.inputs} slider inputs, ${d.fps.toFixed(1)} renders/s, ${d.outputs} outputs; one render ${cost(rc)}` +
      (rc.coarse ? `, while moving ${cost(rc.coarse)}` : '') +
      (pic ? ` (${pic.skipped} of ${pic.frames} frames skipped by the worker, covered by a later one; ${pic.coarseRenders} of the renders coarse;` +
        ` per frame ${(pic.uploadMs / Math.max(1, pic.frames - pic.skipped)).toFixed(1)} ms copying and uploading the changed box, ${pic.indexBuilds} index rebuilds of ${(pic.indexMs / Math.max(1, pic.indexBuilds)).toFixed(0)} ms)` : '') +
      `; host load average ${readFileSync('/proc/loadavg', 'utf8').split(' ').slice(0, 3).join(' ')}`);
    ok(d.inputs > 0, `the slider drag is handled in ${name}`, `${d.inputs} inputs`);
    if (mode === 'frame') {
      // moving: the coarse picture; once still, the full detail again
      ok(pic && pic.coarseRenders > 0 && await wait(page, () => !window.omote.view.grid.moving && window.omote.view.grid.meshes.front.visible &&
        window.omote.view.renderer.getPixelRatio() === window.omote.view.pixelRatio, null, 10000),
      `${name}: the drag drew the coarse picture, the full one once still`, JSON.stringify(pic));
      ok(pic && pic.frames > 0 && pic.parsedInWorker === (decode === 'worker' ? pic.frames : 0),
        `${name}: ${decode === 'worker' ? 'the worker parsed every Frame (the page none)' : 'the page parsed every Frame'}`, JSON.stringify(pic));
    }
    if (pic && decode === 'worker') {
      // the picture after the drag: the page's FRAME equals a fresh
      // viewer's key frame of the same frame (range exact, colour within 1 %)
      const fresh = watch(await browser.newPage(), 'frame-check');
      await fresh.goto(`${server.viewUrl}&mode=frame`);
      let same = false, a = null, b = null;
      for (let i = 0; i < 60 && !same; i++) {
        await sleep(500);
        a = await om(page, () => window.omote.picture());
        b = await om(fresh, () => window.omote.picture && window.omote.picture());
        same = b && a.frameNo === b.frameNo && a.rangeSum === b.rangeSum && Math.abs(a.rgbSum - b.rgbSum) < 0.01 * b.rgbSum;
      }
      ok(same && (await om(page, () => window.omote.errors.length)) === 0,
        'after the drag the picture the worker built is a fresh viewer\'s (range exact, colour within 1 %)', JSON.stringify([a, b]));
      await shot(page, 'frame-after-drag');
      await fresh.close();
    }
  }
  await om(page, () => { window.omote.view.opts.decode = 'worker'; });
  // the mouth closed (neutral) in MESH and BASIS: no bright sliver between
  // the lips (the first check looked at COEFFS; the view mesh keeps the
  // slit's rows, every column along the lips)
  await page.locator('#panel .presets button', { hasText: 'neutral' }).first().click();
  await wait(page, () => window.omote.weights && window.omote.weights.every((v) => v === 0), null, 20000);
  for (const m of ['basis', 'mesh']) {
    await page.selectOption('#mode', m);
    await wait(page, (mm) => window.omote.view.geo && !window.omote.view.grid && (mm === 'basis') === !!window.omote.view.basis &&
      window.omote.frames > 0, m, 30000);
    await drawn(page);
    R = await regions(page);
    const closed = await shot(page, `${m}-mouth-closed`);
    const mc = (await stats(page, closed, null, [R.mouth])).regions[0];
    ok(mc.bright === 0 && mc.r > 90, `${m} mode, mouth closed: no bright sliver between the lips`,
      `${mc.bright} bright pixels of ${mc.n} in the mouth box, mean red ${mc.r.toFixed(0)}`);
  }

  // ---- restart under the open pages ----
  await page.locator('#w-happiness').fill('1.5');
  await sleep(1500);
  // a camera of the user's (kept across the reconnect)
  await placeCamera(page, { pos: [260, 90, 640], target: [0, 30, 0] });
  const camBefore = await om(page, () => window.omote.view.camera.position.toArray().map((v) => Math.round(v)));
  const port = server.port;
  await stopServer(server);
  ok(await wait(page, () => /^reconnecting .*next try in \d+ s/.test(window.omote.status), null, 10000),
    'server gone: the page says it reconnects and when it tries next', await om(page, () => window.omote.status));
  await shot(page, 'restart-reconnecting');
  // with backoff: the next try after the first failed one waits twice as
  // long (jitter aside: Link.backoff is the undithered delay)
  const b1 = await om(page, () => window.omote.view.link.backoff);
  await wait(page, (b) => window.omote.view.link.backoff > b, b1, 15000);
  const b2 = await om(page, () => window.omote.view.link.backoff);
  ok(b1 > 0 && b2 === Math.min(2 * b1, 15000), 'a dropped connection is retried with backoff (each failed try doubles the wait)', `${b1} -> ${b2} ms`);
  server = await startServer(port);
  ok(server.pub === su.searchParams.get('view') ? false : server.view === su.searchParams.get('view'),
    'after a restart the demo keeps its tokens', `${server.view}`);
  ok(await wait(page, () => window.omote.canPublish && window.omote.ready, null, 30000) &&
    await om(page, () => window.omote.status) === 'publishing demo (mesh)', 'the open page reconnects by itself and publishes again',
  await om(page, () => window.omote.status));
  await wait(page, () => window.omote.frames > 0 && window.omote.view.geo, null, 30000);
  await sleep(800);
  const camAfter = await om(page, () => window.omote.view.camera.position.toArray().map((v) => Math.round(v)));
  ok(JSON.stringify(camBefore) === JSON.stringify(camAfter), 'the camera is kept across the reconnect', `${camBefore} -> ${camAfter}`);
  ok(await wait(viewer, () => window.omote.ready && document.getElementById('w-happiness').value === '1.5', null, 30000),
    "the viewer reconnects and the page's weights come back", await viewer.locator('#w-happiness').inputValue());
  const s2 = await om(page, () => window.omote.sentSeq);
  await page.locator('#w-happiness').fill('0.3');
  ok(await wait(page, (s) => window.omote.lastFrameSeq > s, s2), 'and its slider moves the face again');
  await shot(page, 'restart-back');

  // ---- NOT_READY retried: an enrolled avatar with --load-on-demand ----
  const adminToken = readFileSync(join(store, 'admin-token'), 'utf8').trim();
  const en = spawnSync(cliExe, ['enroll', '--url', `ws://127.0.0.1:${server.port}`, '--avatar', 'ada',
    '--scan', join(src, 'core/data/demo/scan.exr'), '--landmarks', landmarks], { encoding: 'utf8', env: { ...process.env, OMOTE_ADMIN_TOKEN: adminToken }, timeout: 120000 });
  const adaPub = (en.stdout.match(/publish_token=(\w+)/) || [])[1], adaView = (en.stdout.match(/view_token=(\w+)/) || [])[1];
  ok(en.status === 0 && adaPub && adaView, 'an avatar enrols', en.stderr);
  await stopServer(server);
  server = await startServer(port, ['--load-on-demand']);
  const nr = watch(await browser.newPage(), 'not-ready');
  await nr.goto(`${server.origin}/?avatar=ada&token=${adaPub}&view=${adaView}`);
  const sawNotReady = await wait(nr, () => /not ready yet.*next try in \d+ s/.test(window.omote.status), null, 15000);
  ok(sawNotReady, 'the first open of an avatar still loading says not ready and when it tries next', await om(nr, () => window.omote.status));
  if (sawNotReady) await shot(nr, 'not-ready');
  ok(await wait(nr, () => window.omote.canPublish && window.omote.frames > 0, null, 60000), 'NOT_READY is retried until it works',
    await om(nr, () => window.omote.status));
  await nr.close();
  // an avatar the server does not have: 'gone', and when it tries next
  const gone = watch(await browser.newPage(), 'gone');
  await gone.goto(`${server.origin}/?avatar=nobody&view=${'0'.repeat(32)}`);
  ok(await wait(gone, () => /^gone: the server has no avatar 'nobody'; next try in \d+ s/.test(window.omote.status), null, 20000) &&
    await om(gone, () => window.omote.statusLevel) === 'error', "an avatar the server does not have: the page says it is gone and when it tries next",
  await om(gone, () => window.omote.status));
  await gone.close();

  // ---- phone layout, folding, keyboard ----
  const phone = watch(await browser.newPage({ viewport: { width: 390, height: 844 } }), 'phone');
  await phone.setViewportSize({ width: 390, height: 844 });
  await phone.goto(server.url);
  await wait(phone, () => window.omote.frames > 0, null, 30000);
  await sleep(1200);
  const pshot = await shot(phone, 'phone');
  const panel = await phone.locator('#panel').boundingBox();
  const ph = await stats(phone, pshot, null, [[0, 0, 389, panel.y - 1]], 390);
  ok(panel.y > 844 * 0.45 && panel.width <= 390, 'phone: the panel sits at the bottom, within the screen', JSON.stringify(panel));
  ok(ph.fg > 0.05 * 390 * panel.y, 'phone: the face is visible above the panel', `${ph.fg} foreground pixels`);
  await phone.click('#fold');
  await sleep(300);
  const folded = await phone.locator('#panel').boundingBox();
  ok(folded.height < panel.height / 2 && await phone.locator('#fold').getAttribute('aria-expanded') === 'false', 'the panel folds', JSON.stringify(folded));
  await shot(phone, 'phone-folded');
  await phone.click('#fold');
  await phone.click('#take-over');   // the main page publishes
  await wait(phone, () => window.omote.canPublish, null, 10000);
  const k0 = await om(phone, () => window.omote.sentSeq);
  await phone.locator('#w-anger').focus();
  for (let i = 0; i < 10; i++) await phone.keyboard.press('ArrowRight');
  await sleep(500);
  ok(await phone.locator('#w-anger').inputValue() === '0.1' && await om(phone, () => window.omote.sentSeq) > k0,
    'the sliders work from the keyboard', await phone.locator('#w-anger').inputValue());
  const labelBox = await phone.locator('label[for=w-anger]').boundingBox(), trackBox = await phone.locator('#w-anger').boundingBox();
  const outBox = await phone.locator('output[for=w-anger]').boundingBox();
  ok(labelBox.x + labelBox.width <= trackBox.x && trackBox.x + trackBox.width + 4 <= outBox.x, 'labels and values do not touch the slider track',
    JSON.stringify([labelBox, trackBox, outBox].map((r) => Math.round(r.x) + '+' + Math.round(r.width))));
  await phone.click('#fullscreen');
  const full = await wait(phone, () => !!document.fullscreenElement, null, 5000);
  await phone.click('#fullscreen');
  ok(full && await wait(phone, () => !document.fullscreenElement, null, 5000), 'the fullscreen button enters fullscreen, and a second press leaves it');
  await page.click('#take-over').catch(() => {});
  await phone.close();
  await viewer.close();
  await page.close();

  // ---- a meeting: 9 tiles (yours + 8), from a JSON file; join and leave ----
  const tilesJson = [{ avatar: 'demo', publish: server.pub, name: 'me' }];
  for (let i = 1; i <= 7; i++) tilesJson.push({ avatar: 'demo', view: server.view, name: `guest ${i}` });
  tilesJson.push({ avatar: 'ada', view: adaView, name: 'Ada' });
  writeFileSync(join(web, 'team.json'), JSON.stringify({ title: 'stand-up', tiles: tilesJson }));
  const meet = watch(await browser.newPage({ viewport: { width: 1280, height: 800 } }), 'meeting');
  await meet.goto(`${server.origin}/meeting.html?config=team.json`);
  const allLive = await wait(meet, () => window.omote.tiles.length === 9 && window.omote.tiles.every((t) => t.link.state === 'open' && t.view.outputs > 0) &&
    window.omote.me && window.omote.me.publisher.publishing, null, 60000);
  ok(allLive, 'a meeting of 9 tiles from a JSON file: every tile live, yours publishing',
    JSON.stringify(await om(meet, () => window.omote.tiles.map((t) => t.statusText))));
  // your own tile: the six sliders and the presets, which publish
  const meSeq = await om(meet, () => window.omote.me.publisher.sentSeq);
  const meCtl = await om(meet, () => [document.querySelectorAll('#me-controls input[type=range]:not([disabled])').length,
    document.querySelectorAll('#me-controls .presets button').length, document.querySelectorAll('#grid input[type=range]').length]);
  await meet.locator('#me-controls .presets button', { hasText: 'happiness' }).first().click();
  ok(meCtl[0] === 6 && meCtl[1] >= 6 && meCtl[2] === 0 && await wait(meet, (q) => window.omote.me.publisher.sentSeq > q, meSeq, 10000),
    'your tile has the six sliders and the presets (the others none), and a preset publishes', JSON.stringify(meCtl));
  // drive your face for 10 s, as a person moving a slider would
  await om(meet, () => {
    let t = 0;
    window.drive = setInterval(() => { t += 0.1; window.omote.me.publisher.setWeights([0, 0, 0, 1 + Math.sin(t * 2), 0, 0.5 + 0.5 * Math.sin(t * 3)], 0); }, 100);
  });
  await sleep(1500);
  const r0 = await om(meet, () => window.omote.tiles.map((t) => t.view.renders)), o0 = await om(meet, () => window.omote.tiles.map((t) => t.view.outputs));
  const c0 = chromiumCpu(), t0 = Date.now();
  await sleep(10000);
  const r1 = await om(meet, () => window.omote.tiles.map((t) => t.view.renders)), o1 = await om(meet, () => window.omote.tiles.map((t) => t.view.outputs));
  const c1 = chromiumCpu(), secs = (Date.now() - t0) / 1000;
  await om(meet, () => clearInterval(window.drive));
  const fps = r1.map((v, i) => (v - r0[i]) / secs), outs = o1.map((v, i) => (v - o0[i]) / secs);
  const cpu = (c1 - c0) / secs * 100, ls = await om(meet, () => window.omote.loopStats);
  const load = readFileSync('/proc/loadavg', 'utf8').split(' ').slice(0, 3).join(' ');
  figure(`meeting: main thread ${(ls.ms / ls.frames).toFixed(1)} ms per animation frame drawing all tiles (${ls.frames} frames); host load average ${load}`);
  figure(`meeting, 9 tiles (MESH, 1280x800, SwiftShader, ${secs.toFixed(1)} s, publisher at 10 Hz): renders/s per tile ${fps.map((v) => v.toFixed(1)).join(' ')}; outputs/s ${outs.map((v) => v.toFixed(1)).join(' ')}; chromium CPU ${cpu.toFixed(0)} % of one core in all, ${(cpu / 9).toFixed(1)} % per tile`);
  ok(fps.slice(0, 8).every((v) => v > 0), 'with 9 tiles every live tile keeps rendering', fps.map((v) => v.toFixed(1)).join(' '));
  const bars = await om(meet, () => [...document.querySelectorAll('.tile')].map((t) => [t.querySelector('.name').textContent,
    t.querySelector('.tstatus').textContent, t.querySelector('.fresh').textContent]));
  ok(bars.length === 9 && bars.every(([n, st, fr]) => n && st && /now|s ago/.test(fr)) && bars[0][0] === 'me' && bars[8][0] === 'Ada',
    'every tile shows its name, its status and the age of what it shows', JSON.stringify(bars));
  await shot(meet, 'meeting-9');
  await meet.locator('.tile').nth(3).locator('.leave').click();
  ok(await om(meet, () => window.omote.tiles.length === 8 && document.querySelectorAll('.tile').length === 8), 'a tile leaves without a reload');
  await meet.fill('#join-avatar', 'demo');
  await meet.fill('#join-token', server.view);
  await meet.fill('#join-name', 'late');
  await meet.click('#join button');
  ok(await wait(meet, () => window.omote.tiles.length === 9 && window.omote.tiles[8].link.state === 'open', null, 20000) &&
    await om(meet, () => window.omote.tiles[8].name === 'late'), 'a tile joins without a reload');
  await sleep(1500);
  await shot(meet, 'meeting-joined');
  await meet.close();
  // the URL form, on a phone
  const mphone = watch(await browser.newPage({ viewport: { width: 390, height: 844 } }), 'meeting-phone');
  await mphone.goto(`${server.origin}/meeting.html?me=demo:${server.pub}:me&tile=demo:${server.view}:guest&tile=ada:${adaView}:Ada&tile=demo:nothex:bad`);
  ok(await wait(mphone, () => window.omote.tiles.length === 3 && window.omote.tiles.every((t) => t.link.state === 'open'), null, 30000) &&
    /tile 3: view token of 'demo' is not 32 lowercase hex digits/.test(await mphone.locator('#summary').textContent()),
  'a meeting from the URL; a bad tile is refused by name', await mphone.locator('#summary').textContent());
  await sleep(1500);
  await shot(mphone, 'meeting-phone');
  await mphone.close();

  // ---- the camera switch, in a chromium with a fake camera (camera.mjs) ----
  await cameraCase({ ok, note, figure, server, cliExe, src, outDir, tmp, watch, wait, om, sleep });
} catch (e) {
  ok(false, `unexpected: ${e.stack}`);
} finally {
  writeFileSync(join(outDir, 'console.log'), logs.join('\n'));
  writeFileSync(join(outDir, 'figures.txt'), figures.join('\n') + '\n');
  if (browser) await browser.close();
  if (server) server.proc.kill('SIGTERM');
  rmSync(tmp, { recursive: true, force: true });
}
done();
