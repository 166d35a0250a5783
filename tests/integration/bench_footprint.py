"""Footprint of one avatar, for sizing deployments (deploy/k8s): resident
memory added by enrolling a synthetic head of a few grid widths, and the
mean synthesis time per frame with a FRAME and a MESH viewer, one worker
(OPENBLAS_NUM_THREADS=1, as deployed).
Prints figures; asserts nothing (meson test --benchmark deploy-footprint)."""
import asyncio
import tempfile

import websockets

from omote_test import (Server, cleanup, enroll, envelope, head_fixture,
                        hello, pb, recv, web_root)

tmp = tempfile.mkdtemp(prefix="omote-bench-")
web_root(tmp)
srv = Server(tmp=tmp, args=["--workers", "1"])


async def drain(ws):
    """Reads what is queued: a full queue would stall the close handshake."""
    try:
        while True:
            await asyncio.wait_for(ws.recv(), 0.2)
    except (asyncio.TimeoutError, websockets.ConnectionClosed):
        pass


async def one(cols, rows):
    rss0 = srv.rss_kb()
    fx = head_fixture(tmp, cols, rows)
    r = await enroll(srv, f"bench-{cols}-{rows}", fx["scan"], fx["landmarks"],
                     model=fx["model"])
    e = r.enrolled
    rss1 = srv.rss_kb()
    pub = await hello(srv, f"bench-{cols}-{rows}", e.publish_token,
                      role=pb.PUBLISHER)
    await recv(pub)
    viewers = []
    for mode in (pb.FRAME, pb.MESH):
        v = await hello(srv, f"bench-{cols}-{rows}", e.view_token, mode=mode)
        await recv(v)
        viewers.append(v)
    c0 = srv.metric("omote_synth_seconds_count")
    s0 = srv.metric("omote_synth_seconds_sum")
    for i in range(60):
        await pub.send(envelope(emotion=pb.Emotion(
            seq=i + 1, weights=[0, 0, 0, 0.02 * i, 0, 0.01 * i])))
        await asyncio.sleep(1 / 30)
    await asyncio.sleep(0.5)
    n = srv.metric("omote_synth_seconds_count") - c0
    t = srv.metric("omote_synth_seconds_sum") - s0
    print(f"{cols} x {rows}: enrolment {e.precompute_ms:.0f} ms, "
          f"+{(rss1 - rss0) / 1024:.1f} MiB resident, {e.region_vertices} "
          f"moving vertices; {n:.0f} frames, {t / max(n, 1) * 1e3:.2f} ms "
          f"each (FRAME + MESH), RSS with viewers {srv.rss_kb() / 1024:.1f}"
          " MiB", flush=True)
    for ws in [pub, *viewers]:
        await drain(ws)
        await ws.close()


async def main():
    # 512 x 450 is the Cyberware grid of the thesis, the size that counts.
    for cols, rows in ((128, 112), (512, 112), (512, 450)):
        await one(cols, rows)

try:
    asyncio.run(main())
finally:
    srv.stop()
    cleanup(tmp)
