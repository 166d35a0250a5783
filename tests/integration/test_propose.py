"""Propose on /v1/admin (issue 21, the web client's enrolment page) against
the real omote-server on loopback: the demo's glb (LeePerrySmith.glb) made
ready to enrol, its 11 points proposed with confidences, the scan, colour
image, range and six previews returned; the demo's OpenEXR scan proposed;
one point moved and previewed again from the returned scan; enrolled with
it and streamed to a viewer. Refusals: a wrong admin token judged before
the body (on a message above --max-enroll), a message above --max-enroll,
two above --max-enroll-total together, not a head (a sphere, bytes that are
no mesh), bad fields (texture size, units), bad landmarks. Figures (time to
propose, bytes) go to TAP diagnostics."""
import asyncio
import math
import os
import tempfile
import time

from omote_test import (ADMIN_TOKEN, Server, connect, diag, enroll, envelope,
                        expect_error, hello, ok, pb, recv, run, wait_until)

SRC = os.environ.get("OMOTE_SOURCE_ROOT",
                     os.path.join(os.path.dirname(__file__), "..", ".."))
GLB = os.path.join(SRC, "core", "data", "third_party", "leeperrysmith",
                   "LeePerrySmith.glb")
MAX_ENROLL = 4 << 20
MAX_TOTAL = 6 << 20
DEMO = os.path.join(SRC, "core", "data", "demo")

tmp = tempfile.mkdtemp(prefix="omote-propose-")
srv = Server(tmp=tmp, args=["--max-enroll", str(MAX_ENROLL),
                           "--max-enroll-total", str(MAX_TOTAL)])
state = {}


async def propose(token=ADMIN_TOKEN, timeout=120, **kw):
    """One Propose; returns the answer Envelope (proposal or error)."""
    ws = await connect(srv, "/v1/admin")
    try:
        await ws.send(envelope(propose=pb.Propose(admin_token=token, **kw)))
        return await recv(ws, timeout)
    finally:
        await ws.close()


def error_of(r):
    if r.WhichOneof("msg") != "error":
        return r.WhichOneof("msg")
    return f"{pb.ErrorCode.Name(r.error.code)} '{r.error.message}'"


def tsv(points, moved=None):
    """A landmark TSV of ProposedPoints; moved = (name, dcol, drow)."""
    lines = ["index\tname\tcol\trow"]
    for p in points:
        c, r = p.col, p.row
        if moved and p.name == moved[0]:
            c, r = c + moved[1], r + moved[2]
        lines.append(f"{p.index}\t{p.name}\t{c!r}\t{r!r}")
    return "\n".join(lines) + "\n"


async def test_propose_glb():
    with open(GLB, "rb") as f:
        glb = f.read()
    t0 = time.monotonic()
    r = await propose(file=glb, name="LeePerrySmith.glb", previews=True)
    wall = time.monotonic() - t0
    if not ok(r.WhichOneof("msg") == "proposal",
              "Propose of the demo's glb answers a Proposal", error_of(r)):
        return
    p = r.proposal
    names = [q.name for q in p.points]
    ok(len(p.points) == 11 and names[:2] == ["mouth_corner_r",
                                            "mouth_corner_l"] and
       names[-5:] == ["N", "M_r", "M_l", "E_r", "E_l"],
       "the 11 enrolled points in TSV order", names)
    ok(all(0 <= q.confidence <= 1 for q in p.points) and
       all(0 <= q.col < p.cols and 0 <= q.row < p.rows for q in p.points),
       "every point in the grid with a confidence in [0, 1]",
       [(q.name, q.col, q.row, q.confidence) for q in p.points])
    ok(p.cols == 512 and p.rows == 450 and p.pitch_mm > 0,
       "the scan's grid is 512 x 450", f"{p.cols} x {p.rows}")
    ok(p.scan[:4] == b"\x76\x2f\x31\x01", "Proposal.scan is an OpenEXR file")
    ok(p.image[:2] == b"\xff\xd8" and p.image[-2:] == b"\xff\xd9",
       "Proposal.image is a JPEG")
    ok(len(p.range) == p.cols * p.rows * 4, "Proposal.range is cols x rows "
       "float32", len(p.range))
    ok(len(p.previews) == 6 and all(b[:2] == b"\xff\xd8" for b in
                                    p.previews),
       "six previews, JPEG", len(p.previews))
    ok(p.landmarks.startswith("#") and "mouth_corner_r" in p.landmarks,
       "Proposal.landmarks is a landmark TSV", p.landmarks[:80])
    ok(30 < p.mm_per_unit < 70, "the glb's unit is found from the face "
       "(no units in the file)", p.mm_per_unit)
    diag(f"propose LeePerrySmith.glb ({len(glb)} B) with previews: "
         f"{p.propose_ms:.0f} ms on the server, {wall * 1e3:.0f} ms round "
         f"trip; Proposal {len(r.SerializeToString())} B (scan "
         f"{len(p.scan)}, image {len(p.image)}, range {len(p.range)}, "
         f"previews {sum(len(b) for b in p.previews)}); residual "
         f"{p.rms_mm:.2f} mm, {p.mm_per_unit:.1f} mm per unit")
    state["p"] = p
    t0 = time.monotonic()
    r = await propose(file=glb, name="LeePerrySmith.glb")
    wall = time.monotonic() - t0
    ok(r.WhichOneof("msg") == "proposal" and not r.proposal.previews and
       [(q.col, q.row) for q in r.proposal.points] ==
       [(q.col, q.row) for q in p.points],
       "a second Propose without previews proposes the same points, no "
       "previews", error_of(r))
    diag(f"propose LeePerrySmith.glb again (face model loaded), no "
         f"previews: {r.proposal.propose_ms:.0f} ms on the server, "
         f"{wall * 1e3:.0f} ms round trip")


async def test_preview_moved():
    p = state.get("p")
    if not p:
        return
    lm = tsv(p.points, ("M_l", 3.0, -1.0))
    r = await propose(file=p.scan, name="scan.exr", landmarks=lm,
                      previews=True)
    if not ok(r.WhichOneof("msg") == "proposal",
              "Propose of the returned scan with a moved point answers",
              error_of(r)):
        return
    q = r.proposal
    ml = [x for x in q.points if x.name == "M_l"][0]
    old = [x for x in p.points if x.name == "M_l"][0]
    ok(abs(ml.col - old.col - 3) < 1e-9 and abs(ml.row - old.row + 1) < 1e-9
       and ml.confidence == 1, "the moved point comes back where it was "
       "put, confidence 1", (ml.col, ml.row, old.col, old.row))
    ok(not q.scan and not q.image and not q.range,
       "with landmarks given no scan, image or range is sent again")
    ok(len(q.previews) == 6 and q.previews != p.previews,
       "six new previews, not the old ones")
    diag(f"previews of given landmarks: {q.propose_ms:.0f} ms on the server")
    state["lm"] = lm


async def test_enrol_and_stream():
    p, lm = state.get("p"), state.get("lm")
    if not lm:
        return
    r = await enroll(srv, "lps-web", p.scan, lm)
    if not ok(r.WhichOneof("msg") == "enrolled", "Enroll with the proposal's "
              "scan and the moved point", error_of(r)):
        return
    ws = await hello(srv, "lps-web", r.enrolled.view_token, mode=pb.MESH)
    try:
        env = await recv(ws, 30)
        while env.WhichOneof("msg") not in ("mesh_init", "error"):
            env = await recv(ws, 30)
        ok(env.WhichOneof("msg") == "mesh_init" and
           env.mesh_init.vertex_count > 0,
           "the enrolled avatar streams its MeshInit to a viewer",
           env.WhichOneof("msg"))
    finally:
        await ws.close()


async def test_propose_exr():
    """The demo's OpenEXR scan: the points proposed near its hand-placed
    ones (the accuracy itself is autolandmarks-accuracy's)."""
    with open(os.path.join(DEMO, "scan.exr"), "rb") as f:
        exr = f.read()
    truth = {}
    with open(os.path.join(DEMO, "landmarks.tsv")) as f:
        for line in f:
            c = line.split("\t")
            if len(c) >= 4 and c[0].isdigit():
                truth[c[1]] = (float(c[2]), float(c[3]))
    r = await propose(file=exr, name="scan.exr")
    if not ok(r.WhichOneof("msg") == "proposal", "Propose of the demo's "
              "OpenEXR scan answers a Proposal", error_of(r)):
        return
    far = [(q.name, round(q.col - truth[q.name][0], 1),
            round(q.row - truth[q.name][1], 1)) for q in r.proposal.points
           if math.hypot(q.col - truth[q.name][0],
                         q.row - truth[q.name][1]) > 8]
    ok(len(r.proposal.points) == 11 and not far and
       r.proposal.scan[:4] == b"\x76\x2f\x31\x01",
       "its 11 points are within 8 pixels of the demo's own, the scan "
       "comes back", far)
    r = await propose(file=exr, texture_rgb=bytes(12), texture_width=2,
                      texture_height=2)
    ok(r.WhichOneof("msg") == "error" and r.error.code == pb.BAD_MESSAGE and
       "goes with a mesh" in r.error.message,
       "a texture with an OpenEXR scan is refused", error_of(r))


async def test_total():
    """--max-enroll-total bounds Propose as it does Enroll: one Propose of
    3.5 MiB is held half-sent (its buffer counts), a second is refused."""
    body = envelope(propose=pb.Propose(admin_token=ADMIN_TOKEN,
                                       file=bytes(7 << 19), name="big"))
    release = asyncio.Event()

    async def parts():
        yield body[:3 << 20]
        await release.wait()
        yield body[3 << 20:]
    first = await connect(srv, "/v1/admin")
    b0 = srv.metric("omote_bytes_received_total")
    sending = asyncio.create_task(first.send(parts()))
    held = await wait_until(lambda: srv.metric("omote_bytes_received_total")
                            >= b0 + (3 << 20), 30)
    second = await connect(srv, "/v1/admin")
    await second.send(body)
    good, what = await expect_error(second, pb.TOO_LARGE, close=1009,
                                    contains="--max-enroll-total")
    ok(held and good, "a second Propose while the first is received, above "
       "--max-enroll-total together, is TOO_LARGE", what)
    release.set()
    await sending
    r = await recv(first, 60)
    ok(r.WhichOneof("msg") == "error" and r.error.code == pb.BAD_SCAN and
       "big" in r.error.message, "the first, whole, is then judged (zeros "
       "are no mesh: BAD_SCAN naming it)", error_of(r))
    await first.close()


async def test_bad_token_first():
    """A wrong token on a message above --max-enroll: BAD_TOKEN, not
    TOO_LARGE, so the token was judged from the first bytes."""
    big = bytes(MAX_ENROLL + 4096)
    ws = await connect(srv, "/v1/admin")
    await ws.send(envelope(propose=pb.Propose(admin_token="wrong" * 7,
                                              file=big)))
    good, what = await expect_error(ws, pb.BAD_TOKEN, close=1008,
                                    contains="not this server's admin token")
    ok(good, "a wrong admin token is refused before the body (BAD_TOKEN on "
       "a message above --max-enroll)", what)


async def test_too_large():
    ws = await connect(srv, "/v1/admin")
    await ws.send(envelope(propose=pb.Propose(admin_token=ADMIN_TOKEN,
                                              file=bytes(MAX_ENROLL + 1))))
    good, what = await expect_error(ws, pb.TOO_LARGE, close=1009,
                                    contains="exceeds the limit")
    ok(good, "a Propose above --max-enroll is TOO_LARGE", what)


def sphere_obj(radius=90.0, n=48):
    """A sphere of radius mm as OBJ: a mesh that is no face."""
    v, f = [], []
    for i in range(n + 1):
        th = math.pi * i / n
        for j in range(n):
            ph = 2 * math.pi * j / n
            v.append((radius * math.sin(th) * math.sin(ph),
                      radius * math.cos(th),
                      radius * math.sin(th) * math.cos(ph)))
    for i in range(n):
        for j in range(n):
            a, b = i * n + j + 1, i * n + (j + 1) % n + 1
            f.append((a, a + n, b + n))
            f.append((a, b + n, b))
    return ("".join(f"v {x:.3f} {y:.3f} {z:.3f}\n" for x, y, z in v) +
            "".join(f"f {a} {b} {c}\n" for a, b, c in f)).encode()


async def test_refusals():
    cases = [
        ("a sphere (no face)", dict(file=sphere_obj(), name="ball.obj",
                                    units_mm=1.0),
         pb.BAD_SCAN, "no face found"),
        ("bytes that are no mesh", dict(file=b"solid nonsense\n\x00\x01",
                                        name="junk.stl"),
         pb.BAD_SCAN, "junk.stl"),
        ("an empty file", dict(file=b""), pb.BAD_SCAN, "Propose.file is "
         "empty"),
        ("a texture of the wrong size", dict(file=b"v 0 0 0\n",
                                            texture_rgb=bytes(10),
                                            texture_width=2,
                                            texture_height=2),
         pb.BAD_MESSAGE, "Propose.texture_rgb is 10 bytes"),
        ("negative units", dict(file=b"v 0 0 0\n", units_mm=-2),
         pb.BAD_MESSAGE, "Propose.units_mm -2"),
        ("a name of 200 bytes", dict(file=b"v 0 0 0\n", name="n" * 200),
         pb.BAD_MESSAGE, "Propose.name is 200 bytes"),
    ]
    p = state.get("p")
    if p:
        cases.append(("landmarks off the grid",
                      dict(file=p.scan, landmarks=tsv(p.points,
                                                      ("N", 5000, 0))),
                      pb.BAD_LANDMARKS, "Propose.landmarks"))
        cases.append(("landmarks missing points",
                      dict(file=p.scan, landmarks="index\tname\tcol\trow\n"
                           "56\tN\t256\t200\n"),
                      pb.BAD_LANDMARKS, "Propose.landmarks"))
    for what, kw, code, contains in cases:
        r = await propose(**kw)
        good = (r.WhichOneof("msg") == "error" and r.error.code == code and
                not r.error.fatal and contains in r.error.message)
        ok(good, f"{what} is refused ({pb.ErrorCode.Name(code)}, not "
           f"fatal, naming '{contains}')", error_of(r))


async def test_session_goes_on():
    """After a refused Propose the session takes the next command."""
    ws = await connect(srv, "/v1/admin")
    try:
        await ws.send(envelope(propose=pb.Propose(admin_token=ADMIN_TOKEN,
                                                  file=b"")))
        a = await recv(ws)
        await ws.send(envelope(delete=pb.Delete(admin_token=ADMIN_TOKEN,
                                                avatar="lps-web")))
        b = await recv(ws, 30)
        ok(a.WhichOneof("msg") == "error" and
           b.WhichOneof("msg") in ("deleted", "error") and
           (b.WhichOneof("msg") == "deleted" or
            b.error.code == pb.UNKNOWN_AVATAR),
           "a Delete follows a refused Propose on the same session",
           f"{error_of(a)}; {error_of(b)}")
    finally:
        await ws.close()


async def test_stop():
    ok(srv.stop() == 0, "the server exits cleanly", srv.log_text()[-2000:])


run([test_propose_glb, test_preview_moved, test_enrol_and_stream,
     test_propose_exr, test_total, test_bad_token_first, test_too_large,
     test_refusals, test_session_goes_on, test_stop])
