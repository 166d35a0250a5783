// Browser test of the texture's seam down the back of the head (TAP output;
// issue 22): the view mesh closes the cylinder, and its triangles between
// the last columns and column 0 would sample the whole texture backwards
// (a light stripe) unless the page gives them copies of their corners at
// u + 1 (clients/web/lib/refine.js seamSplit), and the copies' normals must
// be summed over both sides (no shading crease; on the GPU, COEFFS' shader
// takes both sides' neighbours). The real omote-server with the demo
// avatar at neutral, Debian's chromium (software WebGL2): the back of the
// head from one camera behind it (yawed 180 degrees from the front) in
// FRAME (the full range image, no seam of its own: the reference), MESH,
// MESH without the page's refinement (a tile's), BASIS and COEFFS on the GPU
// and the CPU. Per mode, across the seam's screen column: the profile of
// the mean brightness per screen column over the back of the head's rows;
// no column near the seam stands out from its neighbours in its rows more
// than FRAME's do (a stripe), the brightness does not step between
// neighbouring columns at the seam (a crease; the sun is moved to graze the
// back of the head, so that the normals show), and the profile is FRAME's
// within a tolerance. Screenshots:
// OUTDIR/seam-<mode>.png.
//   node seam.test.mjs OUTDIR SOURCE-ROOT SERVER
// (run.sh's arguments: OMOTE_BROWSER_TEST=seam.test.mjs)
import { mkdtempSync, writeFileSync, mkdirSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { done, installPixels, ok } from './lib.mjs';
import { finish, launchChromium, startDemoServer } from './harness.mjs';
import { placeCamera } from './silhouette.mjs';

const [outDir, src, serverExe] = process.argv.slice(2);
const store = mkdtempSync(join(tmpdir(), 'omote-seam-store-'));
const chromiumDir = mkdtempSync(join(tmpdir(), 'omote-seam-chromium-'));
// the page under test (the source tree's, or OMOTE_SEAM_WEB's: another
// client's, to look at what it drew)
const webRoot = process.env.OMOTE_SEAM_WEB || join(src, 'clients/web');

const startServer = () => startDemoServer(serverExe, ['--port', '0', '--store', store, '--web-root', webRoot]);

const until = (page, fn, arg, ms = 120000) => page.waitForFunction(fn, arg, { timeout: ms, polling: 100 });

// The scan rows of the demo's forehead (points 7, 8) and mouth (43, 44):
// the back of the head between those heights is the region looked at.
const lm = {};
for (const line of readFileSync(join(src, 'core/data/demo/landmarks.tsv'), 'utf8').split('\n')) {
  const f = line.split('\t');
  if (f.length >= 4 && /^\d+$/.test(f[0])) lm[Number(f[0])] = [Number(f[2]), Number(f[3])];
}
const rowTop = Math.min(lm[7][1], lm[8][1]), rowBottom = Math.max(lm[43][1], lm[44][1]);

// The camera behind the head, looking at it from -z (the front's camera
// turned by 180 degrees about the vertical axis).
const BACK = { pos: [0, 40, -600], target: [0, 40, 0] };
const SUN = [500, 150, -300];
const HALF = 60;   // the profile's half width, px either side of the seam

// Per screen column x0..x1 (HALF either side of the seam's column cx) over
// rows y0..y1, decoded in the page: `mean`, the mean luma of the pixels
// that are not the background (NaN where under half the rows are), and
// `rough`, the mean over the rows of how far the pixel's luma lies from
// the mean of its row's neighbours 8-20 px either side (a stripe a few
// pixels wide stands out in every row it crosses, however the rows'
// brightness varies).
async function profile(page, png, cx, y0, y1) {
  await installPixels(page);
  return page.evaluate(async ({ b64, cx, y0, y1, half }) => {
    const { w, h, d } = await window.omotePixels(b64);
    const bgi = (w * (h - 1)) * 4, bg = [d[bgi], d[bgi + 1], d[bgi + 2]];
    const L = (x, y) => { const i = (y * w + x) * 4; return 0.3 * d[i] + 0.59 * d[i + 1] + 0.11 * d[i + 2]; };
    const fg = (x, y) => { const i = (y * w + x) * 4; return Math.abs(d[i] - bg[0]) + Math.abs(d[i + 1] - bg[1]) + Math.abs(d[i + 2] - bg[2]) > 30; };
    const mean = [], rough = [];
    for (let x = cx - half; x <= cx + half; x++) {
      let s = 0, n = 0, r = 0, m = 0;
      for (let y = y0; y <= y1; y++) {
        if (!fg(x, y)) continue;
        s += L(x, y);
        n++;
        let nb = 0;
        for (let k = 8; k <= 20; k++) nb += L(x - k, y) + L(x + k, y);
        r += Math.abs(L(x, y) - nb / 26);
        m++;
      }
      mean.push(n > (y1 - y0) / 2 ? s / n : NaN);
      rough.push(m ? r / m : NaN);
    }
    return { mean, rough };
  }, { b64: png.toString('base64'), cx, y0, y1, half: HALF });
}

// Of a profile (index HALF: the seam's column): `stripe`, the largest
// roughness of a column within `near` px of the seam; `jump`, the largest
// change of the mean brightness between neighbouring columns within 3 px
// of it (a crease: one-sided normals either side of the seam put a step
// there, 3.4 luma levels in the refined MESH, 11.5 unrefined; 0.8 welded).
const mean = (a) => a.reduce((x, y) => x + y, 0) / a.length;
function seamFigures(p, near = 10) {
  const stripe = Math.max(...p.rough.slice(HALF - near, HALF + near + 1));
  let jump = 0;
  for (let x = HALF - 3; x < HALF + 3; x++) jump = Math.max(jump, Math.abs(p.mean[x + 1] - p.mean[x]));
  return { stripe, jump };
}

const MODES = [
  ['frame', '&mode=frame'],
  ['mesh', '&mode=mesh'],
  ['mesh-unrefined', '&mode=mesh&refine=0'],
  ['basis', '&mode=basis'],
  ['coeffs-gpu', '&mode=coeffs'],
  ['coeffs-cpu', '&mode=coeffs&coeffs=cpu'],
];

mkdirSync(outDir, { recursive: true });
let server = null, browser = null;
try {
  server = await startServer();
  ok(true, 'server prints the page URL', server.url);
  browser = await launchChromium(chromiumDir, 800, 600);
  const viewUrl = server.url.replace('token=', 'view=');
  const shots = {}, profiles = {};
  let cx = 0, y0 = 0, y1 = 0, frame = null;
  for (const [name, q] of MODES) {
    const page = await browser.newPage();
    await page.goto(viewUrl + q);
    await until(page, () => window.omote && window.omote.ready && window.omote.frames > 0 && window.omote.view.geo);
    if (name === 'coeffs-gpu' || name === 'coeffs-cpu') {
      ok(await page.evaluate(() => window.omote.coeffsPath) === name.slice(7), `${name}: COEFFS on the ${name.slice(7).toUpperCase()}`);
    }
    if (name !== 'frame') {
      const c = await page.evaluate(() => { const v = window.omote.view; return [v.weld.length / 2, v.base.length / 3]; });
      ok(c[0] > 0, `${name}: the seam's triangles have copies of their corners (the page's, none on the wire)`,
        `${c[0]} copies of ${c[1]} vertices drawn`);
    }
    await page.locator('#fold').click();   // the panel out of the way
    // the sun from behind and the side, where it grazes the back of the
    // head (from the front's light the back is lit by the ambient only, and
    // normals there would not show): a crease in the normals shows
    await page.evaluate((p) => {
      for (const o of window.omote.view.scene.children) if (o.isDirectionalLight) o.position.set(...p);
    }, SUN);
    await placeCamera(page, BACK);
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    if (name === 'frame') {
      // the seam (column 0) from behind: the screen's middle column; the
      // rows between the forehead's and the mouth's heights
      frame = page;
      const a = await page.evaluate(([c, r]) => window.omote.gridToScreen(c, r), [0, rowTop]);
      const b = await page.evaluate(([c, r]) => window.omote.gridToScreen(c, r), [0, rowBottom]);
      const box = await page.locator('#view canvas').boundingBox();
      cx = Math.round(a.x - box.x);
      y0 = Math.round(a.y - box.y);
      y1 = Math.round(b.y - box.y);
      ok(Math.abs(cx - box.width / 2) < 2 && y1 - y0 > 60, 'from behind, the seam is the screen\'s middle column',
        `x ${cx} of ${box.width}, rows ${y0}..${y1}`);
    }
    const png = await page.locator('#view canvas').screenshot();
    writeFileSync(join(outDir, `seam-${name}.png`), png);
    shots[name] = png;
    profiles[name] = await profile(frame, png, cx, y0, y1);
    ok(profiles[name].mean.every((v) => Number.isFinite(v)), `${name}: the back of the head fills the region across the seam`,
      `${profiles[name].mean.filter((v) => !Number.isFinite(v)).length} of ${2 * HALF + 1} columns empty`);
    ok(await page.evaluate(() => window.omote.errors.length) === 0, `${name}: no error on the page`,
      await page.evaluate(() => window.omote.errors.join('; ')));
    if (page !== frame) await page.close();
  }
  const F = seamFigures(profiles.frame), fmt = (a) => a.filter((_, i) => i % 10 === 0).map((v) => v.toFixed(0)).join(' ');
  console.log(`# frame: near ${profiles.frame.mean.slice(HALF - 12, HALF + 13).map((v) => v.toFixed(1)).join(" ")}`);
  console.log(`# FRAME across the seam: stripe ${F.stripe.toFixed(2)}, jump ${F.jump.toFixed(2)} (luma of 255; FRAME's jump is the scan texture's own at column 0); ` +
    `brightness every 10 px ${fmt(profiles.frame.mean)}`);
  for (const [name] of MODES.slice(1)) {
    const p = profiles[name], S = seamFigures(p);
    const dm = p.mean.map((v, i) => Math.abs(v - profiles.frame.mean[i]));
    console.log(`# ${name}: near ${p.mean.slice(HALF - 12, HALF + 13).map((v) => v.toFixed(1)).join(" ")}`);
    console.log(`# ${name}: brightness every 10 px ${fmt(p.mean)}; roughness within 10 px of the seam ` +
      `${p.rough.slice(HALF - 10, HALF + 11).map((v) => v.toFixed(1)).join(' ')}`);
    ok(S.stripe < F.stripe + 3, `${name}: no light stripe down the seam (no column within 10 px of it rougher than FRAME's roughest + 3)`,
      `roughest ${S.stripe.toFixed(2)}, FRAME's ${F.stripe.toFixed(2)}`);
    ok(S.jump < 2, `${name}: no shading crease at the seam (the brightness changes by under 2 between neighbouring columns there)`,
      `largest ${S.jump.toFixed(2)}`);
    ok(mean(dm) < 6 && Math.max(...dm) < 12, `${name}: the brightness across the seam is FRAME's (per column, mean difference < 6, largest < 12)`,
      `mean ${mean(dm).toFixed(2)}, largest ${Math.max(...dm).toFixed(2)}`);
  }
} catch (e) {
  ok(false, `browser run: ${e.message}`);
} finally {
  await finish(browser, server, chromiumDir, store);
}
done();
