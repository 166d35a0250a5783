// Browser test of the upper-lid crease under a lowered brow in the mesh
// modes (issue 20 item 5; lib/crease.js, MeshInit.crease): the real
// omote-server with its open-eyed built-in avatar `ict` (whose anger lowers
// the brows past folds_brow.c's onset), Debian's chromium (software WebGL2)
// driven by playwright-core. One close camera over the eyes; per eye, a
// band around the crease as the server moved it (from the MESH page's
// samples, placed on screen by the FRAME page's own surface). In the band,
// "dark" pixels are those under CREASE_DARK_OF times their column's light
// (a line, not the folds' broad shade). In anger FRAME has a line of
// them; MESH, BASIS, COEFFS on the GPU and on the CPU must have them too,
// where FRAME's are (overlap), and none in neutral; ?crease=0 (what an old
// client draws) has none. The pictures: crease-{neutral,anger}-<page>.png.
//   node crease.test.mjs OUTDIR SOURCE-ROOT SERVER
// (run.sh's arguments: OMOTE_BROWSER_TEST=crease.test.mjs)
import { mkdtempSync, mkdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { bandColumns, done, ok } from './lib.mjs';
import { launchChromium, finish, note, startIctServer, sendWeight, ictPages, shootCanvas } from './harness.mjs';
import { placeCamera } from './silhouette.mjs';
import { iou } from './eyes.mjs';

const [outDir, src, serverExe] = process.argv.slice(2);
const store = mkdtempSync(join(tmpdir(), 'omote-crease-store-'));
const profile = mkdtempSync(join(tmpdir(), 'omote-chromium-'));
mkdirSync(outDir, { recursive: true });
const CREASE_DARK_OF = 0.8;
// the band around the moved crease: mm above and below it (the line's
// half width is folds_brow.c's 0.7 mm)
const BAND_MM = 1.5;

const until = async (page, fn, arg, ms = 180000) => page.waitForFunction(fn, arg, { timeout: ms, polling: 100 });

// The line's pixels of a screenshot in a band that follows the crease:
// per screen column between the band's top and bottom edges (screen
// points, ascending x, linear between them), those under CREASE_DARK_OF
// times the column's 90th percentile luma in the band (a line across the
// band, not the folds' broad shade or the light), as indices.
async function darkLine(page, png, band) {
  const dark = [];
  let px = 0;
  for (const { x, y0, rgb, w } of await bandColumns(page, png, band)) {
    if (rgb.length < 6) continue;
    const col = [];
    for (let j = 0; j < rgb.length; j += 3) col.push(0.2126 * rgb[j] + 0.7152 * rgb[j + 1] + 0.0722 * rgb[j + 2]);
    const ref = col.slice().sort((a, b) => a - b)[Math.floor(0.9 * (col.length - 1))];
    col.forEach((l, j) => { if (l < CREASE_DARK_OF * ref) dark.push((y0 + j) * w + x); });
    px += col.length;
  }
  return { dark, px };
}

let server = null, browser = null;
try {
  server = await startIctServer(serverExe, store, join(src, 'clients/web'));
  ok(true, 'server prints the ict avatar\'s links', server.pub);
  browser = await launchChromium(profile, 800, 600);
  const { pub, pages, all } = await ictPages(browser, server, { 'crease=0': 'mode=mesh&crease=0' });
  ok(await pages['COEFFS (GPU)'].evaluate(() => window.omote.coeffsPath) === 'gpu', 'a COEFFS page on the GPU');
  ok(await pages['COEFFS (CPU)'].evaluate(() => window.omote.coeffsPath) === 'cpu', 'a COEFFS page on the CPU');
  const info = await pub.evaluate(async () => {
    const { envelope } = await import('./lib/wire.js');
    const C = window.omote.view.crease;
    if (!C) return null;
    const T = envelope().root.lookupType('omote.v1.MeshCrease');
    return { eyes: C.eyes.map((e) => e.n), bytes: T.encode(C.c).finish().length, onset: C.c.fallOnsetMm, full: C.c.fallFullMm };
  });
  ok(info && info.eyes.length === 2 && info.eyes.every((n) => n >= 8), 'MeshInit.crease carries both eyes\' samples',
    info && `${info.eyes.join(' + ')} samples, ${info.bytes} B, onset ${info.onset} mm, full ${info.full} mm`);
  for (const name of ['BASIS', 'COEFFS (GPU)', 'COEFFS (CPU)']) {
    ok(await pages[name].evaluate(() => !!window.omote.view.crease), `the ${name} page draws the crease`);
  }
  ok(await pages['crease=0'].evaluate(() => window.omote.view.crease) === null, '?crease=0 draws none');

  // the page's checks of MeshInit.crease (lib/crease.js creaseProblem):
  // a copy of the server's with one thing wrong at a time is refused, so
  // the page draws none and says why
  const refusals = await pub.evaluate(async () => {
    const { creaseProblem } = await import('./lib/crease.js');
    const v = window.omote.view, C = v.crease.c, tw = v.welcome.cols, th = v.welcome.rows;
    const real = { ...C, eyes: C.eyes.map((e) => ({ ...e, lid: Array.from(e.lid), crease: Array.from(e.crease), brow: Array.from(e.brow) })) };
    const bad = (f) => { const c = structuredClone(real); f(c); return creaseProblem(c, tw, th); };
    return [creaseProblem(real, tw, th),
      bad((c) => { c.eyes[0].brow.pop(); }), bad((c) => { c.eyes[1].lid[0] = -3; }),
      bad((c) => { c.eyes[1].side = c.eyes[0].side; }), bad((c) => { c.eyes[0].upX = 2; }),
      bad((c) => { c.fallFullMm = c.fallOnsetMm; }), bad((c) => { c.creaseDark = 1.5; }),
      bad((c) => { c.eyes.push(c.eyes[0]); }), bad((c) => { c.sC = NaN; })];
  });
  ok(refusals[0] === '' && refusals.slice(1).every((r) => r.startsWith('MeshInit.crease: ')),
    'the page accepts the server\'s MeshInit.crease and refuses a wrong one (sizes, sides, ranges)',
    refusals.slice(1).join('; '));
  const demo = await browser.newPage();
  await demo.goto(`${server.demo}&mode=mesh`);
  await until(demo, () => window.omote && window.omote.ready && window.omote.frames > 0);
  const demoInfo = await demo.evaluate(async () => {
    const { envelope } = await import('./lib/wire.js');
    const C = window.omote.view.crease;
    return C && { eyes: C.eyes.map((e) => e.n), bytes: envelope().root.lookupType('omote.v1.MeshCrease').encode(C.c).finish().length };
  });
  note(`the demo's MeshInit.crease: ${demoInfo ? `${demoInfo.eyes.join(' + ')} samples, ${demoInfo.bytes} B` : 'none'}`);
  await demo.close();

  // the camera: in front of the eyes, close, the panel hidden
  const cam = await pub.evaluate(() => {
    const v = window.omote.view, C = v.crease, W = v.welcome;
    const rows = C.eyes.flatMap((e) => e.pts.slice(e.n, 2 * e.n).map((p) => p[1]));
    const y = W.topYMm - (rows.reduce((a, b) => a + b, 0) / rows.length) * W.pitchMm;
    return { pos: [0, y, 270], target: [0, y, 0] };
  });
  for (const p of all) {
    await p.getByRole('button', { name: 'hide', exact: true }).click();
    await placeCamera(p, cam);
  }

  const shot = (p, name) => shootCanvas(p, join(outDir, `crease-${name}.png`));

  const tag = (name) => name.toLowerCase().replace(/[^a-z0-9]+/g, '-').replace(/-$/, '');
  const expression = async (w, label) => {
    await sendWeight(pub, all, 'anger', w);
    const nos = await Promise.all(all.map((p) => p.evaluate(() => window.omote.lastFrameNo)));
    ok(nos.every((n) => n === nos[0]), `${label}: every page shows the same frame`, nos.join(' '));
    const shots = {};
    for (const [name, p] of Object.entries(pages)) shots[name] = await shot(p, `${label}-${tag(name)}`);
    return shots;
  };
  // the neutral first (a small anger: the slider must move to send)
  const neutral = await expression(0.01, 'neutral');
  const neutralMost = await pub.evaluate(() => window.omote.view.crease.most());
  const anger = await expression(1, 'anger');
  const most = await Promise.all(['MESH', 'BASIS', 'COEFFS (GPU)', 'COEFFS (CPU)'].map((n) =>
    pages[n].evaluate(() => window.omote.view.crease.most())));
  ok(neutralMost.every((s) => s === 0) && most[0].every((s) => s > 0.3),
    'anger lowers the brows past the onset (the crease\'s strength), neutral does not',
    `neutral ${neutralMost.map((s) => s.toFixed(2)).join('/')}, anger ${most.map((m) => m.map((s) => s.toFixed(2)).join('/')).join(' ')} ` +
    '(MESH, BASIS, COEFFS GPU, CPU; right/left)');
  ok(most.every((m) => m.every((s, k) => Math.abs(s - most[0][k]) < 0.1)),
    'every mesh mode gives the crease the same strength (BASIS blends the fields, COEFFS from Psi alpha)');

  // per eye: the band around the moved crease, on FRAME's surface
  const lines = await pub.evaluate(() => {
    const v = window.omote.view, C = v.crease;
    return C.eyes.map((e, k) => ({ side: e.side, line: C.line(k), up: e.up, sr: C.c.sR, sc: C.c.sC }));
  });
  const frame = pages.FRAME;
  for (const L of lines) {
    const edge = (dr) => frame.evaluate((pts) => pts.map(([c, r]) => {
      const p = window.omote.gridToScreen(c, r), rc = window.omote.view.renderer.domElement.getBoundingClientRect();
      return [p.x - rc.left, p.y - rc.top];
    }).sort((a, b) => a[0] - b[0]), L.line.map(([c, r]) => [c, r + dr / L.sr]));
    const band = { top: await edge(-BAND_MM), bot: await edge(BAND_MM) };
    const side = L.side ? 'left' : 'right';
    const res = {};
    for (const [name] of Object.entries(pages)) {
      const N = await darkLine(frame, neutral[name], band), A = await darkLine(frame, anger[name], band);
      res[name] = { n: N.dark, a: A.dark, px: A.px };
    }
    const F = res.FRAME;
    ok(F.a.length > 30 && F.n.length < 0.1 * F.a.length, `FRAME draws the ${side} eye's crease in anger, none in neutral`,
      `band x ${band.top[0][0].toFixed(0)}-${band.top[band.top.length - 1][0].toFixed(0)} (${F.px} px): ` +
      `anger ${F.a.length} dark px, neutral ${F.n.length}`);
    for (const name of ['MESH', 'BASIS', 'COEFFS (GPU)', 'COEFFS (CPU)']) {
      const M = res[name], o = iou(F.a, M.a);
      ok(M.a.length > 0.6 * F.a.length && M.a.length < 1.6 * F.a.length && o > 0.5 && M.n.length < 0.1 * F.a.length,
        `${name}'s ${side} eye: the crease's dark pixels where FRAME's are in anger, none in neutral`,
        `anger ${M.a.length} dark px (FRAME ${F.a.length}), overlap ${o.toFixed(2)}; neutral ${M.n.length}`);
    }
    const O = res['crease=0'];
    ok(O.a.length < 0.25 * F.a.length, `?crease=0 (an old client): no crease over the ${side} eye`,
      `anger ${O.a.length} dark px, neutral ${O.n.length}`);
  }
  const errs = await Promise.all(all.map((p) => p.evaluate(() => window.omote.errors.length)));
  ok(errs.every((n) => n === 0), 'no error on any page', errs.join(' '));
  note(`pictures: ${outDir}/crease-{neutral,anger}-{frame,mesh,basis,coeffs-gpu,coeffs-cpu,crease-0}.png`);
} catch (e) {
  ok(false, `browser run: ${e.message}`);
} finally {
  await finish(browser, server, profile, store);
}
done();
