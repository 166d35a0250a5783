// The ear outline of a mesh-like mode against FRAME's (the full range
// image, every pixel: the true silhouette), both drawn from one fixed
// front camera. Per screen row around each ear the outermost foreground x;
// a staircase or saw-teeth show as reversals (the outline turning back by
// 2 px or more: a smooth ear turns about twice) and as distance to FRAME's
// outline; the shoulders' top outline the same way, per column.
// Used by web.test.mjs; screenshots go to OUTDIR.
import { installPixels, toothSource } from './lib.mjs';

// The camera both pictures are taken from (mm; Welcome's frame): the head's
// front, 800 mm away, looking at its middle.
export const FRONT = { pos: [0, 40, 800], target: [0, 40, 0] };

// Places the page's camera (kept across mode switches) and redraws.
export async function placeCamera(page, cam = FRONT) {
  await page.evaluate((c) => {
    const v = window.omote.view, V = v.camera.position.constructor;
    v.savedCamera = { pos: new V(...c.pos), target: new V(...c.target), zoom: 1 };
    v.frameCamera();
  }, cam);
}

// Per row y0..y1 the outermost foreground x of a PNG in [x0, x1], from the
// left (side -1: the leftmost) or the right (side 1), -1 where the row has
// none; decoded in the page. columns: the same per column x0..x1, the
// topmost foreground y in [y0, y1] (side ignored).
export async function outline(page, png, y0, y1, x0, x1, side, columns = false) {
  await installPixels(page);
  return page.evaluate(async ({ b64, y0, y1, x0, x1, side, columns }) => {
    const { w, h, d } = await window.omotePixels(b64);
    const bgi = (w * (h - 1)) * 4, bg = [d[bgi], d[bgi + 1], d[bgi + 2]];
    const fg = (x, y) => { const i = (y * w + x) * 4; return Math.abs(d[i] - bg[0]) + Math.abs(d[i + 1] - bg[1]) + Math.abs(d[i + 2] - bg[2]) > 30; };
    const xs = [];
    if (columns) {
      for (let x = x0; x <= x1; x++) {
        let found = -1;
        for (let y = y0; y <= y1 && found < 0; y++) if (fg(x, y)) found = y;
        xs.push(found);
      }
      return xs;
    }
    for (let y = y0; y <= y1; y++) {
      let found = -1;
      if (side < 0) { for (let x = x0; x <= x1 && found < 0; x++) if (fg(x, y)) found = x; }
      else { for (let x = x1; x >= x0 && found < 0; x--) if (fg(x, y)) found = x; }
      xs.push(found);
    }
    return xs;
  }, { b64: png.toString('base64'), y0: Math.round(y0), y1: Math.round(y1), x0: Math.round(x0), x1: Math.round(x1), side, columns });
}

// Times the outline turns back by `hyst` px or more (a hysteresis, so
// that one-pixel rounding on a smooth curve does not count).
export function reversals(xs, hyst = 2) {
  let dir = 0, ext = null, n = 0;
  for (const x of xs) {
    if (x < 0) continue;
    if (ext === null) { ext = x; continue; }
    if (dir === 0) { if (Math.abs(x - ext) >= hyst) { dir = Math.sign(x - ext); ext = x; } continue; }
    if (dir * (x - ext) > 0) ext = x;
    else if (Math.abs(x - ext) >= hyst) { n++; dir = -dir; ext = x; }
  }
  return n;
}

// Mean |a - b| over rows where both have an outline, px.
export function distance(a, b) {
  let s = 0, n = 0;
  for (let i = 0; i < a.length; i++) if (a[i] >= 0 && b[i] >= 0) { s += Math.abs(a[i] - b[i]); n++; }
  return n ? s / n : Infinity;
}

// The two ears' outlines of a screenshot: rows around the screen height of
// the points beside the ears (E_r, E_l, given as screen points), outermost
// x outwards from each (side -1 for the one on the left of the screen).
export async function ears(page, png, er, el, maxX, half = 75) {
  const [left, right] = er.x < el.x ? [er, el] : [el, er];
  const mid = (left.x + right.x) / 2;
  return {
    left: await outline(page, png, left.y - half, left.y + half, 0, mid, -1),
    right: await outline(page, png, right.y - half, right.y + half, mid, maxX, 1),
  };
}

// The jaw's outline under both ears: the rows from where ears() stops
// (E_r and E_l's screen rows + 75 px) to 70 px lower, above where the neck
// meets the shoulders (shoulder() measures those), outermost x outwards
// from the face's middle (the jaw angle's silhouette, then the neck's).
export async function jaw(page, png, er, el, maxX) {
  const [left, right] = er.x < el.x ? [er, el] : [el, er];
  const mid = (left.x + right.x) / 2, y0 = Math.max(er.y, el.y) + 75;
  return {
    left: await outline(page, png, y0, y0 + 70, left.x - 20, mid, -1),
    right: await outline(page, png, y0, y0 + 70, mid, Math.min(maxX, right.x + 20), 1),
  };
}

// The top outline of the shoulder on the left of the screen (the other
// lies under the page's panel): per screen column, the topmost foreground
// y below the ears (from 40 px under the rows of E_r and E_l down to maxY),
// in the columns from `from` + `width` px to `from` px left of the ear
// point there. Polygons show as distance to FRAME's curve.
export function shoulder(page, png, er, el, maxY, from = 60, width = 180) {
  const left = er.x < el.x ? er : el, y0 = Math.max(er.y, el.y) + 40;
  return outline(page, png, y0, maxY, Math.max(0, left.x - from - width), left.x - from, 0, true);
}

// The open mouth's inside of two screenshots (a mesh-like mode's, a,
// against FRAME's, b, from one camera) in a box (CSS px): per column of
// the box the top and bottom of its dark pixels (luma < 60) or teeth
// (lib.mjs's isTooth: FRAME draws both rows of core/warp/teeth.c inside the
// lips, the mesh modes both rows of lib/lipgap.js, so the lips' outline is
// what the two share); their count in each, the overlap of the two dark sets over their union (IoU), the
// mean distance of a's top and bottom edges to b's (columns both have) and
// each edge's roughness: the mean |second difference| along the columns
// (a staircase of 7-px steps has large ones where a smooth lip has few).
export async function cavity(page, a, b, box) {
  await installPixels(page);
  return page.evaluate(async ({ a64, b64, box, toothSrc }) => {
    const A = await window.omotePixels(a64), B = await window.omotePixels(b64);
    const isTooth = (0, eval)(`(${toothSrc})`);
    const [x0, y0, x1, y1] = box.map(Math.round);
    const dark = (P, x, y) => {
      const i = (y * P.w + x) * 4, R = P.d[i], G = P.d[i + 1], B = P.d[i + 2];
      return 0.3 * R + 0.59 * G + 0.11 * B < 60 || isTooth(R, G, B);
    };
    const edges = (P) => {
      const top = [], bot = [];
      let n = 0;
      for (let x = x0; x <= x1; x++) {
        let t = -1, bo = -1;
        for (let y = y0; y <= y1; y++) if (dark(P, x, y)) { if (t < 0) t = y; bo = y; n++; }
        top.push(t); bot.push(bo);
      }
      return { top, bot, n };
    };
    let inter = 0, union = 0;
    for (let y = y0; y <= y1; y++) for (let x = x0; x <= x1; x++) {
      const p = dark(A, x, y), q = dark(B, x, y);
      inter += p && q; union += p || q;
    }
    const ea = edges(A), eb = edges(B);
    const dist = (u, v) => { let s = 0, k = 0; for (let i = 0; i < u.length; i++) if (u[i] >= 0 && v[i] >= 0) { s += Math.abs(u[i] - v[i]); k++; } return k ? s / k : Infinity; };
    const rough = (u) => { let s = 0, k = 0; for (let i = 1; i + 1 < u.length; i++) if (u[i - 1] >= 0 && u[i] >= 0 && u[i + 1] >= 0) { s += Math.abs(u[i - 1] - 2 * u[i] + u[i + 1]); k++; } return k ? s / k : Infinity; };
    return { darkA: ea.n, darkB: eb.n, iou: union ? inter / union : 0, top: dist(ea.top, eb.top), bottom: dist(ea.bot, eb.bot),
      roughA: [rough(ea.top), rough(ea.bot)], roughB: [rough(eb.top), rough(eb.bot)] };
  }, { a64: a.toString('base64'), b64: b.toString('base64'), box, toothSrc: toothSource });
}

// Outline roughness: the mean |second difference| of an outline (-1s
// skipped): a staircase's corners count, a smooth curve's barely.
export function roughness(xs) {
  let s = 0, k = 0;
  for (let i = 1; i + 1 < xs.length; i++) {
    if (xs[i - 1] >= 0 && xs[i] >= 0 && xs[i + 1] >= 0) { s += Math.abs(xs[i - 1] - 2 * xs[i] + xs[i + 1]); k++; }
  }
  return k ? s / k : Infinity;
}

// Where a mesh-like mode's cavity (its back faces, drawn unlit) shows on
// the skin: screenshot a with them against b, the same camera without
// them. Pixels that differ (summed |RGB| over 30) inside the foreground
// of b (every pixel 2 px away non-background: not the outline, where a
// back face beyond the contour may share a pixel with the skin), left of
// maxX; their count, the outline's, and up to 20 of the first.
export async function backShows(page, a, b, maxX) {
  await installPixels(page);
  return page.evaluate(async ({ a64, b64, maxX }) => {
    const A = await window.omotePixels(a64), B = await window.omotePixels(b64);
    const { w, h } = B, bgi = (w * (h - 1)) * 4, bg = [B.d[bgi], B.d[bgi + 1], B.d[bgi + 2]];
    const fg = (x, y) => { const i = (y * w + x) * 4; return Math.abs(B.d[i] - bg[0]) + Math.abs(B.d[i + 1] - bg[1]) + Math.abs(B.d[i + 2] - bg[2]) > 30; };
    let inside = 0, outline = 0;
    const where = [];
    for (let y = 2; y < h - 2; y++) {
      for (let x = 2; x < Math.min(w - 2, maxX); x++) {
        const i = (y * w + x) * 4;
        if (Math.abs(A.d[i] - B.d[i]) + Math.abs(A.d[i + 1] - B.d[i + 1]) + Math.abs(A.d[i + 2] - B.d[i + 2]) <= 30) continue;
        let all = true;
        for (let dy = -2; dy <= 2 && all; dy += 2) for (let dx = -2; dx <= 2 && all; dx += 2) all = fg(x + dx, y + dy);
        if (all) { inside++; if (where.length < 20) where.push([x, y]); } else outline++;
      }
    }
    return { inside, outline, where };
  }, { a64: a.toString('base64'), b64: b.toString('base64'), maxX });
}
