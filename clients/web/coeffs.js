// COEFFS in the browser (proto/omote.proto, MeshInit fields 10-19 and
// Coeffs): the viewer holds the view mesh's masked Psi and rebuilds every
// vertex from the n x 3 RBF coefficients alpha of each frame (n = MeshInit
// point_count: the model's points, 59 in the thesis's set).
//   GPU (WebGL2): Psi in an RGBA32F texture (four points a texel), alpha as
//     uniforms, Psi alpha and the domain's mapping in the vertex shader
//     (gl_VertexID picks the vertex's texels); normals as three.js's
//     computeVertexNormals makes them (the area-weighted sum over the
//     vertex's triangles, up to eight) from the displaced neighbours.
//   CPU: the same formulas in JavaScript into the position attribute.
import * as THREE from 'three';

const f32 = (b) => new Float32Array(b.slice().buffer);
const u32 = (b) => new Uint32Array(b.slice().buffer);

// What MeshInit says about the mapping, checked.
export function coeffsSetup(m) {
  const n = m.vertexCount, np = m.pointCount;
  if (!np || m.psi.length !== n * np * 4 || m.pixels.length !== n * 4) {
    throw new Error(`MeshInit: ${n} vertices, ${np} points, ${m.psi.length} Psi bytes, ${m.pixels.length} pixel bytes`);
  }
  const image = m.domain !== 'cartesian';
  if (image && !(m.sC > 0 && m.sR > 0)) throw new Error(`MeshInit: image domain with s_c ${m.sC}, s_r ${m.sR}`);
  return {
    n, np, image, psi: f32(m.psi), pixels: u32(m.pixels), sC: m.sC, sR: m.sR,
    cols: m.cols, pitch: m.pitchMm, top: m.topYMm,
    kPhi: image ? 2 * Math.PI / (m.cols * m.sC) : 0, kY: image ? m.pitchMm / m.sR : 0,
  };
}

// CPU: positions (Float32Array n x 3) for alpha (np x 3) from neutral `base`.
export function coeffsPositions(s, base, alpha, out) {
  const { n, np, psi } = s;
  for (let v = 0; v < n; v++) {
    let d0 = 0, d1 = 0, d2 = 0;
    const row = v * np;
    for (let i = 0; i < np; i++) {
      const p = psi[row + i];
      d0 += p * alpha[i * 3]; d1 += p * alpha[i * 3 + 1]; d2 += p * alpha[i * 3 + 2];
    }
    const x = base[v * 3], y = base[v * 3 + 1], z = base[v * 3 + 2];
    if (!s.image) {
      out[v * 3] = x + d0; out[v * 3 + 1] = y + d1; out[v * 3 + 2] = z + d2;
      continue;
    }
    // the proto's rotation form: exact on the neutral positions as sent,
    // and it follows the page's smoothed outline (view.js) as MESH does
    const phi = d0 * s.kPhi, rho = Math.hypot(x, z), g = rho > 0 ? (rho + d2) / rho : 1;
    const cp = Math.cos(phi), sp = Math.sin(phi);
    out[v * 3] = g * (x * cp + z * sp);
    out[v * 3 + 1] = y - d1 * s.kY;
    out[v * 3 + 2] = g * (z * cp - x * sp);
  }
  return out;
}

// Whether the GPU path can run: WebGL2 with vertex texture fetch, float
// textures and room for the texture and the uniforms.
export function coeffsGpuOk(renderer, s) {
  const gl = renderer.getContext();
  if (typeof WebGL2RenderingContext === 'undefined' || !(gl instanceof WebGL2RenderingContext)) return false;
  const texels = s.n * Math.ceil(s.np / 4);
  return renderer.capabilities.maxVertexTextures > 0 &&
    Math.ceil(texels / 4096) <= renderer.capabilities.maxTextureSize &&
    gl.getParameter(gl.MAX_VERTEX_UNIFORM_VECTORS) >= Math.ceil(s.np / 4) * 4 + 64;
}

// GPU: patches `materials` (three.js built-in materials drawing `geo`) so
// that their vertex shaders displace geo's neutral positions by Psi alpha;
// returns { update(alpha) } to call per Coeffs. weld: the seam's copies
// (below).
export function coeffsGpu(s, geo, materials, weld = null) {
  const per = Math.ceil(s.np / 4), W = 4096, texels = s.n * per;
  const H = Math.ceil(texels / W), data = new Float32Array(W * H * 4);
  for (let v = 0; v < s.n; v++) {
    for (let i = 0; i < s.np; i++) data[(v * per) * 4 + i] = s.psi[v * s.np + i];
  }
  const tex = new THREE.DataTexture(data, W, H, THREE.RGBAFormat, THREE.FloatType);
  tex.minFilter = tex.magFilter = THREE.NearestFilter;
  tex.needsUpdate = true;
  // each vertex's triangles (up to FACES) as the pairs of their other
  // corners, counter-clockwise; -1: none. A copy at the texture's seam
  // (weld: pairs copy, original; lib/refine.js seamSplit) and its original
  // both get the triangles of both sides, as the unsplit mesh's vertex had
  // (no shading crease down the back of the head).
  const FACES = 8, idx = geo.index.array, fc = new Uint8Array(s.n);
  const fv = new Float32Array(s.n * FACES * 2).fill(-1), one = new Uint32Array(s.n).map((_, v) => v);
  if (weld) for (let j = 0; j < weld.length; j += 2) one[weld[j]] = weld[j + 1];
  for (let t = 0; t < idx.length; t += 3) {
    for (let k = 0; k < 3; k++) {
      const v = one[idx[t + k]];
      if (fc[v] >= FACES) continue;
      fv[(v * FACES + fc[v]) * 2] = idx[t + (k + 1) % 3];
      fv[(v * FACES + fc[v]) * 2 + 1] = idx[t + (k + 2) % 3];
      fc[v]++;
    }
  }
  for (let v = 0; v < s.n; v++) if (one[v] !== v) fv.copyWithin(v * FACES * 2, one[v] * FACES * 2, (one[v] + 1) * FACES * 2);
  for (let q = 0; q < FACES / 2; q++) {
    const a = new Float32Array(s.n * 4);
    for (let v = 0; v < s.n; v++) for (let l = 0; l < 4; l++) a[v * 4 + l] = fv[v * FACES * 2 + q * 4 + l];
    geo.setAttribute(`coeffsF${q}`, new THREE.BufferAttribute(a, 4));
  }
  const uniforms = {
    coeffsPsi: { value: tex },
    coeffsAlpha: { value: new Float32Array(per * 4 * 3) },
    coeffsBase: { value: null },
  };
  // neutral positions of any vertex by index, for the neighbours
  const bdata = new Float32Array(Math.ceil(s.n / W) * W * 4);
  const base = geo.attributes.position.array;
  for (let v = 0; v < s.n; v++) {
    bdata[v * 4] = base[v * 3]; bdata[v * 4 + 1] = base[v * 3 + 1]; bdata[v * 4 + 2] = base[v * 3 + 2];
    bdata[v * 4 + 3] = s.pixels[v];
  }
  const btex = new THREE.DataTexture(bdata, W, Math.ceil(s.n / W), THREE.RGBAFormat, THREE.FloatType);
  btex.minFilter = btex.magFilter = THREE.NearestFilter;
  btex.needsUpdate = true;
  uniforms.coeffsBase.value = btex;
  const map = s.image ? `
      float phi = d.x * ${s.kPhi.toExponential(9)};
      float rho = length(b.xz), g = rho > 0.0 ? (rho + d.z) / rho : 1.0;
      float cp = cos(phi), sp = sin(phi);
      return vec3(g * (b.x * cp + b.z * sp), b.y - d.y * ${s.kY.toExponential(9)}, g * (b.z * cp - b.x * sp));`
    : 'return b.xyz + d;';
  const head = `
    uniform highp sampler2D coeffsPsi;
    uniform highp sampler2D coeffsBase;
    uniform vec4 coeffsAlpha[${per * 3}];
    attribute vec4 coeffsF0, coeffsF1, coeffsF2, coeffsF3;
    vec3 coeffsAt(int v) {
      vec4 b = texelFetch(coeffsBase, ivec2(v % ${W}, v / ${W}), 0);
      vec3 d = vec3(0.0);
      for (int j = 0; j < ${per}; j++) {
        int k = v * ${per} + j;
        vec4 p = texelFetch(coeffsPsi, ivec2(k % ${W}, k / ${W}), 0);
        d += vec3(dot(p, coeffsAlpha[j * 3]), dot(p, coeffsAlpha[j * 3 + 1]), dot(p, coeffsAlpha[j * 3 + 2]));
      }
      ${map}
    }
    // the face normal (area-weighted) of corners p, a, b, if a is one
    vec3 coeffsFace(vec3 p, float a, float b) {
      if (a < 0.0) return vec3(0.0);
      return cross(coeffsAt(int(a)) - p, coeffsAt(int(b)) - p);
    }
  `;
  const patch = (sh) => {
    Object.assign(sh.uniforms, uniforms);
    sh.vertexShader = head + sh.vertexShader
      .replace('#include <beginnormal_vertex>', `
        vec3 coeffsN = coeffsAt(gl_VertexID);
        vec3 objectNormal = normalize(
          coeffsFace(coeffsN, coeffsF0.x, coeffsF0.y) + coeffsFace(coeffsN, coeffsF0.z, coeffsF0.w) +
          coeffsFace(coeffsN, coeffsF1.x, coeffsF1.y) + coeffsFace(coeffsN, coeffsF1.z, coeffsF1.w) +
          coeffsFace(coeffsN, coeffsF2.x, coeffsF2.y) + coeffsFace(coeffsN, coeffsF2.z, coeffsF2.w) +
          coeffsFace(coeffsN, coeffsF3.x, coeffsF3.y) + coeffsFace(coeffsN, coeffsF3.z, coeffsF3.w));
        #ifdef USE_TANGENT
          vec3 objectTangent = vec3(tangent.xyz);
        #endif`)
      .replace('#include <begin_vertex>', 'vec3 transformed = coeffsAt(gl_VertexID);');
  };
  for (const mt of materials) {
    mt.onBeforeCompile = patch;
    mt.needsUpdate = true;
  }
  // alpha as vec4s: for axis k and texel j, points 4j .. 4j+3
  const a4 = uniforms.coeffsAlpha.value;
  return {
    update(alpha) {
      a4.fill(0);
      for (let i = 0; i < s.np; i++) {
        const j = i >> 2, l = i & 3;
        for (let k = 0; k < 3; k++) a4[(j * 3 + k) * 4 + l] = alpha[i * 3 + k];
      }
    },
  };
}
