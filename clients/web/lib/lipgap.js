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
//
// The slit and the lip's colours are the server's (MeshInit.slit: the
// neutral slit's row and FRAME's lip colour at each texture column, and
// FRAME's shade and depth); the upper lip's edge is the mesh outline's
// vertex just above that row at each column, the lower lip's just below.
// A server without MeshInit.slit (older), or ?slit=0: the slit is guessed
// from the mesh outline (mouthChains' sizes) and the colour sampled from
// the texture, as before.
//
// The upper teeth (issue 20; FRAME's core/warp/teeth.c): where the upper
// lip rose TEETH.partMm or more off the slit, the strip shows the upper
// row of teeth instead of the lip: fixed to the skull, their edge
// TEETH.edgeMm under the neutral slit (the strip goes down to it, behind
// the lower lip, so an opening jaw uncovers it), crowns TEETH.crownMm tall
// (so up to crownMm - edgeMm above the slit; past it the lip's colour
// again), ivory in the lip's shadow over TEETH.lipShadowMm under its edge
// and darker toward the corners. The lips' parting is the upper lip's rise
// plus the lower lip's drop (its vertex at each column; COEFFS computes
// both from alpha). TEETH mirrors teeth.c's #defines (a mirror, not a wire
// field: web-teeth compares the two).
//
// The lower teeth ride the jaw: with MeshInit.chin (the chin tip's drop
// at weight 1 of each expression: its target is linear in the weights)
// the tip's drop this frame is jaw = max(sum w_k drop_k, 0) for the
// weights shown (every mesh mode has them; view.js sets this.weights),
// exactly FRAME's, and a second strip under the slit shows the lower row
// as teeth.c does (down from the slit's point toward the lower lip's
// edge, both recessed): its edge edgeMm - overbiteMm + jaw under the slit
// (hidden behind the upper row until the jaw drops), the cavity's colour
// between the two
// rows, crowns crownMm tall, lowerShade darker, in the lower lip's shadow
// over lipShadowMm above its edge. The lower row is FRAME's pixels: the
// rows of its grid (Welcome's topYMm, pitchMm) whose centres lie between
// that edge and the lower lip's, colours linear between the centres as
// FRAME's picture is filtered (the cavity's row above, the lower lip's
// colour below), on the neutral surface RECESS_MM behind (FRAME's range
// there, not the moved lip's: 10 mm nearer in surprise), and the lower
// lip's edge and the lips' parting are those of FRAME's polygon of the
// slit points (straight between the slit's vertices, found in
// MeshSlit.rows: slitKnots). Without MeshInit.chin (an older server) the
// lower strip is the cavity's colour. Not drawn: the one-pixel lines
// between the front teeth.
import * as THREE from 'three';
import { coeffsPositions } from '../coeffs.js';
import { outlineNeighbours } from './refine.js';

// core/warp/raster_holes.c's figures (MeshInit.slit sends them)
const RECESS_MM = 6, LIP_SAMPLE_MM = [1.5, 2.5, 3.5], LIP_SHADE = 0.35, LIP_SHADE_MM = 4;
const CAVITY_RGB = [0.035, 0.008, 0.006];
const OVERLAP_MM = 3;
// how far under the slit the lower row can reach (a jaw's drop and a crown)
const UNDER_MM = 40;
// core/teeth.h's OM_TEETH_* (OM_TEETH_RGB: linear) and core/warp/teeth.c's
// TEETH_PART_MM, TEETH_LIP_SHADOW_MM, compared with them by
// tests/browser/teeth.test.mjs
export const TEETH = {
  edgeMm: 1.5, overbiteMm: 2.0, crownMm: 8.0, partMm: 1.0, lipShadowMm: 1.5,
  lowerShade: 0.75, cornerIn: 0.35, cornerDark: 0.15, rgb: [0.70, 0.64, 0.50],
  gapDark: 0.3,   // the lines between teeth: not drawn here (see above)
};
const smooth01 = (x) => { x = Math.min(Math.max(x, 0), 1); return x * x * (3 - 2 * x); };
// rows a column: the upper teeth's edge (edgeMm under the slit), the slit,
// two along the teeth, the teeth's top twice (the tooth's colour, then the
// lip's), the upper lip's edge + OVERLAP_MM
const ROWS = 6;
// and under the slit, the lower row: the upper teeth's edge and the
// cavity's last (the cavity's colour), the lower teeth's first, the lower
// lip's shadow's start, their last (the tooth's colour; FRAME's pixel
// centres, or their edges without the grid), the row after and the
// strip's end (the lower lip's colour, or the cavity's without the grid)
const LROWS = 7, R_ALL = ROWS + LROWS;
// MeshInit.chin's largest drop a weight (envelope.h's OM_PROTO_CHIN_DROP_MM)
const CHIN_DROP_MM = 100;
// the lips' outline vertices at most this many rows from the server's slit
const NEAR_ROWS = 3;

// The slit polyline's vertices (teeth.c's SLIT_VERTS: the two corners and
// the four lips' midpoints) in MeshSlit.rows (FRAME's om_warp_slit_row at
// each column: linear between them), as offsets from its first column:
// the ends, and between them where two straight runs of two columns or
// more meet. null unless there are four such (collinear points, or two
// within three columns: then the mesh's own lips, as before).
export function slitKnots(rows, eps = 1e-3) {
  const n = rows.length, runs = [];
  for (let j = 0; j + 1 < n;) {
    const m = rows[j + 1] - rows[j];
    let e = j + 1;
    while (e + 1 < n && Math.abs(rows[e + 1] - rows[e] - m) < eps) e++;
    if (e - j >= 2) runs.push({ a: j, m });
    j = e;
  }
  const knots = [0];
  for (let k = 0; k + 1 < runs.length; k++) {
    const L = runs[k], R = runs[k + 1];
    if (Math.abs(L.m - R.m) < eps) return null;
    knots.push((rows[R.a] - R.m * R.a - rows[L.a] + L.m * L.a) / (L.m - R.m));
  }
  knots.push(n - 1);
  return knots.length === 6 ? knots : null;
}

export function slitWanted(search = location.search) {
  return new URLSearchParams(search).get('slit') !== '0';
}

// MeshInit.chin's problem ('' when none; envelope.c's check_chin): the
// pixel inside the tw x th texture, six finite drops within 100 mm.
export function chinProblem(c, tw, th) {
  const col = c.column || 0, row = c.row || 0, d = c.dropMm || [];
  if (!(col >= 0 && col < tw && row >= 0 && row < th)) return `MeshInit.chin: pixel (${col}, ${row}) outside the ${tw}x${th} texture`;
  if (d.length !== 6) return `MeshInit.chin: ${d.length} drops, expected 6`;
  for (let k = 0; k < 6; k++) {
    if (!(Math.abs(d[k]) <= CHIN_DROP_MM)) return `MeshInit.chin: drop ${k} is ${d[k]} mm, expected within ${CHIN_DROP_MM}`;
  }
  return '';
}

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

// The columns of the strip from the server's slit (MeshInit.slit): at each
// texture column, the outline's front vertex nearest above the slit's row
// (u) and nearest below it (l), both within NEAR_ROWS; the slit's row s
// and the server's lip colour (none where FRAME shows the cavity).
function fromSlit(pos, index, colOf, rowOf, sl) {
  const near = new Map();
  for (const v of outlineNeighbours(pos.length / 3, index).keys()) {
    if (!(pos[v * 3 + 2] > 0)) continue;
    const k = colOf(v) - sl.firstColumn;
    if (k < 0 || k >= sl.rows.length) continue;
    const d = rowOf(v) - sl.rows[k];
    if (Math.abs(d) > NEAR_ROWS) continue;
    const e = near.get(k) || { u: -1, du: -Infinity, l: -1, dl: Infinity };
    if (d < 0 && d > e.du) { e.u = v; e.du = d; }
    if (d >= 0 && d < e.dl) { e.l = v; e.dl = d; }
    near.set(k, e);
  }
  const out = [];
  for (const k of [...near.keys()].sort((p, q) => p - q)) {
    const e = near.get(k);
    if (e.u < 0 || e.l < 0) continue;
    const rgb = sl.lipRgb.slice(k * 3, k * 3 + 3);
    out.push({ c: sl.firstColumn + k, s: sl.rows[k], u: e.u, l: e.l, rgb: rgb[0] >= 0 ? rgb : CAVITY_RGB });
  }
  return out;
}

// An older server's: the mouth's chains among the outline loops
// (mouthChains); per column of the upper chain its vertex nearest the
// slit, the lower chain's vertex there (the nearest column), the slit
// halfway between them; the colour from the texture (rgb null).
function fromOutline(pos, uv, index, th, colOf, rowOf) {
  const ch = mouthChains(pos, uv, outlineLoops(pos.length / 3, index), th);
  if (!ch) return null;
  const upper = new Map();
  for (const v of ch.upper) if (!upper.has(colOf(v)) || rowOf(v) > rowOf(upper.get(colOf(v)))) upper.set(colOf(v), v);
  const lowerAt = (c) => ch.lower.reduce((best, v) => (best < 0 ||
    Math.abs(colOf(v) - c) < Math.abs(colOf(best) - c) ||
    (Math.abs(colOf(v) - c) === Math.abs(colOf(best) - c) && rowOf(v) < rowOf(best)) ? v : best), -1);
  return [...upper.keys()].sort((p, q) => p - q).map((c) => {
    const u = upper.get(c), l = lowerAt(c);
    return { c, s: (rowOf(u) + rowOf(l)) / 2, u, l, rgb: null };
  });
}

// The neutral surface (base, uv, index: the mesh drawn) at texture pixel
// (column cs[i], row floor(ss[i]) + k) for k = 0 .. rows - 1, each column's
// rows * 3 values, recessed by mm (FRAME draws the mouth's inside on the
// neutral range there, raster_holes.c); a pixel no triangle covers (the
// slit's gap) takes its column's nearest; null when a column has none.
function neutralUnder(base, uv, index, tw, th, cs, ss, rows, mm) {
  const c0 = cs[0] - 1, c1 = cs[cs.length - 1] + 1, r0 = Math.floor(Math.min(...ss)) - 1, r1 = Math.ceil(Math.max(...ss)) + rows + 1;
  const U = (v) => uv[v * 2] * tw - 0.5, V = (v) => uv[v * 2 + 1] * th - 0.5, tris = [];
  for (let t = 0; t < index.length; t += 3) {
    const a = index[t], b = index[t + 1], c = index[t + 2];
    if (Math.max(U(a), U(b), U(c)) < c0 || Math.min(U(a), U(b), U(c)) > c1 ||
        Math.max(V(a), V(b), V(c)) < r0 || Math.min(V(a), V(b), V(c)) > r1) continue;
    if (!(base[a * 3 + 2] > 0 && base[b * 3 + 2] > 0 && base[c * 3 + 2] > 0)) continue;
    tris.push([a, b, c]);
  }
  const out = [];
  for (let i = 0; i < cs.length; i++) {
    const col = new Float32Array(rows * 3).fill(NaN), rb = Math.floor(ss[i]), x = cs[i];
    const here = tris.filter(([a, b, c]) => Math.min(U(a), U(b), U(c)) <= x && Math.max(U(a), U(b), U(c)) >= x);
    for (let k = 0; k < rows; k++) {
      const y = rb + k;
      for (const [a, b, c] of here) {
        const ax = U(a), ay = V(a), d = (U(b) - ax) * (V(c) - ay) - (U(c) - ax) * (V(b) - ay);
        if (d === 0) continue;
        const l1 = ((x - ax) * (V(c) - ay) - (U(c) - ax) * (y - ay)) / d, l2 = ((U(b) - ax) * (y - ay) - (x - ax) * (V(b) - ay)) / d;
        if (l1 < -1e-6 || l2 < -1e-6 || l1 + l2 > 1 + 1e-6) continue;
        const p = [0, 1, 2].map((j) => base[a * 3 + j] + l1 * (base[b * 3 + j] - base[a * 3 + j]) + l2 * (base[c * 3 + j] - base[a * 3 + j]));
        recessed(col, k * 3, p[0], p[1], p[2], mm);
        break;
      }
    }
    for (let k = 0, last = -1; k < rows; k++) if (!Number.isNaN(col[k * 3])) last = k; else if (last >= 0) col.copyWithin(k * 3, last * 3, last * 3 + 3);
    for (let k = rows - 1, next = -1; k >= 0; k--) if (!Number.isNaN(col[k * 3])) next = k; else if (next >= 0) col.copyWithin(k * 3, next * 3, next * 3 + 3);
    if (Number.isNaN(col[0])) return null;
    out.push(col);
  }
  return out;
}

function recessed(out, o, x, y, z, mm = RECESS_MM) {
  const rho = Math.hypot(x, z), g = rho > mm ? (rho - mm) / rho : 0;
  out[o] = x * g; out[o + 1] = y; out[o + 2] = z * g;
}

const linear = (b) => new THREE.Color().setRGB(b / 255, 0, 0, THREE.SRGBColorSpace).r;

export class LipGap {
  // base: the neutral positions drawn (after view.js's outline smoothing
  // and refinement), uv, index; m: MeshInit (its texture); pitch: mm per
  // row; chin: MeshInit.chin, checked (chinProblem), or null; topY: the
  // y (mm) of the grid's row 0 (Welcome.topYMm), or null.
  constructor(base, uv, index, m, pitch, useSlit = true, chin = null, topY = null) {
    const tw = m.textureWidth, th = m.textureHeight, tex = m.texture;
    this.mesh = null;
    this.source = null;
    if (!(pitch > 0) || !tex || tex.length !== tw * th * 3) return;
    const colOf = (v) => Math.round(uv[v * 2] * tw - 0.5), rowOf = (v) => uv[v * 2 + 1] * th - 0.5;
    const sl = useSlit && m.slit && m.slit.rows && m.slit.rows.length >= 2 ? m.slit : null;
    const at = sl ? fromSlit(base, index, colOf, rowOf, sl) : fromOutline(base, uv, index, th, colOf, rowOf);
    if (!at || at.length < 2) return;
    this.source = sl ? 'server' : 'outline';
    this.server = sl && { firstColumn: sl.firstColumn, rows: Array.from(sl.rows), lipRgb: Array.from(sl.lipRgb) };
    this.shade = sl ? sl.lipShade : LIP_SHADE;
    this.shadeMm = sl && sl.lipShadeMm > 0 ? sl.lipShadeMm : LIP_SHADE_MM;
    this.recess = sl ? sl.recessMm : RECESS_MM;
    const n = at.length;
    this.columns = at.map((e) => e.c);
    this.slitRows = at.map((e) => e.s);
    this.top = at.map((e) => e.u);
    // the lower lip's vertex at each column and its neutral height: how
    // far it dropped counts in the lips' parting, as FRAME's does
    this.low = at.map((e) => e.l);
    this.lowY = this.low.map((v) => base[v * 3 + 1]);
    this.upY = this.top.map((v) => base[v * 3 + 1]);
    // FRAME's opened mouth is the polygon of the lips' points at the
    // slit's vertices (raster_holes.c's mouth_polygon), straight between
    // them: the strip's columns of those vertices (i, f: between columns
    // i and i + 1), from the server's slit (slitKnots), or null
    const kn = sl && slitKnots(sl.rows);
    this.knots = kn && kn.map((x) => {
      const c = sl.firstColumn + x, cs = this.columns;
      let i = 0;
      while (i + 2 < n && cs[i + 1] < c) i++;
      return { i, f: Math.min(Math.max((c - cs[i]) / (cs[i + 1] - cs[i]), 0), 1), c };
    });
    this.poly = { lower: new Float32Array(n), parted: new Float32Array(n) };
    // FRAME's grid rows (y = topY - row pitch): its lower row is whole
    // pixels, rows whose centres lie between the lower teeth's edge and
    // the lower lip's (null: the lips' own heights, unsnapped)
    this.grid = this.knots && Number.isFinite(topY) ? { topY, pitch } : null;
    // and draws them on the neutral surface's range there, recess behind
    this.under = this.grid && neutralUnder(base, uv, index, tw, th, this.columns, this.slitRows,
      Math.ceil(UNDER_MM / pitch) + 2, this.recess);
    this.bottom = new Float32Array(n * 3);
    this.lip = new Float32Array(n * 3);
    const lin = new Float32Array(256).map((_, b) => linear(b));
    const texel = (c, r, k) => tex[(Math.min(Math.max(r, 0), th - 1) * tw + Math.min(Math.max(c, 0), tw - 1)) * 3 + k];
    at.forEach((e, i) => {
      // the slit's point between the upper and the lower lip's vertex
      const dr = rowOf(e.l) - rowOf(e.u), t = dr > 0 ? Math.min(Math.max((e.s - rowOf(e.u)) / dr, 0), 1) : 0.5;
      const p = [0, 1, 2].map((k) => base[e.u * 3 + k] + t * (base[e.l * 3 + k] - base[e.u * 3 + k]));
      recessed(this.bottom, i * 3, p[0], p[1], p[2], this.recess);
      if (e.rgb) {
        this.lip.set(e.rgb, i * 3);
        return;
      }
      // the lip's colour LIP_SAMPLE_MM above the slit, bilinear in rows
      for (const mm of LIP_SAMPLE_MM) {
        const r = e.s - mm / pitch, r0 = Math.floor(r), f = r - r0;
        for (let k = 0; k < 3; k++) {
          this.lip[i * 3 + k] += ((1 - f) * lin[texel(e.c, r0, k)] + f * lin[texel(e.c, r0 + 1, k)]) / LIP_SAMPLE_MM.length;
        }
      }
    });
    // the lower lip's colour just under the slit (what FRAME shows past
    // its lower row's last pixel: the lower lip moved there)
    this.lipLow = new Float32Array(n * 3);
    at.forEach((e, i) => {
      for (let k = 0; k < 3; k++) this.lipLow[i * 3 + k] = lin[texel(e.c, Math.ceil(e.s) + 1, k)];
    });
    // the arch's turn (teeth.c tooth_shade): full light inside cornerIn of
    // the slit's half width, cornerDark of it left at the corners
    const c0 = this.columns[0], c1 = this.columns[n - 1], mid = (c0 + c1) / 2, half = Math.abs(c1 - c0) / 2;
    this.arch = this.columns.map((c) => {
      const u = half > 0 ? Math.abs(c - mid) / half : 1;
      return 1 - (1 - TEETH.cornerDark) * smooth01((u - TEETH.cornerIn) / (1 - TEETH.cornerIn));
    });
    this.teethShown = new Uint8Array(n);
    this.lowerShown = new Uint8Array(n);
    // the chin tip (MeshInit.chin): its drop at weight 1 of each expression
    this.chin = chin && { column: chin.column || 0, row: chin.row || 0, drop: Array.from(chin.dropMm) };
    this.weights = null;
    this.jaw = 0;
    // R_ALL rows a column (place): ROWS up, LROWS down
    const geo = new THREE.BufferGeometry();
    this.pos = new Float32Array(n * R_ALL * 3);
    this.col = new Float32Array(n * R_ALL * 3);
    geo.setAttribute('position', new THREE.BufferAttribute(this.pos, 3));
    geo.setAttribute('color', new THREE.BufferAttribute(this.col, 3));
    const idx = [];
    for (let i = 0; i + 1 < n; i++) {
      for (const [j0, j1] of [[0, ROWS], [ROWS, R_ALL]]) {
        for (let j = j0; j + 1 < j1; j++) {
          const a = i * R_ALL + j, b = (i + 1) * R_ALL + j;
          idx.push(a, b, b + 1, a, b + 1, a + 1);
        }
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
    const v2 = [...this.top, ...this.low], k = v2.length, psi = new Float32Array(k * c.np), b = new Float32Array(k * 3);
    v2.forEach((v, i) => {
      psi.set(c.psi.subarray(v * c.np, (v + 1) * c.np), i * c.np);
      b.set(base.subarray(v * 3, v * 3 + 3), i * 3);
    });
    this.sub = { ...c, n: k, psi, base: b, out: new Float32Array(k * 3), at: this.top.map((_, i) => i),
      low: this.low.map((_, i) => this.top.length + i) };
  }

  coeffs(alpha) {
    const s = this.sub;
    if (!s) return;
    coeffsPositions(s, s.base, alpha, s.out);
    this.place(s.out, s.at, s.low);
  }

  // The strip for the positions drawn (MESH, BASIS, COEFFS on the CPU).
  follow(pos) {
    if (this.mesh) this.place(pos, this.top, this.low);
  }

  // FRAME's opened mouth this frame from the lips' vertices at the slit's
  // vertices (this.knots), linear in the column between them: the lower
  // lip's edge (y) FRAME's lower row stops at, and the lips' parting (mm)
  // teeth.c's parted[] (the corners 0: both lips meet there). null
  // without the knots.
  polygon(pos, at, low) {
    const K = this.knots, P = this.poly, cs = this.columns;
    if (!K) return null;
    const at2 = (idx, y0, { i, f }) => {
      const a = pos[idx[i] * 3 + 1], b = pos[idx[i + 1] * 3 + 1];
      return { y: a + f * (b - a), rest: y0 ? y0[i] + f * (y0[i + 1] - y0[i]) : 0 };
    };
    const v = K.map((k, j) => {
      const u = at2(at, this.upY, k), l = at2(low, this.lowY, k);
      return j === 0 || j === K.length - 1 ? { lo: (u.y + l.y) / 2, parted: 0 } :
        { lo: l.y, parted: (u.y - u.rest) + (l.rest - l.y) };
    });
    for (let i = 0, j = 0; i < cs.length; i++) {
      while (j + 2 < K.length && cs[i] > K[j + 1].c) j++;
      const f = Math.min(Math.max((cs[i] - K[j].c) / (K[j + 1].c - K[j].c), 0), 1);
      P.lower[i] = v[j].lo + f * (v[j + 1].lo - v[j].lo);
      P.parted[i] = v[j].parted + f * (v[j + 1].parted - v[j].parted);
    }
    return P;
  }

  // pos: positions; at, low: where in them the upper lip's vertex and the
  // lower lip's are
  place(pos, at, low) {
    const P = this.pos, C = this.col, B = this.bottom, L = this.lip, SM = this.shadeMm, R3 = R_ALL * 3;
    // the chin tip's drop, mm (teeth.c's jaw_mm)
    const w = this.weights;
    this.jaw = this.chin && w ? Math.max(this.chin.drop.reduce((j, d, k) => j + (w[k] || 0) * d, 0), 0) : 0;
    const lowerEdge = TEETH.edgeMm - TEETH.overbiteMm + this.jaw, t0 = Math.max(lowerEdge, TEETH.edgeMm);
    const crownBot = lowerEdge + TEETH.crownMm;
    const shade = (d) => 1 - this.shade * Math.max(1 - d / SM, 0);
    const top = [0, 0, 0], crownTop = TEETH.crownMm - TEETH.edgeMm;
    const poly = this.polygon(pos, at, low);
    at.forEach((v, i) => {
      const o = i * R3;
      recessed(top, 0, pos[v * 3], pos[v * 3 + 1], pos[v * 3 + 2], this.recess);
      // how far the lip's edge is above the slit (mm, 0 when below); the
      // top goes OVERLAP_MM further up, behind the lip, so that no ray
      // from a camera below the lip passes over the recessed strip's top
      const d = Math.max(top[1] - B[i * 3 + 1], 0);
      top[1] += OVERLAP_MM;
      const h = Math.max(top[1] - B[i * 3 + 1], 1e-6);
      // the lips' parting: the upper lip's rise and the lower lip's drop
      const drop = Math.max(this.lowY[i] - pos[low[i] * 3 + 1], 0);
      const teeth = d + drop >= TEETH.partMm, t2 = Math.min(d, crownTop);
      this.teethShown[i] = teeth ? 1 : 0;
      const hs = teeth ? [-TEETH.edgeMm, 0, Math.min(Math.max(d - TEETH.lipShadowMm, 0), crownTop), t2, t2, d + OVERLAP_MM] :
        [-TEETH.edgeMm, 0, d / 3, 2 * d / 3, d, d + OVERLAP_MM];
      const tooth = (y) => this.arch[i] * (0.45 + 0.55 * smooth01((d - y) / TEETH.lipShadowMm));
      hs.forEach((y, j) => {
        // under the slit straight down (the upper teeth are the skull's),
        // above it toward the upper lip's edge
        const f = Math.min(Math.max(y, 0) / h, 1);
        for (let k = 0; k < 3; k++) P[o + j * 3 + k] = B[i * 3 + k] + f * (top[k] - B[i * 3 + k]);
        P[o + j * 3 + 1] += Math.min(y, 0);
        const isTooth = teeth && (j < 4 || d <= crownTop);
        const g = isTooth ? tooth(Math.min(y, d)) : shade(Math.max(y, 0));
        const rgb = isTooth ? TEETH.rgb : j === 0 ? CAVITY_RGB : L.subarray(i * 3, i * 3 + 3);
        for (let k = 0; k < 3; k++) C[o + j * 3 + k] = rgb[k] * (j === 0 && !isTooth ? 1 : g);
      });
      // the lower row (mm under the slit, y0 the slit's y: on FRAME's grid
      // when there is one): ul the lower lip's edge, pl FRAME's (its
      // polygon's: the teeth stop there, in its shadow)
      const G = this.grid, s = this.slitRows[i], y0 = G ? G.topY - s * G.pitch : B[i * 3 + 1];
      const ul = y0 - pos[low[i] * 3 + 1];
      const pl = poly ? y0 - poly.lower[i] : ul;
      const lower = (poly ? poly.parted[i] >= TEETH.partMm : teeth) && !!this.chin && crownBot > t0;
      // the teeth from ta to tb: with the grid FRAME's pixels, the rows
      // from the first whose centre is t0 or more under the slit to the
      // last above both lips' edges and the crowns' bottom, each a row tall
      // (FRAME's picture filtered linearly between pixel centres: the
      // cavity's row above, the lip's below, ya and yb)
      let ta = t0, tb = Math.max(Math.min(ul, pl, crownBot), t0), ya = ta, yb = tb, some = tb > ta;
      if (G) {
        const ra = Math.ceil(s + t0 / G.pitch - 1e-6), rb = Math.ceil(s + tb / G.pitch - 1e-6) - 1;
        some = rb >= ra;
        ta = tb = ya = yb = t0;
        if (some) {
          ta = (ra - s) * G.pitch; tb = (rb - s) * G.pitch;
          ya = Math.max(ta - G.pitch, TEETH.edgeMm); yb = tb + G.pitch;
        }
      }
      this.lowerShown[i] = lower && some ? 1 : 0;
      // the strip ends OVERLAP_MM behind the lower lip (below it the
      // crowns are hidden, and a strip further down would stand out of the
      // receding skin at the mouth's corners)
      // (the rows of a column with teeth, but its end, on the neutral
      // surface: a lip that moved back can stand behind it, so the rest
      // stays between the slit and the lower lip's edge)
      const U = lower && some && this.under && this.under[i];
      const bot = Math.max(Math.min(crownBot, ul + OVERLAP_MM), yb);
      const clampY = (y) => Math.min(Math.max(y, ta), tb);
      const ls = [TEETH.edgeMm, ya, ta, clampY(pl - TEETH.lipShadowMm), tb, yb, bot];
      const past = G ? this.lipLow.subarray(i * 3, i * 3 + 3) : CAVITY_RGB;
      // across, from the slit's point toward the lower lip's edge (both
      // recessed), so that a lip that dropped back still hides the strip
      recessed(top, 0, pos[low[i] * 3], pos[low[i] * 3 + 1], pos[low[i] * 3 + 2], this.recess);
      ls.forEach((y, j) => {
        const q = o + (ROWS + j) * 3, f = ul > 1e-6 ? Math.min(Math.max(y / ul, 0), 1) : 1;
        if (U && j < LROWS - 1) {
          const k = Math.min(Math.max(s + y / this.grid.pitch - Math.floor(s), 0), U.length / 3 - 1.001), k0 = Math.floor(k), g = k - k0;
          P[q] = U[k0 * 3] + g * (U[k0 * 3 + 3] - U[k0 * 3]); P[q + 2] = U[k0 * 3 + 2] + g * (U[k0 * 3 + 5] - U[k0 * 3 + 2]);
        } else {
          P[q] = B[i * 3] + f * (top[0] - B[i * 3]); P[q + 2] = B[i * 3 + 2] + f * (top[2] - B[i * 3 + 2]);
        }
        P[q + 1] = y0 - y;
        const g = TEETH.lowerShade * this.arch[i] * (0.45 + 0.55 * smooth01((pl - y) / TEETH.lipShadowMm));
        for (let k = 0; k < 3; k++) C[q + k] = lower && j >= 2 && j <= 4 ? TEETH.rgb[k] * g : j >= 5 && lower ? past[k] : CAVITY_RGB[k];
      });
    });
    this.geo.attributes.position.needsUpdate = true;
    this.geo.attributes.color.needsUpdate = true;
    this.geo.computeVertexNormals();
  }
}
