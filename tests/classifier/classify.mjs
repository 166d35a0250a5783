// Judges rendered expressions with two open-source classifiers whose models
// ship inside their npm packages, in Debian's chromium driven by
// playwright-core (no network: every request is answered from disk).
//   node classify.mjs OUTDIR [--expect EXPECTED.tsv] [--tap] [--no-human]
// OUTDIR holds renders.tsv (avatar, expression, yaw, png path; written by
// run.sh) and receives results.json, table.md and sheet.png.
//
// Judges:
//   face-api  @vladmandic/face-api's expression net (SSD MobileNet face
//             detector, 68-point landmarks to align, then the FER net):
//             the class with the highest mean probability over the views.
//   human     @vladmandic/human's emotion model (BlazeFace, face mesh, the
//             oarriaga FER net): it reads the closed-eyed demo's neutral face
//             as angry, so it is judged by which class rises most from the
//             neutral render of the same avatar and view (mean over views).
// With --expect, prints TAP: one test per line of EXPECTED.tsv (avatar or
// '*', expression, judge) that the judge's verdict is the expression; the
// table goes out as '#' comments. --no-human runs face-api alone (half the
// time). How long each judge took goes to stderr.
import { readFileSync, writeFileSync, existsSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { availableParallelism } from 'node:os';
import { chromium } from 'playwright-core';
import { LAUNCH, ORIGIN, offlinePage } from './page.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
let outDir = null, expectFile = null, tap = args.includes('--tap'), withHuman = true;
for (let i = 0; i < args.length; i++) {
  if (args[i] === '--expect') expectFile = args[++i];
  else if (args[i] === '--tap') tap = true;
  else if (args[i] === '--no-human') withHuman = false;
  else if (!outDir) outDir = args[i];
  else die(`unexpected argument '${args[i]}'`);
}
if (!outDir) die('usage: node classify.mjs OUTDIR [--expect EXPECTED.tsv] [--tap] [--no-human]');

function die(msg) {
  if (tap) console.log(`Bail out! ${msg}`);
  console.error(`classify.mjs: ${msg}`);
  process.exit(1);
}

// The expressions in table order, and each judge's name for them.
export const EXPRESSIONS = ['neutral', 'anger', 'disgust', 'fear', 'happiness', 'sadness', 'surprise'];
const CLASSES = {
  'face-api': { neutral: 'neutral', anger: 'angry', disgust: 'disgusted', fear: 'fearful',
    happiness: 'happy', sadness: 'sad', surprise: 'surprised' },
  human: { neutral: 'neutral', anger: 'angry', disgust: 'disgust', fear: 'fear',
    happiness: 'happy', sadness: 'sad', surprise: 'surprise' },
};
const JUDGES = Object.keys(CLASSES);

// renders.tsv: avatar <TAB> expression <TAB> yaw <TAB> png
function readTsv(path, ncol, what) {
  const rows = [];
  readFileSync(path, 'utf8').split('\n').forEach((line, i) => {
    if (line.trim() === '' || line.startsWith('#')) return;
    const f = line.split('\t');
    if (f.length < ncol) die(`${path}:${i + 1}: ${what}: expected ${ncol} tab-separated fields, got ${f.length}`);
    rows.push({ f, where: `${path}:${i + 1}` });
  });
  return rows;
}
const renders = readTsv(join(outDir, 'renders.tsv'), 4, 'avatar, expression, yaw, png').map(({ f, where }) => {
  const [avatar, expression, yaw, png] = f;
  if (!EXPRESSIONS.includes(expression)) die(`${where}: unknown expression '${expression}'`);
  if (!/^-?[0-9]+(\.[0-9]+)?$/.test(yaw)) die(`${where}: yaw '${yaw}' is not a number`);
  if (!existsSync(png)) die(`${where}: no file ${png}`);
  return { avatar, expression, yaw: Number(yaw), png: resolve(png) };
});
if (renders.length === 0) die(`${join(outDir, 'renders.tsv')}: no renders`);

let expected = [];
if (expectFile) {
  expected = readTsv(expectFile, 3, 'avatar, expression, judge').map(({ f, where }) => {
    const [avatar, expression, judge] = f.map((s) => s.trim());
    if (!EXPRESSIONS.includes(expression)) die(`${where}: unknown expression '${expression}'`);
    if (!JUDGES.includes(judge)) die(`${where}: unknown judge '${judge}' (${JUDGES.join(', ')})`);
    return { avatar, expression, judge, where };
  });
}
// In a test, human runs only where an expectation asks for it.
if (tap && !expected.some((x) => x.judge === 'human')) withHuman = false;

// Files the page may load: the two packages' bundles and models, and the
// renders (by index, so no path from a TSV reaches the page).
const mods = join(here, 'node_modules', '@vladmandic');
function fileFor(pathname) {
  let m;
  if (pathname === '/') return null;
  if ((m = pathname.match(/^\/face-api\/((dist|model)\/[A-Za-z0-9_.-]+)$/))) return join(mods, 'face-api', m[1]);
  if ((m = pathname.match(/^\/human\/((dist|models)\/[A-Za-z0-9_.-]+)$/))) return join(mods, 'human', m[1]);
  if ((m = pathname.match(/^\/render\/([0-9]+)\.png$/)) && renders[Number(m[1])]) return renders[Number(m[1])].png;
  return undefined;
}

// Framing: the judges see each render cropped to the same square around
// the face that face-api's detector (SSD MobileNet) finds in the neutral
// render of that avatar and view (1.4 times the box, centred on it;
// outside the render the render's background colour), so every expression
// of a view is framed alike and the face fills the picture as in the
// classifiers' training data. In the crop face-api runs its own chain:
// the detector again, the 68 landmarks in its box, the expression net on
// the face aligned on them. (Keeping the neutral view's box instead, as a
// tracker would, takes a third of the time but moves the probabilities by
// up to 0.25 on the demo: the judge is that sensitive to its box.)
const FRAME = 1.4, CROP = 320;
// OMOTE_CLASSIFIER_PAGES: how many pages judge at once (default: the
// cores, at most one per view)
const PAGES = (() => {
  const v = process.env.OMOTE_CLASSIFIER_PAGES;
  if (v === undefined || v === '') return availableParallelism();
  if (!/^[1-9][0-9]*$/.test(v)) die(`OMOTE_CLASSIFIER_PAGES='${v}' is not a positive count`);
  return Number(v);
})();
// face-api's chain in a page on the renders todo (indices into renders;
// neutralOf[i]: the neutral render of render i's view, which must be in
// todo too): each neutral view's frame, then each render cropped to it and
// judged. Resolves with the backend and [index, result] pairs.
async function faceApiJudge({ todo, neutralOf, FRAME, CROP }) {
  const faceapi = await import('/face-api/dist/face-api.esm.js');
  // The CPU backend: WebGL (software in headless chromium, SwiftShader in
  // the one GPU process all pages share) took as many CPU seconds and gave
  // the same probabilities to 1e-6, and the CPU backend's pages each
  // compute in their own renderer, so PAGES of them use PAGES cores.
  await faceapi.tf.setBackend('cpu');
  await faceapi.tf.ready();
  await faceapi.nets.ssdMobilenetv1.loadFromUri('/face-api/model');
  await faceapi.nets.faceLandmark68Net.loadFromUri('/face-api/model');
  await faceapi.nets.faceExpressionNet.loadFromUri('/face-api/model');
  const opts = new faceapi.SsdMobilenetv1Options({ minConfidence: 0.3 });
  async function load(i) {
    const img = new Image();
    img.src = `/render/${i}.png`;
    await img.decode();
    return img;
  }
  // The frame of each neutral view.
  const frames = {};
  for (const i of new Set(todo.map((k) => neutralOf[k]))) {
    if (i < 0) continue;
    const img = await load(i);
    const d = await faceapi.detectSingleFace(img, opts);
    if (!d) { frames[i] = { error: 'no face in the neutral render' }; continue; }
    const b = d.box, s = FRAME * Math.max(b.width, b.height);
    frames[i] = { x: b.x + b.width / 2 - s / 2, y: b.y + b.height / 2 - s / 2, s };
  }
  const out = [];
  for (const i of todo) {
    const f = frames[neutralOf[i]];
    if (!f || f.error) { out.push([i, { error: f ? f.error : 'no neutral render of this view' }]); continue; }
    const img = await load(i);
    const c = document.createElement('canvas');
    c.width = CROP; c.height = CROP;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0, 1, 1, 0, 0, CROP, CROP);   // the corner: background
    g.drawImage(img, f.x, f.y, f.s, f.s, 0, 0, CROP, CROP);
    const d = await faceapi.detectSingleFace(c, opts).withFaceLandmarks().withFaceExpressions();
    out.push([i, { crop: c.toDataURL('image/png'), frame: f,
      fa: d ? { score: d.detection.score, probs: { ...d.expressions } } : null }]);
  }
  return { backend: faceapi.tf.getBackend(), out };
}

const browser = await chromium.launch(LAUNCH);
let results = renders.map(() => ({ fa: null, hu: null }));
let crops = [];
let backend = null;
const newPage = () => offlinePage(browser, fileFor);
const t0 = Date.now();
try {
  // face-api (and the framing), in pages of its own: the two packages each
  // bundle their own TensorFlow.js, which must not meet. The renders go to
  // PAGES pages at once by view (an avatar and a yaw: the neutral render
  // that frames them with its expressions), each page in its own renderer
  // process: a render's figures do not depend on which page judged it.
  const neutralOf = renders.map((r) => renders.findIndex((x) => x.avatar === r.avatar && x.yaw === r.yaw &&
    x.expression === 'neutral'));
  const views = [...new Set(neutralOf)];
  const nPages = Math.max(1, Math.min(PAGES, views.length));
  const share = Array.from({ length: nPages }, () => []);
  renders.forEach((r, i) => share[views.indexOf(neutralOf[i]) % nPages].push(i));
  const judged = await Promise.all(share.map(async (todo) => {
    const p = await newPage();
    const r = await p.evaluate(faceApiJudge, { todo, neutralOf, FRAME, CROP });
    await p.close();
    return r;
  }));
  backend = [...new Set(judged.map((r) => r.backend))].join(', ');
  for (const { out } of judged) {
    for (const [i, r] of out) {
      if (r.error) die(`${renders[i].avatar} ${renders[i].expression} yaw ${renders[i].yaw}: ${r.error}`);
      results[i].fa = r.fa;
      results[i].frame = r.frame;
      crops[i] = r.crop;
    }
  }

  const t1 = Date.now();
  console.error(`face-api (${backend}): ${renders.length} renders in ${((t1 - t0) / 1000).toFixed(0)} s`);

  // human, on the same crops.
  if (withHuman) {
    const page = await newPage();
    const hu = await page.evaluate(async ({ crops }) => {
      const { Human } = await import('/human/dist/human.esm.js');
      const human = new Human({
        backend: 'webgl', modelBasePath: '/human/models/', cacheModels: false, warmup: 'none',
        debug: false, cacheSensitivity: 0,   // no reuse of the last image's boxes
        face: { enabled: true, detector: { maxDetected: 1, rotation: false }, mesh: { enabled: true },
          iris: { enabled: false }, description: { enabled: false }, antispoof: { enabled: false },
          liveness: { enabled: false }, emotion: { enabled: true, minConfidence: 0 } },
        body: { enabled: false }, hand: { enabled: false }, object: { enabled: false },
        gesture: { enabled: false }, segmentation: { enabled: false },
      });
      await human.load();
      const out = [];
      for (const src of crops) {
        const img = new Image();
        img.src = src;
        await img.decode();
        const h = await human.detect(img);
        if (h.face && h.face.length > 0) {
          const probs = {};
          for (const e of h.face[0].emotion || []) probs[e.emotion] = e.score;
          out.push({ score: h.face[0].score, probs });
        } else {
          out.push(null);
        }
      }
      return out;
    }, { crops });
    hu.forEach((r, i) => { results[i].hu = r; });
    console.error(`human: ${renders.length} renders in ${((Date.now() - t1) / 1000).toFixed(0)} s`);
  }
} finally {
  await browser.close();
}

// Aggregation: per avatar and expression, each judge's probabilities per
// view, their mean over the views, and the verdict.
const avatars = [...new Set(renders.map((r) => r.avatar))];
const yaws = [...new Set(renders.map((r) => r.yaw))].sort((a, b) => a - b);
const judges = withHuman ? JUDGES : ['face-api'];
const report = { backend, framing: `each view cropped to a square ${FRAME} x face-api's face box in the neutral render, scaled to ${CROP} px`,
  judges: {}, avatars: {} };
report.judges['face-api'] = '@vladmandic/face-api expression net: top class of the mean probabilities over the views';
if (withHuman) report.judges.human = '@vladmandic/human emotion model: class whose mean probability rose most from the neutral render';
function mean(list) {
  const m = {};
  for (const p of list) for (const [k, v] of Object.entries(p)) m[k] = (m[k] || 0) + v / list.length;
  return m;
}
function top(p) {
  let best = null;
  for (const [k, v] of Object.entries(p)) if (best === null || v > p[best]) best = k;
  return best;
}
const KEY = { 'face-api': 'fa', human: 'hu' };
const toExpr = {};
for (const j of JUDGES) toExpr[j] = Object.fromEntries(Object.entries(CLASSES[j]).map(([e, c]) => [c, e]));
renders.forEach((r, i) => { r.res = results[i]; });
for (const a of avatars) {
  const A = report.avatars[a] = {};
  for (const e of EXPRESSIONS) {
    const views = renders.filter((r) => r.avatar === a && r.expression === e);
    if (views.length === 0) continue;
    const E = A[e] = { views: {} };
    for (const v of views) {
      E.views[v.yaw] = { png: v.png, frame: v.res.frame };
      for (const j of judges) {
        const r = v.res[KEY[j]];
        E.views[v.yaw][j] = r ? { top: toExpr[j][top(r.probs)], detection: r.score, probs: r.probs } : null;
      }
    }
    // A view without a detected face counts as a miss (probability 0).
    for (const j of judges) {
      const zero = Object.fromEntries(Object.values(CLASSES[j]).map((c) => [c, 0]));
      const m = mean(views.map((v) => ({ ...zero, ...(v.res[KEY[j]] ? v.res[KEY[j]].probs : {}) })));
      const missed = views.filter((v) => !v.res[KEY[j]]).length;
      E[j] = { mean: m, top: toExpr[j][top(m)], missed };
      E[j].verdict = E[j].top;
    }
  }
  // human: the rise of each class from the neutral render, view by view;
  // neutral cannot rise from itself, so its verdict stays its top class.
  for (const e of EXPRESSIONS) {
    if (!withHuman || !A[e] || !A.neutral || e === 'neutral') continue;
    const rises = [];
    for (const [yaw, v] of Object.entries(A[e].views)) {
      const n = A.neutral.views[yaw];
      if (!v.human || !n || !n.human) continue;
      const d = {};
      for (const c of Object.values(CLASSES.human)) d[c] = (v.human.probs[c] || 0) - (n.human.probs[c] || 0);
      rises.push(d);
    }
    A[e].human.rise = rises.length ? mean(rises) : null;
    A[e].human.verdict = rises.length ? toExpr.human[top(A[e].human.rise)] : null;
  }
}

// The tables (Markdown), per avatar. First one row per expression: each
// view's top face-api class and its probability, the mean's top class and
// the mean probability of the intended class; human's verdict and its
// rise. Then face-api's mean probability of every class.
const f2 = (x) => (x === undefined || x === null ? '–' : x.toFixed(2));
const bold = (s, yes) => (yes ? `**${s}**` : s);
const sign = (y) => `${y > 0 ? '+' : ''}${y}°`;
const lines = [];
for (const a of avatars) {
  const A = report.avatars[a];
  const present = EXPRESSIONS.filter((e) => A[e]);
  lines.push(`avatar ${a}: face-api per view (top class, probability) and mean over the views` +
    (withHuman ? '; human by the class that rises most from neutral' : ''));
  lines.push('');
  lines.push(`| expression | ${yaws.map(sign).join(' | ')} | face-api mean: top | p(intended) |` +
    (withHuman ? ' human: rises most | rise |' : ''));
  lines.push(`|---|${yaws.map(() => '---').join('|')}|---|---|${withHuman ? '---|---|' : ''}`);
  for (const e of present) {
    const E = A[e];
    const cells = yaws.map((y) => {
      const v = E.views[y];
      if (!v || !v['face-api']) return 'no face';
      return `${v['face-api'].top} ${f2(v['face-api'].probs[CLASSES['face-api'][v['face-api'].top]])}`;
    });
    const fa = E['face-api'];
    let row = `| ${e} | ${cells.join(' | ')} | ` +
      `${bold(`${fa.verdict} ${f2(fa.mean[CLASSES['face-api'][fa.verdict]])}`, fa.verdict === e)} | ` +
      `${f2(fa.mean[CLASSES['face-api'][e]])} |`;
    if (withHuman) {
      const hu = E.human;
      const fig = e === 'neutral' ? `(top, p ${f2(hu.mean[CLASSES.human[hu.verdict]])})`
        : hu.rise ? f2(hu.rise[CLASSES.human[hu.verdict]]) : '–';
      row += ` ${bold(hu.verdict ?? 'no face', hu.verdict === e)} | ${fig} |`;
    }
    lines.push(row);
  }
  lines.push('');
  lines.push(`face-api, mean probability over the views:`);
  lines.push('');
  lines.push(`| expression | ${EXPRESSIONS.join(' | ')} |`);
  lines.push(`|---|${EXPRESSIONS.map(() => '---').join('|')}|`);
  for (const e of present) {
    const m = A[e]['face-api'].mean;
    lines.push(`| ${e} | ${EXPRESSIONS.map((c) => bold(f2(m[CLASSES['face-api'][c]]), c === e)).join(' | ')} |`);
  }
  lines.push('');
  const rec = (j) => present.filter((e) => A[e][j].verdict === e);
  lines.push(`recognised: face-api ${rec('face-api').length} of ${present.length} (${rec('face-api').join(', ') || 'none'})` +
    (withHuman ? `; human ${rec('human').length} (${rec('human').join(', ') || 'none'})` : ''));
  lines.push('');
}
writeFileSync(join(outDir, 'results.json'), JSON.stringify(report, null, 1) + '\n');
writeFileSync(join(outDir, 'table.md'), lines.join('\n'));

// The contact sheet: one row per avatar and expression, one column per view,
// each tile the crop the judges saw, labelled with face-api's top class;
// drawn by chromium too.
await (async () => {
  const b = await chromium.launch(LAUNCH);
  try {
    const page = await b.newPage();
    const tiles = [];
    for (const a of avatars) {
      for (const e of EXPRESSIONS) {
        if (!report.avatars[a][e]) continue;
        const row = [];
        for (const y of yaws) {
          const i = renders.findIndex((x) => x.avatar === a && x.expression === e && x.yaw === y);
          const v = report.avatars[a][e].views[y];
          row.push(i >= 0 ? { src: crops[i],
            label: v && v['face-api'] ? `${v['face-api'].top} ${f2(v['face-api'].probs[CLASSES['face-api'][v['face-api'].top]])}` : 'no face' } : null);
        }
        tiles.push({ name: `${a}: ${e}`, verdict: report.avatars[a][e]['face-api'].verdict, ok: report.avatars[a][e]['face-api'].verdict === e, row });
      }
    }
    const png = await page.evaluate(async ({ tiles, yaws }) => {
      const T = 224, L = 20, head = 22, left = 120;   // tile, its label below
      const c = document.createElement('canvas');
      c.width = left + yaws.length * T; c.height = head + tiles.length * (T + L);
      const g = c.getContext('2d');
      g.fillStyle = '#202020'; g.fillRect(0, 0, c.width, c.height);
      g.font = '15px sans-serif'; g.fillStyle = '#e0e0e0';
      yaws.forEach((y, i) => g.fillText(`yaw ${y > 0 ? '+' : ''}${y}°`, left + i * T + 8, 16));
      for (let r = 0; r < tiles.length; r++) {
        const t = tiles[r], y0 = head + r * (T + L);
        g.fillStyle = '#e0e0e0'; g.font = 'bold 15px sans-serif';
        t.name.split(': ').forEach((s, k) => g.fillText(s, 8, y0 + 24 + 20 * k));
        g.font = '14px sans-serif'; g.fillStyle = t.ok ? '#7fdc7f' : '#f08080';
        g.fillText(`→ ${t.verdict}`, 8, y0 + 72);
        for (let i = 0; i < t.row.length; i++) {
          if (!t.row[i]) continue;
          const img = new Image(); img.src = t.row[i].src; await img.decode();
          g.drawImage(img, left + i * T, y0, T, T);
          g.fillStyle = '#ffffff'; g.font = '14px sans-serif';
          g.fillText(t.row[i].label, left + i * T + 6, y0 + T + 15);
        }
      }
      return c.toDataURL('image/png').split(',')[1];
    }, { tiles, yaws });
    writeFileSync(join(outDir, 'sheet.png'), Buffer.from(png, 'base64'));
  } finally {
    await b.close();
  }
})();

if (!tap) {
  console.log(lines.join('\n'));
  console.log(`results: ${join(outDir, 'results.json')}, table: ${join(outDir, 'table.md')}, contact sheet: ${join(outDir, 'sheet.png')}`);
} else {
  for (const l of lines) console.log(`# ${l}`);
  let n = 0, failed = 0;
  for (const x of expected) {
    const list = x.avatar === '*' ? avatars : [x.avatar];
    for (const a of list) {
      n++;
      const E = report.avatars[a] && report.avatars[a][x.expression];
      const verdict = E && E[x.judge] ? E[x.judge].verdict : null;
      const good = verdict === x.expression;
      if (!good) failed++;
      console.log(`${good ? '' : 'not '}ok ${n} - ${a}: ${x.expression} recognised by ${x.judge}` +
        ` # verdict ${verdict ?? (!E ? 'no such avatar or render' : E[x.judge] ? 'none' : 'judge not run')}` +
        (E && x.judge === 'face-api' ? `, p(${x.expression}) ${f2(E['face-api'].mean[CLASSES['face-api'][x.expression]])}` : ''));
    }
  }
  if (n === 0) console.log('# no expectations');
  console.log(`1..${n}`);
  process.exit(failed ? 1 : 0);
}
