// The closed eyes in the mesh modes (MESH, COEFFS): the demo's scan has its
// eyes shut, and FRAME opens a closed eye on a synthesised eyeball when the
// model raises the upper lid (core/warp/eyeball.c). MeshInit.eyes carries
// each closed eye (proto/omote.proto, MeshEye: the formulas) and each frame
// its lifts: MESH in MeshDelta.eye_lifts, COEFFS from alpha and the eye's
// lift rows. The skin's fragment shader draws the same eye where the
// displaced surface lies on the cylinder grid: the vertex shader gives
// every vertex its grid place (column from the azimuth, row from the
// height), so the eye is drawn in the output grid's coordinates as FRAME
// paints it, over the texture's colour before the folds' shade and the
// lights, as FRAME's colour is. The shader is om_eye_shade in GLSL.
import * as THREE from 'three';

const f32 = (b) => new Float32Array(b.slice().buffer);
const LIFTS = 6;               // the rise, then the lash line's 5 moves
const OPEN_MIN_MM = 0.05, OPEN_RAMP_MM = 2.0;

// ?eyes=0 turns them off (the closed lid stretches, as old clients show it).
export function eyesWanted(search = location.search) {
  return new URLSearchParams(search).get('eyes') !== '0';
}

// The vertex shader's part that gives the fragments the output grid's
// place (column, row) of the displaced surface, in varying `name` (FRAME
// paints that grid: Welcome's cylinder, uniform `grid` = cols, top_y_mm,
// pitch_mm). Shared with lib/crease.js.
export function gridVarying(grid, name) {
  return {
    vertexHead: `\nuniform vec3 ${grid};\nvarying vec2 ${name};\n`,
    vertex: `\n  ${name} = vec2(${grid}.x * 0.5 + atan(transformed.x, transformed.z) * ${grid}.x / 6.283185307,\n` +
      `    (${grid}.y - transformed.y) / ${grid}.z);\n`,
  };
}
const GRID = gridVarying('eyeGrid', 'vEyeGrid');
const FRAGMENT_HEAD = `
uniform int eyeN;
uniform vec2 eyeScale;               // s_c, s_r
uniform float eyeAa;
uniform vec2 eyeA[2], eyeU[2], eyeUp[2];
uniform vec4 eyeP[2];                // length, lid bulge, iris t, iris radius
uniform float eyeOpen[2];
uniform float eyeM[10];              // the lash line's moves, 5 an eye
uniform vec3 eyeIris[2];
varying vec2 vEyeGrid;
const vec3 EYE_SCLERA = vec3(0.47, 0.43, 0.40), EYE_CORNER = vec3(0.42, 0.25, 0.22);
const vec3 EYE_PUPIL = vec3(0.008, 0.007, 0.007), EYE_LASH = vec3(0.025, 0.018, 0.015);
vec3 eyeBall(int k, float x, float y, float t) {
  float len = eyeP[k].x, R = eyeP[k].w, rr = length(vec2(x, y));
  float shade = 1.0 - 0.6 * pow(min(abs(x) / (len * 0.5), 1.0), 1.5) - 0.12 * min(y * y / (R * R), 1.0);
  vec3 rgb = EYE_SCLERA * shade;
  rgb = mix(rgb, EYE_CORNER, 0.8 * (1.0 - smoothstep(0.0, 0.16, t)));
  rgb = mix(rgb, EYE_CORNER, 0.35 * smoothstep(0.88, 1.0, t));
  if (rr < R + 0.3) {
    float ang = atan(y, x), q = (rr / R - 0.48) / 0.1;
    float fib = 0.82 + 0.18 * sin(ang * 19.0 + 1.3 * sin(ang * 7.0)) * (0.6 + 0.4 * sin(rr * 5.1));
    fib *= 1.0 + 0.45 * exp(-q * q);
    float lim = 1.0 - 0.6 * smoothstep(1.0 - 2.0 * 0.18, 1.0, rr / R);
    rgb = mix(rgb, eyeIris[k] * fib * lim, 1.0 - smoothstep(R - 0.3, R + 0.3, rr));
    rgb = mix(rgb, EYE_PUPIL, 1.0 - smoothstep(0.32 * R - 0.25, 0.32 * R + 0.25, rr));
    float hx = x + 0.3 * R * (eyeU[k].x < 0.0 ? -1.0 : 1.0), hy = y - 0.35 * R;
    float a = 0.85 * exp(-(hx * hx + hy * hy) / (2.0 * 0.45 * 0.45));
    rgb += a * (vec3(0.95) - rgb);
  }
  return rgb;
}
void eyeShade(inout vec3 rgb) {
  vec2 p = vEyeGrid * eyeScale;
  for (int k = 0; k < 2; k++) {
    float open = eyeOpen[k];
    if (k >= eyeN || !(open > 0.0)) continue;
    vec2 d = p - eyeA[k];
    float len = eyeP[k].x, kc = eyeP[k].y;
    float t = dot(d, eyeU[k]) / len, h = dot(d, eyeUp[k]);
    if (!(t > 0.0 && t < 1.0)) continue;
    float s = t * 6.0 - 1.0, m;
    int i = int(floor(s));
    if (i < 0) m = eyeM[k * 5];
    else if (i >= 4) m = eyeM[k * 5 + 4];
    else m = mix(eyeM[k * 5 + i], eyeM[k * 5 + i + 1], s - float(i));
    float w = t * (1.0 - t), lo = kc * w + m, hi = lo + open * 4.0 * w;
    if (h > hi && h < hi + 0.7 + eyeAa) {
      rgb = mix(rgb, EYE_LASH, (1.0 - smoothstep(0.0, 0.7 + eyeAa, h - hi)) *
                smoothstep(0.0, 0.08, w) * 0.85 * min(1.0, open / 0.8));
      continue;
    }
    float cov = smoothstep(-eyeAa * 0.5, eyeAa * 0.5, h - lo) * smoothstep(-eyeAa * 0.5, eyeAa * 0.5, hi - h);
    if (!(cov > 0.0)) continue;
    vec3 ball = eyeBall(k, (t - eyeP[k].z) * len, h - (kc / 4.0 + eyeP[k].w - 0.5), t);
    ball *= (0.4 + 0.6 * smoothstep(0.0, 1.8, hi - h)) * (0.7 + 0.3 * smoothstep(0.0, 0.8, h - lo));
    rgb = mix(rgb, ball, cov);
  }
}
`;

// Patches a skin material mt (after any patch of it before) with uniforms
// and GLSL: vertexHead and fragmentHead before the shaders, vertex before
// the projection (where `transformed` is the displaced position), and
// call(diffuseColor.rgb) on the texture's colour; key names the patch in
// the program cache. Shared with lib/crease.js.
export function patchSkin(mt, uniforms, key, { vertexHead, vertex, fragmentHead, call }) {
  const prev = mt.onBeforeCompile, prevKey = mt.customProgramCacheKey();
  mt.onBeforeCompile = (sh, renderer) => {
    if (prev) prev.call(mt, sh, renderer);
    Object.assign(sh.uniforms, uniforms);
    sh.vertexShader = vertexHead + sh.vertexShader.replace('#include <project_vertex>', vertex + '#include <project_vertex>');
    sh.fragmentShader = fragmentHead + sh.fragmentShader
      .replace('#include <map_fragment>', `#include <map_fragment>\n  ${call}(diffuseColor.rgb);`);
  };
  mt.customProgramCacheKey = () => `${prevKey}|${key}`;
  mt.needsUpdate = true;
}

export class Eyes {
  // m: MeshInit (its eyes), welcome: Welcome (the cylinder grid);
  // materials: the skin's, patched (after any other patch of theirs).
  constructor(m, welcome, materials) {
    const list = m.eyes.slice(0, 2);
    this.np = m.pointCount || 0;
    this.eyes = list.map((e) => ({
      a0: e.neutralGapMm || 0, up: [e.upX || 0, e.upY || 0],
      rows: this.np && e.liftPsi && e.liftPsi.length === LIFTS * this.np * 4 ? f32(e.liftPsi) : null,
    }));
    const v2 = (x, y) => new THREE.Vector2(x || 0, y || 0);
    const e0 = list[0];
    this.uniforms = {
      eyeGrid: { value: new THREE.Vector3(welcome.cols, welcome.topYMm, welcome.pitchMm) },
      eyeN: { value: list.length },
      eyeScale: { value: v2(e0.sC, e0.sR) },
      eyeAa: { value: 1.5 * Math.max(e0.sC, e0.sR) },
      eyeA: { value: [0, 1].map((k) => (list[k] ? v2(list[k].innerX, list[k].innerY) : v2())) },
      eyeU: { value: [0, 1].map((k) => (list[k] ? v2(list[k].uX, list[k].uY) : v2())) },
      eyeUp: { value: [0, 1].map((k) => (list[k] ? v2(list[k].upX, list[k].upY) : v2())) },
      eyeP: { value: [0, 1].map((k) => (list[k] ? new THREE.Vector4(list[k].lengthMm, list[k].lidBulgeMm || 0,
        list[k].irisT || 0, list[k].irisRadiusMm) : new THREE.Vector4(1, 0, 0, 1))) },
      eyeOpen: { value: new Float32Array(2) },
      eyeM: { value: new Float32Array(10) },
      eyeIris: { value: [0, 1].map((k) => new THREE.Vector3(...((list[k] && list[k].irisRgb) || [0.1, 0.05, 0.03]))) },
    };
    this.lifts = new Float32Array(2 * LIFTS);
    for (const mt of materials) this.patch(mt);
  }

  patch(mt) {
    patchSkin(mt, this.uniforms, 'eyes', { ...GRID, fragmentHead: FRAGMENT_HEAD, call: 'eyeShade' });
  }

  // The lifts of every eye (MeshInit.eyes order, 6 each; empty: no lid rose).
  setLifts(l) {
    const u = this.uniforms;
    this.lifts.fill(0);
    if (l && l.length === this.eyes.length * LIFTS) this.lifts.set(l);
    this.eyes.forEach((e, k) => {
      const rise = this.lifts[k * LIFTS];
      u.eyeOpen.value[k] = rise > OPEN_MIN_MM ? rise + e.a0 * Math.min(1, rise / OPEN_RAMP_MM) : 0;
      for (let j = 0; j < 5; j++) u.eyeM.value[k * 5 + j] = this.lifts[k * LIFTS + 1 + j];
    });
  }

  // COEFFS: the lifts from alpha (np x 3) and each eye's lift rows.
  fromAlpha(alpha) {
    const np = this.np, l = new Float32Array(this.eyes.length * LIFTS);
    this.eyes.forEach((e, k) => {
      if (!e.rows) return;
      for (let j = 0; j < LIFTS; j++) {
        let s = 0;
        for (let i = 0; i < np; i++) s += e.rows[j * np + i] * (e.up[0] * alpha[i * 3] + e.up[1] * alpha[i * 3 + 1]);
        l[k * LIFTS + j] = s;
      }
    });
    this.setLifts(l);
    return l;
  }

  // For tests: each eye's opening (mm) as drawn.
  openings() { return Array.from(this.uniforms.eyeOpen.value.subarray(0, this.eyes.length)); }
}
