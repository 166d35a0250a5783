// omote web client: a viewer WebSocket renders the avatar with three.js
// (MESH: neutral mesh + deltas, BASIS: six fields blended here, FRAME: the
// range + colour image as a displaced grid), and, when the page holds the
// publish token, a second WebSocket publishes the sliders' weights.
// Messages are decoded with protobufjs from proto/omote.proto (vendored as
// vendor/omote-proto.js), the same
// contract the C clients and the server use.
import * as THREE from 'three';
import { OrbitControls } from './vendor/OrbitControls.js';
import { OMOTE_PROTO } from './vendor/omote-proto.js';

const EXPRESSIONS = ['anger', 'disgust', 'fear', 'happiness', 'sadness', 'surprise'];
const PRESETS = {
  neutral: [0, 0, 0, 0, 0, 0],
  anger: [1, 0, 0, 0, 0, 0],
  disgust: [0, 1, 0, 0, 0, 0],
  fear: [0, 0, 1, 0, 0, 0],
  happiness: [0, 0, 0, 1, 0, 0],
  sadness: [0, 0, 0, 0, 1, 0],
  surprise: [0, 0, 0, 0, 0, 1],
  'happily surprised': [0, 0, 0, 0.8, 0, 0.8],
  'fearfully surprised': [0, 0, 0.7, 0, 0, 0.7],
  'angrily disgusted': [0.6, 0.7, 0, 0, 0, 0],
  'sadly angry': [0.5, 0, 0, 0, 0.7, 0],
  'broad smile': [0, 0, 0, 1.6, 0, 0],
};
const ROLE = { PUBLISHER: 1, VIEWER: 2 };
const MODE = { frame: 1, mesh: 2, basis: 3 };

const q = new URLSearchParams(location.search);
const avatar = q.get('avatar') || 'demo';
const viewToken = q.get('token') || q.get('view') || '';
const publishToken = q.get('publish') || q.get('token') || '';
let mode = MODE[q.get('mode')] ? q.get('mode') : 'mesh';

// Exposed for tests and the curious: what arrived, what was sent.
const state = window.omote = {
  ready: false, frames: 0, lastFrameSeq: 0, lastFrameNo: 0, sentSeq: 0,
  canPublish: false, mode, latencyMs: null, errors: [],
};

const $ = (id) => document.getElementById(id);
function status(text, level = '') {
  const el = $('status');
  el.textContent = text;
  el.className = 'status ' + level;
}

// ---- wire ----
let Envelope = null;
function loadProto() {
  const root = protobuf.parse(OMOTE_PROTO).root;
  Envelope = root.lookupType('omote.v1.Envelope');
}
function encode(obj) {
  return Envelope.encode(Envelope.create(obj)).finish();
}
function decode(buf) {
  const env = Envelope.decode(new Uint8Array(buf));
  return [env.msg, env[env.msg]];
}
function wsUrl() {
  const scheme = location.protocol === 'https:' ? 'wss:' : 'ws:';
  return `${scheme}//${location.host}/v1/avatars/${encodeURIComponent(avatar)}`;
}
const nowUs = () => Math.round((performance.timeOrigin + performance.now()) * 1000);
// The bytes of a protobuf `bytes` field as a typed array (copied, aligned).
function f32(b) { return new Float32Array(b.slice().buffer); }
function u32(b) { return new Uint32Array(b.slice().buffer); }
function i16(b) { return new Int16Array(b.slice().buffer); }
function u16(b) { return new Uint16Array(b.slice().buffer); }

// ---- rendering ----
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1d2023);
const camera = new THREE.PerspectiveCamera(30, 1, 10, 5000);
camera.position.set(0, 0, 800);
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
$('view').appendChild(renderer.domElement);
const controls = new OrbitControls(camera, renderer.domElement);
controls.enableDamping = true;
scene.add(new THREE.AmbientLight(0xffffff, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.4);
sun.position.set(200, 300, 600);
scene.add(sun);

let mesh = null;          // the THREE.Mesh shown
let geo = null;           // its BufferGeometry
let base = null;          // neutral positions (Float32Array)
let disp = null;          // MESH: current displacement, mm (Float32Array)
let basis = null;         // BASIS: six Float32Arrays
let meshUnit = 0.01;
let welcome = null;
let grid = null;          // FRAME: { cols, rows, range: Uint16Array, rgb: Uint8Array }
let dirty = false;

function resize() {
  const w = window.innerWidth, h = window.innerHeight;
  renderer.setSize(w, h);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);
resize();

function clearMesh() {
  if (mesh) {
    scene.remove(mesh);
    mesh.geometry.dispose();
    if (mesh.material.map) mesh.material.map.dispose();
    mesh.material.dispose();
  }
  mesh = geo = base = disp = basis = grid = null;
}

function frameCamera() {
  geo.computeBoundingSphere();
  const s = geo.boundingSphere;
  controls.target.copy(s.center);
  camera.position.set(s.center.x, s.center.y, s.center.z + s.radius * 4.2);
  camera.near = s.radius * 0.1;
  camera.far = s.radius * 20;
  camera.updateProjectionMatrix();
  controls.update();
}

function onMeshInit(m) {
  clearMesh();
  meshUnit = m.meshUnitMm || (welcome && welcome.meshUnitMm) || 0.01;
  base = f32(m.positions);
  geo = new THREE.BufferGeometry();
  geo.setAttribute('position', new THREE.BufferAttribute(base.slice(), 3));
  geo.setAttribute('uv', new THREE.BufferAttribute(f32(m.uvs), 2));
  geo.setIndex(new THREE.BufferAttribute(u32(m.indices), 1));
  geo.computeVertexNormals();
  const tw = m.textureWidth, th = m.textureHeight, rgb = m.texture;
  const rgba = new Uint8Array(tw * th * 4);
  for (let i = 0; i < tw * th; i++) {
    rgba[i * 4] = rgb[i * 3];
    rgba[i * 4 + 1] = rgb[i * 3 + 1];
    rgba[i * 4 + 2] = rgb[i * 3 + 2];
    rgba[i * 4 + 3] = 255;
  }
  // row 0 is the top and v = row / (rows - 1): no flip needed
  const tex = new THREE.DataTexture(rgba, tw, th, THREE.RGBAFormat);
  tex.colorSpace = THREE.SRGBColorSpace;
  tex.magFilter = THREE.LinearFilter;
  tex.minFilter = THREE.LinearFilter;
  tex.needsUpdate = true;
  mesh = new THREE.Mesh(geo, new THREE.MeshLambertMaterial({ map: tex, side: THREE.DoubleSide }));
  scene.add(mesh);
  disp = new Float32Array(base.length);
  if (m.basis && m.basis.length === 6) basis = m.basis.map(f32);
  frameCamera();
}

function applyDelta(d) {
  if (!geo) return;
  const pos = geo.attributes.position.array;
  if (d.key) {
    disp.fill(0);
    pos.set(base);
  }
  const vs = u32(d.vertices), vals = i16(d.values);
  for (let i = 0; i < vs.length; i++) {
    const v = vs[i] * 3;
    for (let k = 0; k < 3; k++) {
      disp[v + k] = vals[i * 3 + k] * meshUnit;
      pos[v + k] = base[v + k] + disp[v + k];
    }
  }
  dirty = true;
}

function applyBasis(w) {
  if (!geo || !basis) return;
  const pos = geo.attributes.position.array;
  pos.set(base);
  for (let k = 0; k < 6; k++) {
    if (!w[k]) continue;
    const b = basis[k], wk = w[k];
    for (let i = 0; i < pos.length; i++) pos[i] += wk * b[i];
  }
  dirty = true;
}

// FRAME_PACKED (omote.proto, Frame): range = zlib stream of zigzagged
// residuals (1 byte, or 255 + uint16 LE), predicted from the left (first
// column from above) on the difference to the previous picture; rgb = JPEG.
const FRAME_RAW = 0, FRAME_PACKED = 1;
async function inflate(bytes) {
  const s = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('deflate'));
  return new Uint8Array(await new Response(s).arrayBuffer());
}
async function unpackRange(bytes, w, h, base) {
  const raw = await inflate(bytes), n = w * h, d = new Uint16Array(n);
  let k = 0, above = 0, prev = 0;
  for (let i = 0; i < n; i++) {
    let z;
    if (k < raw.length && raw[k] < 255) z = raw[k++];
    else if (k + 3 <= raw.length) { z = raw[k + 1] | raw[k + 2] << 8; k += 3; }
    else throw new Error(`Frame.range: ${n} residuals expected, the stream ends at ${i}`);
    const e = z & 1 ? -((z + 1) >> 1) : z >> 1;
    if (i % w === 0) prev = above;
    d[i] = prev + e;
    if (i % w === 0) above = d[i];
    prev = d[i];
  }
  if (k !== raw.length) throw new Error(`Frame.range: ${raw.length - k} bytes after ${n} residuals`);
  for (let i = 0; i < n; i++) d[i] += base[i];
  return d;
}
async function unpackRgb(bytes, w, h) {
  const bmp = await createImageBitmap(new Blob([bytes], { type: 'image/jpeg' }),
    { colorSpaceConversion: 'none', premultiplyAlpha: 'none' });
  if (bmp.width !== w || bmp.height !== h) throw new Error(`Frame.rgb: JPEG ${bmp.width}x${bmp.height}, rectangle ${w}x${h}`);
  const c = new OffscreenCanvas(w, h), ctx = c.getContext('2d');
  ctx.drawImage(bmp, 0, 0);
  const rgba = ctx.getImageData(0, 0, w, h).data, rgb = new Uint8Array(w * h * 3);
  for (let i = 0; i < w * h; i++) {
    rgb[i * 3] = rgba[i * 4]; rgb[i * 3 + 1] = rgba[i * 4 + 1]; rgb[i * 3 + 2] = rgba[i * 4 + 2];
  }
  return rgb;
}

// The rectangle's range and rgb as RAW arrays, every size checked.
async function frameRect(f, cols, rows) {
  const w = f.width, h = f.height, n = w * h;
  if (f.x + w > cols || f.y + h > rows) throw new Error(`Frame rectangle ${w}x${h} at (${f.x}, ${f.y}) is outside the ${cols}x${rows} grid`);
  const codec = f.codec || FRAME_RAW;
  if (codec === FRAME_RAW) {
    if (f.range.length !== 2 * n || f.rgb.length !== 3 * n) throw new Error(`Frame ${w}x${h}: range ${f.range.length} bytes, rgb ${f.rgb.length}`);
    return [u16(f.range), f.rgb];
  }
  if (codec !== FRAME_PACKED) throw new Error(`Frame.codec ${codec}: expected FRAME_RAW (0) or FRAME_PACKED (1)`);
  if (!n) {
    if (f.range.length || f.rgb.length) throw new Error('an empty FRAME_PACKED rectangle carries no bytes');
    return [new Uint16Array(0), new Uint8Array(0)];
  }
  if (!f.key && Number(f.baseFrameNo) !== grid.frameNo) throw new Error(`Frame ${f.frameNo}: delta against ${f.baseFrameNo}, this viewer has ${grid.frameNo}`);
  const base = new Uint16Array(n);
  for (let r = 0; r < h && !f.key; r++) base.set(grid.range.subarray((f.y + r) * cols + f.x, (f.y + r) * cols + f.x + w), r * w);
  return Promise.all([unpackRange(f.range, w, h, base), unpackRgb(f.rgb, w, h)]);
}

// FRAME: the cylinder grid itself becomes the mesh, one vertex per pixel.
async function applyFrame(f) {
  const cols = welcome.cols, rows = welcome.rows;
  if (!grid) {
    clearMesh();
    grid = { cols, rows, range: new Uint16Array(cols * rows), rgb: new Uint8Array(cols * rows * 3), frameNo: 0 };
    geo = new THREE.BufferGeometry();
    geo.setAttribute('position', new THREE.BufferAttribute(new Float32Array(cols * rows * 3), 3));
    geo.setAttribute('color', new THREE.BufferAttribute(new Float32Array(cols * rows * 3), 3));
    mesh = new THREE.Mesh(geo, new THREE.MeshLambertMaterial({ vertexColors: true, side: THREE.DoubleSide }));
    scene.add(mesh);
    grid.framed = false;
  }
  const [r16, rgb] = await frameRect(f, cols, rows);
  if (f.key) { grid.range.fill(0); grid.rgb.fill(0); }
  for (let r = 0; r < f.height; r++) {
    const dst = (f.y + r) * cols + f.x, src = r * f.width;
    grid.range.set(r16.subarray(src, src + f.width), dst);
    grid.rgb.set(rgb.subarray(src * 3, (src + f.width) * 3), dst * 3);
  }
  grid.frameNo = Number(f.frameNo);
  state.packedDeltas = (state.packedDeltas || 0) + (f.codec === FRAME_PACKED && !f.key ? 1 : 0);
  state.picture = { frameNo: grid.frameNo, packedDeltas: state.packedDeltas, rangeSum: grid.range.reduce((a, v) => a + v, 0),
    rgbSum: grid.rgb.reduce((a, v) => a + v, 0) };
  const pos = geo.attributes.position.array, col = geo.attributes.color.array;
  const unit = welcome.rangeUnitMm, pitch = welcome.pitchMm, top = welcome.topYMm;
  for (let r = 0; r < rows; r++) {
    for (let c = 0; c < cols; c++) {
      const i = r * cols + c, rho = grid.range[i] * unit;
      const th = (c - cols / 2) * 2 * Math.PI / cols;
      pos[i * 3] = rho * Math.sin(th);
      pos[i * 3 + 1] = top - r * pitch;
      pos[i * 3 + 2] = rho * Math.cos(th);
    }
  }
  // sRGB bytes into a linear-light vertex colour attribute
  for (let i = 0; i < cols * rows * 3; i++) col[i] = SRGB_TO_LINEAR[grid.rgb[i]];
  geo.attributes.color.needsUpdate = true;
  const idx = [];
  for (let r = 0; r + 1 < rows; r++) {
    for (let c = 0; c + 1 < cols; c++) {
      const a = r * cols + c, b = a + 1, d = a + cols, e = d + 1;
      if (grid.range[a] && grid.range[b] && grid.range[d] && grid.range[e]) idx.push(a, d, b, b, d, e);
    }
  }
  geo.setIndex(idx);
  dirty = true;
  if (!grid.framed && idx.length) {
    grid.framed = true;
    geo.computeVertexNormals();
    frameCamera();
  }
}

const SRGB_TO_LINEAR = Float32Array.from({ length: 256 }, (_, v) => {
  const c = v / 255;
  return c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4;
});

// Screen position (CSS px in the canvas) of cylinder-grid pixel (col, row)
// as currently drawn, or null: lets tests find the mouth from landmarks.
state.gridToScreen = (col, row) => {
  if (!geo || !welcome) return null;
  const pos = geo.attributes.position.array;
  let vi = -1;
  if (grid) {
    vi = Math.round(row) * grid.cols + Math.round(col);
  } else {
    const uv = geo.attributes.uv.array;
    const tu = col / (welcome.cols - 1), tv = row / (welcome.rows - 1);
    let best = Infinity;
    for (let i = 0; i < uv.length / 2; i++) {
      const d = (uv[i * 2] - tu) ** 2 + (uv[i * 2 + 1] - tv) ** 2;
      if (d < best) { best = d; vi = i; }
    }
  }
  if (vi < 0) return null;
  const v = new THREE.Vector3(pos[vi * 3], pos[vi * 3 + 1], pos[vi * 3 + 2]).project(camera);
  const r = renderer.domElement.getBoundingClientRect();
  return { x: r.left + (v.x + 1) / 2 * r.width, y: r.top + (1 - v.y) / 2 * r.height };
};

let fpsCount = 0;
function shown(seq, clientTimeUs, frameNo) {
  state.frames++;
  fpsCount++;
  state.lastFrameSeq = Math.max(state.lastFrameSeq, Number(seq));
  state.lastFrameNo = Number(frameNo);
  $('seq').textContent = String(seq);
  // latency only for states this page sent: other publishers use other clocks
  const sent = sentAt.get(Number(seq));
  if (sent !== undefined && Number(clientTimeUs) === sent) {
    state.latencyMs = (nowUs() - sent) / 1000;
    $('latency').textContent = state.latencyMs.toFixed(1) + ' ms';
  }
}
setInterval(() => { $('fps').textContent = String(fpsCount); fpsCount = 0; }, 1000);

// Draws only when something changed: a software-rendered page (no GPU)
// stays responsive, and an idle one costs nothing.
let redraw = true;
controls.addEventListener('change', () => { redraw = true; });
window.addEventListener('resize', () => { redraw = true; });
function animate() {
  requestAnimationFrame(animate);
  if (dirty && geo) {
    geo.attributes.position.needsUpdate = true;
    geo.computeVertexNormals();
    geo.computeBoundingSphere();
    dirty = false;
    redraw = true;
  }
  controls.update();
  if (redraw) {
    renderer.render(scene, camera);
    redraw = false;
  }
}

// ---- connections ----
// One reconnecting WebSocket; `hello` builds the first message.
class Link {
  constructor(name, hello, onMessage, onState) {
    Object.assign(this, { name, hello, onMessage, onState, ws: null, backoff: 250, stopped: false });
  }
  open() {
    if (this.stopped) return;
    const ws = this.ws = new WebSocket(wsUrl(), 'omote.v1');
    ws.binaryType = 'arraybuffer';
    ws.onopen = () => { this.backoff = 250; ws.send(encode({ hello: this.hello() })); };
    ws.onmessage = (ev) => {
      if (typeof ev.data === 'string') return;
      let kind, msg;
      try { [kind, msg] = decode(ev.data); } catch (e) { this.onState('error', `undecodable message: ${e.message}`); return; }
      if (kind === 'error') {
        state.errors.push(msg.code);
        this.onState(msg.fatal ? 'fatal' : 'warn', msg.message, msg.code);
        if (msg.fatal) this.stopped = true;
        return;
      }
      if (kind === 'welcome') this.onState('open', '', 0, msg);
      this.onMessage(kind, msg);
    };
    ws.onclose = (ev) => {
      if (this.ws !== ws) return;
      this.onState('closed', ev.reason || `connection closed (${ev.code})`);
      if (!this.stopped) {
        const d = this.backoff * (0.75 + Math.random() / 2);
        this.backoff = Math.min(this.backoff * 2, 5000);
        setTimeout(() => this.open(), d);
      }
    };
  }
  send(obj) {
    if (this.ws && this.ws.readyState === WebSocket.OPEN) { this.ws.send(encode(obj)); return true; }
    return false;
  }
  restart() {
    this.stopped = false;
    const old = this.ws;
    this.ws = null;
    if (old) old.close();
    this.open();
  }
}

let frameChain = Promise.resolve();
const viewer = new Link('viewer',
  () => ({ version: 1, role: ROLE.VIEWER, token: viewToken, mode: MODE[mode], client: 'omote-web/0.1',
    frameCodec: q.get('codec') === 'raw' ? FRAME_RAW : FRAME_PACKED }),
  (kind, m) => {
    switch (kind) {
      case 'welcome': welcome = m; clearMesh(); break;
      case 'meshInit': onMeshInit(m); break;
      case 'meshDelta': applyDelta(m); shown(m.seq, m.clientTimeUs, m.frameNo); break;
      case 'basisWeights': applyBasis(m.weights); shown(m.seq, m.clientTimeUs, m.frameNo); break;
      case 'frame':
        // decoding is asynchronous: keep frames in order
        frameChain = frameChain.then(() => applyFrame(m)).then(() => shown(m.seq, m.clientTimeUs, m.frameNo), (e) => {
          state.errors.push(e.message);
          status(`bad frame: ${e.message}; asking for a key frame`, 'warn');
          viewer.send({ keyFrameRequest: {} });
        });
        break;
      default: break;
    }
  },
  (what, text, code, welcomeMsg) => {
    if (what === 'open') { state.ready = true; status(`watching ${avatar} (${mode})`); }
    else if (what === 'fatal') status(`server refused: ${text}`, 'error');
    else if (what === 'warn') status(text, 'warn');
    else if (what === 'closed') { state.ready = false; if (!viewer.stopped) status(`connection lost: ${text}; reconnecting…`, 'warn'); }
    else status(text, 'error');
  });

let seq = 0;
const sentAt = new Map();   // seq -> client_time_us, the last 256
const publisher = new Link('publisher',
  () => ({ version: 1, role: ROLE.PUBLISHER, token: publishToken, client: 'omote-web/0.1' }),
  (kind, m) => {
    if (kind === 'welcome') {
      seq = Math.max(seq, Number(m.lastSeq || 0));
      state.canPublish = true;
      $('publish-state').textContent = '(publishing)';
      $('controls').classList.remove('disabled');
      publish(0);
    }
  },
  (what, text, code) => {
    if (what === 'fatal') {
      state.canPublish = false;
      $('controls').classList.add('disabled');
      $('publish-state').textContent = code === 6 ? '(view only: no publish token)' : `(${text})`;
    } else if (what === 'closed') {
      state.canPublish = false;
      $('publish-state').textContent = '(publisher reconnecting…)';
    }
  });

// ---- controls ----
const weights = [0, 0, 0, 0, 0, 0];
let pending = null;
function publish(transitionMs) {
  // coalesce slider drags to one Emotion per animation frame
  if (pending) { pending.transitionMs = Math.max(pending.transitionMs, transitionMs); return; }
  pending = { transitionMs };
  requestAnimationFrame(() => {
    const t = pending.transitionMs;
    pending = null;
    if (!state.canPublish) return;
    const s = ++seq, now = nowUs();
    if (publisher.send({ emotion: { seq: s, clientTimeUs: now, weights: weights.slice(), transitionMs: t } })) {
      sentAt.set(s, now);
      if (sentAt.size > 256) sentAt.delete(sentAt.keys().next().value);
      state.sentSeq = s;
    }
  });
}
function buildControls() {
  const box = $('sliders');
  EXPRESSIONS.forEach((name, k) => {
    const row = document.createElement('label');
    row.className = 'slider';
    row.innerHTML = `<span>${name}</span><input type="range" id="w-${name}" min="-0.5" max="2" step="0.01" value="0"><output>0.00</output>`;
    const input = row.querySelector('input'), out = row.querySelector('output');
    input.addEventListener('input', () => {
      weights[k] = Number(input.value);
      out.textContent = weights[k].toFixed(2);
      publish(0);
    });
    box.appendChild(row);
  });
  for (const [name, w] of Object.entries(PRESETS)) {
    const b = document.createElement('button');
    b.textContent = name;
    b.addEventListener('click', () => {
      w.forEach((v, k) => {
        weights[k] = v;
        const input = $(`w-${EXPRESSIONS[k]}`);
        input.value = String(v);
        input.nextElementSibling.textContent = v.toFixed(2);
      });
      publish(300);   // presets ease in
    });
    $('presets').appendChild(b);
  }
  $('controls').classList.add('disabled');
  const sel = $('mode');
  sel.value = mode;
  sel.addEventListener('change', () => {
    mode = state.mode = sel.value;
    state.frames = 0;
    viewer.restart();
  });
}

async function main() {
  $('avatar-name').textContent = avatar;
  buildControls();
  if (!viewToken) {
    status('no token: open the URL omote-server prints (…/?avatar=ID&token=…)', 'error');
    return;
  }
  try {
    loadProto();
  } catch (e) {
    status(`cannot load the wire schema: ${e.message}`, 'error');
    return;
  }
  animate();
  status(`connecting to ${avatar}…`, 'warn');
  viewer.open();
  if (publishToken) publisher.open();
}
main();
