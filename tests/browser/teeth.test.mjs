// Browser test of the teeth in the mesh modes (issue 20; lib/lipgap.js
// drawing what FRAME's core/warp/teeth.c draws where the lips part): the
// real omote-server with its built-in avatar `ict` (whose anger lifts the
// upper lip off the slit), Debian's chromium (software WebGL2) driven by
// playwright-core. One close camera in front of the mouth; a band over the
// server's neutral slit (MeshInit.slit: from the teeth's top, crownMm -
// edgeMm above it, to 1 mm under it), placed on screen by the FRAME page's
// own surface. In the band, "tooth" pixels are light and unsaturated
// (lib.mjs's isTooth), unlike the lips' red or the cavity's dark. In anger
// FRAME has them; MESH, BASIS, COEFFS on the GPU and on the CPU must have
// them too, where FRAME's are (overlap), and none in neutral. The lower
// row (MeshInit.chin: the chin tip's drop): in a band under the slit, none
// in neutral, in anger (its recipe lowers the lower lip), fear and
// surprise (the jaw drops) where FRAME's are; the page refuses a wrong
// MeshInit.chin. lipgap.js's TEETH mirrors teeth.c's #defines: compared
// here with the source. The pictures:
// teeth-{neutral,anger,fear,surprise}-<page>.png.
//   node teeth.test.mjs OUTDIR SOURCE-ROOT SERVER
// (run.sh's arguments: OMOTE_BROWSER_TEST=teeth.test.mjs)
import { mkdtempSync, mkdirSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { bandColumns, done, isTooth, ok } from './lib.mjs';
import { launchChromium, finish, note, startIctServer, sendWeight, ictPages, shootCanvas } from './harness.mjs';
import { placeCamera } from './silhouette.mjs';
import { iou } from './eyes.mjs';

const [outDir, src, serverExe] = process.argv.slice(2);
const store = mkdtempSync(join(tmpdir(), 'omote-teeth-store-'));
const profile = mkdtempSync(join(tmpdir(), 'omote-chromium-'));
mkdirSync(outDir, { recursive: true });

// core/teeth.h's #define OM_TEETH_EDGE_MM 1.5 ... and teeth.c's own
// #define TEETH_PART_MM 1.0 ... as { edgeMm: 1.5, ... } and OM_TEETH_RGB
// as rgb
function coreTeeth() {
  const out = {};
  for (const [file, prefix] of [['core/include/core/teeth.h', 'OM_TEETH_'], ['core/warp/teeth.c', 'TEETH_']]) {
    const c = readFileSync(join(src, file), 'utf8');
    for (const [, name, v] of c.matchAll(new RegExp(`^#define ${prefix}([A-Z_]+)\\s+([-0-9.]+)f?\\b`, 'gm'))) {
      out[name.toLowerCase().replace(/_([a-z])/g, (_, ch) => ch.toUpperCase())] = Number(v);
    }
    const rgb = c.match(new RegExp(`^#define ${prefix}RGB\\s*\\{([^}]*)\\}`, 'm'));
    if (rgb) out.rgb = rgb[1].split(',').map((x) => parseFloat(x));
  }
  return out;
}

// The tooth pixels of a screenshot in a band (top and bottom edges as
// screen points, ascending x, linear between them), as indices.
async function toothPixels(page, png, band) {
  const teeth = [];
  let px = 0;
  for (const { x, y0, rgb, w } of await bandColumns(page, png, band)) {
    for (let j = 0; j < rgb.length; j += 3, px++) {
      const R = rgb[j], G = rgb[j + 1], B = rgb[j + 2];
      if (isTooth(R, G, B)) {
        teeth.push((y0 + j / 3) * w + x);
      }
    }
  }
  return { teeth, px };
}

let server = null, browser = null;
try {
  server = await startIctServer(serverExe, store, join(src, 'clients/web'));
  browser = await launchChromium(profile, 800, 600);
  const { pub, pages, all } = await ictPages(browser, server);

  const mirror = await pub.evaluate(async () => (await import('./lib/lipgap.js')).TEETH);
  const core = coreTeeth();
  const keys = Object.keys(core);
  ok(keys.length >= 9 && keys.every((k) => JSON.stringify(mirror[k]) === JSON.stringify(core[k])) &&
     Object.keys(mirror).every((k) => k in core),
  "lipgap.js's TEETH is core/teeth.h's and teeth.c's constants", JSON.stringify(core));
  for (const name of ['MESH', 'BASIS', 'COEFFS (GPU)', 'COEFFS (CPU)']) {
    ok(await pages[name].evaluate(() => window.omote.view.lipgap?.source === 'server'), `the ${name} page draws the lip strip on the server's slit`);
  }

  // the slit's six vertices (lib/lipgap.js slitKnots: FRAME's polygon of
  // the slit points) in the server's MeshSlit.rows, and in a made polyline
  // (vertices at columns 0, 10.3, 20.6, 30.2, 40.8 and 50, flat beyond)
  const knots = await pub.evaluate(async () => {
    const { slitKnots } = await import('./lib/lipgap.js');
    const V = [[0, 100], [10.3, 101.5], [20.6, 102.2], [30.2, 102], [40.8, 101], [50, 99.5]];
    const row = (c) => { for (let k = 0; k + 1 < V.length; k++) if (c <= V[k + 1][0]) return V[k][1] + (c - V[k][0]) / (V[k + 1][0] - V[k][0]) * (V[k + 1][1] - V[k][1]); return V[5][1]; };
    const made = slitKnots(Array.from({ length: 51 }, (_, c) => Math.fround(row(c))));
    return { server: window.omote.view.lipgap.knots?.map((k) => k.c) ?? null, made, line: slitKnots(Array.from({ length: 51 }, (_, c) => c / 10)) };
  });
  ok(knots.server?.length === 6 && knots.made?.every((x, k) => Math.abs(x - [0, 10.3, 20.6, 30.2, 40.8, 50][k]) < 0.01) && knots.line === null,
    "the page finds the slit's six vertices in MeshInit.slit's rows (none in a straight line)",
    `server ${knots.server?.map((c) => c.toFixed(1)).join(' ')}; made ${knots.made?.map((c) => c.toFixed(2)).join(' ')}`);

  // the camera: in front of the mouth, close, the panel hidden
  const slit = await pub.evaluate(() => {
    const v = window.omote.view, L = v.lipgap, W = v.welcome;
    return { c0: L.server.firstColumn, rows: L.server.rows, top: W.topYMm, pitch: W.pitchMm };
  });
  const y = slit.top - slit.rows.reduce((a, b) => a + b, 0) / slit.rows.length * slit.pitch;
  for (const p of all) {
    await p.getByRole('button', { name: 'hide', exact: true }).click();
    await placeCamera(p, { pos: [0, y, 230], target: [0, y, 0] });
  }
  const shot = (p, name) => shootCanvas(p, join(outDir, `teeth-${name}.png`));

  const tag = (name) => name.toLowerCase().replace(/[^a-z0-9]+/g, '-').replace(/-$/, '');
  const expression = async (w, label, name = 'anger') => {
    await sendWeight(pub, all, name, w);
    const shots = {};
    for (const [name, p] of Object.entries(pages)) shots[name] = await shot(p, `${label}-${tag(name)}`);
    return shots;
  };
  const meshNames = ['MESH', 'BASIS', 'COEFFS (GPU)', 'COEFFS (CPU)'];
  ok((await Promise.all(meshNames.map((n) => pages[n].evaluate(() => !!window.omote.view.lipgap?.chin)))).every(Boolean),
    'every mesh page has the chin tip (MeshInit.chin) for the lower teeth');
  // the page's checks of MeshInit.chin (lib/lipgap.js chinProblem): a
  // copy of the server's with one thing wrong at a time is refused
  const refusals = await pub.evaluate(async () => {
    const { chinProblem } = await import('./lib/lipgap.js');
    const v = window.omote.view, C = v.lipgap.chin, tw = v.welcome.cols, th = v.welcome.rows;
    const real = { column: C.column, row: C.row, dropMm: Array.from(C.drop) };
    const bad = (f) => { const c = structuredClone(real); f(c); return chinProblem(c, tw, th); };
    return [chinProblem(real, tw, th), bad((c) => { c.dropMm.pop(); }), bad((c) => { c.dropMm[5] = NaN; }),
      bad((c) => { c.dropMm[0] = -150; }), bad((c) => { c.row = th; }), bad((c) => { c.column = -1; })];
  });
  ok(refusals[0] === '' && refusals.slice(1).every((r) => r.startsWith('MeshInit.chin: ')),
    'the page accepts the server\'s MeshInit.chin and refuses a wrong one (drops, range, pixel)', refusals.slice(1).join('; '));
  const chinState = () => Promise.all(meshNames.map((n) => pages[n].evaluate(() => {
    const L = window.omote.view.lipgap;
    return { jaw: L.jaw, lower: Array.from(L.lowerShown).reduce((a, b) => a + b, 0) };
  })));
  const teethShown = () => Promise.all(['MESH', 'BASIS', 'COEFFS (GPU)', 'COEFFS (CPU)'].map((n) =>
    pages[n].evaluate(() => Array.from(window.omote.view.lipgap.teethShown).reduce((a, b) => a + b, 0))));
  // a true neutral: the slider moved off 0 first (it sends only when it
  // moves), then back; at anger 0.01 one strip column of 51 showed teeth
  // once anger's recipe lowered the lower lip (core/data/gen/README.md)
  await sendWeight(pub, all, 'anger', 0.01);
  const neutral = await expression(0, 'neutral');
  const shownNeutral = await teethShown();
  const chinNeutral = await chinState();
  const anger = await expression(1, 'anger');
  const shown = await teethShown();
  const chin = { anger: await chinState() };
  // the lower row: fear and surprise drop the jaw, anger the lower lip
  await sendWeight(pub, all, 'anger', 0);
  const fear = await expression(1, 'fear', 'fear');
  chin.fear = await chinState();
  await sendWeight(pub, all, 'fear', 0);
  const surprise = await expression(1, 'surprise', 'surprise');
  chin.surprise = await chinState();
  ok(shownNeutral.every((n) => n === 0) && shown.every((n) => n > 0.5 * slit.rows.length),
    'the strip shows teeth in anger\'s raised lip, none in neutral',
    `strip columns with teeth: anger ${shown.join(' ')}, neutral ${shownNeutral.join(' ')} (MESH, BASIS, COEFFS GPU, CPU) of ${slit.rows.length}`);

  // the band over the slit, on FRAME's surface
  const crown = mirror.crownMm - mirror.edgeMm;
  const edge = (dmm) => pages.FRAME.evaluate((pts) => pts.map(([c, r]) => {
    const p = window.omote.gridToScreen(c, r), rc = window.omote.view.renderer.domElement.getBoundingClientRect();
    return [p.x - rc.left, p.y - rc.top];
  }).sort((a, b) => a[0] - b[0]), slit.rows.map((r, k) => [slit.c0 + k, r + dmm / slit.pitch]));
  const band = { top: await edge(-(crown + 0.5)), bot: await edge(1) };
  const res = {};
  for (const name of Object.keys(pages)) {
    const N = await toothPixels(pages.FRAME, neutral[name], band), A = await toothPixels(pages.FRAME, anger[name], band);
    res[name] = { n: N.teeth, a: A.teeth, px: A.px };
  }
  const F = res.FRAME;
  ok(F.a.length > 30 && F.n.length < 0.1 * F.a.length, 'FRAME draws teeth in anger, none in neutral',
    `band x ${band.top[0][0].toFixed(0)}-${band.top[band.top.length - 1][0].toFixed(0)} (${F.px} px): ` +
    `anger ${F.a.length} tooth px, neutral ${F.n.length}`);
  for (const name of ['MESH', 'BASIS', 'COEFFS (GPU)', 'COEFFS (CPU)']) {
    const M = res[name], o = iou(F.a, M.a);
    ok(M.a.length > 0.5 * F.a.length && M.a.length < 2 * F.a.length && o > 0.4 && M.n.length < 0.1 * F.a.length,
      `${name}: tooth pixels where FRAME's are in anger, none in neutral`,
      `anger ${M.a.length} tooth px (FRAME ${F.a.length}), overlap ${o.toFixed(2)}; neutral ${M.n.length}`);
  }

  // the lower row: a band under the slit, from 0.5 mm under the upper
  // teeth's edge to 22 mm down (the jaw's drop and a crown)
  const lowBand = { top: await edge(mirror.edgeMm + 0.5), bot: await edge(22) };
  const lowN = {};
  for (const name of Object.keys(pages)) lowN[name] = (await toothPixels(pages.FRAME, neutral[name], lowBand)).teeth;
  note(`chin (jaw mm, strip columns with lower teeth; MESH BASIS COEFFS GPU CPU): neutral ${chinNeutral.map((c) => `${c.jaw.toFixed(2)}/${c.lower}`).join(' ')}`);
  ok(chinNeutral.every((c) => c.jaw < 0.5 && c.lower === 0) && Object.values(lowN).every((t) => t.length < 10),
    'neutral: no lower teeth in any page', `lower tooth px: ${Object.entries(lowN).map(([k, t]) => `${k} ${t.length}`).join(', ')}`);
  for (const [label, shots] of [['anger', anger], ['fear', fear], ['surprise', surprise]]) {
    const L = {};
    for (const name of Object.keys(pages)) L[name] = (await toothPixels(pages.FRAME, shots[name], lowBand)).teeth;
    note(`${label}: chin ${chin[label].map((c) => `${c.jaw.toFixed(2)}/${c.lower}`).join(' ')}; FRAME ${L.FRAME.length} lower tooth px`);
    // anger: FRAME shows the lower row where the recipe lowers the lower
    // lip (checked as fear's and surprise's below), or none, and then the
    // mesh pages must not either
    if (label === 'anger' && L.FRAME.length <= 30) {
      ok(meshNames.every((n) => L[n].length < 30), 'anger: no lower teeth where FRAME has none',
        meshNames.map((n) => `${n} ${L[n].length}`).join(', '));
      continue;
    }
    // lipgap.js draws FRAME's pixels: its rows of the grid, on the
    // neutral surface, stopped at the slit points' polygon. Measured:
    // overlap 0.62-0.63, 0.84 and 0.70 with 1.57, 1.08 and 1.38 times
    // FRAME's pixels (the lips' own heights and depths before: 0.46, 0.75
    // and 0.49, 2.15, 1.22 and 2.06 times); the rest is the mesh's smooth
    // edges against FRAME's pixels and its lower lip's middle vertex
    const least = { anger: 0.55, fear: 0.78, surprise: 0.6 }[label];
    ok(L.FRAME.length > 30, `${label}: FRAME draws lower teeth`, `${L.FRAME.length} px in the band under the slit`);
    for (const name of meshNames) {
      const M = L[name], o = iou(L.FRAME, M);
      ok(M.length > 0.5 * L.FRAME.length && M.length < 1.8 * L.FRAME.length && o > least,
        `${label}, ${name}: lower tooth pixels where FRAME's are`,
        `${M.length} lower tooth px (FRAME ${L.FRAME.length}), overlap ${o.toFixed(2)}`);
    }
  }
  const errs = await Promise.all(all.map((p) => p.evaluate(() => window.omote.errors.length)));
  ok(errs.every((n) => n === 0), 'no error on any page', errs.join(' '));
  note(`pictures: ${outDir}/teeth-{neutral,anger,fear,surprise}-{frame,mesh,basis,coeffs-gpu,coeffs-cpu}.png`);
} catch (e) {
  ok(false, `browser run: ${e.message}`);
} finally {
  await finish(browser, server, profile, store);
}
done();
