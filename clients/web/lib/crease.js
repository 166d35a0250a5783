// The upper-lid crease under a lowered brow in the mesh modes (MESH, BASIS,
// COEFFS). FRAME draws it per pixel (core/warp/folds_brow.c): over each eye
// a line a millimetre wide between the lid and the scan's own brow edge,
// with the fold's shadow below it and the brow's above, as far as the warp
// lowers that brow. Per vertex (lib/folds.js) a line that thin cannot be
// held, so the skin's fragment shader draws it: MeshInit.crease carries the
// eyes' neutral samples (lid point, crease, brow edge: texture pixels) and
// folds_brow.c's figures (proto/omote.proto, MeshCrease: the formulas);
// each frame the page takes the displacement at those points from the
// mesh (the positions it draws, or COEFFS' Psi alpha when the GPU moves the
// vertices), moves the samples with the skin and gives each its strength,
// and the fragment shader shades the output grid's place of the displaced
// surface as FRAME shades its output pixels. No MeshInit.crease (an older
// server, the cartesian domain), ?crease=0 or ?folds=0: none, as before.
import * as THREE from 'three';
import { patchSkin, gridVarying } from './eyes.js';

export const CREASE_SAMPLES = 17;    // core/crease.h's OM_CREASE_SAMPLES: at most this many an eye

// ?crease=0 turns it off (what an old client draws: no crease).
export function creaseWanted(search = location.search) {
  return new URLSearchParams(search).get('crease') !== '0';
}

const smooth01 = (x) => { x = x < 0 ? 0 : x > 1 ? 1 : x; return x * x * (3 - 2 * x); };
const fin = (x) => typeof x === 'number' && Number.isFinite(x);

// MeshInit.crease checked against the texture (tw x th): the error naming
// what is wrong, or '' (proto/omote.proto's ranges; proto/envelope.c checks
// the same on the C side).
export function creaseProblem(c, tw, th) {
  const eyes = c.eyes || [];
  if (eyes.length < 1 || eyes.length > 2) return `MeshInit.crease: ${eyes.length} eyes, expected 1 or 2`;
  const sides = new Set();
  for (let k = 0; k < eyes.length; k++) {
    const e = eyes[k], side = e.side || 0, n = (e.lid || []).length;
    if (side > 1 || sides.has(side)) return `MeshInit.crease: eye ${k} has side ${side}, expected 0 or 1, once each`;
    sides.add(side);
    if (!(Math.abs(Math.hypot(e.upX || 0, e.upY || 0) - 1) < 1e-3)) return `MeshInit.crease: eye ${k}'s up is not a unit`;
    if (n < 4 || n > 2 * CREASE_SAMPLES || n % 2 || (e.crease || []).length !== n || (e.brow || []).length !== n) {
      return `MeshInit.crease: eye ${k} has ${n} lid, ${(e.crease || []).length} crease and ${(e.brow || []).length} ` +
        `brow values, expected the same even 4 .. ${2 * CREASE_SAMPLES}`;
    }
    for (const name of ['lid', 'crease', 'brow']) {
      for (let i = 0; i < n; i++) {
        const x = e[name][i], lim = i % 2 ? th : tw;
        if (!(fin(x) && x >= 0 && x < lim)) return `MeshInit.crease: eye ${k} ${name} ${i >> 1}: ${x} outside the ${tw}x${th} texture`;
      }
    }
  }
  const pos = ['sC', 'sR', 'lineMm', 'shadowMm', 'fallOnsetMm'];
  for (const f of pos) if (!(fin(c[f]) && c[f] > 0)) return `MeshInit.crease: ${f} ${c[f]}, expected positive`;
  if (!(fin(c.fallFullMm) && c.fallFullMm > c.fallOnsetMm)) return `MeshInit.crease: fall_full_mm ${c.fallFullMm} not over the onset ${c.fallOnsetMm}`;
  for (const f of ['creaseDark', 'shadowDark', 'browShade']) {
    const x = c[f] || 0;
    if (!(fin(x) && x >= 0 && x <= 1)) return `MeshInit.crease: ${f} ${x}, expected 0 .. 1`;
  }
  return '';
}

const GRID = gridVarying('creaseGrid', 'vCreaseGrid');
// folds_brow.c's crease_col and crease_factor
const FRAGMENT_HEAD = `
uniform int creaseN[2];                       // samples of each eye (0: none drawn this frame)
uniform vec2 creaseAt[${2 * CREASE_SAMPLES}];  // the moved crease, pixels
uniform float creaseBrow[${2 * CREASE_SAMPLES}];   // the moved brow edge's row
uniform float creaseS[${2 * CREASE_SAMPLES}];  // strengths
uniform vec2 creaseScale;                     // s_c, s_r
uniform vec4 creaseP;                         // line, shadow mm; crease, shadow depth
uniform float creaseBrowShade;
varying vec2 vCreaseGrid;
float creaseEye(int k, vec2 p) {
  int n = creaseN[k], o = k * ${CREASE_SAMPLES};
  for (int i = 1; i < ${CREASE_SAMPLES}; i++) {
    if (i >= n) break;
    vec2 a = creaseAt[o + i - 1], b = creaseAt[o + i];
    if ((p.x - a.x) * (p.x - b.x) > 0.0 || a.x == b.x) continue;
    float t = (p.x - a.x) / (b.x - a.x);
    float sa = i == 1 ? 0.0 : creaseS[o + i - 1], sb = i == n - 1 ? 0.0 : creaseS[o + i];
    float s = mix(sa, sb, t);
    if (!(s > 0.0)) return 1.0;
    float row = mix(a.y, b.y, t), brow = mix(creaseBrow[o + i - 1], creaseBrow[o + i], t);
    vec2 d = (b - a) * creaseScale;
    float cs = abs(d.x) / length(d);
    float v = (p.y - row) * creaseScale.y * cs, gap = (row - brow) * creaseScale.y * cs;
    float line = exp(-(v * v) / (creaseP.x * creaseP.x)), sh = 0.0;
    if (v > 0.0) sh = creaseP.w * exp(-v / creaseP.y);
    else if (-v < gap) sh = creaseBrowShade * -v / gap;
    return 1.0 - s * (creaseP.z * line + sh * (1.0 - line));
  }
  return 1.0;
}
void creaseShade(inout vec3 rgb) {
  rgb *= creaseEye(0, vCreaseGrid) * creaseEye(1, vCreaseGrid);
}
`;

export class Crease {
  // c: MeshInit.crease (checked: creaseProblem), welcome: Welcome (the
  // cylinder grid); pos, uv, index: the mesh the page draws (neutral
  // positions, texture coordinates, triangles); tw, th: the texture's size;
  // materials: the skin's, patched (after COEFFS' patch of them).
  constructor(c, welcome, pos, uv, index, tw, th, materials) {
    this.c = c;
    this.base = pos;
    this.cols = welcome.cols;
    this.pitch = welcome.pitchMm;
    this.r0 = c.sC * welcome.cols / (2 * Math.PI);    // s_c = R0 2 pi / cols
    this.eyes = c.eyes.map((e) => {
      const n = e.lid.length / 2, pts = [];
      for (const name of ['lid', 'crease', 'brow']) {
        for (let i = 0; i < n; i++) pts.push([e[name][2 * i], e[name][2 * i + 1]]);
      }
      return { side: e.side || 0, up: [e.upX || 0, e.upY || 0], n, pts, at: pts.map((p) => locate(pos, uv, index, tw, th, p)) };
    });
    this.eyes.sort((a, b) => a.side - b.side);
    this.uniforms = {
      creaseGrid: { value: new THREE.Vector3(welcome.cols, welcome.topYMm, welcome.pitchMm) },
      creaseN: { value: new Int32Array(2) },
      creaseAt: { value: Array.from({ length: 2 * CREASE_SAMPLES }, () => new THREE.Vector2()) },
      creaseBrow: { value: new Float32Array(2 * CREASE_SAMPLES) },
      creaseS: { value: new Float32Array(2 * CREASE_SAMPLES) },
      creaseScale: { value: new THREE.Vector2(c.sC, c.sR) },
      creaseP: { value: new THREE.Vector4(c.lineMm, c.shadowMm, c.creaseDark || 0, c.shadowDark || 0) },
      creaseBrowShade: { value: c.browShade || 0 },
    };
    this.strengths = this.eyes.map((e) => new Float32Array(e.n));
    this.setDisp(() => [0, 0]);
    for (const mt of materials) {
      patchSkin(mt, this.uniforms, 'crease', { ...GRID, fragmentHead: FRAGMENT_HEAD, call: 'creaseShade' });
    }
  }

  // The image domain's displacement (column mm, row mm down) of vertex v
  // from the drawn positions: the turn about the axis times R0, the fall.
  follow(positions) {
    const b = this.base;
    this.setDisp((v) => {
      const i = v * 3;
      let dt = Math.atan2(positions[i], positions[i + 2]) - Math.atan2(b[i], b[i + 2]);
      if (dt > Math.PI) dt -= 2 * Math.PI; else if (dt < -Math.PI) dt += 2 * Math.PI;
      return [dt * this.r0, b[i + 1] - positions[i + 1]];
    });
  }

  // COEFFS on the GPU: the displacement from Psi alpha (coeffs.js' psi,
  // vertex-major, np points) at the few vertices the samples need.
  fromAlpha(psi, np, alpha) {
    this.setDisp((v) => {
      const d = [0, 0];
      if ((v + 1) * np > psi.length) return d;
      for (let i = 0; i < np; i++) {
        const p = psi[v * np + i];
        d[0] += p * alpha[i * 3];
        d[1] += p * alpha[i * 3 + 1];
      }
      return d;
    });
  }

  // Moves each sample and gives it its strength (proto/omote.proto,
  // MeshCrease) from disp(vertex) -> [column mm, row mm].
  setDisp(disp) {
    const c = this.c, u = this.uniforms, sc = c.sC, sr = c.sR, memo = new Map();
    const at = (loc) => {
      const d = [0, 0];
      for (let j = 0; j < loc.v.length; j++) {
        let x = memo.get(loc.v[j]);
        if (!x) memo.set(loc.v[j], (x = disp(loc.v[j])));
        d[0] += loc.w[j] * x[0];
        d[1] += loc.w[j] * x[1];
      }
      return d;
    };
    this.eyes.forEach((e, k) => {
      const o = k * CREASE_SAMPLES, n = e.n;
      for (let i = 0; i < n; i++) {
        const lid = e.pts[i], cr = e.pts[n + i], br = e.pts[2 * n + i];
        const dl = at(e.at[i]), dc = at(e.at[n + i]), db = at(e.at[2 * n + i]);
        const gx = (br[0] - lid[0]) * sc, gy = (br[1] - lid[1]) * sr;
        const g0 = gx * gx + gy * gy, g1 = (gx + db[0] - dl[0]) ** 2 + (gy + db[1] - dl[1]) ** 2;
        const fall = -(db[0] * e.up[0] + db[1] * e.up[1]);
        const s = g1 < g0 ? smooth01((fall - c.fallOnsetMm) / (c.fallFullMm - c.fallOnsetMm)) : 0;
        this.strengths[k][i] = s;
        u.creaseS.value[o + i] = s;
        u.creaseAt.value[o + i].set(cr[0] + dc[0] / sc, cr[1] + dc[1] / sr);
        u.creaseBrow.value[o + i] = br[1] + db[1] / sr;
      }
      // an eye whose brow is not lowered: none, and no loop per fragment
      u.creaseN.value[k] = this.strengths[k].some((s) => s > 0) ? n : 0;
    });
  }

  // For tests: each eye's largest strength, and its moved crease (pixels).
  most() { return this.strengths.map((s) => Math.max(0, ...s)); }
  line(k) {
    const o = k * CREASE_SAMPLES;
    return Array.from({ length: this.eyes[k].n }, (_, i) => [this.uniforms.creaseAt.value[o + i].x, this.uniforms.creaseAt.value[o + i].y]);
  }
}

// Where texture pixel p (column, row) lies on the mesh: the corners of the
// triangle holding it in texture space and their barycentric weights, or
// the nearest vertex (a hole).
function locate(pos, uv, index, tw, th, p) {
  const x = (p[0] + 0.5) / tw, y = (p[1] + 0.5) / th;
  for (let t = 0; t < index.length; t += 3) {
    const a = index[t], b = index[t + 1], c = index[t + 2];
    const ax = uv[a * 2], ay = uv[a * 2 + 1], bx = uv[b * 2], by = uv[b * 2 + 1], cx = uv[c * 2], cy = uv[c * 2 + 1];
    if (x < Math.min(ax, bx, cx) || x > Math.max(ax, bx, cx) || y < Math.min(ay, by, cy) || y > Math.max(ay, by, cy)) continue;
    const det = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay);
    if (!det) continue;
    const wb = ((x - ax) * (cy - ay) - (cx - ax) * (y - ay)) / det;
    const wc = ((bx - ax) * (y - ay) - (x - ax) * (by - ay)) / det;
    const wa = 1 - wb - wc;
    if (wa >= -1e-6 && wb >= -1e-6 && wc >= -1e-6) return { v: [a, b, c], w: [wa, wb, wc] };
  }
  let best = 0, bd = Infinity;
  for (let v = 0; v < uv.length / 2; v++) {
    const d = (uv[v * 2] - x) ** 2 + (uv[v * 2 + 1] - y) ** 2;
    if (d < bd) { bd = d; best = v; }
  }
  return { v: [best], w: [1] };
}
