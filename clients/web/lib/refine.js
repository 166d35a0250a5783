// The view mesh's coarse parts, refined in the page: the server's view
// mesh keeps the face's step only in the face and beside the ears, and
// seen from the front the shoulders, the top of the head and the ears'
// tops are outlines across its coarse triangles: polygons. refineMesh
// splits every curved edge longer than `maxLen` at a curved midpoint (the cubic
// Hermite curve between its ends, tangent to both ends' surfaces: the
// midpoint of the chord moved by ((d.nb) nb - (d.na) na) / 8 for d = b - a),
// a triangle into 2, 3 or 4 by how many of its edges split (every edge
// split once for all the triangles beside it: no T-junctions, orientation
// kept), in `rounds` rounds. The face (short edges) stays as it came.
// Every new vertex is the mean of two parents (`parents`, in order: a
// parent may be an earlier new vertex), which is how the page carries
// what comes per vertex (displacements, BASIS fields, COEFFS' Psi rows)
// onto it: extend() and spread().

// Area-weighted vertex normals of (pos, idx) into `out` (a new
// Float64Array if not given); weld: pairs (copy, original) of vertices at
// one place (the texture seam's, seamSplit), whose normals are the sum
// over both's triangles, as if they were one vertex.
export function vertexNormals(pos, idx, weld = null, out = null) {
  const n = new Float64Array(pos.length);
  for (let t = 0; t < idx.length; t += 3) {
    const a = idx[t] * 3, b = idx[t + 1] * 3, c = idx[t + 2] * 3;
    const ux = pos[b] - pos[a], uy = pos[b + 1] - pos[a + 1], uz = pos[b + 2] - pos[a + 2];
    const vx = pos[c] - pos[a], vy = pos[c + 1] - pos[a + 1], vz = pos[c + 2] - pos[a + 2];
    const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    for (const v of [a, b, c]) { n[v] += nx; n[v + 1] += ny; n[v + 2] += nz; }
  }
  if (weld) {
    for (let j = 0; j < weld.length; j += 2) {
      const d = weld[j] * 3, o = weld[j + 1] * 3;
      for (let k = 0; k < 3; k++) n[o + k] = n[d + k] = n[o + k] + n[d + k];
    }
  }
  out = out || n;
  for (let v = 0; v < n.length; v += 3) {
    const l = Math.hypot(n[v], n[v + 1], n[v + 2]) || 1;
    out[v] = n[v] / l; out[v + 1] = n[v + 1] / l; out[v + 2] = n[v + 2] / l;
  }
  return out;
}
const normals = (pos, idx) => vertexNormals(pos, idx);

// The outline of (n vertices, idx): each vertex on an edge of one triangle
// only, with its neighbours along such edges (a Map, vertex -> array).
export function outlineNeighbours(n, idx) {
  const edges = new Map();
  for (let t = 0; t < idx.length; t += 3) {
    for (let k = 0; k < 3; k++) {
      const a = idx[t + k], b = idx[t + (k + 1) % 3];
      const key = a < b ? a * n + b : b * n + a;
      edges.set(key, (edges.get(key) || 0) + 1);
    }
  }
  const nb = new Map();
  const add = (a, b) => { if (!nb.has(a)) nb.set(a, []); nb.get(a).push(b); };
  for (const [key, count] of edges) {
    if (count !== 1) continue;
    const a = Math.floor(key / n), b = key % n;
    add(a, b);
    add(b, a);
  }
  return nb;
}

// The edge length below which `share` of the mesh's edges lie.
export function edgeLength(pos, idx, share) {
  const ls = [];
  for (let t = 0; t < idx.length; t += 3) {
    for (let k = 0; k < 3; k++) {
      const a = idx[t + k] * 3, b = idx[t + (k + 1) % 3] * 3;
      ls.push(Math.hypot(pos[b] - pos[a], pos[b + 1] - pos[a + 1], pos[b + 2] - pos[a + 2]));
    }
  }
  ls.sort((x, y) => x - y);
  return ls.length ? ls[Math.min(ls.length - 1, Math.floor(share * ls.length))] : 0;
}

// Only edges whose midpoint moves by more than `bent` times their length
// split (flat parts, where the curve is the chord, stay as they are).
// Returns { pos (Float32Array), uv, idx (Uint32Array), n0 (vertices as
// given), parents (Uint32Array, two per new vertex) }.
export function refineMesh(pos0, uv0, idx0, maxLen, rounds = 2, bent = 0) {
  let pos = Array.from(pos0), uv = Array.from(uv0), idx = Array.from(idx0);
  const n0 = pos0.length / 3, parents = [];
  for (let r = 0; r < rounds; r++) {
    const nrm = normals(pos, idx), mids = new Map(), out = [];
    const KEY = 2 ** 24;
    const mid = (a, b) => {
      const key = a < b ? a * KEY + b : b * KEY + a;
      if (mids.has(key)) return mids.get(key);
      const pa = a * 3, pb = b * 3;
      const dx = pos[pb] - pos[pa], dy = pos[pb + 1] - pos[pa + 1], dz = pos[pb + 2] - pos[pa + 2];
      let m = -1;
      const len = Math.hypot(dx, dy, dz);
      const da = dx * nrm[pa] + dy * nrm[pa + 1] + dz * nrm[pa + 2];
      const db = dx * nrm[pb] + dy * nrm[pb + 1] + dz * nrm[pb + 2];
      const bend = [0, 1, 2].map((k) => (db * nrm[pb + k] - da * nrm[pa + k]) / 8);
      if (len > maxLen && Math.hypot(...bend) > bent * len) {
        m = pos.length / 3;
        for (let k = 0; k < 3; k++) pos.push(0.5 * (pos[pa + k] + pos[pb + k]) + bend[k]);
        // u the short way round: an edge across the texture's seam (u
        // near 1 and near 0) has its midpoint beside the seam
        const ua = uv[a * 2], ub = uv[b * 2], um = 0.5 * (ua + ub) + (Math.abs(ua - ub) > 0.5 ? 0.5 : 0);
        uv.push(um > 1 ? um - 1 : um, 0.5 * (uv[a * 2 + 1] + uv[b * 2 + 1]));
        parents.push(a, b);
      }
      mids.set(key, m);
      return m;
    };
    for (let t = 0; t < idx.length; t += 3) {
      const v = [idx[t], idx[t + 1], idx[t + 2]];
      const m = [mid(v[0], v[1]), mid(v[1], v[2]), mid(v[2], v[0])];   // m[k]: edge v[k] v[k+1]
      const split = m.filter((x) => x >= 0).length;
      if (split === 0) { out.push(v[0], v[1], v[2]); continue; }
      if (split === 3) {
        out.push(v[0], m[0], m[2], m[0], v[1], m[1], m[2], m[1], v[2], m[0], m[1], m[2]);
        continue;
      }
      // rotate: with one split, edge a-b is it; with two, c-a is the one left
      let k = 0;
      if (split === 1) while (m[k] < 0) k++;
      else while (m[(k + 2) % 3] >= 0) k++;
      const a = v[k], b = v[(k + 1) % 3], c = v[(k + 2) % 3], mab = m[k], mbc = m[(k + 1) % 3];
      if (split === 1) out.push(a, mab, c, mab, b, c);
      else out.push(mab, b, mbc, a, mab, mbc, a, mbc, c);
    }
    idx = out;
  }
  return { pos: new Float32Array(pos), uv: new Float32Array(uv), idx: new Uint32Array(idx), n0, parents: new Uint32Array(parents) };
}

// The view mesh closes the cylinder: its triangles between the last
// columns and column 0 have corners with u near 1 and near 0 (the
// texture's two edges), and across them the texture would be sampled
// backwards, all of it squeezed into a stripe down the back of the head.
// seamSplit gives such a triangle copies of its corners with u < 0.5 at
// u + 1 (the same place; the texture repeats), as the glTF export's
// seam_split (core/export/gltf.c) does. The copies are new vertices whose
// two parents are the original (so extend() and spread() carry the
// displacements, fields and Psi rows onto them: nothing more on the wire),
// and `weld` pairs (copy, original) so that normals are summed over both
// sides (vertexNormals) and no shading crease shows. m: refineMesh's
// result or { pos, uv, idx, n0, parents } of a mesh as given.
export function seamSplit(m) {
  const nv = m.pos.length / 3, copy = new Int32Array(nv).fill(-1), uv = m.uv, idx = m.idx.slice();
  const pos = [], uvs = [], parents = Array.from(m.parents), weld = [];
  for (let t = 0; t < idx.length; t += 3) {
    const u = [uv[idx[t] * 2], uv[idx[t + 1] * 2], uv[idx[t + 2] * 2]];
    if (Math.max(...u) - Math.min(...u) <= 0.5) continue;
    for (let k = 0; k < 3; k++) {
      const v = idx[t + k];
      if (u[k] >= 0.5) continue;
      if (copy[v] < 0) {
        copy[v] = nv + weld.length / 2;
        pos.push(m.pos[v * 3], m.pos[v * 3 + 1], m.pos[v * 3 + 2]);
        uvs.push(uv[v * 2] + 1, uv[v * 2 + 1]);
        parents.push(v, v);
        weld.push(copy[v], v);
      }
      idx[t + k] = copy[v];
    }
  }
  const grow = (a, more) => { const o = new Float32Array(a.length + more.length); o.set(a); o.set(more, a.length); return o; };
  return { pos: grow(m.pos, pos), uv: grow(uv, uvs), idx, n0: m.n0, parents: new Uint32Array(parents), weld: new Uint32Array(weld) };
}

// Per-vertex data of the mesh as given (`per` values a vertex) extended
// to the refined mesh: each new vertex the mean of its parents.
export function extend(data, n0, parents, per) {
  const n = n0 + parents.length / 2, out = new Float32Array(n * per);
  out.set(data.subarray(0, n0 * per));
  spread(out, n0, parents, per);
  return out;
}

// Fills the new vertices' values of `data` (refined layout) from their
// parents' (the vertices as given already set).
export function spread(data, n0, parents, per) {
  for (let j = 0; j < parents.length / 2; j++) {
    const v = (n0 + j) * per, a = parents[j * 2] * per, b = parents[j * 2 + 1] * per;
    for (let k = 0; k < per; k++) data[v + k] = 0.5 * (data[a + k] + data[b + k]);
  }
}
