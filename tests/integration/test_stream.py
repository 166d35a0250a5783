"""omote-server streaming: each output mode reproduces core's synthesis
within the stated quantisation, transitions ease, frames fan out to 50
viewers with a slow one converging to the last frame, and a viewer that
stops reading is disconnected as a slow consumer."""
import asyncio
import socket
import tempfile

import numpy as np
import websockets

from omote_test import (Server, cleanup, diag, enroll,
                        enroll_fixture, envelope, head_fixture,
                        hello, ok, pb, recv, reference, run, skip, srgb8,
                        wait_metric, until_output)
from omote_test import wait_until

tmp = tempfile.mkdtemp(prefix="omote-it-")
srv = Server(tmp=tmp, args=["--write-timeout", "1500", "--frame-idle", "1"])
fx = head_fixture(tmp)
tok = {}
W = [0.0, 0.0, 0.0, 1.0, 0.0, 0.5]     # happiness + half surprise


class FrameView:
    """Rebuilds a FRAME viewer's image from key frames and rectangles."""

    def __init__(self, cols, rows):
        self.range = np.zeros((rows, cols), np.uint16)
        self.rgb = np.zeros((rows, cols, 3), np.uint8)
        self.keyed = False

    def apply(self, f):
        if f.key:
            self.keyed = True
        if f.width and f.height:
            r = np.frombuffer(f.range, "<u2").reshape(f.height, f.width)
            c = np.frombuffer(f.rgb, np.uint8).reshape(f.height, f.width, 3)
            self.range[f.y:f.y + f.height, f.x:f.x + f.width] = r
            self.rgb[f.y:f.y + f.height, f.x:f.x + f.width] = c


class MeshView:
    """Rebuilds a MESH viewer's quantised displacements from deltas."""

    def __init__(self, n):
        self.q = np.zeros((n, 3), np.int32)
        self.frame_no = 0

    def apply(self, d):
        if d.key:
            self.q[:] = 0
        elif d.base_frame_no != self.frame_no:
            raise AssertionError(f"delta against {d.base_frame_no}, "
                                 f"viewer has {self.frame_no}")
        idx = np.frombuffer(d.vertices, "<u4")
        val = np.frombuffer(d.values, "<i2").reshape(-1, 3)
        self.q[idx] = val
        self.frame_no = d.frame_no


async def until_seq(ws, seq, handle, timeout=20):
    """Reads outputs, applying each, until one shows Emotion `seq`."""
    m, _ = await until_output(ws, ("frame", "mesh_delta", "basis_weights"),
                              seq, handle, timeout)
    return m


async def test_fixture_enrols_in_both_domains():
    for name, domain in (("img", "image"), ("cart", "cartesian")):
        t = await enroll_fixture(srv, fx, name, f"{domain} avatar enrols",
                                 domain)
        if not t:
            return
        tok[name] = t


async def publish(avatar, weights, seq, transition_ms=0):
    p = await hello(srv, avatar, tok[avatar][0], role=pb.PUBLISHER)
    w = await recv(p)
    assert w.WhichOneof("msg") == "welcome", w
    await p.send(envelope(emotion=pb.Emotion(
        seq=seq, client_time_us=seq * 1000, weights=weights,
        transition_ms=transition_ms)))
    return p


async def test_frame_matches_core():
    if "img" not in tok:
        return
    v = await hello(srv, "img", tok["img"][1], mode=pb.FRAME)
    w = (await recv(v)).welcome
    view = FrameView(w.cols, w.rows)
    p = await publish("img", W, 7)
    last = await until_seq(v, 7, view.apply)
    ref = reference(fx, W)
    valid = np.isfinite(ref["range"]) & (ref["range"] > 0)
    got = view.range.astype(np.float64) * w.range_unit_mm
    err = np.abs(got - ref["range"])[valid]
    ok(view.keyed and list(last.weights) == W and
       last.client_time_us == 7000,
       "FRAME output carries the seq, time and weights it shows")
    ok(np.all(view.range[~valid] == 0), "no-data pixels are 0 on the wire")
    ok(err.max() <= w.range_unit_mm / 2 + 1e-3,
       "FRAME range equals core's synthesis within range_unit_mm / 2",
       f"max error {err.max():.4f} mm")
    drgb = np.abs(view.rgb.astype(np.int32) - srgb8(ref["rgb"]))
    ok(drgb.max() <= 1, "FRAME colour equals core's (sRGB8) within 1",
       f"max {drgb.max()}")
    diag(f"FRAME: max range error {err.max():.4f} mm over {valid.sum()} px")
    # A key frame on request, equal to what the deltas built.
    await v.send(envelope(key_frame_request=pb.KeyFrameRequest()))
    env = await recv(v)
    while env.WhichOneof("msg") != "frame":
        env = await recv(v)
    k = env.frame
    kr = np.frombuffer(k.range, "<u2").reshape(k.height, k.width)
    ok(k.key and k.width == w.cols and np.array_equal(kr, view.range),
       "KeyFrameRequest gets a key frame equal to the rebuilt image")
    await p.close()
    await v.close()


async def test_mesh_matches_core():
    if "img" not in tok:
        return
    v = await hello(srv, "img", tok["img"][1], mode=pb.MESH)
    w = (await recv(v)).welcome
    init = (await recv(v)).mesh_init
    view = MeshView(init.vertex_count)
    W2 = [0.3, 0, 0.2, 0.8, 0, 0]
    p = await publish("img", W2, 9)
    await until_seq(v, 9, view.apply)
    ref = reference(fx, W2)
    ok(init.vertex_count == w.vertex_count == len(ref["mesh"]) and
       len(init.positions) == 12 * init.vertex_count and
       len(init.indices) % 12 == 0 and
       len(init.texture) == 3 * init.texture_width * init.texture_height,
       "MeshInit holds the neutral mesh, UVs, triangles and texture")
    err = np.abs(view.q * w.mesh_unit_mm - ref["mesh"])
    ok(err.max() <= w.mesh_unit_mm / 2 + 1e-4,
       "MESH reconstructed from deltas equals core's displacement within "
       "mesh_unit_mm / 2", f"max error {err.max():.5f} mm")
    diag(f"MESH: {init.vertex_count} vertices, max error "
         f"{err.max():.5f} mm, {len(init.positions) >> 10} KiB of positions")
    await p.close()
    await v.close()


async def basis_check(avatar, domain, exact):
    v = await hello(srv, avatar, tok[avatar][1], mode=pb.BASIS)
    w = (await recv(v)).welcome
    init = (await recv(v)).mesh_init
    n = init.vertex_count
    basis = [np.frombuffer(b, "<f4").reshape(n, 3) for b in init.basis]
    one = reference(fx, [0, 0, 0, 1, 0, 0], domain)["mesh"]
    ok(len(basis) == 6 and np.abs(basis[3] - one).max() < 1e-4,
       f"{domain}: basis field of happiness equals core at weight 1")
    p = await publish(avatar, W, 11)
    m = await until_seq(v, 11, lambda m: None)
    blend = sum(wk * b for wk, b in zip(m.weights, basis))
    err = np.abs(blend - reference(fx, W, domain)["mesh"]).max()
    ok(w.basis_exact == exact, f"{domain}: Welcome.basis_exact = {exact}")
    if exact:
        ok(err < 1e-3, "cartesian: blended basis equals core's synthesis",
           f"max error {err:.6f} mm")
    diag(f"BASIS {domain}: blend vs synthesis max error {err:.4f} mm")
    await p.close()
    await v.close()


async def test_basis_blend_matches_core():
    if "img" not in tok:
        return
    await basis_check("cart", "cartesian", True)
    await basis_check("img", "image", False)


async def test_full_warp_only_while_frame_viewers():
    """The full-grid warp exists only while FRAME viewers need it: MESH and
    BASIS run on the view mesh's subset warp."""
    if "cart" not in tok:
        return
    ok(await wait_metric(srv, "omote_full_warps", 0),
       "the full warp is dropped --frame-idle after the last FRAME viewer")
    m = await hello(srv, "cart", tok["cart"][1], mode=pb.MESH)
    w = (await recv(m)).welcome
    view = MeshView((await recv(m)).mesh_init.vertex_count)
    p = await publish("cart", W, 21)
    await until_seq(m, 21, view.apply)
    ok(srv.metric("omote_full_warps") == 0,
       "a MESH viewer needs no full-grid warp")
    f = await hello(srv, "cart", tok["cart"][1], mode=pb.FRAME)
    fw = await recv(f)
    ok(fw.WhichOneof("msg") == "welcome",
       "a FRAME viewer gets its Welcome before the warp is built")
    fv = FrameView(fw.welcome.cols, fw.welcome.rows)
    last = await until_seq(f, 21, fv.apply)
    ref = reference(fx, W, "cartesian")
    valid = np.isfinite(ref["range"]) & (ref["range"] > 0)
    err = np.abs(fv.range * w.range_unit_mm - ref["range"])[valid]
    ok(last.key and srv.metric("omote_full_warps") == 1 and
       err.max() <= w.range_unit_mm / 2 + 1e-3,
       "then its key frame from the lazily built warp equals core's",
       f"max error {err.max():.4f} mm")
    await f.close()
    ok(await wait_metric(srv, "omote_full_warps", 0),
       "the full warp is freed after the last FRAME viewer left")
    await p.send(envelope(emotion=pb.Emotion(seq=22, weights=[0, 0, 0, 0.5,
                                                            0, 0])))
    d = await until_seq(m, 22, view.apply)
    ok(d.seq == 22, "MESH goes on after the full warp is freed")
    await p.close()
    await m.close()


async def test_transition_eases_through_weights():
    if "img" not in tok:
        return
    v = await hello(srv, "img", tok["img"][1], mode=pb.BASIS)
    await recv(v)
    await recv(v)
    p = await publish("img", [0] * 6, 20)
    await until_seq(v, 20, lambda m: None)
    await p.send(envelope(emotion=pb.Emotion(
        seq=21, weights=[0, 0, 0, 1.5, 0, 0], transition_ms=400)))
    seen = []

    def keep(m):
        if m.seq == 21:
            seen.append(m.weights[3])
    while not seen or seen[-1] < 1.5:
        await until_seq(v, 21, keep)
    mid = [h for h in seen if 0 < h < 1.5]
    ok(len(mid) >= 3 and all(a <= b for a, b in zip(seen, seen[1:])),
       "transition_ms eases through intermediate weights at the avatar fps",
       str(seen))
    await p.close()
    await v.close()


async def test_max_fps_caps_rate_ends_on_newest():
    """Hello.max_fps caps a viewer's rate; it still ends on the newest."""
    if "img" not in tok:
        return
    v = await hello(srv, "img", tok["img"][1], mode=pb.BASIS, max_fps=4)
    await recv(v)
    await recv(v)
    p = await publish("img", [0] * 6, 300)
    got = []
    t0 = asyncio.get_running_loop().time()
    for s in range(301, 331):       # 30 emotions over one second
        await p.send(envelope(emotion=pb.Emotion(
            seq=s, weights=[0, (s % 10) / 10, 0, 0, 0, 0])))
        await asyncio.sleep(1 / 30)
    m = await until_seq(v, 330, lambda m: got.append(m.seq))
    span = asyncio.get_running_loop().time() - t0
    # At 4 per second, at most 4 * span + 1 can have been sent in the
    # window, plus one sent just before it and read inside.
    ok(len(got) <= 4 * span + 2 and m.seq == 330,
       "max_fps 4 caps the viewer's outputs and it ends on the newest",
       f"{len(got)} outputs in {span:.2f} s")
    await p.close()
    await v.close()


def small_socket(port):
    """A connected socket with a tiny receive buffer: a slow reader."""
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    s.connect(("127.0.0.1", port))
    s.setblocking(False)
    return s


async def slow_hello(avatar, token, mode):
    ws = await websockets.connect(
        srv.url(f"/v1/avatars/{avatar}"), sock=small_socket(srv.port),
        subprotocols=["omote.v1"], max_size=None, compression=None,
        ping_interval=None, max_queue=1, read_limit=4096, write_limit=4096)
    await ws.send(envelope(hello=pb.Hello(version=1, role=pb.VIEWER,
                                          token=token, mode=mode)))
    return ws


async def test_fan_out_slow_viewer_ends_on_latest():
    if "img" not in tok:
        return
    computed0 = srv.metric("omote_frames_computed_total")
    viewers = []
    for i in range(50):
        viewers.append(await hello(srv, "img", tok["img"][1],
                                   mode=(pb.MESH, pb.FRAME, pb.BASIS)[i % 3]))
    slow = await slow_hello("img", tok["img"][1], pb.FRAME)

    async def first_output(ws):
        while True:
            env = await recv(ws, 120)
            if env.WhichOneof("msg") in ("frame", "mesh_delta",
                                         "basis_weights"):
                return

    # FRAME's full-grid warp is built when its first viewer arrives (seconds
    # under a sanitizer): publish only once every viewer has its first
    # output, so that the publisher's 2.5 s all produce frames to skip.
    await asyncio.gather(*[first_output(v) for v in viewers + [slow]])
    p = await publish("img", [0] * 6, 100)
    last = 200

    async def fast(ws):
        got = []
        while True:
            env = await recv(ws, 30)
            kind = env.WhichOneof("msg")
            if kind in ("frame", "mesh_delta", "basis_weights"):
                m = getattr(env, kind)
                got.append(m.seq)
                if m.seq == last:
                    return got

    done = asyncio.Event()
    fast_done = []

    async def slowly(ws):
        # Reads a frame every 0.25 s while the publisher runs (never
        # unwritable for long: it is slow, not stuck), then catches up.
        got = []
        while True:
            if not done.is_set():
                await asyncio.sleep(0.25)
            env = await recv(ws, 30)
            kind = env.WhichOneof("msg")
            if kind == "frame":
                got.append(env.frame.seq)
                if env.frame.seq == last:
                    break
        await ws.send(envelope(stats_request=pb.StatsRequest()))
        while True:
            env = await recv(ws, 30)
            if env.WhichOneof("msg") == "stats":
                return got, env.stats

    async def fast_and_log(ws):
        got = await fast(ws)
        fast_done.append(len(got))
        return got

    async def publisher():
        # Alternating extremes: every frame changes the whole face.
        for s in range(101, last + 1):
            h = 2.0 * (s % 2)
            await p.send(envelope(emotion=pb.Emotion(
                seq=s, weights=[0, 0, 0, h, 0, 2 - h])))
            await asyncio.sleep(1 / 40)
        done.set()

    results = await asyncio.gather(publisher(), slowly(slow),
                                   *[fast_and_log(v) for v in viewers])
    slow_got, stats = results[1]
    fast_got = results[2:]
    ok(all(g[-1] == last for g in fast_got),
       "all 50 viewers end on the last frame")
    computed = srv.metric("omote_frames_computed_total") - computed0
    skips = "the slow viewer skips stale frames and ends on the last one"
    median_fast = sorted(len(g) for g in fast_got)[25]
    held = "the slow viewer does not hold the others back"
    if computed < 2 * len(slow_got):
        # A slow host (a sanitizer build) makes a frame in about the slow
        # viewer's 0.25 s: there was nothing stale to skip, and nothing
        # for the others to get ahead with.
        ok(slow_got[-1] == last, "the slow viewer ends on the last one")
        why = (f"{computed:.0f} frames made, the slow viewer read "
               f"{len(slow_got)}: frames came no faster than it read")
        skip(skips, why)
        skip(held, why)
    else:
        ok(slow_got[-1] == last and stats.frames_skipped > 0, skips,
           f"slow got {len(slow_got)} outputs, skipped "
           f"{stats.frames_skipped}")
        ok(median_fast > len(slow_got), held,
           f"fast median {median_fast} outputs, slow {len(slow_got)}")
    ok(computed <= (last - 100) + 5,
       "each frame is computed once per avatar, not per viewer",
       f"{computed} frames computed for {last - 100} emotions, 51 viewers")
    diag(f"fan-out: {computed:.0f} frames computed, slow viewer got "
         f"{len(slow_got)} (skipped {stats.frames_skipped}), fast median "
         f"{median_fast}, {srv.metric('omote_bytes_sent_total') / 1e6:.1f} MB "
         "sent in all")
    for v in viewers + [slow, p]:
        await v.close()


async def test_slow_consumer_closed():
    if "img" not in tok:
        return
    before = srv.metric("omote_slow_consumers_total")
    stuck = await slow_hello("img", tok["img"][1], pb.FRAME)
    p = await publish("img", [0] * 6, 500)
    # Loopback send buffers take about a megabyte: ask for key frames
    # (each the whole grid) so that the stuck viewer's socket fills up.
    for s in range(501, 560):
        h = (s % 20) / 10.0
        await p.send(envelope(emotion=pb.Emotion(seq=s,
                                                 weights=[h, 0, 0, 0, 0, 0])))
        try:
            await stuck.send(envelope(
                key_frame_request=pb.KeyFrameRequest()))
        except websockets.ConnectionClosed:
            pass    # closed by the server already
        await asyncio.sleep(1 / 30)
    # the state: the sweep has closed it (a generous bound, not a figure)
    await wait_until(
        lambda: srv.metric("omote_slow_consumers_total") > before, 60)
    ok(srv.metric("omote_slow_consumers_total") == before + 1,
       "a viewer unwritable past --write-timeout is closed and counted")
    ok(p.open, "the publisher is undisturbed")
    await p.close()
    stuck.transport.abort()


async def test_shutdown_is_clean():
    ok(srv.stop() == 0, "clean shutdown", srv.log_text()[-2000:])


run([test_fixture_enrols_in_both_domains, test_frame_matches_core,
     test_mesh_matches_core, test_basis_blend_matches_core,
     test_full_warp_only_while_frame_viewers,
     test_transition_eases_through_weights,
     test_max_fps_caps_rate_ends_on_newest,
     test_fan_out_slow_viewer_ends_on_latest, test_slow_consumer_closed,
     test_shutdown_is_clean])
cleanup(tmp)
