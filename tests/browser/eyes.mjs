// The closed eyes opened in surprise (lib/eyes.js, core/warp/eyeball.c):
// where a mesh mode's page draws the eyeball against FRAME's picture of
// the same frame from the same camera. Per eye, the screen box of its
// opening (from the mesh page's MeshInit.eyes and lifts, placed on screen
// by the FRAME page's own surface), and in it the dark pixels (pupil, iris
// ring, lashes: luma < 60) and the light, grey ones (the sclera: luma > 100,
// channels within 30 of each other; skin is redder). Used by
// coeffs.test.mjs.
import { installPixels } from './lib.mjs';

// The camera of the eye pictures (mm, Welcome's frame): in front of the
// eyes, at their height, close.
export async function eyeCamera(page) {
  return page.evaluate(() => {
    const v = window.omote.view, u = v.eyes.uniforms, W = v.welcome;
    const r = (u.eyeA.value[0].y / u.eyeScale.value.y + u.eyeA.value[1].y / u.eyeScale.value.y) / 2;
    const y = W.topYMm - r * W.pitchMm;
    return { pos: [35, y, 420], target: [35, y, 0] };   // the face left of the panel
  });
}

// Grid points (column, row) around each eye's opening as the mesh page
// draws it: the lash line and the lid's new edge, 3 mm beyond both.
export async function eyeOutline(page) {
  return page.evaluate(() => {
    const E = window.omote.view.eyes, u = E.uniforms, out = [];
    for (let k = 0; k < u.eyeN.value; k++) {
      const a = u.eyeA.value[k], d = u.eyeU.value[k], up = u.eyeUp.value[k], P = u.eyeP.value[k];
      const sc = u.eyeScale.value.x, sr = u.eyeScale.value.y, open = u.eyeOpen.value[k], pts = [];
      for (let i = 0; i <= 10; i++) {
        const t = i / 10, w = t * (1 - t), m = E.lifts[k * 6 + 1 + Math.min(4, Math.max(0, Math.round(t * 6 - 1)))];
        for (const h of [P.y * w + m - 3, P.y * w + m + open * 4 * w + 3]) {
          pts.push([(a.x + t * P.x * d.x + h * up.x) / sc, (a.y + t * P.x * d.y + h * up.y) / sr]);
        }
      }
      out.push({ open, pts });
    }
    return out;
  });
}

// The screen box (CSS px in the canvas) of grid points on the FRAME page.
export async function screenBox(framePage, pts) {
  return framePage.evaluate((pts) => {
    const rc = window.omote.view.renderer.domElement.getBoundingClientRect();
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    for (const [c, r] of pts) {
      const s = window.omote.gridToScreen(c, r);
      x0 = Math.min(x0, s.x - rc.left); x1 = Math.max(x1, s.x - rc.left);
      y0 = Math.min(y0, s.y - rc.top); y1 = Math.max(y1, s.y - rc.top);
    }
    return { x0: Math.floor(x0), y0: Math.floor(y0), x1: Math.ceil(x1), y1: Math.ceil(y1) };
  }, pts);
}

// The dark and the sclera pixels of a screenshot in box (its pixel ratio
// dpr: screenshots are in device pixels), as index lists.
export async function eyeClasses(page, png, box, dpr = 1) {
  await installPixels(page);
  return page.evaluate(async ({ b64, box, dpr }) => {
    const { w, d } = await window.omotePixels(b64);
    const dark = [], sclera = [];
    for (let y = Math.round(box.y0 * dpr); y <= Math.round(box.y1 * dpr); y++) {
      for (let x = Math.round(box.x0 * dpr); x <= Math.round(box.x1 * dpr); x++) {
        const i = (y * w + x) * 4, R = d[i], G = d[i + 1], B = d[i + 2];
        const l = 0.2126 * R + 0.7152 * G + 0.0722 * B;
        if (l < 60) dark.push(y * w + x);
        else if (l > 100 && Math.max(R, G, B) - Math.min(R, G, B) < 30) sclera.push(y * w + x);
      }
    }
    return { dark, sclera };
  }, { b64: png.toString('base64'), box, dpr });
}

// Overlap of two index lists: |A and B| / |A or B|.
export function iou(a, b) {
  const s = new Set(a);
  let both = 0;
  for (const i of b) if (s.has(i)) both++;
  const union = a.length + b.length - both;
  return union ? both / union : 1;
}
