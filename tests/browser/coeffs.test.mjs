// Browser test of the web client's COEFFS mode (TAP output; issue 24): the
// real omote-server with the demo avatar, Debian's chromium (software
// WebGL2) driven by playwright-core. A MESH page publishes an expression; a
// COEFFS page evaluating Psi alpha in its vertex shader, and one on the CPU
// fallback, must draw the same face as the MESH page (pixel check), and the
// COEFFS page's render rate while the expression moves at 30 Hz is printed
// (a figure, not an assertion). In surprise the demo's closed eyes open:
// MESH and both COEFFS pages draw the dark iris and pupil and the light
// sclera where FRAME's picture has them (the overlap of those pixels in
// each eye's box, from one close camera; coeffs-eyes-*.png), and ?eyes=0
// (what an old client draws) shows none.
//   node coeffs.test.mjs OUTDIR SOURCE-ROOT SERVER
// (web.test.mjs's arguments, so that run.sh runs either:
// OMOTE_BROWSER_TEST=coeffs.test.mjs)
import { mkdtempSync, rmSync, writeFileSync, mkdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';
import { done, installPixels, ok } from './lib.mjs';
import { startDemoServer } from './harness.mjs';
import { placeCamera } from './silhouette.mjs';
import { eyeCamera, eyeOutline, screenBox, eyeClasses, iou } from './eyes.mjs';

const [outDir, src, serverExe] = process.argv.slice(2);
const store = mkdtempSync(join(tmpdir(), 'omote-coeffs-store-'));
const serverArgs = ['--port', '0', '--store', store, '--web-root', join(src, 'clients/web')];

const startServer = () => startDemoServer(serverExe, serverArgs);

const until = async (page, fn, arg, ms = 120000) => page.waitForFunction(fn, arg, { timeout: ms, polling: 100 });

// Mean absolute difference per channel and the share of pixels differing
// by more than 32 (of 255) in any channel, where either picture is not the
// background, decoded in the page.
async function diff(page, a, b, maxX) {
  await installPixels(page);
  return page.evaluate(async ({ a64, b64, maxX }) => {
    const ia = await window.omotePixels(a64), ib = await window.omotePixels(b64), w = ia.w;
    const A = ia.d, B = ib.d, bg = [A[0], A[1], A[2]];
    let sum = 0, cnt = 0, far = 0;
    for (let i = 0; i < A.length; i += 4) {
      if ((i / 4) % w >= maxX) continue;   // the panel
      const isbg = (P) => Math.abs(P[i] - bg[0]) + Math.abs(P[i + 1] - bg[1]) + Math.abs(P[i + 2] - bg[2]) < 6;
      if (isbg(A) && isbg(B)) continue;
      let m = 0;
      for (let k = 0; k < 3; k++) { const d = Math.abs(A[i + k] - B[i + k]); sum += d; m = Math.max(m, d); }
      cnt++;
      if (m > 32) far++;
    }
    return { mean: sum / Math.max(cnt, 1) / 3, far: far / Math.max(cnt, 1), pixels: cnt };
  }, { a64: a.toString('base64'), b64: b.toString('base64'), maxX });
}

const profile = mkdtempSync(join(tmpdir(), 'omote-chromium-'));
mkdirSync(outDir, { recursive: true });
let server = null, browser = null;
try {
  server = await startServer();
  ok(true, 'server prints the page URL', server.url);
  browser = await chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium', headless: true, viewport: { width: 800, height: 600 },
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
      '--disable-component-update', '--no-first-run', '--enable-unsafe-swiftshader', '--use-angle=swiftshader'],
  });
  // folds=0 on every page: the fold shading is computed from the CPU's
  // positions, which COEFFS on the GPU does not have; this test compares
  // the displaced surfaces, Psi alpha against MESH's deltas.
  const viewUrl = server.url.replace('token=', 'view=') + '&folds=0';
  const pub = await browser.newPage();
  await pub.goto(server.url + '&mode=mesh&folds=0');
  const gpu = await browser.newPage();
  await gpu.goto(viewUrl);   // no mode: the default
  const cpu = await browser.newPage();
  await cpu.goto(viewUrl + '&mode=coeffs&coeffs=cpu');
  const pages = [pub, gpu, cpu];
  for (const p of pages) await until(p, () => window.omote && window.omote.ready && window.omote.frames > 0);
  await until(pub, () => window.omote.canPublish);
  ok(await gpu.evaluate(() => window.omote.mode) === 'coeffs', 'COEFFS is the default mode with WebGL2');
  ok(await gpu.evaluate(() => window.omote.coeffsPath) === 'gpu', 'the COEFFS page evaluates Psi alpha on the GPU');
  ok(await cpu.evaluate(() => window.omote.coeffsPath) === 'cpu', '?coeffs=cpu takes the CPU fallback');

  // one expression, then every page on the same, last frame
  await pub.getByRole('button', { name: 'happily surprised', exact: true }).click();
  await until(pub, () => window.omote.sentSeq > 0);
  const seq = await pub.evaluate(() => window.omote.sentSeq);
  for (const p of pages) await until(p, (s) => window.omote.lastFrameSeq >= s, seq);
  await new Promise((r) => setTimeout(r, 1500));   // the 300 ms ease is over
  const nos = await Promise.all(pages.map((p) => p.evaluate(() => window.omote.lastFrameNo)));
  ok(nos[0] === nos[1] && nos[1] === nos[2], 'all three pages show the same frame', nos.join(' '));
  const shot = async (p, name) => {
    await p.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    const b = await p.locator('#view canvas').screenshot();
    writeFileSync(join(outDir, `coeffs-${name}.png`), b);
    return b;
  };
  const [sm, sg, sc] = [await shot(pub, 'mesh'), await shot(gpu, 'gpu'), await shot(cpu, 'cpu')];
  // left of the control panel, which floats over the canvas
  const maxX = Math.floor(await pub.evaluate(() => document.getElementById('panel').getBoundingClientRect().left)) - 2;
  const dg = await diff(pub, sm, sg, maxX), dc = await diff(pub, sm, sc, maxX);
  ok(dc.pixels > 10000 && dc.mean < 1 && dc.far < 0.001, 'COEFFS on the CPU draws the MESH page\'s face',
    `mean ${dc.mean.toFixed(3)}, ${(100 * dc.far).toFixed(3)} % of ${dc.pixels} px over 32`);
  ok(dg.pixels > 10000 && dg.mean < 1 && dg.far < 0.001, 'COEFFS on the GPU draws the MESH page\'s face',
    `mean ${dg.mean.toFixed(3)}, ${(100 * dg.far).toFixed(3)} % of ${dg.pixels} px over 32`);

  // surprise opens the demo's closed eyes: FRAME paints an eyeball, and
  // the mesh pages draw it too (lib/eyes.js); ?eyes=0, as an old client,
  // shows the closed lid stretched
  const frame = await browser.newPage();
  await frame.goto(viewUrl + '&mode=frame');
  const old = await browser.newPage();
  await old.goto(viewUrl + '&mode=mesh&eyes=0');
  for (const p of [frame, old]) await until(p, () => window.omote && window.omote.ready && window.omote.frames > 0);
  ok(await pub.evaluate(() => window.omote.view.eyes && window.omote.view.eyes.eyes.length) === 2,
    'MeshInit carries the demo\'s two closed eyes');
  ok(await old.evaluate(() => window.omote.view.eyes) === null, '?eyes=0 draws none');
  await pub.getByRole('button', { name: 'surprise', exact: true }).click();
  await until(pub, (s) => window.omote.sentSeq > s, seq);
  const seq2 = await pub.evaluate(() => window.omote.sentSeq);
  const all = [pub, gpu, cpu, frame, old];
  for (const p of all) await until(p, (s) => window.omote.lastFrameSeq >= s, seq2);
  await new Promise((r) => setTimeout(r, 1500));   // the ease is over
  const cam = await eyeCamera(pub);
  for (const p of all) await placeCamera(p, cam);
  const eyes = await eyeOutline(pub);
  const lift = await Promise.all([pub, gpu, cpu].map((p) => p.evaluate(() => window.omote.view.eyes.openings())));
  ok(eyes.length === 2 && eyes.every((e) => e.open > 8), 'surprise opens both eyes (MESH: MeshDelta.eye_lifts)',
    `openings ${lift.map((l) => l.map((o) => o.toFixed(2)).join('/')).join(' ')} mm (MESH, COEFFS GPU, CPU)`);
  ok(lift.every((l) => l.every((o, k) => Math.abs(o - lift[0][k]) < 0.02)),
    'COEFFS\' openings from alpha and the lift rows are MESH\'s');
  const sFrame = await shot(frame, 'eyes-frame'), sMesh = await shot(pub, 'eyes-mesh');
  const sGpu = await shot(gpu, 'eyes-gpu'), sCpu = await shot(cpu, 'eyes-cpu'), sOld = await shot(old, 'eyes-old');
  for (let k = 0; k < eyes.length; k++) {
    const box = await screenBox(frame, eyes[k].pts);
    const F = await eyeClasses(frame, sFrame, box);
    const side = k ? 'left' : 'right';
    ok(F.dark.length > 100 && F.sclera.length > 100, `FRAME's ${side} eye shows iris and sclera`,
      `box ${box.x0}-${box.x1} x ${box.y0}-${box.y1}: ${F.dark.length} dark, ${F.sclera.length} sclera px`);
    for (const [name, png] of [['MESH', sMesh], ['COEFFS (GPU)', sGpu], ['COEFFS (CPU)', sCpu]]) {
      const M = await eyeClasses(frame, png, box);
      const di = iou(F.dark, M.dark), si = iou(F.sclera, M.sclera);
      ok(di > 0.6 && si > 0.4, `${name}'s ${side} eye: the dark iris and pupil and the light sclera where FRAME's are`,
        `dark ${M.dark.length} px, overlap ${di.toFixed(2)}; sclera ${M.sclera.length} px, overlap ${si.toFixed(2)}`);
    }
    const O = await eyeClasses(frame, sOld, box);
    ok(O.sclera.length < 0.2 * F.sclera.length, `?eyes=0 (an old client): no sclera in the ${side} eye`,
      `${O.dark.length} dark, ${O.sclera.length} sclera px`);
  }
  await frame.close();
  await old.close();

  // render rate while the expression moves: a COEFFS page that also
  // publishes (in front: background pages' animation frames are
  // throttled) moves its slider at 30 Hz for 3 s
  await pub.close();
  await cpu.close();
  await gpu.close();
  const live = await browser.newPage();
  await live.goto(server.url);
  await live.bringToFront();
  await until(live, () => window.omote && window.omote.canPublish && window.omote.frames > 0 && window.omote.coeffsPath);
  const r0 = await live.evaluate(() => [window.omote.renders, window.omote.frames]);
  const t0 = Date.now();
  await live.evaluate(() => new Promise((done) => {
    const s = document.getElementById('w-happiness');
    let k = 0;
    const id = setInterval(() => {
      s.value = String(Math.sin(k++ / 5) + 0.5);
      s.dispatchEvent(new Event('input'));
      if (k >= 90) { clearInterval(id); done(); }
    }, 33);
  }));
  const r1 = await live.evaluate(() => [window.omote.renders, window.omote.frames]);
  const s = (Date.now() - t0) / 1000;
  console.log(`# COEFFS page (${await live.evaluate(() => window.omote.coeffsPath)}, software WebGL2): ${((r1[0] - r0[0]) / s).toFixed(1)} renders/s, ` +
    `${((r1[1] - r0[1]) / s).toFixed(1)} outputs/s while the publisher moves at 30 Hz`);
  ok(r1[1] > r0[1], 'the COEFFS page keeps showing outputs while the expression moves');
  ok(await live.evaluate(() => window.omote.errors.length) === 0, 'no error on the COEFFS page');
} catch (e) {
  ok(false, `browser run: ${e.message}`);
} finally {
  if (browser) await browser.close();
  if (server) server.proc.kill('SIGTERM');
  rmSync(profile, { recursive: true, force: true });
  rmSync(store, { recursive: true, force: true });
}
done();
