// AvatarView: one viewer connection of one avatar drawn with three.js into
// its own canvas, in any of the three output modes:
//   MESH   the neutral view mesh once, then displacement deltas
//   BASIS  the mesh and six fields once, then weights blended here
//   COEFFS the mesh and its Psi once, then the RBF coefficients: Psi alpha
//          evaluated here, in the vertex shader (WebGL2) or on the CPU
//          (coeffs.js; opts.coeffs 'cpu' forces the CPU)
//   FRAME  the range + colour image on the GPU: two textures updated only
//          in the box of texels that changed, drawn as the cylinder grid
//          displaced in the vertex shader. The page never parses a Frame:
//          its Envelope goes to a worker as it came (transferred), which
//          parses and decodes it (lib/frame-worker.js); opts.decode 'main'
//          parses it here first (the old way, for comparison)
// MESH, BASIS and COEFFS draw the view mesh with its coarse curved parts
// refined in the page (lib/refine.js: smooth shoulders, head and neck
// outlines instead of polygons), every per-vertex input carried onto the
// new vertices as the mean of two parents.
// The opened mouth shows the same dark cavity as FRAME in every mode: the
// mesh's inner side is drawn in the cavity colour, so the slit shows the
// dark inside of the head instead of its lit back; where the upper lip rose
// off the neutral slit, a strip behind it shows the lip (lib/lipgap.js).
// The demo's closed eyes open on the same synthesised eyeball as FRAME's in
// MESH and COEFFS (lib/eyes.js: MeshInit.eyes, the lifts of each frame).
// The upper-lid crease under a lowered brow is FRAME's line too, drawn per
// fragment from the server's samples (lib/crease.js: MeshInit.crease).
import * as THREE from 'three';
import { OrbitControls } from '../vendor/OrbitControls.js';
import { Link, ROLE, MODE, FRAME_RAW, FRAME_PACKED, CLIENT, nowUs } from './wire.js';
import { OMOTE_PROTO } from '../vendor/omote-proto.js';
import { Folds, foldsWanted } from './folds.js';
import { Eyes, eyesWanted } from './eyes.js';
import { coeffsSetup, coeffsPositions, coeffsGpuOk, coeffsGpu } from '../coeffs.js';
import { refineMesh, seamSplit, vertexNormals, edgeLength, extend, spread, outlineNeighbours } from './refine.js';
import { LipGap, slitWanted, chinProblem } from './lipgap.js';
import { Crease, creaseWanted, creaseProblem } from './crease.js';

// core/raster.c's cavity colour (linear light), as FRAME draws it
const CAVITY = new THREE.Color().setRGB(0.035, 0.008, 0.006, THREE.LinearSRGBColorSpace);
// the cavity's polygon offset (show), in depth slopes and units: 1 left a
// few of the dotted line's pixels on the demo's shoulder, 4 none
const BACK_OFFSET = 4;
const f32 = (b) => new Float32Array(b.slice().buffer);
const u32 = (b) => new Uint32Array(b.slice().buffer);
const i16 = (b) => new Int16Array(b.slice().buffer);

// One animation loop for every view on the page: each draws only when
// something changed, so an idle page costs nothing.
const views = new Set();
export const loopStats = { frames: 0, ms: 0 };   // main-thread time drawing
function loop() {
  requestAnimationFrame(loop);
  const t = performance.now();
  for (const v of views) v.tick();
  loopStats.frames++;
  loopStats.ms += performance.now() - t;
}
requestAnimationFrame(loop);
// A pointer held down anywhere on the page (a slider or the camera being
// dragged): FRAME draws its coarse picture meanwhile (frameDetail).
let pointerHeld = false;
for (const [type, held] of [['pointerdown', true], ['pointerup', false], ['pointercancel', false]]) {
  window.addEventListener(type, () => { pointerHeld = held; }, true);
}

export class AvatarView {
  // opts: { avatar, token, mode, codec ('packed' | 'raw'), maxFps, light,
  //         onLink(state), onOutput({ weights, seq, clientTimeUs }), onRender() }
  constructor(container, opts) {
    this.opts = opts;
    this.mode = opts.mode || 'mesh';
    this.container = container;
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x1d2023);
    this.camera = new THREE.PerspectiveCamera(30, 1, 10, 5000);
    this.camera.position.set(0, 0, 800);
    // a tile (opts.light) draws without multisampling at one pixel per
    // CSS pixel: nine of them must stay fluid on a software renderer
    this.renderer = new THREE.WebGLRenderer({ antialias: !opts.light, preserveDrawingBuffer: !opts.light });
    this.pixelRatio = opts.light ? 1 : Math.min(window.devicePixelRatio || 1, 2);
    this.renderer.setPixelRatio(this.pixelRatio);
    container.appendChild(this.renderer.domElement);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = true;
    this.controls.addEventListener('change', () => { this.redraw = true; this.userCamera = true; this.frameMoved(); });
    this.scene.add(new THREE.AmbientLight(0xffffff, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(200, 300, 600);
    this.scene.add(sun);
    this.group = null;       // what is drawn: THREE.Group
    this.welcome = null;
    this.redraw = true;
    this.dirty = false;
    this.savedCamera = null; // kept across mode switches and reconnects
    this.renders = 0;
    this.outputs = 0;
    this.latencyMs = null;   // emotion -> output, where the clocks agree
    this.intervalMs = null;  // between outputs
    this.lastOutputAt = 0;   // performance.now()
    this.lastSeq = 0;
    this.lastFrameNo = 0;
    this.weights = null;
    this.errors = [];
    this.seenSeq = new Set();
    this.ro = new ResizeObserver(() => this.resize());
    this.ro.observe(container);
    this.resize();
    this.link = new Link({
      avatar: opts.avatar,
      hello: () => ({ version: 1, role: ROLE.VIEWER, token: opts.token, mode: MODE[this.mode], client: CLIENT,
        maxFps: opts.maxFps || 0, frameCodec: opts.codec === 'raw' ? FRAME_RAW : FRAME_PACKED }),
      onMessage: (kind, m) => this.message(kind, m),
      onState: (st) => opts.onLink && opts.onLink(st),
      route: (buf) => this.routeFrame(buf),
    });
    views.add(this);
    this.link.start();
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth), h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.redraw = true;
  }

  setMode(mode) {
    if (mode === this.mode) return;
    this.keepCamera();
    this.mode = mode;
    this.link.restart();
  }

  // The camera stops where it is (a drag's damping would carry it on).
  stopMomentum() {
    const c = this.controls;
    c._sphericalDelta.set(0, 0, 0);
    c._panOffset.set(0, 0, 0);
    c._scale = 1;
  }

  keepCamera() {
    this.stopMomentum();
    if (!this.group || !this.userCamera) return;
    this.savedCamera = { pos: this.camera.position.clone(), target: this.controls.target.clone(),
      zoom: this.camera.zoom };
  }

  resetView() {
    this.savedCamera = null;
    this.userCamera = false;
    this.frameCamera();
  }

  destroy() {
    views.delete(this);
    this.link.stop('left');
    this.ro.disconnect();
    this.clear();
    if (this.worker) this.worker.terminate();
    this.controls.dispose();
    this.renderer.dispose();
    this.renderer.forceContextLoss();
    this.renderer.domElement.remove();
  }

  clear() {
    if (this.group) {
      this.scene.remove(this.group);
      this.group.traverse((o) => {
        if (o.geometry) o.geometry.dispose();
        if (o.material) {
          for (const t of ['map', 'rangeTex']) if (o.material[t]) o.material[t].dispose();
          o.material.dispose();
        }
      });
    }
    if (this.grid && this.grid.moving) this.renderer.setPixelRatio(this.pixelRatio);
    this.group = this.geo = this.geoCoarse = this.base = this.basis = this.grid = this.folds = this.coeffs = this.refined = this.weld = this.lipgap = null;
    this.eyes = this.crease = null;
  }

  // Fits the camera to the head, unless the user placed it (then kept).
  frameCamera() {
    const s = this.sphere;
    if (!s) return;
    this.stopMomentum();
    if (this.savedCamera) {
      this.camera.position.copy(this.savedCamera.pos);
      this.controls.target.copy(this.savedCamera.target);
      this.camera.zoom = this.savedCamera.zoom;
    } else {
      this.controls.target.copy(s.center);
      this.camera.position.set(s.center.x, s.center.y, s.center.z + s.radius * 4.2);
      this.camera.zoom = 1;
    }
    this.camera.near = s.radius * 0.1;
    this.camera.far = s.radius * 20;
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.userCamera = !!this.savedCamera;
    this.redraw = true;
  }

  message(kind, m) {
    const t = performance.now();
    this.handle(kind, m);
    this.messageMs = (this.messageMs || 0) + performance.now() - t;
  }

  handle(kind, m) {
    // the lower teeth's drop comes from the weights shown (MeshInit.chin)
    if (this.lipgap && m && m.weights && m.weights.length === 6) this.lipgap.weights = m.weights;
    switch (kind) {
      case 'welcome':
        this.keepCamera();
        this.welcome = m;
        this.clear();
        this.seenSeq.clear();
        this.fresh = true;
        this.latencyMs = this.intervalMs = null;
        if (this.worker) this.worker.postMessage({ reset: true });
        break;
      case 'meshInit': this.meshInit(m); break;
      case 'meshDelta': this.delta(m); this.output(m); break;
      case 'basisWeights': this.blend(m.weights); this.output(m); break;
      case 'coeffs': this.applyCoeffs(m); this.output(m); break;
      case 'frame': this.frame(m); break;
      case 'error': this.errors.push(`${m.code}: ${m.message}`); break;
      case 'undecodable': this.errors.push(m.message); break;
      default: break;
    }
  }

  // Every output: weights shown, freshness, latency where clocks agree.
  output(m) {
    const t = performance.now(), seq = Number(m.seq), ct = Number(m.clientTimeUs);
    // the first output of a connection replays the state: neither its age
    // nor the time since the previous connection's last says anything
    const first = this.fresh;
    this.fresh = false;
    if (first) this.seenSeq.add(seq);
    if (this.lastOutputAt && !first) this.intervalMs = t - this.lastOutputAt;
    this.lastOutputAt = t;
    this.outputs++;
    this.lastSeq = Math.max(this.lastSeq, seq);
    this.lastFrameNo = Number(m.frameNo);
    if (m.weights && m.weights.length === 6) this.weights = Array.from(m.weights);
    // the first output of an emotion: its age is the latency, when the
    // publisher's clock is this one's (same machine) or close to it
    if (!this.seenSeq.has(seq)) {
      this.seenSeq.add(seq);
      if (this.seenSeq.size > 512) this.seenSeq.delete(this.seenSeq.values().next().value);
      const age = (nowUs() - ct) / 1000;
      this.latencyMs = ct && age >= 0 && age < 10000 ? age : null;
    }
    if (this.opts.onOutput) this.opts.onOutput({ weights: this.weights, seq, clientTimeUs: ct });
  }

  // ---- MESH and BASIS ----
  meshInit(m) {
    this.clear();
    const unit = m.meshUnitMm || (this.welcome && this.welcome.meshUnitMm) || 0.01;
    this.meshUnit = unit;
    let base = f32(m.positions), uvs = f32(m.uvs), indices = u32(m.indices);
    smoothOutline(base, indices);
    // the coarse parts' curved edges (over 1.6 times the median edge, the
    // midpoint moved by over 3 % of the length) split twice at curved
    // midpoints (lib/refine.js): the demo's 5,636 triangles -> 8,860; a
    // tile, or ?refine=0: as sent. Then the triangles across the
    // texture's seam (the back of the head) get their own copies of the
    // corners at u + 1 (seamSplit: no stripe of the whole texture there).
    let R = { pos: base, uv: uvs, idx: indices, n0: base.length / 3, parents: new Uint32Array(0) };
    if (this.opts.refine !== false && !this.opts.light) {
      R = refineMesh(base, uvs, indices, 1.6 * edgeLength(base, indices, 0.5), 2, 0.03);
    }
    R = seamSplit(R);
    this.refined = R.parents.length ? R : null;
    this.weld = R.weld;
    base = R.pos; uvs = R.uv; indices = R.idx;
    this.base = base;
    const geo = this.geo = new THREE.BufferGeometry();
    geo.setAttribute('position', new THREE.BufferAttribute(this.base.slice(), 3));
    geo.setAttribute('uv', new THREE.BufferAttribute(uvs, 2));
    geo.setAttribute('normal', new THREE.BufferAttribute(new Float32Array(base.length), 3));
    geo.setIndex(new THREE.BufferAttribute(indices, 1));
    this.normals();
    const tw = m.textureWidth, th = m.textureHeight, rgb = m.texture;
    const rgba = new Uint8Array(tw * th * 4);
    for (let i = 0; i < tw * th; i++) {
      rgba[i * 4] = rgb[i * 3]; rgba[i * 4 + 1] = rgb[i * 3 + 1]; rgba[i * 4 + 2] = rgb[i * 3 + 2]; rgba[i * 4 + 3] = 255;
    }
    // row 0 is the top and v = row / (rows - 1): no flip needed
    const tex = new THREE.DataTexture(rgba, tw, th, THREE.RGBAFormat);
    tex.colorSpace = THREE.SRGBColorSpace;
    tex.magFilter = tex.minFilter = THREE.LinearFilter;
    tex.wrapS = THREE.RepeatWrapping;   // the seam's copies sample u just over 1
    tex.needsUpdate = true;
    this.disp = new Float32Array(this.base.length);
    const D = this.refined, more = (data, per) => (D ? extend(data, D.n0, D.parents, per) : data);
    if (m.basis && m.basis.length === 6) this.basis = m.basis.map((b) => more(f32(b), 3));
    const skin = new THREE.MeshLambertMaterial({ map: tex, side: THREE.FrontSide });
    this.show(geo, skin);
    if (m.pointCount) {
      const c = this.coeffs = coeffsSetup(m);
      if (D) {
        c.psi = more(c.psi, c.np);
        const px = new Uint32Array(c.n + D.parents.length / 2);   // the new ones unused: the mapping needs none
        px.set(c.pixels);
        c.pixels = px;
        c.n = px.length;
      }
      if (this.opts.coeffs !== 'cpu' && coeffsGpuOk(this.renderer, c)) {
        c.gpu = coeffsGpu(c, geo, this.group.children.map((o) => o.material), this.weld);
      }
    }
    // the closed eyes FRAME opens (lib/eyes.js; ?eyes=0: none), after the
    // COEFFS patch: their shader reads the displaced positions
    if (m.eyes && m.eyes.length && this.welcome && eyesWanted()) this.eyes = new Eyes(m, this.welcome, [skin]);
    // the upper-lid crease under a lowered brow, per fragment (lib/crease.js:
    // MeshInit.crease; ?crease=0 or ?folds=0: none), also after COEFFS' patch
    if (m.crease && this.welcome && foldsWanted() && creaseWanted()) {
      const why = creaseProblem(m.crease, tw, th);
      if (why) this.errors.push(why);
      else this.crease = new Crease(m.crease, this.welcome, base, uvs, indices, tw, th, [skin]);
    }
    // ?folds=0: none. The folds are computed from the positions on the CPU,
    // which COEFFS on the GPU never writes: there the skin stays unshaded.
    if (foldsWanted() && !(this.coeffs && this.coeffs.gpu)) {
      this.folds = new Folds(geo, this.base, skin);
    }
    // the gap a raised upper lip opens shows the lip, as FRAME draws it
    // (lib/lipgap.js, on the server's slit: MeshInit.slit; ?slit=0 or an
    // older server: the outline's); added after COEFFS patched the skin's materials
    // and the lower teeth riding the chin tip (MeshInit.chin; a malformed
    // one is an error and no lower row)
    const chinWhy = m.chin ? chinProblem(m.chin, tw, th) : '';
    if (chinWhy) this.errors.push(chinWhy);
    const lg = new LipGap(this.base, uvs, indices, m, this.welcome ? this.welcome.pitchMm : m.pitchMm, slitWanted(),
      m.chin && !chinWhy ? m.chin : null, this.welcome ? this.welcome.topYMm : m.topYMm);
    if (lg.mesh) {
      this.lipgap = lg;
      this.group.add(lg.mesh);
      if (this.coeffs && this.coeffs.gpu) lg.coeffsSetup(this.coeffs, this.base);
    }
  }

  // The skin's normals, summed over both sides of the seam (seamSplit).
  normals() {
    const n = this.geo.attributes.normal;
    vertexNormals(this.geo.attributes.position.array, this.geo.index.array, this.weld, n.array);
    n.needsUpdate = true;
  }

  // COEFFS: the shader's uniforms, or the positions on the CPU.
  applyCoeffs(m) {
    const c = this.coeffs;
    if (!this.geo || !c) return;
    const alpha = f32(m.alpha);
    if (alpha.length !== c.np * 3) {
      this.errors.push(`Coeffs: ${alpha.length / 3} points, MeshInit has ${c.np}`);
      return;
    }
    if (this.eyes) this.eyes.fromAlpha(alpha);
    if (c.gpu) {
      c.gpu.update(alpha);
      if (this.lipgap) this.lipgap.coeffs(alpha);
      if (this.crease) this.crease.fromAlpha(c.psi, c.np, alpha);
      this.redraw = true;
    } else {
      coeffsPositions(c, this.base, alpha, this.geo.attributes.position.array);
      this.dirty = true;
    }
  }

  // The skin (front faces) and, behind it, the cavity (back faces, unlit).
  // Where the surface turns away from the camera (a fold of the cylinder
  // grid: the shoulders seen from behind) a back face lies just behind the
  // front one at their shared edge and, depths equal to rounding there,
  // showed through as a dotted dark line: the cavity is drawn pushed back
  // (polygon offset), so the skin wins every tie; the mouth's cavity lies
  // centimetres behind the lips, far beyond the offset.
  show(geo, skin) {
    this.group = new THREE.Group();
    const front = new THREE.Mesh(geo, skin);
    const back = new THREE.Mesh(geo, new THREE.MeshBasicMaterial({ color: CAVITY, side: THREE.BackSide,
      polygonOffset: true, polygonOffsetFactor: BACK_OFFSET, polygonOffsetUnits: BACK_OFFSET }));
    front.frustumCulled = back.frustumCulled = false;
    this.group.add(back, front);
    this.scene.add(this.group);
    geo.computeBoundingSphere();
    this.sphere = geo.boundingSphere.clone();
    this.frameCamera();
  }

  delta(d) {
    if (!this.geo || !this.disp) return;
    const pos = this.geo.attributes.position.array, base = this.base, disp = this.disp, unit = this.meshUnit;
    if (d.key) { disp.fill(0); pos.set(base); }
    if (this.eyes) this.eyes.setLifts(d.eyeLifts);
    const vs = u32(d.vertices), vals = i16(d.values);
    for (let i = 0; i < vs.length; i++) {
      const v = vs[i] * 3;
      for (let k = 0; k < 3; k++) {
        disp[v + k] = vals[i * 3 + k] * unit;
        pos[v + k] = base[v + k] + disp[v + k];
      }
    }
    const R = this.refined;
    if (R) {
      spread(disp, R.n0, R.parents, 3);
      for (let v = R.n0 * 3; v < pos.length; v++) pos[v] = base[v] + disp[v];
    }
    this.dirty = true;
  }

  blend(w) {
    if (!this.geo || !this.basis) return;
    const pos = this.geo.attributes.position.array;
    pos.set(this.base);
    for (let k = 0; k < 6; k++) {
      if (!w[k]) continue;
      const b = this.basis[k], wk = w[k];
      for (let i = 0; i < pos.length; i++) pos[i] += wk * b[i];
    }
    this.dirty = true;
  }

  // ---- FRAME ----
  frameGrid() {
    const W = this.welcome, cols = W.cols, rows = W.rows, n = cols * rows;
    const g = this.grid = { cols, rows, range: new Uint16Array(n), frameNo: 0, pending: 0 };
    g.rangeBytes = new Uint8Array(n * 4);   // R = high byte, G = low byte
    g.rgba = new Uint8Array(n * 4);
    const tex = (data, srgb) => {
      const t = new THREE.DataTexture(data, cols, rows, THREE.RGBAFormat);
      t.magFilter = t.minFilter = srgb ? THREE.LinearFilter : THREE.NearestFilter;
      if (srgb) t.colorSpace = THREE.SRGBColorSpace;
      t.generateMipmaps = false;
      t.needsUpdate = true;
      return t;
    };
    g.rangeTex = tex(g.rangeBytes, false);
    g.colorTex = tex(g.rgba, true);
    g.colorTex.wrapS = THREE.RepeatWrapping;
    // a vertex every `step` pixels at (col, row), every quad between them;
    // the shader places them, the colour texture keeps every pixel. Step 2
    // draws a quarter of the triangles (a software renderer takes some
    // 2 s for the full grid's 460,000 on a busy host); ?detail=1: all.
    const step = this.opts.frameStep || 2;
    const cs = [], rs = [];
    for (let c = 0; c < cols; c += step) cs.push(c);
    if (cs[cs.length - 1] !== cols - 1) cs.push(cols - 1);
    // and column 0 again as column `cols`: the quads across the cylinder's
    // seam (at the back of the head), which would be a dark line; the
    // shader takes the column mod cols, the colour texture repeats
    cs.push(cols);
    for (let r = 0; r < rows; r += step) rs.push(r);
    if (rs[rs.length - 1] !== rows - 1) rs.push(rows - 1);
    const nc = cs.length, nr = rs.length;
    const cell = new Float32Array(nc * nr * 3), uv = new Float32Array(nc * nr * 2);
    for (let j = 0; j < nr; j++) {
      for (let i = 0; i < nc; i++) {
        const k = j * nc + i;
        cell[k * 3] = cs[i]; cell[k * 3 + 1] = rs[j];
        uv[k * 2] = (cs[i] + 0.5) / cols; uv[k * 2 + 1] = (rs[j] + 0.5) / rows;
      }
    }
    g.lattice = { cs, rs, nc, nr, idx: new Uint32Array((nc - 1) * (nr - 1) * 6),
      coarseIdx: new Uint32Array(Math.ceil((nc - 1) / 2) * Math.ceil((nr - 1) / 2) * 6) };
    const geo = this.geo = new THREE.BufferGeometry();
    geo.setAttribute('position', new THREE.BufferAttribute(cell, 3));
    geo.setAttribute('uv', new THREE.BufferAttribute(uv, 2));
    geo.setIndex(new THREE.BufferAttribute(g.lattice.idx, 1));
    geo.setDrawRange(0, 0);
    const uniforms = {
      rangeTex: { value: g.rangeTex }, gridSize: { value: new THREE.Vector2(cols, rows) },
      rangeUnit: { value: W.rangeUnitMm }, pitch: { value: W.pitchMm }, topY: { value: W.topYMm },
    };
    const place = (m) => {
      m.onBeforeCompile = (sh) => {
        Object.assign(sh.uniforms, uniforms);
        sh.vertexShader = FRAME_VERTEX_HEAD + sh.vertexShader
          .replace('#include <begin_vertex>', FRAME_BEGIN);
        sh.fragmentShader = 'varying float vValid;\n' + sh.fragmentShader
          .replace('void main() {', 'void main() {\n\tif (vValid < 0.999) discard;');
      };
      m.customProgramCacheKey = () => 'omote-frame-' + m.type;
      return m;
    };
    // the picture has its cavity (core/raster.c): one pass, front faces
    this.group = new THREE.Group();
    // flat shading: normals from the pixel's screen derivatives, one
    // texture read per vertex (a quad is about a pixel on screen)
    const front = new THREE.Mesh(geo, place(new THREE.MeshLambertMaterial({ map: g.colorTex, side: THREE.FrontSide, flatShading: true })));
    front.frustumCulled = false;
    front.material.rangeTex = g.rangeTex;
    // while the picture moves (a pointer held, or frames or the camera
    // changing within a second of each other): every other lattice vertex
    // (a quarter of the triangles) at half the pixel ratio (a quarter of
    // the fragments), the full detail a second after the last change
    // (frameDetail)
    const coarse = new THREE.Mesh(this.geoCoarse = new THREE.BufferGeometry(), front.material);
    for (const k of ['position', 'uv']) this.geoCoarse.setAttribute(k, geo.attributes[k]);
    this.geoCoarse.setIndex(new THREE.BufferAttribute(g.lattice.coarseIdx, 1));
    this.geoCoarse.setDrawRange(0, 0);
    coarse.frustumCulled = false;
    coarse.visible = false;
    g.meshes = { front, coarse };
    this.group.add(front, coarse);
    this.scene.add(this.group);
    if (!this.worker) {
      this.worker = new Worker(new URL('./frame-worker.js', import.meta.url));
      this.worker.onmessage = (ev) => this.frameDecoded(ev.data);
      this.worker.postMessage({ proto: OMOTE_PROTO });
      this.frameQueue = new Map();
      this.frameId = 0;
    }
  }

  // A FRAME Envelope off the socket (field 4, Envelope.frame, is its first
  // and only field: tag byte 0x22) goes to the worker unparsed, the
  // ArrayBuffer transferred; true when taken.
  routeFrame(buf) {
    if (this.mode !== 'frame' || this.opts.decode === 'main' || !this.welcome || !(buf instanceof ArrayBuffer) ||
        buf.byteLength < 2 || new Uint8Array(buf, 0, 1)[0] !== 0x22) return false;
    if (!this.grid) this.frameGrid();
    const id = ++this.frameId;
    this.frameQueue.set(id, { grid: this.grid });
    this.grid.pending++;
    this.worker.postMessage({ id, buf, cols: this.grid.cols, rows: this.grid.rows }, [buf]);
    return true;
  }

  // ?decode=main: a Frame the page parsed (its bytes copied to the worker).
  frame(m) {
    if (!this.welcome) return;
    if (!this.grid) this.frameGrid();
    const id = ++this.frameId;
    const f = { x: m.x, y: m.y, width: m.width, height: m.height, key: !!m.key, codec: m.codec || 0,
      frameNo: Number(m.frameNo), baseFrameNo: Number(m.baseFrameNo), seq: Number(m.seq),
      clientTimeUs: Number(m.clientTimeUs), weights: m.weights ? Array.from(m.weights) : null, range: m.range, rgb: m.rgb };
    this.frameQueue.set(id, { grid: this.grid });
    this.grid.pending++;
    this.worker.postMessage({ id, frame: f, cols: this.grid.cols, rows: this.grid.rows });
  }

  frameDecoded(res) {
    const q = this.frameQueue.get(res.id);
    this.frameQueue.delete(res.id);
    if (!q || q.grid !== this.grid) return;   // from before a reconnect
    const g = this.grid, f = res.meta;
    g.pending--;
    if (res.error || !f) {
      this.errors.push(res.error || 'frame worker: an answer without a Frame');
      if (!g.askedKey) { g.askedKey = true; this.link.send({ keyFrameRequest: {} }); }
      return;
    }
    g.frameNo = f.frameNo;
    g.decoded = (g.decoded || 0) + 1;
    if (res.parsed) g.parsedInWorker = (g.parsedInWorker || 0) + 1;
    g.rectPixels = (g.rectPixels || 0) + f.width * f.height;
    g.packedDeltas = (g.packedDeltas || 0) + (f.codec === FRAME_PACKED && !f.key ? 1 : 0);
    if (res.skipped) {   // a later frame covers it: only counted
      g.skipped = (g.skipped || 0) + 1;
      this.output(f);
      return;
    }
    if (f.key) {
      g.askedKey = false;
      g.range.fill(0); g.rangeBytes.fill(0); g.rgba.fill(0);
    }
    // the box of texels that changed (the worker found it): into the
    // page's copies, and to the GPU as one sub-image per texture
    const cols = g.cols, bx = res.box, bw = bx.width, bh = bx.height, t0 = performance.now();
    for (let r = 0; r < bh; r++) {
      const i0 = (bx.y + r) * cols + bx.x, j0 = r * bw;
      g.range.set(res.boxRange.subarray(j0, j0 + bw), i0);
      g.rangeBytes.set(res.rangeTexels.subarray(j0 * 4, (j0 + bw) * 4), i0 * 4);
      g.rgba.set(res.colorTexels.subarray(j0 * 4, (j0 + bw) * 4), i0 * 4);
    }
    let uploaded = bw * bh;
    if (f.key || !this.subImage(g.rangeTex, bx, res.rangeTexels) || !this.subImage(g.colorTex, bx, res.colorTexels)) {
      g.rangeTex.needsUpdate = g.colorTex.needsUpdate = true;   // the whole textures, at the next render
      uploaded = cols * g.rows;
      if (f.key) g.keys = (g.keys || 0) + 1;
    }
    g.uploadMs = (g.uploadMs || 0) + performance.now() - t0;
    if (f.key || !g.lattice.at) this.frameIndex();
    else g.lattice.stale = true;
    g.updatedPixels = (g.updatedPixels || 0) + uploaded;
    this.frameMoved();
    this.redraw = true;
    if (!g.framed) this.frameFit();
    this.output(f);
  }

  // Writes a box of texels into a texture the GPU already has (one
  // texSubImage2D, three.js's state re-synchronised after it); false when
  // it has none yet (the next render uploads the whole texture).
  subImage(tex, box, data) {
    if (!box.width || !box.height) return true;
    const props = this.renderer.properties.get(tex);
    if (!props.__webglTexture || tex.version !== props.__version) return false;
    const gl = this.renderer.getContext();
    gl.bindTexture(gl.TEXTURE_2D, props.__webglTexture);
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 4);
    gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
    gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
    gl.pixelStorei(gl.UNPACK_ROW_LENGTH, 0);
    gl.pixelStorei(gl.UNPACK_SKIP_PIXELS, 0);
    gl.pixelStorei(gl.UNPACK_SKIP_ROWS, 0);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, box.x, box.y, box.width, box.height, gl.RGBA, gl.UNSIGNED_BYTE, data);
    this.renderer.resetState();
    return true;
  }

  // Where the camera looks at the head from: azimuth about the vertical
  // axis (0 = front, the grid's middle column) and elevation, radians.
  viewAngles() {
    const d = this.camera.position.clone().sub(this.controls.target);
    return { az: Math.atan2(d.x, d.z), el: Math.atan2(d.y, Math.hypot(d.x, d.z)) };
  }

  // FRAME's triangles: only quads with data at a corner or next to one
  // (the margin covers what the next frames move), and only the columns
  // that can face the camera: within 110 degrees of its azimuth (the far
  // side of the head is back faces, which a software renderer would still
  // transform: half the work); all of them when the camera looks from
  // more than 50 degrees above or below. Rebuilt after a key frame, every
  // 2 s while frames arrive and when the camera has turned 15 degrees.
  frameIndex() {
    const g = this.grid, L = g.lattice, { cs, rs, nc, nr, idx } = L, t0 = performance.now();
    const valid = new Uint8Array(nc * nr);
    for (let j = 0; j < nr; j++) for (let i = 0; i < nc; i++) valid[j * nc + i] = g.range[rs[j] * g.cols + cs[i] % g.cols] ? 1 : 0;
    const { az, el } = this.viewAngles(), all = Math.abs(el) > 50 * Math.PI / 180;
    const faces = new Uint8Array(nc);
    for (let i = 0; i + 1 < nc; i++) {
      const th = ((cs[i] + cs[i + 1]) / 2 - g.cols / 2) * 2 * Math.PI / g.cols;
      faces[i] = all || Math.cos(th - az) > Math.cos(110 * Math.PI / 180) ? 1 : 0;
    }
    let k = 0;
    const used = L.used || (L.used = new Uint8Array((nc - 1) * (nr - 1)));
    used.fill(0);
    for (let j = 0; j + 1 < nr; j++) {
      for (let i = 0; i + 1 < nc; i++) {
        if (!faces[i]) continue;
        let any = 0;
        for (let dj = -1; dj <= 2 && !any; dj++) {
          const jj = j + dj;
          if (jj < 0 || jj >= nr) continue;
          for (let di = -1; di <= 2; di++) {
            const ii = i + di;
            if (ii >= 0 && ii < nc && valid[jj * nc + ii]) { any = 1; break; }
          }
        }
        if (!any) continue;
        used[j * (nc - 1) + i] = 1;
        const a = j * nc + i, b = a + 1, d = a + nc, e = d + 1;
        idx[k++] = a; idx[k++] = d; idx[k++] = b; idx[k++] = b; idx[k++] = d; idx[k++] = e;
      }
    }
    // the coarse lattice: quads of 2 x 2 of those, any of them used
    const cidx = L.coarseIdx;
    let kc = 0;
    for (let j = 0; j + 1 < nr; j += 2) {
      const j2 = Math.min(j + 2, nr - 1);
      for (let i = 0; i + 1 < nc; i += 2) {
        const i2 = Math.min(i + 2, nc - 1);
        let any = 0;
        for (let jj = j; jj < j2 && !any; jj++) for (let ii = i; ii < i2; ii++) if (used[jj * (nc - 1) + ii]) { any = 1; break; }
        if (!any) continue;
        const a = j * nc + i, b = j * nc + i2, d = j2 * nc + i, e = j2 * nc + i2;
        cidx[kc++] = a; cidx[kc++] = d; cidx[kc++] = b; cidx[kc++] = b; cidx[kc++] = d; cidx[kc++] = e;
      }
    }
    for (const [geo, n] of [[this.geo, k], [this.geoCoarse, kc]]) {
      geo.index.needsUpdate = true;
      geo.index.clearUpdateRanges();
      geo.index.addUpdateRange(0, n);
      geo.setDrawRange(0, n);
    }
    g.coarseTriangles = kc / 3;
    g.indexMs = (g.indexMs || 0) + performance.now() - t0;
    g.indexBuilds = (g.indexBuilds || 0) + 1;
    L.at = performance.now();
    L.stale = false;
    L.view = { az, el, all };
    g.triangles = k / 3;
  }

  // The camera turned far enough from where FRAME's index was made for.
  frameIndexTurned() {
    const L = this.grid && this.grid.lattice;
    if (!L || !L.view) return false;
    const { az, el } = this.viewAngles(), lim = 15 * Math.PI / 180;
    const daz = Math.abs(Math.atan2(Math.sin(az - L.view.az), Math.cos(az - L.view.az)));
    return (Math.abs(el) > 50 * Math.PI / 180) !== L.view.all || (!L.view.all && daz > lim);
  }

  // FRAME's picture changed (a frame, the camera): it is moving while a
  // pointer is held or within a second of the previous change.
  frameMoved() {
    const g = this.grid, t = performance.now();
    if (!g) return;
    if (pointerHeld || t - (g.changedAt || -1e9) < 1000) g.moving = true;
    g.changedAt = t;
  }

  // Coarse while moving, full detail (one more render) once no pointer is
  // held and nothing changed for a second; the pixel ratio with it.
  frameDetail() {
    const g = this.grid, { front, coarse } = g.meshes;
    if (g.moving && !pointerHeld && performance.now() - g.changedAt > 1000) {
      g.moving = false;
      this.redraw = true;
    }
    if (coarse.visible === !!g.moving) return;
    coarse.visible = !!g.moving;
    front.visible = !g.moving;
    this.renderer.setPixelRatio(g.moving ? this.pixelRatio / 2 : this.pixelRatio);
    this.redraw = true;
  }

  // The first picture with data: fit the camera to its points.
  frameFit() {
    const g = this.grid, pts = [];
    for (let r = 0; r < g.rows; r += 8) {
      for (let c = 0; c < g.cols; c += 8) if (g.range[r * g.cols + c]) pts.push(this.gridPoint(c, r));
    }
    if (!pts.length) return;
    g.framed = true;
    this.sphere = new THREE.Sphere().setFromPoints(pts);
    this.frameCamera();
  }

  gridPoint(c, r) {
    const W = this.welcome, g = this.grid;
    const rho = g.range[Math.round(r) * g.cols + Math.round(c)] * W.rangeUnitMm;
    const th = (c - g.cols / 2) * 2 * Math.PI / g.cols;
    return new THREE.Vector3(rho * Math.sin(th), W.topYMm - r * W.pitchMm, rho * Math.cos(th));
  }

  // For tests: the FRAME picture's frame number and sums (range, colour).
  picture() {
    const g = this.grid;
    if (!g) return null;
    let rs = 0, cs = 0;
    for (let i = 0; i < g.range.length; i++) rs += g.range[i];
    for (let i = 0; i < g.rgba.length; i++) if ((i & 3) !== 3 && g.range[i >> 2]) cs += g.rgba[i];
    return { frameNo: g.frameNo, packedDeltas: g.packedDeltas || 0, rangeSum: rs, rgbSum: cs, updatedPixels: g.updatedPixels || 0, rectPixels: g.rectPixels, keys: g.keys || 0, frames: g.decoded, skipped: g.skipped || 0, parsedInWorker: g.parsedInWorker || 0,
      uploadMs: g.uploadMs || 0, indexMs: g.indexMs || 0, indexBuilds: g.indexBuilds || 0, coarseRenders: g.coarseRenders || 0 };
  }

  // Screen position (CSS px) of cylinder-grid pixel (col, row) as drawn.
  gridToScreen(col, row) {
    if (!this.geo || !this.welcome) return null;
    let p;
    if (this.grid) {
      p = this.gridPoint(col, row);
    } else {
      const uv = this.geo.attributes.uv.array, pos = this.geo.attributes.position.array;
      const tu = col / (this.welcome.cols - 1), tv = row / (this.welcome.rows - 1);
      let best = Infinity, vi = -1;
      for (let i = 0; i < uv.length / 2; i++) {
        const d = (uv[i * 2] - tu) ** 2 + (uv[i * 2 + 1] - tv) ** 2;
        if (d < best) { best = d; vi = i; }
      }
      p = new THREE.Vector3(pos[vi * 3], pos[vi * 3 + 1], pos[vi * 3 + 2]);
    }
    const v = p.project(this.camera), rc = this.renderer.domElement.getBoundingClientRect();
    return { x: rc.left + (v.x + 1) / 2 * rc.width, y: rc.top + (1 - v.y) / 2 * rc.height };
  }

  tick() {
    if (this.dirty && this.geo) {
      this.geo.attributes.position.needsUpdate = true;
      if (this.folds) this.folds.update();
      if (this.lipgap) this.lipgap.follow(this.geo.attributes.position.array);
      if (this.crease) this.crease.follow(this.geo.attributes.position.array);
      this.normals();
      this.dirty = false;
      this.redraw = true;
    }
    this.controls.update();
    const L = this.grid && this.grid.lattice;
    if (L && L.at && ((L.stale && performance.now() - L.at > 2000) || (this.redraw && this.frameIndexTurned()))) {
      this.frameIndex();
      this.redraw = true;
    }
    if (this.grid && this.grid.meshes) this.frameDetail();
    if (this.redraw) {
      this.renderer.render(this.scene, this.camera);
      this.redraw = false;
      this.renders++;
      if (this.grid && this.grid.moving) this.grid.coarseRenders = (this.grid.coarseRenders || 0) + 1;
      if (this.opts.onRender) this.opts.onRender();
    }
  }
}

// The view mesh is a coarse grid: where its data ends (ears, jaw,
// shoulders) the outline is a staircase of grid cells. Moving each outline
// vertex towards the middle of its two outline neighbours (a few rounds of
// Laplacian smoothing along the boundary) turns it into a smooth curve;
// vertices inside the surface and outline corners with more than two
// outline neighbours stay where they are.
export function smoothOutline(pos, index, rounds = 3) {
  const nb = outlineNeighbours(pos.length / 3, index);
  const list = [...nb].filter(([, v]) => v.length === 2);
  const next = new Float32Array(list.length * 3);
  for (let r = 0; r < rounds; r++) {
    list.forEach(([v, [a, b]], i) => {
      for (let k = 0; k < 3; k++) next[i * 3 + k] = 0.5 * pos[v * 3 + k] + 0.25 * (pos[a * 3 + k] + pos[b * 3 + k]);
    });
    list.forEach(([v], i) => { for (let k = 0; k < 3; k++) pos[v * 3 + k] = next[i * 3 + k]; });
  }
  return list.length;
}

const FRAME_VERTEX_HEAD = `
uniform sampler2D rangeTex;
uniform vec2 gridSize;
uniform float rangeUnit, pitch, topY;
varying float vValid;
float gridRange(vec2 cell) {
	vec2 c = vec2(mod(cell.x, gridSize.x), clamp(cell.y, 0.0, gridSize.y - 1.0));
	vec4 t = texelFetch(rangeTex, ivec2(c), 0);
	return (t.r * 65280.0 + t.g * 255.0) * rangeUnit;
}
vec3 gridPoint(vec2 cell) {
	float rho = gridRange(cell);
	float th = (cell.x - gridSize.x * 0.5) * 6.283185307 / gridSize.x;
	return vec3(rho * sin(th), topY - cell.y * pitch, rho * cos(th));
}
`;
const FRAME_BEGIN = `
	vValid = gridRange(position.xy) > 0.0 ? 1.0 : 0.0;
	vec3 transformed = gridPoint(position.xy);
`;
