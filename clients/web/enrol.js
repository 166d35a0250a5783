// omote enrolment page (enrol.html, issue 21): a head mesh (glb, OBJ, PLY,
// VTK, with its texture image if it has one) or an OpenEXR scan goes to the
// server as Propose over /v1/admin (the admin token first, as for Enroll;
// the server's --max-enroll bounds it). The Proposal brings the scan made
// ready to enrol, its colour image and range, the 11 proposed points with a
// confidence each, and the six expressions as previews. The points are
// drawn on the colour image and on a 3-D head built from the range; any of
// them can be dragged on the image (the mouth corners and the upper slit
// points snap to the lip line: the row of the sharpest inward bend of the
// range, the crease between the lips, within 3 mm of where they are let
// go). The previews come from a second Propose with the scan and the
// points, and again after each move. Enrol sends Enroll with the scan and the points, shows
// the server's Progress and ends with the publish and view links.
// State for tests and the curious: window.enrol.
import * as THREE from 'three';
import { OrbitControls } from './vendor/OrbitControls.js';
import { encode, decode, envelope } from './lib/wire.js';

const EXPRESSIONS = ['anger', 'disgust', 'fear', 'happiness', 'sadness', 'surprise'];
const LIP = new Set(['mouth_corner_r', 'mouth_corner_l', 'slit_upper_20', 'slit_upper_40', 'slit_upper_60', 'slit_upper_80']);
const SNAP_MM = 3;
const MESH_EXT = /\.(glb|obj|ply|vtk|exr)$/i;
const $ = (id) => document.getElementById(id);

const state = window.enrol = {
  state: 'idle', file: null, texture: null, proposal: null, points: [], moved: 0, previews: 0,
  previewMs: null, proposeMs: null, progress: [], enrolled: null, links: null, error: '', status: '',
};

function status(text, level = '') {
  const el = $('status');
  el.textContent = text;
  el.className = 'status ' + level;
  state.status = text;
}
function fail(what, e) {
  state.state = 'error';
  state.error = `${what}: ${e.message || e}`;
  status(state.error, 'error');
}

let errorNames = null;
function errorName(code) {
  if (!errorNames) errorNames = envelope().root.lookupEnum('omote.v1.ErrorCode').valuesById;
  return errorNames[code] || `error ${code}`;
}

// One admin command on its own /v1/admin connection: resolves with the
// answer's [kind, message], rejects on an Error or a close before it.
// onProgress(stage, fraction) hears the upload and the server's Progress.
function command(msg, onProgress = () => {}) {
  return new Promise((resolve, reject) => {
    const scheme = location.protocol === 'https:' ? 'wss:' : 'ws:';
    // coded before the socket opens: the server wants the admin token
    // within its --hello-timeout of the upgrade
    const bytes = encode(msg);
    const ws = new WebSocket(`${scheme}//${location.host}/v1/admin`, 'omote.v1');
    let answered = false, timer = 0;
    ws.binaryType = 'arraybuffer';
    ws.onopen = () => {
      ws.send(bytes);
      timer = setInterval(() => onProgress('upload', 1 - ws.bufferedAmount / bytes.length), 200);
    };
    ws.onmessage = (ev) => {
      const [kind, m] = decode(ev.data);
      if (kind === 'progress') { onProgress(m.stage, m.fraction); return; }
      answered = true;
      clearInterval(timer);
      ws.close();
      if (kind === 'error') reject(new Error(`${errorName(m.code)}: ${m.message}`));
      else resolve([kind, m]);
    };
    ws.onclose = (ev) => {
      clearInterval(timer);
      if (!answered) reject(new Error(`the connection closed (${ev.code}${ev.reason ? ' ' + ev.reason : ''}) before an answer`));
    };
  });
}

function form() {
  const admin = $('admin').value.trim(), avatar = $('avatar').value.trim(), units = $('units').value.trim();
  if (!admin) throw new Error('the admin token is empty (the server prints where it is, or set OMOTE_ADMIN_TOKEN)');
  if (!/^[a-z0-9_-]{1,64}$/.test(avatar)) throw new Error(`avatar id '${avatar}' is not 1..64 of [a-z0-9_-]`);
  const unitsMm = units ? Number(units) : 0;
  if (!(unitsMm >= 0) || !Number.isFinite(unitsMm)) throw new Error(`units '${units}': expected mm per mesh unit, or empty`);
  sessionStorage.setItem('omote-admin', admin);
  return { admin, avatar, unitsMm, flipV: $('flip').checked };
}

// --- files ------------------------------------------------------------------

async function rgbOf(file) {
  const bmp = await createImageBitmap(file);
  const c = new OffscreenCanvas(bmp.width, bmp.height), ctx = c.getContext('2d');
  ctx.drawImage(bmp, 0, 0);
  const d = ctx.getImageData(0, 0, bmp.width, bmp.height).data, rgb = new Uint8Array(bmp.width * bmp.height * 3);
  for (let i = 0, j = 0; i < d.length; i += 4, j += 3) { rgb[j] = d[i]; rgb[j + 1] = d[i + 1]; rgb[j + 2] = d[i + 2]; }
  return { width: bmp.width, height: bmp.height, rgb, name: file.name };
}

async function takeFiles(list) {
  const files = [...list];
  if (['proposing', 'enrolling'].includes(state.state)) { status(`busy ${state.state}: drop the files again when it is done`, 'warn'); return; }
  const mesh = files.find((f) => MESH_EXT.test(f.name));
  const tex = files.find((f) => f !== mesh && (/^image\//.test(f.type) || /\.(jpe?g|png|webp)$/i.test(f.name)));
  if (!mesh) { fail('no mesh or scan', new Error(`expected a .glb, .obj, .ply, .vtk or .exr among: ${files.map((f) => f.name).join(', ')}`)); return; }
  try {
    state.file = { name: mesh.name, bytes: new Uint8Array(await mesh.arrayBuffer()) };
    state.texture = tex && !/\.exr$/i.test(mesh.name) ? await rgbOf(tex) : null;
  } catch (e) { fail(`reading ${mesh.name}`, e); return; }
  $('files-note').textContent = `${mesh.name} (${(state.file.bytes.length / 1e6).toFixed(2)} MB)` +
    (state.texture ? ` with texture ${state.texture.name} (${state.texture.width} x ${state.texture.height})` : '');
  await propose();
}

// --- Propose ------------------------------------------------------------------

async function propose() {
  let f;
  try { f = form(); } catch (e) { fail('check the form', e); return; }
  state.state = 'proposing';
  $('enrol').disabled = true;
  status(`${state.file.name}: uploading and proposing the points (a few seconds)…`, 'warn');
  // the points first, the previews (seconds more) in a second request
  const m = { adminToken: f.admin, file: state.file.bytes, name: state.file.name, previews: false,
    flipV: f.flipV, unitsMm: f.unitsMm };
  if (state.texture) Object.assign(m, { textureRgb: state.texture.rgb, textureWidth: state.texture.width, textureHeight: state.texture.height });
  const t0 = performance.now();
  let p;
  try {
    [, p] = await command({ propose: m }, (stage, x) => {
      if (stage === 'upload' && x < 1) status(`${state.file.name}: uploading ${Math.round(100 * x)} %…`, 'warn');
      else status(`${state.file.name}: proposing the points (a few seconds)…`, 'warn');
    });
  } catch (e) { fail(`${state.file.name} refused`, e); return; }
  state.proposeMs = performance.now() - t0;
  state.generation = (state.generation || 0) + 1;	// previews of an older one are dropped
  // Proposal.range: float32, copied to an aligned buffer
  const range = new Float32Array(p.range.slice().buffer);
  state.proposal = { scan: p.scan, cols: p.cols, rows: p.rows, pitch: p.pitchMm, topY: p.topYMm, range,
    rmsMm: p.rmsMm, mmPerUnit: p.mmPerUnit, serverMs: p.proposeMs, bytes: p.scan.length + p.image.length + p.range.length };
  state.points = p.points.map((q) => ({ index: q.index, name: q.name, col: q.col, row: q.row, confidence: q.confidence, col0: q.col, row0: q.row }));
  state.moved = 0;
  state.image = await createImageBitmap(new Blob([p.image], { type: 'image/jpeg' }));
  $('work').hidden = false;
  viewBox();
  drawImage();
  head3d.build();
  table();
  $('previews').replaceChildren();
  state.state = 'proposed';
  // once the page with its 3-D head is painted
  requestAnimationFrame(() => requestAnimationFrame(refreshPreviews));
  $('enrol').disabled = false;
  status(`${state.file.name}: 11 points proposed in ${(state.proposeMs / 1000).toFixed(1)} s (face model residual ` +
    `${p.rmsMm.toFixed(2)} mm${p.mmPerUnit ? `, ${p.mmPerUnit.toPrecision(3)} mm per unit` : ''}). Check them, drag any that is off, then enrol.`, 'ok');
}

function tsv() {
  return 'index\tname\tcol\trow\n' + state.points.map((q) => `${q.index}\t${q.name}\t${q.col}\t${q.row}`).join('\n') + '\n';
}

// New previews for the points as they are; one at a time, the last asked wins.
let previewBusy = false, previewAgain = false;
async function refreshPreviews() {
  if (previewBusy) { previewAgain = true; return; }
  previewBusy = true;
  $('previews').classList.add('stale');
  $('preview-state').textContent = 'updating…';
  const t0 = performance.now(), gen = state.generation;
  try {
    const [, p] = await command({ propose: { adminToken: form().admin, file: state.proposal.scan, name: 'scan.exr',
      landmarks: tsv(), previews: true } });
    if (gen !== state.generation) throw new Error('a newer file was proposed meanwhile');
    state.previewMs = performance.now() - t0;
    showPreviews(p.previews);
    $('preview-state').textContent = `for the points as they are (${(state.previewMs / 1000).toFixed(1)} s)`;
  } catch (e) {
    $('preview-state').textContent = `not updated: ${e.message}`;
  }
  previewBusy = false;
  if (previewAgain) { previewAgain = false; refreshPreviews(); }
}

function showPreviews(list) {
  const box = $('previews');
  for (const img of box.querySelectorAll('img')) URL.revokeObjectURL(img.src);
  box.replaceChildren(...list.map((b, k) => {
    const fig = document.createElement('figure'), img = document.createElement('img'), cap = document.createElement('figcaption');
    img.src = URL.createObjectURL(new Blob([b], { type: 'image/jpeg' }));
    img.alt = `the face in ${EXPRESSIONS[k]}`;
    cap.textContent = EXPRESSIONS[k];
    fig.append(img, cap);
    return fig;
  }));
  box.classList.remove('stale');
  state.previews++;
}

// --- the colour image and its points -------------------------------------------

const SCALE = 2;			// canvas pixels per CSS pixel
let box = [0, 0, 512, 450];		// the part of the image shown: c0, r0, c1, r1

// The face: the points' box, widened, at the canvas's aspect.
function viewBox() {
  const P = state.proposal, cs = state.points.map((q) => q.col), rs = state.points.map((q) => q.row);
  let c0 = Math.min(...cs) - 25, c1 = Math.max(...cs) + 25, r0 = Math.min(...rs) - 90, r1 = Math.max(...rs) + 70;
  const aspect = P.cols / P.rows, w = c1 - c0, h = r1 - r0;
  if (w / h > aspect) { const d = w / aspect - h; r0 -= d / 2; r1 += d / 2; } else { const d = h * aspect - w; c0 -= d / 2; c1 += d / 2; }
  box = [c0, r0, c1, r1];
  const cv = $('image');
  cv.width = Math.round(cv.clientWidth * SCALE) || 1024;
  cv.height = Math.round(cv.width * P.rows / P.cols);
}
const toCanvas = (c, r) => { const cv = $('image'); return [(c + 0.5 - box[0]) / (box[2] - box[0]) * cv.width, (r + 0.5 - box[1]) / (box[3] - box[1]) * cv.height]; };
const toImage = (x, y) => { const cv = $('image'); return [box[0] + x / cv.width * (box[2] - box[0]) - 0.5, box[1] + y / cv.height * (box[3] - box[1]) - 0.5]; };
const shade = (conf) => `hsl(${Math.round(120 * Math.min(1, Math.max(0, conf)))}, 90%, 55%)`;

function drawImage() {
  const cv = $('image'), ctx = cv.getContext('2d'), P = state.proposal;
  ctx.fillStyle = '#000';
  ctx.fillRect(0, 0, cv.width, cv.height);
  ctx.imageSmoothingEnabled = true;
  const [x0, y0] = toCanvas(-0.5, -0.5), [x1, y1] = toCanvas(P.cols - 0.5, P.rows - 0.5);
  ctx.drawImage(state.image, x0, y0, x1 - x0, y1 - y0);
  ctx.font = `${11 * SCALE}px system-ui, sans-serif`;
  for (const q of state.points) {
    const [x, y] = toCanvas(q.col, q.row);
    ctx.beginPath();
    ctx.arc(x, y, 4.5 * SCALE, 0, 2 * Math.PI);
    ctx.lineWidth = 1.5 * SCALE;
    ctx.strokeStyle = '#000';
    ctx.stroke();
    ctx.fillStyle = q === dragging ? '#fff' : shade(q.confidence);
    ctx.fill();
    if (q === selected) {
      ctx.beginPath();
      ctx.arc(x, y, 8 * SCALE, 0, 2 * Math.PI);
      ctx.strokeStyle = '#fff';
      ctx.lineWidth = SCALE;
      ctx.stroke();
    }
    if (!q.name.startsWith('slit')) {
      ctx.fillStyle = '#fff';
      ctx.fillText(q.name.replace('mouth_corner_', 'corner '), x + 7 * SCALE, y - 5 * SCALE);
    }
  }
}

// The lip line at column c: the row of the sharpest inward bend of the
// range within SNAP_MM of r (the crease between the lips), followed up to
// the bend's peak when that lies at the window's edge; r without one.
function lipRow(c, r) {
  let row = creaseRow(c, r);
  for (let k = 0; k < 8; k++) {
    const next = creaseRow(c, row);
    if (next === row) break;
    row = next;
  }
  return row;
}
function creaseRow(c, r) {
  const P = state.proposal, w = Math.ceil(SNAP_MM / P.pitch), ci = Math.round(c);
  const rho = (rr) => (rr >= 0 && rr < P.rows ? P.range[rr * P.cols + ci] : 0);
  let best = r, bend = 0;
  for (let rr = Math.round(r) - w; rr <= Math.round(r) + w; rr++) {
    const a = rho(rr - 1), b = rho(rr), d = rho(rr + 1);
    if (!a || !b || !d) continue;
    const v = a + d - 2 * b;
    if (v > bend) { bend = v; best = rr; }
  }
  return best;
}

let dragging = null, selected = null;	// the point held, the last one touched
function pointerAt(ev) {
  const cv = $('image'), r = cv.getBoundingClientRect();
  return [(ev.clientX - r.left) * cv.width / r.width, (ev.clientY - r.top) * cv.height / r.height];
}
function onDown(ev) {
  if (!state.proposal || state.state === 'enrolling') return;
  const [x, y] = pointerAt(ev);
  let best = null, d2 = (12 * SCALE) ** 2;
  for (const q of state.points) {
    const [px, py] = toCanvas(q.col, q.row), d = (px - x) ** 2 + (py - y) ** 2;
    if (d < d2) { d2 = d; best = q; }
  }
  if (!best) return;
  dragging = selected = best;
  $('image').setPointerCapture(ev.pointerId);
  onMove(ev);
}
function onMove(ev) {
  if (!dragging) return;
  const P = state.proposal, [x, y] = pointerAt(ev), [c, r] = toImage(x, y);
  dragging.col = Math.min(P.cols - 1, Math.max(0, c));
  dragging.row = Math.min(P.rows - 1, Math.max(0, r));
  drawImage();
  head3d.update();
}
function onUp() {
  if (!dragging) return;
  const q = dragging;
  dragging = null;
  placed(q);
}
// A point let go: snapped if it is on the lips, counted, previewed.
function placed(q) {
  if (LIP.has(q.name)) q.row = lipRow(q.col, q.row);
  state.moved = state.points.filter((p) => p.col !== p.col0 || p.row !== p.row0).length;
  drawImage();
  head3d.update();
  table();
  refreshPreviews();
}

// The keyboard: n / p pick the next / previous point, the arrows move it a
// pixel (with Shift five); it is placed when no arrow was pressed for 0.4 s.
let keyTimer = 0;
function onKey(ev) {
  if (!state.proposal || state.state === 'enrolling') return;
  const k = state.points.indexOf(selected), P = state.proposal;
  if (ev.key === 'n' || ev.key === 'p') {
    selected = state.points[(Math.max(k, 0) + (ev.key === 'n' ? 1 : state.points.length - 1)) % state.points.length];
  } else if (ev.key.startsWith('Arrow')) {
    if (!selected) selected = state.points[0];
    const d = ev.shiftKey ? 5 : 1, q = selected;
    if (ev.key === 'ArrowLeft') q.col = Math.max(0, q.col - d);
    if (ev.key === 'ArrowRight') q.col = Math.min(P.cols - 1, q.col + d);
    if (ev.key === 'ArrowUp') q.row = Math.max(0, q.row - d);
    if (ev.key === 'ArrowDown') q.row = Math.min(P.rows - 1, q.row + d);
    clearTimeout(keyTimer);
    keyTimer = setTimeout(() => placed(q), 400);
  } else return;
  ev.preventDefault();
  $('selected').textContent = `${selected.name}: column ${selected.col.toFixed(1)}, row ${selected.row.toFixed(1)}`;
  drawImage();
  head3d.update();
}

function table() {
  const rows = state.points.map((q) => {
    const moved = q.col !== q.col0 || q.row !== q.row0;
    return `<tr class="${moved ? 'moved' : q.confidence < 0.15 ? 'low' : ''}"><td>${q.name}</td><td>${q.col.toFixed(1)}</td>` +
      `<td>${q.row.toFixed(1)}</td><td>${moved ? 'moved' : q.confidence.toFixed(2)}</td></tr>`;
  });
  $('points').innerHTML = '<tr><th>point</th><th>column</th><th>row</th><th>confidence</th></tr>' + rows.join('');
}

// --- the 3-D head -----------------------------------------------------------------

const head3d = {
  renderer: null, scene: null, camera: null, controls: null, mesh: null, markers: [],
  point(c, r, out = 1) {	// image (c, r) on the cylinder, mm (omote.proto's convention)
    const P = state.proposal, ci = Math.min(P.cols - 1, Math.max(0, Math.round(c))), ri = Math.min(P.rows - 1, Math.max(0, Math.round(r)));
    const rho = P.range[ri * P.cols + ci] + out, t = (c - P.cols / 2) * 2 * Math.PI / P.cols;
    return new THREE.Vector3(rho * Math.sin(t), P.topY - r * P.pitch, rho * Math.cos(t));
  },
  build() {
    const P = state.proposal, el = $('head3d'), step = 2;
    if (!this.renderer) {
      this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
      el.append(this.renderer.domElement);
      this.scene = new THREE.Scene();
      this.scene.background = new THREE.Color(0x111111);
      this.scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 1.6));
      const sun = new THREE.DirectionalLight(0xffffff, 1.6);
      sun.position.set(200, 300, 500);
      this.scene.add(sun);
      this.camera = new THREE.PerspectiveCamera(28, 512 / 450, 10, 5000);
      this.controls = new OrbitControls(this.camera, this.renderer.domElement);
      this.controls.addEventListener('change', () => this.render());
      new ResizeObserver(() => this.resize()).observe(el);
      this.drag3d();
    }
    if (this.mesh) { this.scene.remove(this.mesh); this.mesh.geometry.dispose(); this.mesh.material.map.dispose(); this.mesh.material.dispose(); }
    const nc = Math.floor((P.cols - 1) / step) + 1, nr = Math.floor((P.rows - 1) / step) + 1;
    const pos = new Float32Array(nc * nr * 3), uv = new Float32Array(nc * nr * 2), idx = [];
    for (let j = 0; j < nr; j++) {
      for (let i = 0; i < nc; i++) {
        const v = j * nc + i, c = i * step, r = j * step, p = this.point(c, r, 0);
        pos.set([p.x, p.y, p.z], 3 * v);
        uv.set([(c + 0.5) / P.cols, 1 - (r + 0.5) / P.rows], 2 * v);
      }
    }
    const has = (i, j) => P.range[j * step * P.cols + i * step] > 0;
    for (let j = 0; j + 1 < nr; j++) {
      for (let i = 0; i + 1 < nc; i++) {
        if (!has(i, j) || !has(i + 1, j) || !has(i, j + 1) || !has(i + 1, j + 1)) continue;
        const a = j * nc + i, b = a + 1, d = a + nc, e = d + 1;
        idx.push(a, d, b, b, d, e);	// counter-clockwise from outside
      }
    }
    const geo = new THREE.BufferGeometry();
    geo.setAttribute('position', new THREE.BufferAttribute(pos, 3));
    geo.setAttribute('uv', new THREE.BufferAttribute(uv, 2));
    geo.setIndex(idx);
    geo.computeVertexNormals();
    const tex = new THREE.CanvasTexture(state.image);
    tex.colorSpace = THREE.SRGBColorSpace;
    this.mesh = new THREE.Mesh(geo, new THREE.MeshLambertMaterial({ map: tex }));
    this.scene.add(this.mesh);
    for (const m of this.markers) this.scene.remove(m);
    this.markers = state.points.map((q) => {
      const m = new THREE.Mesh(new THREE.SphereGeometry(2.2, 12, 8), new THREE.MeshBasicMaterial({ color: shade(q.confidence) }));
      this.scene.add(m);
      return m;
    });
    const n = state.points.find((q) => q.name === 'N') || state.points[0], c = this.point(n.col, n.row, 0);
    this.controls.target.set(0, c.y + 20, 0);
    this.camera.position.set(c.x * 1.2 + 180, c.y + 60, c.z * 1.2 + 480);
    this.controls.update();
    this.resize();
    this.update();
  },
  update() {
    if (!this.renderer) return;
    state.points.forEach((q, k) => {
      this.markers[k].position.copy(this.point(q.col, q.row, 1.2));
      this.markers[k].material.color.set(q === dragging ? '#ffffff' : shade(q.confidence));
    });
    this.render();
  },
  // A marker dragged over the head: the point follows the surface under the
  // pointer (the turning waits until it is let go).
  ray: new THREE.Raycaster(),
  pick(ev, objects) {
    const r = this.renderer.domElement.getBoundingClientRect();
    this.ray.setFromCamera(new THREE.Vector2((ev.clientX - r.left) / r.width * 2 - 1, 1 - (ev.clientY - r.top) / r.height * 2), this.camera);
    return this.ray.intersectObjects(objects, false)[0] || null;
  },
  drag3d() {
    const cv = this.renderer.domElement;
    let held = null;
    cv.addEventListener('pointerdown', (ev) => {
      if (!state.proposal || state.state === 'enrolling') return;
      const hit = this.pick(ev, [this.mesh, ...this.markers]);	// not one behind the head
      if (!hit || hit.object === this.mesh) return;
      held = dragging = selected = state.points[this.markers.indexOf(hit.object)];
      this.controls.enabled = false;
      cv.setPointerCapture(ev.pointerId);
    }, { capture: true });
    cv.addEventListener('pointermove', (ev) => {
      if (!held) return;
      const hit = this.pick(ev, [this.mesh]);
      if (!hit) return;
      const P = state.proposal, p = hit.point;
      held.col = Math.min(P.cols - 1, Math.max(0, Math.atan2(p.x, p.z) * P.cols / (2 * Math.PI) + P.cols / 2));
      held.row = Math.min(P.rows - 1, Math.max(0, (P.topY - p.y) / P.pitch));
      drawImage();
      this.update();
    });
    const up = () => {
      if (!held) return;
      const q = held;
      held = dragging = null;
      this.controls.enabled = true;
      placed(q);
    };
    cv.addEventListener('pointerup', up);
    cv.addEventListener('pointercancel', up);
  },
  resize() {
    const el = $('head3d'), w = el.clientWidth || 512, h = Math.round(w * 450 / 512);
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  },
  render() { if (this.renderer) this.renderer.render(this.scene, this.camera); },
};

// --- Enroll -------------------------------------------------------------------------

async function enrol() {
  let f;
  try { f = form(); } catch (e) { fail('check the form', e); return; }
  state.state = 'enrolling';
  state.progress = [];
  $('enrol').disabled = true;
  $('result').hidden = true;
  const bar = $('progress');
  bar.hidden = false;
  bar.value = 0;
  const requestId = [...crypto.getRandomValues(new Uint8Array(16))].map((b) => b.toString(16).padStart(2, '0')).join('');
  status(`enrolling '${f.avatar}'…`, 'warn');
  const t0 = performance.now();
  let e;
  try {
    [, e] = await command({ enroll: { adminToken: f.admin, avatar: f.avatar, scan: state.proposal.scan, landmarks: tsv(), requestId } },
      (stage, x) => {
        if (stage === 'upload') { $('stage').textContent = `upload ${Math.round(100 * x)} %`; return; }
        state.progress.push([stage, x]);
        bar.value = x;
        $('stage').textContent = `server: ${stage}`;
      });
  } catch (err) {
    bar.hidden = true;
    $('enrol').disabled = false;
    fail(`enrolling '${f.avatar}' refused`, err);
    return;
  }
  bar.value = 1;
  $('stage').textContent = '';
  const base = `${location.origin}${location.pathname.replace(/enrol\.html$/, '')}`;
  const id = encodeURIComponent(e.avatar);
  state.enrolled = { avatar: e.avatar, ms: performance.now() - t0, precomputeMs: e.precomputeMs, regionVertices: Number(e.regionVertices) };
  state.links = { publish: `${base}?avatar=${id}&token=${e.publishToken}&view=${e.viewToken}`, view: `${base}?avatar=${id}&view=${e.viewToken}` };
  $('result-avatar').textContent = e.avatar;
  $('publish-link').href = state.links.publish;
  $('view-link').href = state.links.view;
  $('result-figures').textContent = `${state.enrolled.regionVertices} view-mesh vertices can move; precomputed in ` +
    `${Math.round(e.precomputeMs)} ms; ${state.moved} point${state.moved === 1 ? '' : 's'} moved by hand`;
  $('result').hidden = false;
  $('enrol').disabled = false;
  state.state = 'enrolled';
  status(`'${e.avatar}' enrolled: open the publish link to drive it, share the view link to show it`, 'ok');
}

// --- wiring ------------------------------------------------------------------------

$('admin').value = sessionStorage.getItem('omote-admin') || '';
const drop = $('drop');
drop.addEventListener('dragover', (ev) => { ev.preventDefault(); drop.classList.add('over'); });
drop.addEventListener('dragleave', () => drop.classList.remove('over'));
drop.addEventListener('drop', (ev) => { ev.preventDefault(); drop.classList.remove('over'); takeFiles(ev.dataTransfer.files); });
drop.addEventListener('keydown', (ev) => { if (ev.key === 'Enter' && ev.target === drop) $('files').click(); });
$('choose').addEventListener('click', () => $('files').click());
$('files').addEventListener('change', (ev) => takeFiles(ev.target.files));
$('image').addEventListener('pointerdown', onDown);
$('image').addEventListener('pointermove', onMove);
$('image').addEventListener('pointerup', onUp);
$('image').addEventListener('pointercancel', onUp);
$('image').addEventListener('keydown', onKey);
// a changed token, unit or flip proposes the dropped file again
for (const id of ['admin', 'units', 'flip']) {
  $(id).addEventListener('change', () => { if (state.file && !['proposing', 'enrolling'].includes(state.state)) propose(); });
}
$('form').addEventListener('submit', (ev) => ev.preventDefault());
$('enrol').addEventListener('click', enrol);
addEventListener('resize', () => { if (state.proposal) { viewBox(); drawImage(); } });
// for tests: where a point is on the screen (CSS px, the viewport's), on
// the colour image and on the 3-D head
state.markerOf = (name) => {
  const k = state.points.findIndex((p) => p.name === name), v = head3d.markers[k].position.clone().project(head3d.camera);
  const r = head3d.renderer.domElement.getBoundingClientRect();
  return { x: r.left + (v.x + 1) / 2 * r.width, y: r.top + (1 - v.y) / 2 * r.height };
};
state.screenOf = (name) => {
  const q = state.points.find((p) => p.name === name), cv = $('image'), r = cv.getBoundingClientRect();
  const [x, y] = toCanvas(q.col, q.row);
  return { x: r.left + x * r.width / cv.width, y: r.top + y * r.height / cv.height };
};
state.lipRow = lipRow;
state.ready = true;
