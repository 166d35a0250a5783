// Folds and wrinkles for the MESH and BASIS views, computed here from the
// mesh's own deformation (nothing on the wire changes): the skin darkens
// where it is compressed, most along the ridge of the compression (where a
// fold forms), and lightens a little where it is stretched. The same rule
// and defaults as the server's FRAME shading (core/folds.h, core/warp/folds.c),
// per triangle from the principal stretches of its edges, per vertex the
// area-weighted mean; the ridge test compares a vertex with its ring of
// neighbours (about a fold's half width apart on the face of the view mesh).
import * as THREE from 'three';

export const FOLDS_DEFAULTS = { dark: 0.4, line: 0.85, onset: 0.03, full: 0.15, light: 0.05 };

// ?folds=0 turns them off.
export function foldsWanted(search = location.search) {
  return new URLSearchParams(search).get('folds') !== '0';
}

const smooth01 = (x) => { x = x < 0 ? 0 : x > 1 ? 1 : x; return x * x * (3 - 2 * x); };

export class Folds {
  // geometry: an indexed THREE.BufferGeometry whose positions update()
  // reads; neutral: its neutral positions (Float32Array, borrowed);
  // material: made to multiply its colour by the shade.
  constructor(geometry, neutral, material, params = FOLDS_DEFAULTS) {
    this.geo = geometry;
    this.p = { ...FOLDS_DEFAULTS, ...params };
    const idx = geometry.index.array, nv = neutral.length / 3, nt = idx.length / 3;
    this.idx = idx;
    this.ginv = new Float32Array(nt * 3);   // inverse neutral metric of edges (ab, ac)
    this.area = new Float32Array(nt);
    this.comp = new Float32Array(nv);
    this.stretch = new Float32Array(nv);
    this.weight = new Float32Array(nv);
    this.shade = new Float32Array(nv * 3).fill(1);
    for (let t = 0; t < nt; t++) {
      const g = this.metric(neutral, t);
      const det = g[0] * g[2] - g[1] * g[1];
      if (!(det > 1e-12 * (g[0] + g[2]) ** 2)) continue;   // degenerate: no strain
      this.ginv[t * 3] = g[2] / det;
      this.ginv[t * 3 + 1] = -g[1] / det;
      this.ginv[t * 3 + 2] = g[0] / det;
      this.area[t] = Math.sqrt(det) / 2;
      for (let k = 0; k < 3; k++) this.weight[idx[t * 3 + k]] += this.area[t];
    }
    // each vertex's ring: the other corners of its triangles (CSR)
    const ring = Array.from({ length: nv }, () => new Set());
    for (let t = 0; t < nt; t++)
      for (let k = 0; k < 3; k++)
        for (let j = 1; j < 3; j++) ring[idx[t * 3 + k]].add(idx[t * 3 + (k + j) % 3]);
    this.ringAt = new Uint32Array(nv + 1);
    for (let v = 0; v < nv; v++) this.ringAt[v + 1] = this.ringAt[v] + ring[v].size;
    this.ring = new Uint32Array(this.ringAt[nv]);
    ring.forEach((s, v) => { let i = this.ringAt[v]; for (const u of s) this.ring[i++] = u; });
    geometry.setAttribute('color', new THREE.BufferAttribute(this.shade, 3));
    material.vertexColors = true;
    material.needsUpdate = true;
  }

  // Metric (ab.ab, ab.ac, ac.ac) of triangle t's edges in positions pos.
  metric(pos, t) {
    const i = this.idx, a = i[t * 3] * 3, b = i[t * 3 + 1] * 3, c = i[t * 3 + 2] * 3;
    let uu = 0, uv = 0, vv = 0;
    for (let k = 0; k < 3; k++) {
      const u = pos[b + k] - pos[a + k], v = pos[c + k] - pos[a + k];
      uu += u * u; uv += u * v; vv += v * v;
    }
    return [uu, uv, vv];
  }

  // Recomputes the shade from the geometry's current positions.
  update() {
    const pos = this.geo.attributes.position.array, idx = this.idx, p = this.p;
    const comp = this.comp.fill(0), stretch = this.stretch.fill(0);
    for (let t = 0; t < this.area.length; t++) {
      const w = this.area[t];
      if (!w) continue;
      const gi = this.ginv.subarray(t * 3, t * 3 + 3), g = this.metric(pos, t);
      // M = G^-1 g: its eigenvalues are the squared principal stretches
      const m0 = gi[0] * g[0] + gi[1] * g[1], m1 = gi[0] * g[1] + gi[1] * g[2];
      const m2 = gi[1] * g[0] + gi[2] * g[1], m3 = gi[1] * g[1] + gi[2] * g[2];
      const tr = m0 + m3, det = m0 * m3 - m1 * m2;
      const disc = Math.sqrt(Math.max(0, tr * tr / 4 - det));
      const c = 1 - Math.sqrt(Math.max(0, tr / 2 - disc));
      const e = Math.sqrt(Math.max(0, tr / 2 + disc)) - 1;
      for (let k = 0; k < 3; k++) {
        const v = idx[t * 3 + k];
        comp[v] += w * c;
        stretch[v] += w * e;
      }
    }
    for (let v = 0; v < comp.length; v++)
      if (this.weight[v]) { comp[v] /= this.weight[v]; stretch[v] /= this.weight[v]; }
    const span = p.full - p.onset, shade = this.shade;
    for (let v = 0; v < comp.length; v++) {
      const c = comp[v], e = stretch[v];
      let s = 1;
      if (c > p.onset) {
        let side = 0;
        const r0 = this.ringAt[v], r1 = this.ringAt[v + 1];
        for (let i = r0; i < r1; i++) side += comp[this.ring[i]];
        side = r1 > r0 ? side / (r1 - r0) : c;
        const ridge = smooth01((c - side) / (0.15 * c));
        s = 1 - p.dark * smooth01((c - p.onset) / span) * ((1 - p.line) + p.line * ridge);
      } else if (e > p.onset) {
        s = 1 + p.light * smooth01((e - p.onset) / span);
      }
      shade[v * 3] = shade[v * 3 + 1] = shade[v * 3 + 2] = s;
    }
    this.geo.attributes.color.needsUpdate = true;
  }
}
