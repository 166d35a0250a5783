"""Figures for COEFFS on the demo avatar (a benchmark, not a test: it prints
and asserts nothing timed): the size of its MeshInit and of a Coeffs
message next to MESH's, and how far a COEFFS viewer's positions are from
the MESH stream's over a sweep of weights, in the image domain (the demo as
served) and the cartesian one (the demo's files enrolled again)."""
import asyncio
import os
import re
import sys
import tempfile

import numpy as np

from omote_test import (ADMIN_TOKEN, Server, cleanup, enroll, envelope,
                        hello, pb, recv, until_output)
from test_coeffs import coeffs_positions

root = os.environ.get("OMOTE_SOURCE_ROOT", ".")
demo = os.path.join(root, "core/data/demo")
SWEEP = [[0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 0, 1], [1, 0, 0, 0, 0, 0],
         [0, 1, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0], [0, 0, 0, 0, 1, 0],
         [0.3, 0, 0.2, 1, 0, 0.5], [2, 2, 2, 2, 2, 2],
         [-0.5, -0.5, -0.5, -0.5, -0.5, -0.5]]


async def measure(srv, avatar, ptok, vtok, label):
    mv = await hello(srv, avatar, vtok, mode=pb.MESH)
    mw = (await recv(mv)).welcome
    menv = await recv(mv)
    minit = menv.mesh_init
    cv = await hello(srv, avatar, vtok, mode=pb.COEFFS)
    await recv(cv)
    cenv = await recv(cv)
    cinit = cenv.mesh_init
    p = await hello(srv, avatar, ptok, role=pb.PUBLISHER)
    await recv(p)
    n = minit.vertex_count
    pos = np.frombuffer(minit.positions, "<f4").reshape(n, 3).astype(float)
    worst, sizes, msizes, per, worst_h = 0.0, [], [], [], 0.0
    q = np.zeros((n, 3))
    for i, w in enumerate(SWEEP):
        seq = 100 + i
        await p.send(envelope(emotion=pb.Emotion(seq=seq, weights=w,
                                                 client_time_us=seq)))
        md, msz = await until_output(mv, "mesh_delta", seq, timeout=60)
        c, csz = await until_output(cv, "coeffs", seq, timeout=60)
        if md.key:
            q[:] = 0
        idx = np.frombuffer(md.vertices, "<u4")
        q[idx] = np.frombuffer(md.values, "<i2").reshape(-1, 3)
        a, _, _ = coeffs_positions(cinit, c)
        e = np.abs(a - (pos + q * mw.mesh_unit_mm)).max()
        ah, _, _ = coeffs_positions(cinit, c, half=True)
        eh = np.abs(ah - (pos + q * mw.mesh_unit_mm)).max()
        worst_h = max(worst_h, eh)
        worst = max(worst, e)
        per.append(f"{e:.4f}")
        sizes.append(csz)
        msizes.append(msz)
    print(f"{label}: {n} vertices; MeshInit MESH {menv.ByteSize()} B, "
          f"COEFFS {cenv.ByteSize()} B (psi {len(cinit.psi)} B); per frame "
          f"COEFFS {max(sizes)} B, MESH key {max(msizes)} B; COEFFS vs "
          f"MESH over {len(SWEEP)} weight sets: max {worst:.5f} mm per axis "
          f"({' '.join(per)}); were Psi binary16 (scaled as core's half "
          f"Psi), max {worst_h:.5f} mm; the slit (MeshInit.slit): "
          f"{len(minit.slit.rows)} columns, {minit.slit.ByteSize()} B "
          f"(MESH), {cinit.slit.ByteSize()} B (COEFFS)")
    for ws in (p, mv, cv):
        await ws.close()


async def main():
    if not os.path.exists(os.path.join(demo, "scan.exr")):
        print("no demo avatar in the tree")
        return 0
    tmp = tempfile.mkdtemp(prefix="omote-bcoeffs-")
    env = {"HOME": tmp, "XDG_STATE_HOME": "", "OMOTE_ADMIN_TOKEN": ADMIN_TOKEN}
    srv = Server(tmp=tmp, bare=True, env=env)
    try:
        m = re.search(r"avatar=demo&token=([0-9a-f]{32})",
                      "\n".join(srv.lines))
        tok = m.group(1)
        for _ in range(600):
            ws = await hello(srv, "demo", tok, mode=pb.COEFFS)
            e = await recv(ws, 30)
            await ws.close()
            if e.WhichOneof("msg") == "welcome":
                break
            await asyncio.sleep(0.2)
        await measure(srv, "demo", tok, tok, "demo, image domain")
        files = {k: open(os.path.join(demo, f), "rb").read() for k, f in
                 (("scan", "scan.exr"), ("lm", "landmarks.tsv"))}
        r = await enroll(srv, "democart", files["scan"],
                         files["lm"].decode(), domain="cartesian")
        if r.WhichOneof("msg") != "enrolled":
            print("cartesian enrolment failed:", r)
            return 1
        await measure(srv, "democart", r.enrolled.publish_token,
                      r.enrolled.view_token, "demo, cartesian domain")
    finally:
        srv.stop()
        cleanup(tmp)
    return 0


if __name__ == "__main__":
    sys.exit(asyncio.run(main()))
