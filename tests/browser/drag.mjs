// A benchmark, not an assertion: a 3 s drag of the happiness slider on a
// publishing page, as fast as the page takes pointer moves (each move
// waits until the page has handled it, so a busy main thread handles
// fewer), and what the page did meanwhile: pointer moves and slider inputs
// handled, renders (frames drawn per second) and outputs received.
export async function dragFigures(page, seconds = 3) {
  await page.evaluate(() => {
    const c = window.dragCount = { moves: 0, inputs: 0 };
    document.addEventListener('pointermove', () => c.moves++, { capture: true });
    document.getElementById('w-happiness').addEventListener('input', () => c.inputs++);
  });
  const tb = await page.locator('#w-happiness').boundingBox(), y = tb.y + tb.height / 2;
  const before = await page.evaluate(() => ({ ...window.dragCount, renders: window.omote.renders, outputs: window.omote.frames }));
  await page.mouse.move(tb.x + 2, y);
  await page.mouse.down();
  const t0 = Date.now();
  let sent = 0;
  while (Date.now() - t0 < seconds * 1000) {
    const k = sent % 40, f = k < 20 ? k / 20 : (40 - k) / 20;   // there and back
    await page.mouse.move(tb.x + 2 + (tb.width - 4) * f, y);
    sent++;
  }
  const s = (Date.now() - t0) / 1000;
  await page.mouse.up();
  const after = await page.evaluate(() => ({ ...window.dragCount, renders: window.omote.renders, outputs: window.omote.frames }));
  return { seconds: s, sent, moves: after.moves - before.moves, inputs: after.inputs - before.inputs,
    fps: (after.renders - before.renders) / s, outputs: after.outputs - before.outputs };
}

// What one render of the page's view costs, ms (median of 5, each made to
// finish by a one-pixel readPixels), and its triangles: on a software
// renderer this, not the page's scripts, is what paces pointer moves
// (Chromium hands them over once per animation frame). vertexMs: the same
// render into a viewport a tenth as wide and high (the fragments' share
// gone: what the triangles cost). FRAME also gives coarse: its picture
// while moving (view.js frameDetail), the same figures.
export async function renderCost(page) {
  return page.evaluate(() => {
    const v = window.omote.view, gl = v.renderer.getContext(), px = new Uint8Array(4);
    const time = () => {
      const ms = [];
      for (let i = 0; i < 5; i++) {
        const t0 = performance.now();
        v.renderer.render(v.scene, v.camera);
        gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
        ms.push(performance.now() - t0);
      }
      ms.sort((a, b) => a - b);
      return ms[2];
    };
    const figures = (triangles) => {
      const ms = time(), w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
      v.renderer.setViewport(0, 0, w / 10 / v.renderer.getPixelRatio(), h / 10 / v.renderer.getPixelRatio());
      const vertexMs = time();
      v.renderer.setViewport(0, 0, w / v.renderer.getPixelRatio(), h / v.renderer.getPixelRatio());
      return { ms, vertexMs, triangles, pixels: w * h };
    };
    const g = v.grid;
    if (!g || !g.meshes) return figures(v.geo.index.count / 3);
    const { front, coarse } = g.meshes, was = coarse.visible;
    const set = (c) => { coarse.visible = c; front.visible = !c; v.renderer.setPixelRatio(c ? v.pixelRatio / 2 : v.pixelRatio); };
    set(false);
    const full = figures(g.triangles);
    set(true);
    full.coarse = figures(g.coarseTriangles);
    set(was);
    return full;
  });
}
