// The gap a raised upper lip opens, in the mesh modes (MESH, BASIS, COEFFS).
// FRAME (core/warp/raster_holes.c, mouth_pixel) fills the opened mouth with
// the dark cavity only below the neutral slit, where the jaw's opening
// explains it; above it, where the upper lip rose off the closed mouth
// (disgust's AU10, anger's AU9), it shows the upper lip's colour sampled
// LIP_SAMPLE_MM above the slit, darker by up to LIP_SHADE over the
// LIP_SHADE_MM above it, RECESS_MM behind the skin. Here the same is a
// strip of triangles behind the upper lip: its bottom edge on the neutral
// slit (still), its top edge on the upper lip's edge (moving with it), both
// RECESS_MM behind the surface. Where the upper lip rose the strip fills
// the gap; where it came down (surprise, fear) the strip folds behind the
// lip and the skin hides it; below the slit the mesh's inner side stays the
// dark cavity (view.js).
import * as THREE from 'three';
import { coeffsPositions } from '../coeffs.js';
import { outlineNeighbours } from './refine.js';

// core/warp/raster_holes.c's figures
const RECESS_MM = 6, LIP_SAMPLE_MM = [1.5, 2.5, 3.5], LIP_SHADE = 0.35, LIP_SHADE_MM = 4;
const OVERLAP_MM = 3;

// The outline loops of a triangle list: arrays of vertex indices in order.
function outlineLoops(n, index) {
  const nb = outlineNeighbours(n, index);
  const seen = new Set(), loops = [];
  for (const v0 of nb.keys()) {
    if (seen.has(v0)) continue;
    const loop = [];
    for (let v = v0, prev = -1; v !== undefined && !seen.has(v);) {
      seen.add(v);
      loop.push(v);
      const next = nb.get(v).find((w) => w !== prev && !seen.has(w));
      prev = v;
      v = next;
    }
    loops.push(loop);
  }
  return loops;
}

// The mouth's slit among the outline loops: in front (z > 0), 15-120 mm
// wide and at most 10 mm high in the neutral mesh (the lips 1 row apart),
// the widest such. Its two chains between the outermost vertices, upper
// (rows nearer the top) first; null when there is none.
function mouthChains(pos, uv, loops, th) {
  let best = null, width = 0;
  for (const loop of loops) {
    if (loop.length < 6) continue;
    const xs = loop.map((v) => pos[v * 3]), ys = loop.map((v) => pos[v * 3 + 1]);
    const w = Math.max(...xs) - Math.min(...xs), h = Math.max(...ys) - Math.min(...ys);
    if (!loop.every((v) => pos[v * 3 + 2] > 0) || w < 15 || w > 120 || h > 10 || w <= width) continue;
    best = loop;
    width = w;
  }
  if (!best) return null;
  const col = (v) => uv[v * 2];
  let i0 = 0, i1 = 0;
  best.forEach((v, i) => { if (col(v) < col(best[i0])) i0 = i; if (col(v) > col(best[i1])) i1 = i; });
  const n = best.length, a = [], b = [];
  for (let i = i0; ; i = (i + 1) % n) { a.push(best[i]); if (i === i1) break; }
  for (let i = i0; ; i = (i - 1 + n) % n) { b.push(best[i]); if (i === i1) break; }
  const row = (chain) => chain.reduce((s, v) => s + uv[v * 2 + 1], 0) / chain.length;
  return row(a) * th <= row(b) * th ? { upper: a, lower: b } : { upper: b, lower: a };
}

function recessed(out, o, x, y, z) {
  const rho = Math.hypot(x, z), g = rho > RECESS_MM ? (rho - RECESS_MM) / rho : 0;
  out[o] = x * g; out[o + 1] = y; out[o + 2] = z * g;
}

const linear = (b) => new THREE.Color().setRGB(b / 255, 0, 0, THREE.SRGBColorSpace).r;

export class LipGap {
  // base: the neutral positions drawn (after view.js's outline smoothing
  // and refinement), uv, index; m: MeshInit (its texture); pitch: mm per row.
  constructor(base, uv, index, m, pitch) {
    const tw = m.textureWidth, th = m.textureHeight, tex = m.texture;
    const ch = mouthChains(base, uv, outlineLoops(base.length / 3, index), th);
    this.mesh = null;
    if (!ch || !(pitch > 0) || !tex || tex.length !== tw * th * 3) return;
    // per column of the upper chain: its vertex nearest the slit, and the
    // lower chain's vertex there (the nearest column)
    const colOf = (v) => Math.round(uv[v * 2] * tw - 0.5), rowOf = (v) => uv[v * 2 + 1] * th - 0.5;
    const upper = new Map();
    for (const v of ch.upper) if (!upper.has(colOf(v)) || rowOf(v) > rowOf(upper.get(colOf(v)))) upper.set(colOf(v), v);
    const cols = [...upper.keys()].sort((p, q) => p - q);
    if (cols.length < 2) return;
    const lowerAt = (c) => ch.lower.reduce((best, v) => (best < 0 ||
      Math.abs(colOf(v) - c) < Math.abs(colOf(best) - c) ||
      (Math.abs(colOf(v) - c) === Math.abs(colOf(best) - c) && rowOf(v) < rowOf(best)) ? v : best), -1);
    const lin = new Float32Array(256).map((_, b) => linear(b));
    const texel = (c, r, k) => tex[(Math.min(Math.max(r, 0), th - 1) * tw + Math.min(Math.max(c, 0), tw - 1)) * 3 + k];
    const n = cols.length;
    this.top = cols.map((c) => upper.get(c));
    this.bottom = new Float32Array(n * 3);
    this.lip = new Float32Array(n * 3);
    cols.forEach((c, i) => {
      const u = upper.get(c), l = lowerAt(c), s = (rowOf(u) + rowOf(l)) / 2;
      recessed(this.bottom, i * 3, (base[u * 3] + base[l * 3]) / 2, (base[u * 3 + 1] + base[l * 3 + 1]) / 2,
        (base[u * 3 + 2] + base[l * 3 + 2]) / 2);
      // the lip's colour LIP_SAMPLE_MM above the slit, bilinear in rows
      for (const mm of LIP_SAMPLE_MM) {
        const r = s - mm / pitch, r0 = Math.floor(r), f = r - r0;
        for (let k = 0; k < 3; k++) {
          this.lip[i * 3 + k] += ((1 - f) * lin[texel(c, r0, k)] + f * lin[texel(c, r0 + 1, k)]) / LIP_SAMPLE_MM.length;
        }
      }
    });
    // three rows a column: the slit, LIP_SHADE_MM above it (or the top
    // when nearer), the upper lip's edge
    const geo = new THREE.BufferGeometry();
    this.pos = new Float32Array(n * 9);
    this.col = new Float32Array(n * 9);
    geo.setAttribute('position', new THREE.BufferAttribute(this.pos, 3));
    geo.setAttribute('color', new THREE.BufferAttribute(this.col, 3));
    const idx = [];
    for (let i = 0; i + 1 < n; i++) {
      for (let j = 0; j < 2; j++) {
        const a = i * 3 + j, b = (i + 1) * 3 + j;
        idx.push(a, b, b + 1, a, b + 1, a + 1);
      }
    }
    geo.setIndex(idx);
    this.geo = geo;
    this.mesh = new THREE.Mesh(geo, new THREE.MeshLambertMaterial({ vertexColors: true, side: THREE.DoubleSide }));
    this.mesh.frustumCulled = false;
    this.follow(base);
  }

  // COEFFS on the GPU: the upper lip's edge from alpha on the CPU (its few
  // vertices' Psi rows), c as coeffsSetup gave it, base the neutral mesh.
  coeffsSetup(c, base) {
    if (!this.mesh) return;
    const k = this.top.length, psi = new Float32Array(k * c.np), b = new Float32Array(k * 3);
    this.top.forEach((v, i) => {
      psi.set(c.psi.subarray(v * c.np, (v + 1) * c.np), i * c.np);
      b.set(base.subarray(v * 3, v * 3 + 3), i * 3);
    });
    this.sub = { ...c, n: k, psi, base: b, out: new Float32Array(k * 3), at: this.top.map((_, i) => i) };
  }

  coeffs(alpha) {
    const s = this.sub;
    if (!s) return;
    coeffsPositions(s, s.base, alpha, s.out);
    this.place(s.out, s.at);
  }

  // The strip for the positions drawn (MESH, BASIS, COEFFS on the CPU).
  follow(pos) {
    if (this.mesh) this.place(pos, this.top);
  }

  place(pos, at) {
    const P = this.pos, C = this.col, B = this.bottom, L = this.lip;
    const shade = (d) => 1 - LIP_SHADE * Math.max(1 - d / LIP_SHADE_MM, 0);
    at.forEach((v, i) => {
      const o = i * 9;
      recessed(P, o + 6, pos[v * 3], pos[v * 3 + 1], pos[v * 3 + 2]);
      P.set(B.subarray(i * 3, i * 3 + 3), o);
      // how far the lip's edge is above the slit (mm, 0 when below); the
      // top goes OVERLAP_MM further up, behind the lip, so that no ray
      // from a camera below the lip passes over the recessed strip's top
      const d = Math.max(P[o + 7] - P[o + 1], 0);
      P[o + 7] += OVERLAP_MM;
      const h = Math.max(P[o + 7] - P[o + 1], 1e-6), f = Math.min(LIP_SHADE_MM / h, 1);
      for (let k = 0; k < 3; k++) P[o + 3 + k] = P[o + k] + f * (P[o + 6 + k] - P[o + k]);
      const g = [shade(0), shade(Math.min(d, LIP_SHADE_MM)), shade(d + OVERLAP_MM)];
      for (let j = 0; j < 3; j++) for (let k = 0; k < 3; k++) C[o + j * 3 + k] = L[i * 3 + k] * g[j];
    });
    this.geo.attributes.position.needsUpdate = true;
    this.geo.attributes.color.needsUpdate = true;
    this.geo.computeVertexNormals();
  }
}
