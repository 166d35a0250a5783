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
