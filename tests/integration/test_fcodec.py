"""FRAME_PACKED end to end: a viewer asking for it gets key frames and deltas
against its previous Frame that this independent decoder (zlib + numpy for
range, libjpeg via jpeg_decode for colour) rebuilds into core's synthesis:
range exactly as a FRAME_RAW viewer gets it (within range_unit_mm / 2 of
core), colour within the JPEG's error; KeyFrameRequest gets a PACKED key;
an unknown Hello.frame_codec is refused; key frames are coded only when a
viewer needs one, and only that viewer waits for it.
usage: test_fcodec.py JPEG_DECODE"""
import asyncio
import os
import subprocess
import sys
import tempfile
import zlib

import numpy as np

from omote_test import (Server, cleanup, connect, diag, enroll,
                        enroll_fixture, envelope,
                        expect_error, head_fixture, ok, pb, recv, reference,
                        run, skip, srgb8, until_output)
from omote_test import wait_metric

JPEG_DECODE = sys.argv[1]
tmp = tempfile.mkdtemp(prefix="omote-fc-")
srv = Server(tmp=tmp)
fx = head_fixture(tmp)
tok = {}
W1 = [0.0, 0.0, 0.0, 1.0, 0.0, 0.5]
W2 = [0.3, 0.0, 0.0, 0.6, 0.2, 0.9]
# JPEG quality 90, 4:2:0, as omote.proto states; the bounds are for the
# fixture head's colour, per channel at pixels with data.
MEAN_MAX, ERR_MAX = 3.0, 64


def residuals(raw, n):
    """Frame.range after inflating: n zigzagged residuals (1 or 3 bytes)."""
    z = np.empty(n, np.int64)
    k = 0
    for i in range(n):
        if raw[k] < 255:
            z[i] = raw[k]
            k += 1
        else:
            z[i] = raw[k + 1] | raw[k + 2] << 8
            k += 3
    assert k == len(raw), f"{len(raw) - k} bytes left over"
    return z


def unpack_range(data, w, h, base):
    d = zlib.decompressobj()
    raw = d.decompress(data)
    assert d.eof and not d.unused_data, "not exactly one zlib stream"
    z = residuals(raw, w * h)
    e = np.where(z & 1, -((z + 1) >> 1), z >> 1).reshape(h, w)
    e[:, 0] = np.cumsum(e[:, 0])          # first column: from above
    diff = np.cumsum(e, axis=1)           # then from the left
    return ((base.astype(np.int64) + diff) & 0xFFFF).astype(np.uint16)


def unpack_rgb(data, w, h):
    path = os.path.join(tmp, "f.jpg")
    with open(path, "wb") as f:
        f.write(data)
    r = subprocess.run([JPEG_DECODE, path, path + ".rgb"],
                       capture_output=True, text=True, check=True)
    assert r.stdout.split() == [str(w), str(h), "3", "0"], r.stdout
    return np.fromfile(path + ".rgb", np.uint8).reshape(h, w, 3)


class Picture:
    """A FRAME viewer's picture, rebuilt from either codec."""

    def __init__(self, cols, rows):
        self.range = np.zeros((rows, cols), np.uint16)
        self.rgb = np.zeros((rows, cols, 3), np.uint8)
        self.frame_no = 0
        self.bytes = 0
        self.kinds = []      # (codec, key, base_frame_no, frame_no)

    def apply(self, f):
        self.kinds.append((f.codec, f.key, f.base_frame_no, f.frame_no))
        self.bytes += len(f.range) + len(f.rgb)
        if f.key:
            self.range[:] = 0
            self.rgb[:] = 0
        h, w, y, x = f.height, f.width, f.y, f.x
        if w and h and f.codec == pb.FRAME_PACKED:
            base = self.range[y:y + h, x:x + w]
            self.range[y:y + h, x:x + w] = unpack_range(f.range, w, h, base)
            self.rgb[y:y + h, x:x + w] = unpack_rgb(f.rgb, w, h)
        elif w and h:
            self.range[y:y + h, x:x + w] = np.frombuffer(
                f.range, "<u2").reshape(h, w)
            self.rgb[y:y + h, x:x + w] = np.frombuffer(
                f.rgb, np.uint8).reshape(h, w, 3)
        self.frame_no = f.frame_no


async def viewer(codec, max_fps=0):
    ws = await connect(srv, "/v1/avatars/img")
    await ws.send(envelope(hello=pb.Hello(
        version=1, role=pb.VIEWER, token=tok["img"][1], mode=pb.FRAME,
        frame_codec=codec, max_fps=max_fps, client="test_fcodec.py")))
    w = (await recv(ws)).welcome
    return ws, Picture(w.cols, w.rows), w


async def publisher():
    ws = await connect(srv, "/v1/avatars/img")
    await ws.send(envelope(hello=pb.Hello(version=1, role=pb.PUBLISHER,
                                          token=tok["img"][0])))
    await recv(ws)
    return ws


async def emotions(p, steps, *views):
    """Publishes (seq, weights) steps, each awaited on every (ws, pic)."""
    for seq, weights in steps:
        await p.send(envelope(emotion=pb.Emotion(
            seq=seq, client_time_us=seq, weights=weights)))
        for ws, pic in views:
            await until_seq(ws, pic, seq)


async def until_seq(ws, pic, seq):
    """Applies each Frame to pic until one shows Emotion `seq`."""
    f, _ = await until_output(ws, "frame", seq, pic.apply, 20)
    return f


async def test_fixture_enrols():
    t = await enroll_fixture(srv, fx, "img", "avatar enrols")
    if t:
        tok["img"] = t


def compare(pic, raw, ref, unit, what):
    valid = np.isfinite(ref["range"]) & (ref["range"] > 0)
    ok(np.array_equal(pic.range, raw.range),
       f"{what}: PACKED range equals the FRAME_RAW viewer's exactly",
       f"{np.count_nonzero(pic.range != raw.range)} pixels differ")
    err = np.abs(pic.range * float(unit) - ref["range"])[valid]
    ok(err.max() <= unit / 2 + 1e-3,
       f"{what}: range equals core's synthesis within range_unit_mm / 2",
       f"max {err.max():.4f} mm")
    drgb = np.abs(pic.rgb.astype(np.int32) - srgb8(ref["rgb"]))[valid]
    ok(drgb.mean() <= MEAN_MAX and drgb.max() <= ERR_MAX,
       f"{what}: colour within the JPEG's error (mean <= {MEAN_MAX}, "
       f"max <= {ERR_MAX})", f"mean {drgb.mean():.2f}, max {drgb.max()}")
    diag(f"{what}: colour error mean {drgb.mean():.2f} max {drgb.max()} "
         f"over {valid.sum()} px")


async def test_packed_matches_core():
    if "img" not in tok:
        return
    vp, pic, w = await viewer(pb.FRAME_PACKED)
    vr, raw, _ = await viewer(pb.FRAME_RAW)
    p = await publisher()
    for seq, weights in ((7, W1), (8, W2)):
        await p.send(envelope(emotion=pb.Emotion(
            seq=seq, client_time_us=seq, weights=weights)))
        await until_seq(vp, pic, seq)
        await until_seq(vr, raw, seq)
        compare(pic, raw, reference(fx, weights), w.range_unit_mm,
                f"seq {seq}")
    codecs = {k[0] for k in pic.kinds}
    ok(codecs == {pb.FRAME_PACKED} and
       {k[0] for k in raw.kinds} == {pb.FRAME_RAW},
       "each viewer gets the codec it asked for", str(pic.kinds))
    keys = [k for k in pic.kinds if k[1]]
    deltas = [k for k in pic.kinds if not k[1]]
    prev = {k[3]: i for i, k in enumerate(pic.kinds)}
    ok(keys and keys[0] == pic.kinds[0] and keys[0][2] == 0 and deltas and
       all(pic.kinds[prev[d[3]] - 1][3] == d[2] for d in deltas),
       "a key frame first (base 0), then deltas against the previous Frame",
       str(pic.kinds))
    ok(pic.bytes * 3 < raw.bytes, "PACKED carries under a third of RAW's "
       "bytes", f"{pic.bytes} against {raw.bytes}")
    diag(f"bytes: PACKED {pic.bytes}, RAW {raw.bytes} "
         f"({len(pic.kinds)} and {len(raw.kinds)} frames)")
    # A key frame on request, PACKED, equal to what the deltas built.
    await vp.send(envelope(key_frame_request=pb.KeyFrameRequest()))
    env = await recv(vp)
    while env.WhichOneof("msg") != "frame":
        env = await recv(vp)
    k = Picture(w.cols, w.rows)
    k.apply(env.frame)
    ok(env.frame.key and env.frame.codec == pb.FRAME_PACKED and
       np.array_equal(k.range, pic.range),
       "KeyFrameRequest gets a PACKED key frame equal to the rebuilt image")
    n, secs = (srv.metric("omote_frames_packed_total"),
               srv.metric("omote_frame_packed_seconds_total"))
    ok(n and n >= len(pic.kinds) - 1 and secs and secs > 0,
       "/metrics counts the PACKED outputs and their worker coding time",
       f"{n} outputs, {secs} s")
    if n and secs:
        diag(f"server: {secs / n * 1e3:.2f} ms per PACKED output "
             "(key + delta)")
    for ws in (p, vp, vr):
        await ws.close()


def chained(pic):
    """A key frame first, then each delta against the Frame before it."""
    k = pic.kinds
    return bool(k) and k[0][1] and k[0][2] == 0 and all(
        f[1] or f[2] == k[i][3] for i, f in enumerate(k[1:]))


async def test_keys_coded_only_on_demand():
    """Keys are coded when a viewer needs one, not with every output: a
    steady viewer gets deltas while the key counter stands still; a late
    joiner gets a key that decodes to the steady viewer's picture."""
    if "img" not in tok:
        return
    va, pa, w = await viewer(pb.FRAME_PACKED)
    p = await publisher()
    seq = 100

    async def step(*views):
        nonlocal seq
        seq += 1
        t = seq / 30.0
        wts = [0.1 * (seq % 3), 0.0, 0.0, 0.6 + 0.6 * np.sin(2.1 * t), 0.0,
               0.6 + 0.6 * np.cos(1.3 * t)]
        await emotions(p, ((seq, wts),), *views)

    await step((va, pa))
    keys0 = srv.metric("omote_frame_packed_keys_total")
    outs0 = srv.metric("omote_frames_packed_total")
    for _ in range(12):
        await step((va, pa))
    keys1 = srv.metric("omote_frame_packed_keys_total")
    outs1 = srv.metric("omote_frames_packed_total")
    ok(keys1 == keys0 and outs1 - outs0 >= 12,
       "a steady viewer alone: no key frame coded for 12 outputs",
       f"keys {keys0} -> {keys1}, outputs {outs0} -> {outs1}")
    ok(chained(pa) and sum(k[1] for k in pa.kinds) == 1,
       "the steady viewer gets one key, then only deltas", str(pa.kinds))
    vb, pc, _ = await viewer(pb.FRAME_PACKED)
    for _ in range(4):
        await step((va, pa), (vb, pc))
    keys2 = srv.metric("omote_frame_packed_keys_total")
    ok(chained(pc) and pc.kinds[0][1] and
       np.array_equal(pc.range, pa.range),
       "a late joiner gets a key first, then deltas, rebuilding the "
       "steady viewer's range exactly", str(pc.kinds))
    ok(chained(pa), "the steady viewer's deltas stay decodable across the "
       "join", str(pa.kinds))
    ok(1 <= keys2 - keys1 <= 2, "the join codes one key (two at most: one "
       "output may be in flight)", f"keys {keys1} -> {keys2}")
    # A viewer paced by max_fps skips outputs, so each frame it is sent
    # needs a key; the steady viewer meanwhile keeps getting deltas.
    vc, pp, _ = await viewer(pb.FRAME_PACKED, max_fps=5)
    for _ in range(12):
        await step((va, pa))
    # (it got the first of these at once and, unless the host is slow,
    # skipped most of the rest; the next step's output reaches it once
    # its 200 ms have passed, however long that takes)
    await step((va, pa), (vc, pp))
    ok(chained(pp) and len(pp.kinds) >= 2 and
       np.array_equal(pp.range, pa.range),
       "a paced viewer that skips outputs gets only frames it can decode, "
       "ending at the steady viewer's range", str(pp.kinds))
    ok(chained(pa) and sum(k[1] for k in pa.kinds) == 1,
       "the steady viewer still gets only deltas", str(pa.kinds))
    diag(f"paced viewer: {len(pp.kinds)} frames, "
         f"{sum(k[1] for k in pp.kinds)} keys; server keys "
         f"{srv.metric('omote_frame_packed_keys_total')}")
    for ws in (p, va, vb, vc):
        await ws.close()

async def test_key_request_holds_only_its_viewer():
    """KeyFrameRequests from one viewer, each sent as the publisher moves
    on (a synthesis likely in flight): that viewer gets a key and decodes
    every frame; the other keeps getting deltas; no request codes more
    than one key (none for the output after it: the requester takes the
    key's output, then that output's delta)."""
    if "img" not in tok:
        return
    # The key counter is the server's: the previous test's paced viewer,
    # closed but perhaps not yet gone on the server's side, would take a
    # key of its own from the outputs below.
    await wait_metric(srv, "omote_viewers", 0, 60)
    va, pa, w = await viewer(pb.FRAME_PACKED)
    vb, pb_, _ = await viewer(pb.FRAME_PACKED)
    p = await publisher()
    await emotions(p, ((400, W1),), (va, pa), (vb, pb_))
    keys0 = srv.metric("omote_frame_packed_keys_total")
    n = 6
    for i in range(n):
        seq = 401 + i
        wts = [0.05 * i, 0.0, 0.0, 0.4 + 0.1 * i, 0.0, 0.9 - 0.1 * i]
        await p.send(envelope(emotion=pb.Emotion(
            seq=seq, client_time_us=seq, weights=wts)))
        await vb.send(envelope(key_frame_request=pb.KeyFrameRequest()))
        await until_seq(va, pa, seq)
        await until_seq(vb, pb_, seq)
    keys1 = srv.metric("omote_frame_packed_keys_total")
    ok(chained(pa) and sum(k[1] for k in pa.kinds) == 1,
       "the other viewer gets one key, then only deltas", str(pa.kinds))
    ok(chained(pb_) and sum(k[1] for k in pb_.kinds) >= 2 and
       np.array_equal(pb_.range, pa.range),
       "the requesting viewer gets keys and frames it can decode, ending "
       "at the other viewer's range", str(pb_.kinds))
    ok(1 <= keys1 - keys0 <= n, f"{n} requests code at most {n} keys",
       f"keys {keys0} -> {keys1}")
    diag(f"{n} key requests: {keys1 - keys0} keys coded, requester got "
         f"{sum(k[1] for k in pb_.kinds) - 1} keys")
    for ws in (p, va, vb):
        await ws.close()


async def test_packed_join_after_raw():
    """A PACKED viewer joining while only RAW viewers watched (the ring's
    newest PACKED output is stale) and the publisher is idle gets the
    current state, as a key frame."""
    if "img" not in tok:
        return
    vr, raw, w = await viewer(pb.FRAME_RAW)
    p = await publisher()
    await emotions(p, ((300, W2), (301, W1)), (vr, raw))
    vp, pic, _ = await viewer(pb.FRAME_PACKED)
    f = await until_seq(vp, pic, 301)
    ok(pic.kinds[0][1] and f.codec == pb.FRAME_PACKED and
       np.array_equal(pic.range, raw.range),
       "a PACKED viewer joining after RAW-only outputs gets the current "
       "state as a key frame", str(pic.kinds))
    for ws in (p, vr, vp):
        await ws.close()


async def test_unknown_codec_refused():
    if "img" not in tok:
        return
    ws = await connect(srv, "/v1/avatars/img")
    await ws.send(envelope(hello=pb.Hello(
        version=1, role=pb.VIEWER, token=tok["img"][1], mode=pb.FRAME,
        frame_codec=9)))
    good, what = await expect_error(ws, pb.BAD_MODE,
                                    contains="Hello.frame_codec 9")
    ok(good, "an unknown Hello.frame_codec is refused as BAD_MODE", what)
    await ws.close()


async def test_shutdown_is_clean():
    ok(srv.stop() == 0, "clean shutdown", srv.log_text()[-2000:])


run([test_fixture_enrols, test_packed_matches_core,
     test_keys_coded_only_on_demand, test_key_request_holds_only_its_viewer,
     test_packed_join_after_raw, test_unknown_codec_refused,
     test_shutdown_is_clean])
cleanup(tmp)
