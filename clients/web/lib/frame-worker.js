// Decodes FRAME off the main thread. The page hands this worker each
// FRAME Envelope as it came off the socket ({ id, buf, cols, rows }, the
// ArrayBuffer transferred, not copied: the page never parses it), or an
// already parsed Frame ({ id, frame, cols, rows }, ?decode=main), or
// { reset: true } when a viewer starts; { proto } first, the schema's text.
// This worker parses the Envelope (protobufjs), keeps the range image every
// FRAME_PACKED delta is coded against and the picture as the page shows it
// (range and colour), and answers each Frame with what the page needs of it
// (meta: seq, times, frame numbers, rectangle, weights) and the box of
// texels that really changed in it (a rectangle's rows are mostly as
// before) as the two textures' bytes, ready for one texSubImage2D each:
// range as RGBA with R = high byte, G = low byte, and colour as RGBA; plus
// the box's range (Uint16Array) for the page's own copy. A Frame whose
// rectangle a later queued one covers (the decoding fell behind: a busy
// host) only advances the range image and is answered { skipped: true }:
// its colour is not decoded, and the next one shows its changes. Errors are
// answered { error } (the page then asks for a key frame). Every length is
// checked before writing.
importScripts('../vendor/protobuf.min.js');
const FRAME_RAW = 0, FRAME_PACKED = 1;
let Envelope = null;
let grid = null;    // { cols, rows, range (the deltas' base), shown, rgba (as the page has them), frameNo }

async function inflate(bytes) {
  const s = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('deflate'));
  return new Uint8Array(await new Response(s).arrayBuffer());
}

// FRAME_PACKED range (omote.proto, Frame): zigzagged residuals predicted
// from the left (first column from above) of the difference to `base`.
async function unpackRange(bytes, w, h, base) {
  const raw = await inflate(bytes), n = w * h, d = new Uint16Array(n);
  let k = 0, above = 0, prev = 0;
  for (let i = 0; i < n; i++) {
    let z;
    if (k < raw.length && raw[k] < 255) z = raw[k++];
    else if (k + 3 <= raw.length && raw[k] === 255) { z = raw[k + 1] | raw[k + 2] << 8; k += 3; }
    else throw new Error(`Frame.range: ${n} residuals expected, the stream ends at ${i}`);
    const e = z & 1 ? -((z + 1) >> 1) : z >> 1;
    if (i % w === 0) prev = above;
    d[i] = prev + e;
    if (i % w === 0) above = d[i];
    prev = d[i];
  }
  if (k !== raw.length) throw new Error(`Frame.range: ${raw.length - k} bytes after ${n} residuals`);
  for (let i = 0; i < n; i++) d[i] += base[i];
  return d;
}

async function unpackRgb(bytes, w, h) {
  const bmp = await createImageBitmap(new Blob([bytes], { type: 'image/jpeg' }),
    { colorSpaceConversion: 'none', premultiplyAlpha: 'none' });
  if (bmp.width !== w || bmp.height !== h) throw new Error(`Frame.rgb: JPEG ${bmp.width}x${bmp.height}, rectangle ${w}x${h}`);
  const c = new OffscreenCanvas(w, h), ctx = c.getContext('2d', { willReadFrequently: true });
  ctx.drawImage(bmp, 0, 0);
  bmp.close();
  return new Uint8Array(ctx.getImageData(0, 0, w, h).data.buffer);
}

function rawRgba(rgb, n) {
  const out = new Uint8Array(n * 4);
  for (let i = 0; i < n; i++) {
    out[i * 4] = rgb[i * 3]; out[i * 4 + 1] = rgb[i * 3 + 1]; out[i * 4 + 2] = rgb[i * 3 + 2]; out[i * 4 + 3] = 255;
  }
  return out;
}

async function decodeFrame(f, cols, rows, skip) {
  if (!grid || grid.cols !== cols || grid.rows !== rows) {
    const n = cols * rows, rgba = new Uint8Array(n * 4);
    grid = { cols, rows, range: new Uint16Array(n), shown: new Uint16Array(n), rgba, rgba32: new Uint32Array(rgba.buffer), frameNo: 0 };
  }
  const w = f.width, h = f.height, n = w * h, codec = f.codec || FRAME_RAW;
  if (f.x + w > cols || f.y + h > rows) throw new Error(`Frame rectangle ${w}x${h} at (${f.x}, ${f.y}) is outside the ${cols}x${rows} grid`);
  let range, rgba = null;
  if (codec === FRAME_RAW) {
    if (f.range.length !== 2 * n || f.rgb.length !== 3 * n) throw new Error(`Frame ${w}x${h}: range ${f.range.length} bytes, rgb ${f.rgb.length}`);
    range = new Uint16Array(f.range.slice().buffer);
    if (!skip) rgba = rawRgba(f.rgb, n);
  } else if (codec === FRAME_PACKED) {
    if (!n) {
      if (f.range.length || f.rgb.length) throw new Error('an empty FRAME_PACKED rectangle carries no bytes');
      range = new Uint16Array(0); rgba = new Uint8Array(0);
    } else {
      if (!f.key && f.baseFrameNo !== grid.frameNo) throw new Error(`Frame ${f.frameNo}: delta against ${f.baseFrameNo}, this viewer has ${grid.frameNo}`);
      const base = new Uint16Array(n);
      for (let r = 0; r < h && !f.key; r++) base.set(grid.range.subarray((f.y + r) * cols + f.x, (f.y + r) * cols + f.x + w), r * w);
      [range, rgba] = await Promise.all([unpackRange(f.range, w, h, base), skip ? null : unpackRgb(f.rgb, w, h)]);
    }
  } else {
    throw new Error(`Frame.codec ${codec}: expected FRAME_RAW (0) or FRAME_PACKED (1)`);
  }
  const G = grid.range;
  if (f.key) G.fill(0);
  for (let r = 0; r < h; r++) G.set(range.subarray(r * w, (r + 1) * w), (f.y + r) * cols + f.x);
  grid.frameNo = f.frameNo;
  if (skip) return null;
  // the box of texels that differ from what the page shows (all of a key's)
  const S = grid.shown, C = grid.rgba32, D = new Uint32Array(rgba.buffer, rgba.byteOffset, n);
  if (f.key) { S.fill(0); C.fill(0); }
  let x0 = w, x1 = -1, y0 = h, y1 = -1;
  for (let r = 0; r < h; r++) {
    const row = (f.y + r) * cols + f.x, src = r * w;
    for (let c = 0; c < w; c++) {
      if (!f.key && S[row + c] === G[row + c] && C[row + c] === D[src + c]) continue;
      if (c < x0) x0 = c;
      if (c > x1) x1 = c;
      if (r < y0) y0 = r;
      y1 = r;
    }
    S.set(G.subarray(row, row + w), row);
    C.set(D.subarray(src, src + w), row);
  }
  const bw = Math.max(0, x1 - x0 + 1), bh = Math.max(0, y1 - y0 + 1), nb = bw * bh;
  const boxRange = new Uint16Array(nb), rangeTexels = new Uint8Array(nb * 4), colorTexels = new Uint32Array(nb);
  for (let r = 0; r < bh; r++) {
    const i0 = (f.y + y0 + r) * cols + f.x + x0;
    boxRange.set(S.subarray(i0, i0 + bw), r * bw);
    colorTexels.set(C.subarray(i0, i0 + bw), r * bw);
  }
  for (let k = 0; k < nb; k++) {
    rangeTexels[k * 4] = boxRange[k] >> 8;
    rangeTexels[k * 4 + 1] = boxRange[k] & 255;
  }
  return { box: { x: f.x + x0, y: f.y + y0, width: bw, height: bh }, boxRange, rangeTexels,
    colorTexels: new Uint8Array(colorTexels.buffer) };
}

// a covers b: a key frame, or a rectangle holding b's (a later one of the
// same viewer, no reset between)
function covers(a, b) {
  return a.key || (a.x <= b.x && a.y <= b.y && a.x + a.width >= b.x + b.width && a.y + a.height >= b.y + b.height);
}

// What the page keeps of a Frame (uint64s as numbers: the schema's
// counters stay far below 2^53).
const num = (v) => (v && typeof v === 'object' ? Number(v.toString()) : Number(v || 0));
function meta(f) {
  return { seq: num(f.seq), clientTimeUs: num(f.clientTimeUs), frameNo: num(f.frameNo), baseFrameNo: num(f.baseFrameNo),
    key: !!f.key, codec: f.codec || 0, x: f.x || 0, y: f.y || 0, width: f.width || 0, height: f.height || 0,
    weights: f.weights && f.weights.length ? Array.from(f.weights) : null };
}

// A queued Frame: { id, frame (meta and the range and rgb bytes), cols,
// rows, parsed (true: this worker parsed its Envelope) }, or an error.
function parse(m) {
  if (!m.buf) return { ...m, frame: { ...m.frame, ...meta(m.frame) }, parsed: false };
  if (!Envelope) return { id: m.id, error: 'frame worker: a Frame before the schema' };
  let env;
  try {
    env = Envelope.decode(new Uint8Array(m.buf));
  } catch (e) {
    return { id: m.id, error: `Frame: undecodable Envelope (${e.message})` };
  }
  if (env.msg !== 'frame') return { id: m.id, error: `frame worker: a ${env.msg} Envelope, not a Frame` };
  const f = env.frame;
  return { id: m.id, cols: m.cols, rows: m.rows, parsed: true, frame: { ...meta(f), range: f.range, rgb: f.rgb } };
}

const queue = [];
let busy = false;
async function pump() {
  busy = true;
  while (queue.length) {
    const m = queue.shift();
    if (m.reset) { grid = null; continue; }
    if (m.error) { grid = null; self.postMessage({ id: m.id, error: m.error }); continue; }
    let skip = false;
    for (const q of queue) {
      if (q.reset) break;
      if (q.error) continue;
      if (!m.frame.key && covers(q.frame, m.frame)) { skip = true; break; }
    }
    const info = { id: m.id, meta: meta(m.frame), parsed: m.parsed };
    try {
      const r = await decodeFrame(m.frame, m.cols, m.rows, skip);
      if (!r) self.postMessage({ ...info, skipped: true });
      else self.postMessage({ ...info, ...r }, [r.boxRange.buffer, r.rangeTexels.buffer, r.colorTexels.buffer]);
    } catch (e) {
      grid = null;   // the next must be a key frame
      self.postMessage({ ...info, error: e.message });
    }
  }
  busy = false;
}
self.onmessage = (ev) => {
  const m = ev.data;
  if (m.proto) {
    Envelope = protobuf.parse(m.proto).root.lookupType('omote.v1.Envelope');
    return;
  }
  queue.push(m.reset ? m : parse(m));
  if (!busy) pump();
};
