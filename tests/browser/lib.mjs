// Shared by the browser tests: TAP's checks and plan, and PNG screenshots
// decoded in a page (there is no PNG library here).
let n = 0, failed = 0;

// One check: prints "ok N - name" or "not ok N - name # detail".
export function ok(cond, name, detail = '') {
  n++;
  if (!cond) failed++;
  console.log(`${cond ? '' : 'not '}ok ${n} - ${name}${detail ? ' # ' + String(detail).replace(/\n/g, ' ') : ''}`);
  return cond;
}

// A failed check that ends the run.
export function bail(msg) {
  ok(false, msg);
  done();
}

// The plan; exits 1 when any check failed.
export function done() {
  console.log(`1..${n}`);
  process.exit(failed ? 1 : 0);
}

// Installs window.omotePixels(base64 PNG) -> { w, h, d } (RGBA bytes) in
// the page, for the statistics page.evaluate computes there.
export async function installPixels(page) {
  await page.evaluate(() => {
    window.omotePixels = async (b64) => {
      const img = new Image();
      img.src = 'data:image/png;base64,' + b64;
      await img.decode();
      const c = document.createElement('canvas');
      c.width = img.width; c.height = img.height;
      const ctx = c.getContext('2d');
      ctx.drawImage(img, 0, 0);
      return { w: c.width, h: c.height, d: ctx.getImageData(0, 0, c.width, c.height).data };
    };
  });
}

// Whether an sRGB pixel shows a tooth (core/warp/teeth.c's ivory, lit or in
// a lip's shadow): light and unsaturated, green at least 0.85 of red, blue
// at least 0.65 of red and not above green, luma at least 70; unlike the
// lips' red, the skin or the cavity's dark. Self-contained, so that a page
// can take it as source (toothSource).
export function isTooth(R, G, B) {
  return G >= 0.85 * R && B >= 0.65 * R && B <= G + 8 && 0.2126 * R + 0.7152 * G + 0.0722 * B >= 70;
}
export const toothSource = isTooth.toString();

// The pixels of a screenshot in a band (its top and bottom edges as
// screen points, ascending x, linear between them): per screen column x
// inside both edges, its rows y0 .. y0 + n - 1 as sRGB bytes rgb (3 n).
export async function bandColumns(page, png, band) {
  await installPixels(page);
  return page.evaluate(async ({ b64, band }) => {
    const { w, h, d } = await window.omotePixels(b64);
    const at = (pts, x) => {
      for (let i = 1; i < pts.length; i++) {
        const [x0, y0] = pts[i - 1], [x1, y1] = pts[i];
        if ((x - x0) * (x - x1) <= 0 && x0 !== x1) return y0 + (x - x0) / (x1 - x0) * (y1 - y0);
      }
      return NaN;
    };
    const cols = [];
    const xa = Math.ceil(Math.max(band.top[0][0], band.bot[0][0]));
    const xb = Math.floor(Math.min(band.top[band.top.length - 1][0], band.bot[band.bot.length - 1][0]));
    for (let x = Math.max(0, xa); x <= Math.min(w - 1, xb); x++) {
      const y0 = Math.max(0, Math.round(at(band.top, x))), y1 = Math.min(h - 1, Math.round(at(band.bot, x)));
      if (!(y1 >= y0)) continue;
      const rgb = [];
      for (let y = y0; y <= y1; y++) rgb.push(d[(y * w + x) * 4], d[(y * w + x) * 4 + 1], d[(y * w + x) * 4 + 2]);
      cols.push({ x, y0, rgb, w });
    }
    return cols;
  }, { b64: png.toString('base64'), band });
}
