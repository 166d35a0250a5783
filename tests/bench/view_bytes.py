#!/usr/bin/python3
"""Bytes per viewer in steady animation (issue 6: mesh <= 30 KB per frame,
basis <= 64 B per frame after set-up) on the demo avatar.

  /usr/bin/python3 tests/bench/view_bytes.py BUILD [--frames N] [-- SERVER-ARGS]

Starts omote-server (port 0, its defaults plus SERVER-ARGS, e.g.
--view-vertices 5000), connects one MESH and one BASIS viewer to the demo
avatar, publishes a blend that changes every frame at 30 Hz (N frames,
default 90) and prints JSON: Welcome.vertex_count, MeshInit bytes of each
mode, and the median and largest MeshDelta and BasisWeights envelopes
(the bytes of one WebSocket message, as sent).
"""
import asyncio
import math
import os
import re
import subprocess
import sys
import json

import websockets

build = sys.argv[1]
sys.path.insert(0, os.path.join(build, "tests"))
import omote_pb2 as pb  # noqa: E402

FRAMES = int(sys.argv[sys.argv.index("--frames") + 1]) if "--frames" in sys.argv else 90
EXTRA = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []


def env(**kw):
    return pb.Envelope(**kw).SerializeToString()


async def viewer(url, token, mode, sizes, done):
    async with websockets.connect(url, subprotocols=["omote.v1"],
                                  max_size=1 << 28) as ws:
        await ws.send(env(hello=pb.Hello(version=1, role=pb.VIEWER,
                                         token=token, mode=mode)))
        while not done.is_set():
            try:
                raw = await asyncio.wait_for(ws.recv(), 1)
            except asyncio.TimeoutError:
                continue
            m = pb.Envelope.FromString(raw)
            kind = m.WhichOneof("msg")
            sizes.setdefault(kind, []).append(len(raw))
            if kind == "welcome":
                sizes["vertex_count"] = m.welcome.vertex_count


async def main():
    srv = subprocess.Popen([f"{build}/server/omote-server", "--port", "0",
                            "--store", f"/tmp/omote-view-bytes-{os.getpid()}",
                            *EXTRA],
                           stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                           text=True,
                           env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    port = token = None
    while token is None:
        line = srv.stdout.readline()
        m = re.search(r"127\.0\.0\.1:(\d+)/", line)
        port = port or (m and m.group(1))
        t = re.search(r"token=([0-9a-f]+)", line)
        token = t and t.group(1)
    url = f"ws://127.0.0.1:{port}/v1/avatars/demo"
    try:
        for _ in range(100):    # the demo avatar precomputes
            async with websockets.connect(url, subprotocols=["omote.v1"]) as ws:
                await ws.send(env(hello=pb.Hello(version=1, role=pb.VIEWER,
                                                 token=token, mode=pb.BASIS)))
                if pb.Envelope.FromString(await ws.recv()).WhichOneof("msg") == "welcome":
                    break
            await asyncio.sleep(0.2)
        done = asyncio.Event()
        mesh, basis = {}, {}
        tasks = [asyncio.create_task(viewer(url, token, pb.MESH, mesh, done)),
                 asyncio.create_task(viewer(url, token, pb.BASIS, basis, done))]
        async with websockets.connect(url, subprotocols=["omote.v1"]) as p:
            await p.send(env(hello=pb.Hello(version=1, role=pb.PUBLISHER,
                                            token=token)))
            await p.recv()
            await asyncio.sleep(1)
            for s in range(1, FRAMES + 1):
                t = s / 30
                w = [0.3 + 0.3 * math.sin(t), 0, 0.2 * (1 + math.sin(2 * t)),
                     0.8 + 0.5 * math.sin(1.3 * t), 0, 0.5 + 0.5 * math.cos(t)]
                await p.send(env(emotion=pb.Emotion(seq=s, weights=w)))
                await asyncio.sleep(1 / 30)
            await asyncio.sleep(1)
        done.set()
        await asyncio.gather(*tasks)
    finally:
        srv.terminate()
        srv.wait()
        subprocess.run(["rm", "-rf", f"/tmp/omote-view-bytes-{os.getpid()}"])

    def stats(v):
        v = sorted(v[1:])   # the first delta is the key against neutral
        return {"n": len(v), "median": v[len(v) // 2], "max": v[-1]} if v else None

    print(json.dumps({
        "vertex_count": mesh.get("vertex_count"),
        "mesh_init_bytes": mesh["mesh_init"][0],
        "basis_init_bytes": basis["mesh_init"][0],
        "mesh_delta_bytes": stats(mesh.get("mesh_delta", [])),
        "basis_weights_bytes": stats(basis.get("basis_weights", [])),
    }, indent=1))


asyncio.run(main())
