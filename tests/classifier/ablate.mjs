// Region ablation for face-api's expression net (issue 20): which part of a
// render makes its verdict. Each job pastes regions of donor renders into a
// base render and classifies the composite as classify.mjs does (face-api's
// chain on a square 1.4 x the neutral render's face box, 320 px).
//   node ablate.mjs JOBS.json OUTDIR
// JOBS.json: [{ name, base, neutral, layers: [{ donor, regions }],
//               lines: [{ pts, dark, width }] }], paths of PNG renders of one
// avatar and view (neutral frames the crop). A region is a polygon from
// face-api's 68 landmarks of the base and of the donor (their union,
// feathered 3 px): brows (forehead and brows down to half way to the lids),
// forehead, browline, eyes, nose, cheeks, undereye, nasolab, upperlip,
// mouth, lowface, all (see polys below). lines: dark strokes multiplied in
// (pts: [landmark a, landmark b, t, dx, dy]: a + t (b - a) + (dx, dy) x the
// face's width), e.g. glabellar lines. Prints one line per job (name, p of
// angry, disgusted, neutral, the top three) and writes OUTDIR/NAME.png
// (the crop judged) and OUTDIR/results.json.
import { readFileSync, writeFileSync, existsSync, mkdirSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { LAUNCH, offlinePage } from './page.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const mods = join(here, 'node_modules', '@vladmandic');
const [jobsFile, outDir] = process.argv.slice(2);
if (!jobsFile || !outDir) {
  console.error('usage: node ablate.mjs JOBS.json OUTDIR');
  process.exit(2);
}
const jobs = JSON.parse(readFileSync(jobsFile, 'utf8'));
mkdirSync(outDir, { recursive: true });
const files = [];
const idx = (p) => { let i = files.indexOf(p); if (i < 0) { files.push(p); i = files.length - 1; } return i; };
const J = jobs.map((j) => ({ ...j, b: idx(j.base), n: idx(j.neutral),
  layers: (j.layers || []).map((l) => ({ d: idx(l.donor), regions: l.regions })) }));
for (const p of files) if (!existsSync(p)) { console.error(`ablate.mjs: ${jobsFile}: no file ${p}`); process.exit(1); }
function fileFor(p) {
  let m;
  if (p === '/') return null;
  if ((m = p.match(/^\/face-api\/((dist|model)\/[A-Za-z0-9_.-]+)$/))) return join(mods, 'face-api', m[1]);
  if ((m = p.match(/^\/img\/([0-9]+)\.png$/)) && files[Number(m[1])]) return files[Number(m[1])];
  return undefined;
}
const browser = await chromium.launch(LAUNCH);
try {
  const page = await offlinePage(browser, fileFor);
  const res = await page.evaluate(async ({ J }) => {
    const faceapi = await import('/face-api/dist/face-api.esm.js');
    try { await faceapi.tf.setBackend('webgl'); await faceapi.tf.ready(); } catch (e) { }
    if (faceapi.tf.getBackend() !== 'webgl') { await faceapi.tf.setBackend('cpu'); await faceapi.tf.ready(); }
    await faceapi.nets.ssdMobilenetv1.loadFromUri('/face-api/model');
    await faceapi.nets.faceLandmark68Net.loadFromUri('/face-api/model');
    await faceapi.nets.faceExpressionNet.loadFromUri('/face-api/model');
    const opts = new faceapi.SsdMobilenetv1Options({ minConfidence: 0.3 });
    const imgs = {}, lms = {}, frames = {};
    async function load(i) {
      if (imgs[i]) return imgs[i];
      const img = new Image(); img.src = `/img/${i}.png`; await img.decode(); imgs[i] = img; return img;
    }
    async function marks(i) {   // 68 landmarks of the whole image
      if (lms[i]) return lms[i];
      const d = await faceapi.detectSingleFace(await load(i), opts).withFaceLandmarks();
      lms[i] = d ? d.landmarks.positions.map((p) => [p.x, p.y]) : null; return lms[i];
    }
    async function frame(i) {
      if (frames[i]) return frames[i];
      const d = await faceapi.detectSingleFace(await load(i), opts);
      const b = d.box, s = 1.4 * Math.max(b.width, b.height);
      frames[i] = { x: b.x + b.width / 2 - s / 2, y: b.y + b.height / 2 - s / 2, s }; return frames[i];
    }
    const R = (a, b) => Array.from({ length: b - a + 1 }, (_, k) => a + k);
    // Region polygons from landmarks L (array of [x,y]).
    function polys(L, region) {
      const P = (ids) => ids.map((i) => L[i]);
      const eyeH = Math.abs(L[41][1] - L[37][1]) + 1;
      const faceW = L[16][0] - L[0][0];
      const up = (pts, dy) => pts.map(([x, y]) => [x, y - dy]);
      const dil = (pts, r) => {   // push away from the centroid by r px
        const c = pts.reduce((a, p) => [a[0] + p[0] / pts.length, a[1] + p[1] / pts.length], [0, 0]);
        return pts.map(([x, y]) => { const dx = x - c[0], dy = y - c[1], n = Math.hypot(dx, dy) || 1; return [x + dx / n * r, y + dy / n * r]; });
      };
      const browTop = 0.55 * faceW;
      const eyeTopR = Math.min(L[37][1], L[38][1]), eyeTopL = Math.min(L[43][1], L[44][1]);
      switch (region) {
        case 'brows': {   // forehead down to just above the lids, glabella included
          const low = [...R(17, 26)].map((i) => [L[i][0], (L[i][1] + (i < 22 ? eyeTopR : eyeTopL)) / 2]);
          low[0][0] -= 0.05 * faceW; low[9][0] += 0.05 * faceW;
          return [[...low, ...up([...low].reverse(), browTop)]];
        }
        case 'forehead': {   // above the brows only
          const low = [...R(17, 26)].map((i) => [L[i][0], L[i][1] - 0.06 * faceW]);
          return [[...low, ...up([...low].reverse(), browTop)]];
        }
        case 'browline': {   // brows, glabella and lids' top: from the brow down to the lid crease
          const hi = [...R(17, 26)].map((i) => [L[i][0], L[i][1] - 0.06 * faceW]);
          const lo = [...R(17, 26)].map((i) => [L[i][0], (L[i][1] + (i < 22 ? eyeTopR : eyeTopL)) / 2]);
          return [[...hi, ...lo.reverse()]];
        }
        case 'eyes':
          return [dil(P(R(36, 41)), 0.6 * eyeH + 4), dil(P(R(42, 47)), 0.6 * eyeH + 4)];
        case 'nose': {   // bridge and wings, down to the nostrils
          const w = 0.06 * faceW;
          return [[[L[27][0] - w, L[27][1]], [L[27][0] + w, L[27][1]], [L[35][0] + 0.3 * w, L[35][1]],
            [L[33][0], L[33][1] + 0.4 * w], [L[31][0] - 0.3 * w, L[31][1]]]];
        }
        case 'cheeks':   // from below the eyes to the mouth's sides (nasolabial folds)
          return [[L[1], L[2], L[3], L[4], L[48], L[31], [L[39][0], L[40][1] + 0.5 * eyeH], [L[36][0], L[41][1] + 0.5 * eyeH]],
            [L[15], L[14], L[13], L[12], L[54], L[35], [L[42][0], L[47][1] + 0.5 * eyeH], [L[45][0], L[46][1] + 0.5 * eyeH]]];
        case 'undereye': {   // below the eyes down to the nose's middle (L29's row)
          const y1r = L[29][1], y1l = L[29][1];
          return [[[L[0][0], L[41][1] + 0.3 * eyeH], [L[39][0], L[40][1] + 0.3 * eyeH], [L[39][0], y1r], [L[1][0], y1r]],
            [[L[42][0], L[47][1] + 0.3 * eyeH], [L[16][0], L[46][1] + 0.3 * eyeH], [L[15][0], y1l], [L[42][0], y1l]]];
        }
        case 'nasolab':   // from the nose's middle row down to the mouth corners' row, beside nose and mouth
          return [[[L[1][0], L[29][1]], [L[31][0] - 0.02 * faceW, L[29][1]], [L[31][0] - 0.02 * faceW, L[31][1]], [L[48][0] - 0.01 * faceW, L[48][1] + 0.03 * faceW], [L[4][0], L[48][1] + 0.03 * faceW], [L[3][0], L[3][1]]],
            [[L[15][0], L[29][1]], [L[35][0] + 0.02 * faceW, L[29][1]], [L[35][0] + 0.02 * faceW, L[35][1]], [L[54][0] + 0.01 * faceW, L[54][1] + 0.03 * faceW], [L[12][0], L[54][1] + 0.03 * faceW], [L[13][0], L[13][1]]]];
        case 'upperlip':   // between the nostrils and the mouth
          return [[[L[31][0], L[33][1]], [L[35][0], L[33][1]], [L[54][0], L[51][1]], [L[48][0], L[51][1]]]];
        case 'mouth':
          return [dil(P(R(48, 59)), 0.04 * faceW)];
        case 'lowface':   // mouth, chin and jaw below the nose
          return [[L[3], L[4], L[5], L[6], L[7], L[8], L[9], L[10], L[11], L[12], L[13], L[54], L[35], L[33], L[31], L[48]]];
        case 'all':
          return [[...P(R(0, 16)), ...up([L[16], L[0]], browTop)]];
      }
      throw new Error(`unknown region ${region}`);
    }
    const out = [];
    for (const j of J) {
      const base = await load(j.b);
      const W = base.width, H = base.height;
      const c = document.createElement('canvas'); c.width = W; c.height = H;
      const g = c.getContext('2d'); g.drawImage(base, 0, 0);
      for (const l of j.layers) {
        const donor = await load(l.d);
        const m = document.createElement('canvas'); m.width = W; m.height = H;
        const mg = m.getContext('2d');
        mg.filter = `blur(${j.feather ?? 3}px)`; mg.fillStyle = '#fff';
        for (const L of [await marks(j.b), await marks(l.d)]) {
          if (!L) continue;
          for (const r of l.regions) for (const poly of polys(L, r)) {
            mg.beginPath(); poly.forEach(([x, y], k) => (k ? mg.lineTo(x, y) : mg.moveTo(x, y))); mg.closePath(); mg.fill();
          }
        }
        mg.filter = 'none';
        mg.globalCompositeOperation = 'source-in'; mg.drawImage(donor, 0, 0);
        g.drawImage(m, 0, 0);
      }
      for (const ln of (j.lines || [])) {   // dark strokes between landmark-relative points (multiply)
        const L = await marks(j.b), fw = L[16][0] - L[0][0];
        const at = ([a, b, t, dx, dy]) => [L[a][0] + t * (L[b][0] - L[a][0]) + dx * fw, L[a][1] + t * (L[b][1] - L[a][1]) + dy * fw];
        g.save(); g.globalCompositeOperation = 'multiply'; g.filter = `blur(${ln.blur ?? 0.8}px)`;
        const v = Math.round(255 * ln.dark); g.strokeStyle = `rgb(${v},${v},${v})`; g.lineWidth = ln.width; g.lineCap = 'round';
        g.beginPath(); ln.pts.forEach((p, k) => { const [x, y] = at(p); k ? g.lineTo(x, y) : g.moveTo(x, y); }); g.stroke(); g.restore();
      }
      const f = await frame(j.n);
      const k = document.createElement('canvas'); k.width = 320; k.height = 320;
      const kg = k.getContext('2d');
      kg.drawImage(c, 0, 0, 1, 1, 0, 0, 320, 320);
      kg.drawImage(c, f.x, f.y, f.s, f.s, 0, 0, 320, 320);
      const d = await faceapi.detectSingleFace(k, opts).withFaceLandmarks().withFaceExpressions();
      out.push({ name: j.name, probs: d ? { ...d.expressions } : null, crop: k.toDataURL('image/png') });
    }
    return out;
  }, { J });
  const fmt = (p) => p ? Object.entries(p).sort((a, b) => b[1] - a[1]).slice(0, 3).map(([k, v]) => `${k} ${v.toFixed(2)}`).join(', ') : 'no face';
  const rows = [];
  for (const r of res) {
    writeFileSync(join(outDir, `${r.name}.png`), Buffer.from(r.crop.split(',')[1], 'base64'));
    delete r.crop;
    rows.push(r);
    console.log(`${r.name}\t${r.probs ? ['angry', 'disgusted', 'neutral'].map((k) => r.probs[k].toFixed(2)).join('\t') : '-'}\t${fmt(r.probs)}`);
  }
  writeFileSync(join(outDir, 'results.json'), JSON.stringify(rows, null, 1));
} finally { await browser.close(); }
