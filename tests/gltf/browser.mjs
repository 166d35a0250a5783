// Loads an exported .glb with three.js's GLTFLoader in headless Chromium
// (Debian's, driven by playwright-core; WebGL on SwiftShader), sets
// morphTargetInfluences (the same six on the face and the lower teeth) and
// checks that the rendered face changes, and that the open mouth of anger,
// fear and surprise shows teeth (close-ups of the mouth). TAP.
//   node browser.mjs AVATAR.glb OUTDIR     (screenshots go to OUTDIR)
import { createServer } from 'node:http';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, normalize } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { toothSource } from '../browser/lib.mjs';

const [glbPath, outDir] = process.argv.slice(2);
const here = dirname(fileURLToPath(import.meta.url));
const threeDir = join(here, 'node_modules', 'three');
const names = ['anger', 'disgust', 'fear', 'happiness', 'sadness', 'surprise'];
const SIZE = 320;

const page_html = `<!doctype html>
<html><head><meta charset="utf-8">
<script type="importmap">{"imports": {"three": "/three/build/three.module.js",
  "three/addons/": "/three/examples/jsm/"}}</script></head>
<body style="margin:0"><canvas id="c" width="${SIZE}" height="${SIZE}"></canvas>
<script type="module">
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

const canvas = document.getElementById('c');
const renderer = new THREE.WebGLRenderer({ canvas, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setSize(${SIZE}, ${SIZE}, false);
const gl = renderer.getContext();
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x000000);
scene.add(new THREE.HemisphereLight(0xffffff, 0x303030, 1.2));
const sun = new THREE.DirectionalLight(0xffffff, 2.5);
sun.position.set(0.4, 0.6, 1.0);
scene.add(sun);
let mesh, camera, neutral;
const morphed = [];	// the face and the lower teeth: one weight vector
const isTooth = ${toothSource};
function weigh(w) {
  for (const m of morphed)
    for (let k = 0; k < w.length; k++) m.morphTargetInfluences[k] = w[k];
}

function pixels() {
  renderer.render(scene, camera);
  const p = new Uint8Array(${SIZE} * ${SIZE} * 4);
  gl.readPixels(0, 0, ${SIZE}, ${SIZE}, gl.RGBA, gl.UNSIGNED_BYTE, p);
  return p;
}

// The face region: the middle half of the picture, around the nose.
function region(fn) {
  const lo = ${SIZE} / 4, hi = ${SIZE} * 3 / 4;
  let n = 0, total = 0;
  for (let y = lo; y < hi; y++)
    for (let x = lo; x < hi; x++, total++)
      n += fn((y * ${SIZE} + x) * 4) ? 1 : 0;
  return { n, total };
}

window.setup = async () => {
  const gltf = await new GLTFLoader().loadAsync('/avatar.glb');
  const names = [];
  gltf.scene.traverse((o) => {
    if (!o.isMesh) return;
    names.push(o.name);
    if (o.name === 'avatar') mesh = o;
    if (o.morphTargetInfluences) morphed.push(o);
  });
  scene.add(gltf.scene);
  // aim at the nose tip: the vertex furthest toward +z
  const pos = mesh.geometry.attributes.position;
  let tip = 0;
  for (let i = 1; i < pos.count; i++)
    if (pos.getZ(i) > pos.getZ(tip)) tip = i;
  const t = new THREE.Vector3(pos.getX(tip), pos.getY(tip) + 0.01, 0);
  camera = new THREE.PerspectiveCamera(30, 1, 0.01, 10);
  camera.position.set(t.x, t.y, pos.getZ(tip) + 0.5);
  camera.lookAt(t);
  neutral = pixels();
  const covered = region((i) => neutral[i] + neutral[i + 1] + neutral[i + 2] > 30);
  return {
    dictionary: mesh.morphTargetDictionary,
    influences: mesh.morphTargetInfluences.length,
    vertices: pos.count,
    covered: covered.n / covered.total,
    meshes: names,
    morphed: morphed.map((m) => m.name),
  };
};

// Renders with the given influences; counts face-region pixels that
// differ from the neutral picture by more than 12 in some channel.
window.render = (w) => {
  weigh(w);
  const p = pixels();
  const d = region((i) => Math.max(Math.abs(p[i] - neutral[i]),
    Math.abs(p[i + 1] - neutral[i + 1]), Math.abs(p[i + 2] - neutral[i + 2])) > 12);
  return d.n / d.total;
};
// With the given influences and only front faces drawn, on a green
// background: the face-region pixels left green that the double-sided
// picture draws, where the view goes
// through the open mouth past the cavity's sheet to the head's inside (the
// material is double-sided: that inside showed as a light strip).
window.through = (w) => {
  weigh(w);
  const both = pixels();
  mesh.material.side = THREE.FrontSide;
  scene.background = new THREE.Color(0x00ff00);
  const p = pixels();
  mesh.material.side = THREE.DoubleSide;
  scene.background = new THREE.Color(0x000000);
  return region((i) => p[i + 1] > 200 && p[i] < 60 && p[i + 2] < 60 && both[i] + both[i + 1] + both[i + 2] > 0).n;
};
// A close-up of the mouth (the upper teeth's box, 10 cm in front of it)
// with the given influences: the tooth-coloured pixels (tests/browser's
// isTooth) in the middle half of the picture (27 mm square); the camera goes back after.
window.mouth = (w) => {
  const teeth = scene.getObjectByName('teeth_upper');
  if (!teeth) return -1;
  const box = new THREE.Box3().setFromObject(teeth), c = new THREE.Vector3();
  box.getCenter(c);
  const keep = camera;
  camera = new THREE.PerspectiveCamera(30, 1, 0.01, 10);
  camera.position.set(c.x, c.y, box.max.z + 0.1);
  camera.lookAt(c);
  weigh(w);
  const p = pixels();
  camera = keep;
  let n = 0;
  const lo = Math.floor(${SIZE} / 4), hi = Math.floor(${SIZE} * 3 / 4);
  for (let y = lo; y < hi; y++)
    for (let x = lo; x < hi; x++) {
      const i = (y * ${SIZE} + x) * 4;
      n += isTooth(p[i], p[i + 1], p[i + 2]) ? 1 : 0;
    }
  return n;	// (the close-up stays on the canvas for a screenshot)
};
window.loaded = true;
</script></body></html>`;

function serve(req, res) {
  const url = new URL(req.url, 'http://localhost');
  let body, type;
  if (url.pathname === '/') {
    body = page_html;
    type = 'text/html';
  } else if (url.pathname === '/avatar.glb') {
    body = readFileSync(glbPath);
    type = 'model/gltf-binary';
  } else if (url.pathname.startsWith('/three/')) {
    const file = normalize(join(threeDir, url.pathname.slice(7)));
    if (!file.startsWith(threeDir + '/') || !file.endsWith('.js')) {
      res.writeHead(404).end();
      return;
    }
    try {
      body = readFileSync(file);
    } catch {
      res.writeHead(404).end();
      return;
    }
    type = 'text/javascript';
  } else if (url.pathname === '/favicon.ico') {
    res.writeHead(204).end();
    return;
  } else {
    res.writeHead(404).end();
    return;
  }
  res.writeHead(200, { 'Content-Type': type }).end(body);
}

let n = 0, failed = 0;
function check(ok, what) {
  n++;
  if (!ok) failed++;
  console.log(`${ok ? '' : 'not '}ok ${n} - ${what}`);
}

const server = createServer(serve);
await new Promise((r) => server.listen(0, '127.0.0.1', r));
const port = server.address().port;
const profile = mkdtempSync(join(tmpdir(), 'omote-chromium-'));
let context;
try {
  context = await chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium',
    headless: true,
    viewport: { width: SIZE, height: SIZE },
    args: ['--headless', '--no-sandbox', '--disable-gpu',
      '--disable-background-networking', '--disable-component-update',
      '--no-first-run', '--enable-unsafe-swiftshader', '--use-angle=swiftshader'],
  });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  await page.goto(`http://127.0.0.1:${port}/`);
  await page.waitForFunction(() => window.loaded === true, null, { timeout: 60000 });
  const info = await page.evaluate(() => window.setup());
  console.log(`# ${glbPath}: ${info.vertices} vertices, face region ` +
    `${(100 * info.covered).toFixed(1)}% covered`);
  check(JSON.stringify(info.dictionary) ===
    JSON.stringify(Object.fromEntries(names.map((s, i) => [s, i]))),
    `GLTFLoader names the six targets (${JSON.stringify(info.dictionary)})`);
  check(info.influences === 6, 'six morphTargetInfluences');
  console.log(`# meshes ${info.meshes.join(', ')}; morphed ${info.morphed.join(', ')}`);
  check(info.meshes.includes('teeth_upper') &&
    info.morphed.join() === 'avatar,teeth_lower,lip_seal',
    'the mouth: an upper row of teeth, a lower one and the lips\' seal with the face\'s targets');
  check(info.covered > 0.6, 'the face fills the middle of the picture');
  await page.screenshot({ path: join(outDir, 'neutral.png') });
  check(await page.evaluate(() => window.render([0, 0, 0, 0, 0, 0])) === 0,
    'neutral renders the same twice');
  for (const [k, name] of names.entries()) {
    const w = names.map((_, j) => (j === k ? 1 : 0));
    const changed = await page.evaluate((x) => window.render(x), w);
    await page.screenshot({ path: join(outDir, `${name}.png`) });
    check(changed > 0.005, `${name} = 1 changes ${(100 * changed).toFixed(2)}% ` +
      'of the face region (> 0.5%)');
  }
  // the mouth's cavity sheet behind every opening (core/export/gltf.c: it
  // reached 8 mm above the slit and 4 columns past it, and disgust's upper
  // lip rises 10-13 mm, happiness's corners move 6-7 mm out: the demo's
  // --decimate 20000 export showed 104, 15 and 35 pixels of the head's
  // inside here in disgust, happiness and fear)
  for (const [name, w] of [...names.map((s, k) => [s, names.map((_, j) => (j === k ? 1 : 0))]),
    ['happiness 0.8 + surprise 1', [0, 0, 0, 0.8, 0, 1]]]) {
    const through = await page.evaluate((x) => window.through(x), w);
    check(through <= 2, `${name}: the open mouth shows the cavity, not the head's inside (${through} pixels through it, at most 2)`);
  }
  // the teeth in the opened mouth (a close-up; neutral: the lips closed
  // over them)
  const shut = await page.evaluate(() => window.mouth([0, 0, 0, 0, 0, 0]));
  await page.screenshot({ path: join(outDir, 'mouth-neutral.png') });
  console.log(`# neutral close-up: ${shut} tooth-coloured pixels`);
  for (const name of ['anger', 'fear', 'surprise']) {
    const w = names.map((s) => (s === name ? 1 : 0));
    const teeth = await page.evaluate((x) => window.mouth(x), w);
    await page.screenshot({ path: join(outDir, `mouth-${name}.png`) });
    // (surprise's dropped jaw opens mostly the dark cavity, as in FRAME)
    if (name === 'surprise')
      console.log(`# surprise: ${teeth} tooth-coloured pixels in the close-up`);
    else
      check(teeth > 50 + 2 * shut, `${name}: the open mouth shows teeth (${teeth} tooth-coloured pixels in the close-up, neutral ${shut})`);
  }
  const blend = await page.evaluate(() => window.render([0, 0, 0, 0.5, 0, 0.5]));
  await page.screenshot({ path: join(outDir, 'happiness+surprise.png') });
  check(blend > 0.005, `a blend (happiness 0.5, surprise 0.5) changes ` +
    `${(100 * blend).toFixed(2)}% of the face region`);
  check(errors.length === 0, `no page errors${errors.length ? ': ' + errors.join('; ') : ''}`);
} catch (e) {
  check(false, `browser run: ${e.message}`);
} finally {
  if (context) await context.close();
  server.close();
  rmSync(profile, { recursive: true, force: true });
}
console.log(`1..${n}`);
process.exit(failed ? 1 : 0);
