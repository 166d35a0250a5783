"""COEFFS against the real server on loopback: a viewer that holds the view
mesh's Psi (MeshInit.psi) and gets only the RBF coefficients per frame
computes, with the formulas of proto/omote.proto, the same vertex positions
as the MESH stream (within 0.01 mm at every vertex) and the same
displacement as `omote synth --displacement` (core's direct evaluation of
eq. 4), in the image and the cartesian domain; a Coeffs message is at most
800 bytes. The demo avatar with the denser 100-point model
(core/data/dense-model.tsv) streams 100 points' Psi and alpha and matches
MESH too."""
import math
import os
import subprocess
import tempfile

import numpy as np

from exr import read_exr_float
from omote_test import (Server, cleanup, diag, enroll, envelope, head_fixture,
                        hello, ok, pb, recv, run, skip, until_output)

tmp = tempfile.mkdtemp(prefix="omote-coeffs-")
srv = Server(tmp=tmp)
fx = head_fixture(tmp)
CLI = os.environ.get("OMOTE_CLI")
tok = {}
W = [0.3, 0.0, 0.2, 1.0, 0.0, 0.5]
NAMES = ["anger", "disgust", "fear", "happiness", "sadness", "surprise"]
TOL_MM = 0.01


async def test_enroll():
    if not fx:
        skip("fixture enrols", "omote_fixture not built")
        return
    for name, domain in (("img", "image"), ("cart", "cartesian")):
        r = await enroll(srv, name, fx["scan"], fx["landmarks"],
                         domain=domain, model=fx["model"])
        ok(r.WhichOneof("msg") == "enrolled", f"{domain} avatar enrols",
           str(r))
        tok[name] = (r.enrolled.publish_token, r.enrolled.view_token)


def coeffs_positions(init, c, half=False):
    """A COEFFS viewer's vertex positions (V x 3, mm) and displacements in
    domain units, by the proto's formulas: the P(c', r', rho') form and the
    vertex shader's rotation form (both returned). half: with Psi rounded
    to binary16 as core's half Psi is (for bench_coeffs.py's figures)."""
    n, npt = init.vertex_count, init.point_count
    psi = np.frombuffer(init.psi, "<f4").reshape(n, npt).astype(np.float64)
    if half:
        s = 2.0 ** (14 - math.floor(math.log2(np.abs(psi).max())))
        psi = (psi * s).astype(np.float16).astype(np.float64) / s
    alpha = np.frombuffer(c.alpha, "<f4").reshape(npt, 3).astype(np.float64)
    d = psi @ alpha
    pos = np.frombuffer(init.positions, "<f4").reshape(n, 3).astype(
        np.float64)
    if init.domain == "cartesian":
        return pos + d, pos + d, d
    px = np.frombuffer(init.pixels, "<u4").astype(np.int64)
    col, row = px % init.cols, px // init.cols
    rho = np.hypot(pos[:, 0], pos[:, 2])
    c2 = col + d[:, 0] / init.s_c
    r2 = row + d[:, 1] / init.s_r
    rho2 = rho + d[:, 2]
    t = (c2 - init.cols / 2) * 2 * math.pi / init.cols
    a = np.stack([rho2 * np.sin(t), init.top_y_mm - r2 * init.pitch_mm,
                  rho2 * np.cos(t)], axis=1)
    phi = d[:, 0] * 2 * math.pi / (init.cols * init.s_c)
    g = rho2 / rho
    b = np.stack([g * (pos[:, 0] * np.cos(phi) + pos[:, 2] * np.sin(phi)),
                  pos[:, 1] - d[:, 1] * init.pitch_mm / init.s_r,
                  g * (pos[:, 2] * np.cos(phi) - pos[:, 0] * np.sin(phi))],
                 axis=1)
    return a, b, d


async def coeffs_check(avatar, domain, seq, points=59, files=None):
    """files: the avatar's scan, landmarks and model paths for omote synth
    (default: the head fixture's)."""
    files = files or {k: os.path.join(fx["dir"], f) for k, f in
                      (("scan", "scan.exr"), ("landmarks", "landmarks.tsv"),
                       ("model", "model.tsv"))}
    mv = await hello(srv, avatar, tok[avatar][1], mode=pb.MESH)
    mw = (await recv(mv)).welcome
    minit = (await recv(mv)).mesh_init
    cv = await hello(srv, avatar, tok[avatar][1], mode=pb.COEFFS)
    cw = (await recv(cv)).welcome
    cenv = await recv(cv)
    cinit = cenv.mesh_init
    init_bytes = cenv.ByteSize()
    n = cinit.vertex_count
    ok(cw.mode == pb.COEFFS and cinit.domain == domain == cw.domain and
       n == minit.vertex_count == cw.vertex_count and
       cinit.positions == minit.positions and
       cinit.indices == minit.indices and
       cinit.point_count == points and
       len(cinit.psi) == 4 * points * n and
       len(cinit.pixels) == 4 * n and cinit.cols == mw.cols and
       cinit.pitch_mm == mw.pitch_mm and
       not cinit.basis,
       f"{domain}: COEFFS MeshInit holds MESH's mesh, Psi and the mapping")
    ok(abs(cinit.s_r - cinit.pitch_mm) < 1e-6 and cinit.s_c > 0,
       f"{domain}: s_r is the row pitch, s_c positive",
       f"s_c {cinit.s_c} s_r {cinit.s_r}")

    q = np.zeros((n, 3), np.int32)

    def mesh_apply(dm):
        if dm.key:
            q[:] = 0
        idx = np.frombuffer(dm.vertices, "<u4")
        q[idx] = np.frombuffer(dm.values, "<i2").reshape(-1, 3)

    p = await hello(srv, avatar, tok[avatar][0], role=pb.PUBLISHER)
    await recv(p)
    await p.send(envelope(emotion=pb.Emotion(
        seq=seq, client_time_us=seq * 1000, weights=W)))
    await until_output(mv, "mesh_delta", seq, mesh_apply)
    c, size = await until_output(cv, "coeffs", seq)
    ok(list(c.weights) == [np.float32(x) for x in W] and
       c.client_time_us == seq * 1000 and c.frame_no > 0 and
       len(c.alpha) == points * 12,
       f"{domain}: Coeffs carries seq, time, frame number, weights, alpha")
    # 12 bytes a point and 45 of the rest: 753 with 59 points
    ok(size <= 800 + 12 * (points - 59),
       f"{domain}: a Coeffs message is <= {800 + 12 * (points - 59)} bytes",
       f"{size} bytes")

    a, b, d = coeffs_positions(cinit, c)
    pos = np.frombuffer(minit.positions, "<f4").reshape(n, 3).astype(
        np.float64)
    mesh = pos + q * mw.mesh_unit_mm
    err = np.abs(a - mesh).max()
    ok(err <= TOL_MM, f"{domain}: COEFFS positions equal MESH's within "
       f"{TOL_MM} mm at every vertex", f"max {err:.5f} mm")
    rot = np.abs(a - b).max()
    ok(rot < 1e-4, f"{domain}: the proto's two mappings agree",
       f"max {rot:.2e} mm")
    moving = np.frombuffer(cinit.psi, "<u4").reshape(n, points).any(axis=1)
    ok(moving.sum() > 0 and np.abs(d[~moving]).max(initial=0) == 0,
       f"{domain}: vertices with a zero Psi row stay at neutral",
       f"{moving.sum()} of {n} move")

    # omote synth --displacement: core's direct eq. 4 at every pixel.
    if CLI:
        out = os.path.join(tmp, f"{avatar}-out.exr")
        dpath = os.path.join(tmp, f"{avatar}-disp.exr")
        wt = ",".join(f"{k}={v}" for k, v in zip(NAMES, W) if v)
        r = subprocess.run([CLI, "synth", "--scan", files["scan"],
                            "--landmarks", files["landmarks"],
                            "--model", files["model"],
                            "--weights", wt, "--domain", domain, "-o", out,
                            "--displacement", dpath],
                           capture_output=True, text=True)
        ok(r.returncode == 0, f"{domain}: omote synth --displacement runs",
           r.stderr)
        if r.returncode == 0:
            ch = read_exr_float(dpath)
            px = np.frombuffer(cinit.pixels, "<u4")
            ref = np.stack([ch[k].reshape(-1)[px] for k in
                            ("dx", "dy", "dz")], axis=1).astype(np.float64)
            e = np.abs(d - ref)[moving].max()
            ok(e <= TOL_MM, f"{domain}: COEFFS displacement equals omote "
               f"synth --displacement within {TOL_MM} mm (moving vertices)",
               f"max {e:.5f} mm")
            still = np.abs(ref[~moving]).max(initial=0)
            ok(still <= 0.02 + 1e-4, f"{domain}: where Psi is zero, omote "
               "synth moves the vertex less than the region threshold",
               f"max {still:.5f} mm")
            diag(f"{domain}: vs omote synth max {e:.2e} mm")
    else:
        skip(f"{domain}: omote synth --displacement", "OMOTE_CLI not set")
    diag(f"{domain}: {n} vertices ({moving.sum()} moving), MeshInit "
         f"{init_bytes} B (psi {len(cinit.psi)} B), Coeffs {size} B, "
         f"vs MESH max {err:.5f} mm")
    await p.close()
    await mv.close()
    await cv.close()


async def test_coeffs_image():
    if "img" in tok:
        await coeffs_check("img", "image", 5)


async def test_coeffs_cartesian():
    if "cart" in tok:
        await coeffs_check("cart", "cartesian", 6)


async def test_coeffs_dense():
    """The demo avatar enrolled with the 100-point model (issue 20 item 4):
    MeshInit's point_count and Psi, Coeffs' alpha follow the model."""
    root = os.environ.get("OMOTE_SOURCE_ROOT")
    if not root:
        skip("dense model", "OMOTE_SOURCE_ROOT not set")
        return
    demo = os.path.join(root, "core", "data", "demo")
    files = {"scan": os.path.join(demo, "scan.exr"),
             "landmarks": os.path.join(demo, "landmarks.tsv"),
             "model": os.path.join(root, "core", "data", "dense-model.tsv")}
    with open(files["scan"], "rb") as f:
        scan = f.read()
    with open(files["landmarks"]) as f:
        lm = f.read()
    with open(files["model"]) as f:
        model = f.read()
    r = await enroll(srv, "dense", scan, lm, domain="image", model=model)
    ok(r.WhichOneof("msg") == "enrolled", "the demo enrols with the "
       "100-point model", str(r))
    if r.WhichOneof("msg") == "enrolled":
        tok["dense"] = (r.enrolled.publish_token, r.enrolled.view_token)
        await coeffs_check("dense", "image", 7, points=100, files=files)


async def test_coeffs_only():
    """An avatar with only COEFFS viewers (its jobs are a solve, no Psi
    alpha): outputs keep coming and show the newest weights."""
    if "img" not in tok:
        return
    cv = await hello(srv, "img", tok["img"][1], mode=pb.COEFFS)
    await recv(cv)
    await recv(cv)
    p = await hello(srv, "img", tok["img"][0], role=pb.PUBLISHER)
    await recv(p)
    for s in range(20, 25):
        await p.send(envelope(emotion=pb.Emotion(
            seq=s, client_time_us=s, weights=[0, 0, 0, 0.2 * (s - 19), 0,
                                              0])))
    c, _ = await until_output(cv, "coeffs", 24)
    ok(abs(c.weights[3] - 1.0) < 1e-6, "COEFFS-only avatar streams the "
       "newest weights")
    await p.close()
    await cv.close()


if __name__ == "__main__":
    try:
        run([test_enroll, test_coeffs_image, test_coeffs_cartesian,
             test_coeffs_dense, test_coeffs_only])
    finally:
        srv.stop()
        cleanup(tmp)
