"""omote-server against the findings of issue 23 (hardening, round 2), each
reproduced as the probe did it and checked to be refused, bounded or fixed:
decompression bombs (3), NUL bytes in strings (5), store permissions (6),
implausible numbers and their messages (9), tokens that survive a retried
enrolment (10). Figures (time, RSS) go to TAP diagnostics; no assertion
depends on the host's speed."""
import asyncio
import os
import signal
import socket
import stat
import struct
import tempfile
import time
import zlib

import numpy as np
import websockets

import omote_test

from http_answers import check_http_answers
from omote_test import (ADMIN_TOKEN, Server, connect, diag, enroll, envelope,
                        expect_error, exr_bytes, exr_header, head_fixture, hello,
                        make_head, ok, pb, recv, run, skip, wait_until)

tmp = tempfile.mkdtemp(prefix="omote-harden-")
srv = Server(tmp=tmp)
fx = head_fixture(tmp, 64, 56)
tok = {}


def zip_exr(cols, rows, pitch=2.0, top_y=100.0):
    """A ZIP-compressed scanline EXR of cols x rows with every sample 0:
    each 16-line chunk deflates to a few hundred bytes, so 4096 x 4096 is a
    ~300 kB file that declares 168 MB of pixels (the probe's bomb)."""
    hdr = exr_header(cols, rows, pitch, top_y, compression=3)
    chunks = (rows + 15) // 16
    blob = zlib.compress(bytes(16 * cols * 10), 9)
    table_end = len(hdr) + 8 * chunks
    offsets, body, at = [], [], table_end
    for k in range(chunks):
        lines = min(16, rows - 16 * k)
        data = blob if lines == 16 else \
            zlib.compress(bytes(lines * cols * 10), 9)
        offsets.append(at)
        body.append(struct.pack("<ii", 16 * k, len(data)) + data)
        at += 8 + len(data)
    return hdr + struct.pack(f"<{chunks}Q", *offsets) + b"".join(body)


def asan(server):
    with open(f"/proc/{server.proc.pid}/maps") as f:
        return "libasan" in f.read()


async def refused(what, scan, lm, code, contains, model="", avatar="bad"):
    r = await enroll(srv, avatar, scan, lm, model=model)
    kind = r.WhichOneof("msg")
    got = f"{pb.ErrorCode.Name(r.error.code)} '{r.error.message}'" \
        if kind == "error" else kind
    good = kind == "error" and r.error.code == code and \
        contains in r.error.message
    ok(good, what, f"got {got}, expected {pb.ErrorCode.Name(code)} "
       f"containing '{contains}'")
    return r.error.message if kind == "error" else ""


async def test_enroll_fixture():
    if not fx:
        skip("hardening tests with an avatar", "omote_fixture not built")
        return
    r = await enroll(srv, "fx", fx["scan"], fx["landmarks"],
                     model=fx["model"])
    ok(r.WhichOneof("msg") == "enrolled", "fixture enrolled", str(r))
    tok["pub"], tok["view"] = (r.enrolled.publish_token,
                               r.enrolled.view_token)


async def test_decompression_bomb():
    """Finding 3: a ZIP EXR declaring 4096 x 4096 is refused from its
    header, in bounded memory, while another avatar's viewer is served."""
    bomb = zip_exr(4096, 4096)
    diag(f"bomb: {len(bomb)} bytes declaring 4096 x 4096 "
         f"({4096 * 4096 * 10 >> 20} MiB of samples)")
    viewer = None
    if "view" in tok:
        viewer = await hello(srv, "fx", tok["view"], mode=pb.MESH)
        first = await recv(viewer)
        ok(first.WhichOneof("msg") == "welcome", "a viewer of fx before "
           "the bomb", str(first))
    rss0 = srv.rss_kb()
    t0 = time.time()
    _, lm = make_head()
    msg = await refused("a 4096 x 4096 ZIP bomb is refused as BAD_SCAN "
                        "naming the pixel limit", bomb, lm, pb.BAD_SCAN,
                        "16777216 pixels; a scan has at most 2097152")
    dt = time.time() - t0
    grown = srv.rss_kb() - rss0
    diag(f"bomb refused in {dt * 1e3:.0f} ms, RSS {rss0 / 1024:.1f} -> "
         f"{(rss0 + grown) / 1024:.1f} MB: '{msg}'")
    ok(grown < 32 * 1024, "the refused bomb leaves RSS within 32 MB",
       f"+{grown / 1024:.1f} MB")
    ok(not msg.startswith("scan: scan:"), "the message names its source "
       "once", msg)
    if viewer:
        kinds = [(await recv(viewer)).WhichOneof("msg") for _ in range(2)]
        ok(kinds == ["mesh_init", "mesh_delta"],
           "the other avatar's viewer is served across the bomb", str(kinds))
        await viewer.close()
    # 8192 x 8192: within the per-axis bounds, over the pixel limit
    t0 = time.time()
    await refused("an 8192 x 8192 ZIP bomb is refused too",
                  zip_exr(8192, 8192), lm, pb.BAD_SCAN, "67108864 pixels")
    diag(f"8192 x 8192 bomb refused in {(time.time() - t0) * 1e3:.0f} ms")


async def test_biggest_scan_accepted():
    """The biggest grid within OM_SCAN_MAX_PIXELS (2048 x 1024) enrols;
    its time and memory are figures for deploy/docs/hardening.md."""
    if not os.environ.get("OMOTE_BIG_SCAN"):
        skip("a 2048 x 1024 scan enrols", "figures only: OMOTE_BIG_SCAN=1")
        return
    big = head_fixture(tmp, 2048, 1024)
    # the coarsest view mesh of 2 Mpx has 12,220 vertices: above the
    # default --view-vertices 2900, which alone allows about 0.5 Mpx
    s = Server(tmp=tempfile.mkdtemp(prefix="omote-harden-big-"),
               args=["--view-vertices", "12500"])
    try:
        rss0, peak = s.rss_kb(), [0]

        async def sample():
            while True:
                peak[0] = max(peak[0], s.rss_kb())
                await asyncio.sleep(0.05)
        sampler = asyncio.ensure_future(sample())
        t0 = time.time()
        r = await enroll(s, "big", big["scan"], big["landmarks"],
                         model=big["model"])
        dt = time.time() - t0
        sampler.cancel()
        ok(r.WhichOneof("msg") == "enrolled", "a 2048 x 1024 scan enrols",
           str(r)[:300])
        diag(f"2048 x 1024 ({len(big['scan'])} bytes): enrolled in "
             f"{dt:.1f} s, RSS {rss0 / 1024:.0f} MB before, peak "
             f"{peak[0] / 1024:.0f} MB, {s.rss_kb() / 1024:.0f} MB after")
    finally:
        s.stop()


async def test_enrolment_leaves_a_worker():
    """Finding 3, the other avatars' side: with two workers and two large
    enrolments in flight, an emotion published meanwhile is shown before
    either enrolment is done (enrolments run on workers - 1 threads). An
    ordering, not a time: enrolment takes seconds, a synthesis milliseconds."""
    if not fx:
        return
    big = head_fixture(tmp, 1024, 448)
    s = Server(tmp=tempfile.mkdtemp(prefix="omote-harden-lane-"),
               args=["--workers", "2"])
    try:
        r = await enroll(s, "fx", fx["scan"], fx["landmarks"],
                         model=fx["model"])
        pub, view = r.enrolled.publish_token, r.enrolled.view_token
        v = await hello(s, "fx", view, mode=pb.MESH)   # synthesised
        p = await hello(s, "fx", pub, role=pb.PUBLISHER)
        for ws in (v, p):
            assert (await recv(ws)).WhichOneof("msg") == "welcome"
        jobs = [asyncio.ensure_future(enroll(s, f"big{k}", big["scan"],
                                             big["landmarks"],
                                             model=big["model"]))
                for k in range(2)]
        # both queued: the server counts them as in flight
        await wait_until(lambda: "enrolling 'big1'" in s.log_text() and
                         "enrolling 'big0'" in s.log_text(), 60)
        t0 = time.time()
        await p.send(envelope(emotion=pb.Emotion(seq=7, weights=[0, 0, 0,
                                                                 1, 0, 0])))
        while True:
            env = await recv(v, 60)
            if env.WhichOneof("msg") == "mesh_delta" and \
                    env.mesh_delta.seq == 7:
                break
        t_out = time.time() - t0
        # the server's own count: the fixture only, neither big one yet
        done = s.metric("omote_enrolments_total") - 1
        ok(done == 0, "an emotion published during two large enrolments is "
           "shown before either is done", f"{done:.0f} of 2 done first")
        res = await asyncio.gather(*jobs)
        diag(f"output {t_out * 1e3:.0f} ms after the emotion; the two "
             f"1024 x 448 enrolments done {time.time() - t0:.1f} s after it")
        ok(all(x.WhichOneof("msg") == "enrolled" for x in res),
           "both large enrolments succeed", str(res)[:300])
        for ws in (v, p):
            await ws.close()
    finally:
        ok(s.stop() == 0, "server exits cleanly")


async def test_nul_in_strings():
    """Finding 5: a NUL inside any string is refused (BAD_MESSAGE), never
    cut: tokens, avatar ids, landmark text."""
    if "pub" not in tok:
        return
    for role, t, name in ((pb.PUBLISHER, tok["pub"], "publish"),
                          (pb.VIEWER, tok["view"], "view")):
        ws = await connect(srv, "/v1/avatars/fx")
        await ws.send(envelope(hello=pb.Hello(
            version=1, role=role, token=t + "\0junk", mode=pb.MESH)))
        good, what = await expect_error(ws, pb.BAD_MESSAGE, close=1007,
                                        contains="Hello.token holds a NUL")
        ok(good, f"a {name} token followed by NUL and junk is refused", what)
    ws = await connect(srv, "/v1/admin")
    _, lm = make_head()
    await ws.send(envelope(enroll=pb.Enroll(
        admin_token=ADMIN_TOKEN + "\0junk", avatar="nul", scan=b"x",
        landmarks=lm)))
    # read from the message's first bytes, before the rest is buffered
    good, what = await expect_error(ws, pb.BAD_TOKEN,
                                    contains="not this server's admin token")
    ok(good, "an admin token followed by NUL and junk is refused", what)
    await ws.close()
    r = await enroll(srv, "ok\0../../escape", fx["scan"], fx["landmarks"])
    ok(r.WhichOneof("msg") == "error" and r.error.code == pb.BAD_MESSAGE and
       "Enroll.avatar holds a NUL" in r.error.message,
       "the avatar id 'ok\\0../../escape' is refused, not enrolled as 'ok'",
       str(r))
    ok(not os.path.exists(os.path.join(srv.store, "avatars", "ok")),
       "no avatar 'ok' in the store")
    cut = fx["landmarks"].replace("\n56\t", "\n\0" + "56\t", 1)
    r = await enroll(srv, "nul", fx["scan"], cut)
    ok(r.WhichOneof("msg") == "error" and
       "Enroll.landmarks holds a NUL" in r.error.message,
       "landmark lines after a NUL are refused, not dropped", str(r))


async def test_long_admin_token():
    """Finding 5: an admin token longer than 255 characters is compared
    whole (it was cut at 255); one over 1024 is refused at start."""
    if not fx:
        return
    long_tok = "x" * 300
    s = Server(tmp=tempfile.mkdtemp(prefix="omote-harden-tok-"),
               env={"OMOTE_ADMIN_TOKEN": long_tok})
    try:
        r = await enroll(s, "t", fx["scan"], fx["landmarks"],
                         model=fx["model"], token=long_tok[:255])
        ok(r.WhichOneof("msg") == "error" and r.error.code == pb.BAD_TOKEN,
           "the first 255 characters of a 300-character admin token are "
           "refused", str(r))
        r = await enroll(s, "t", fx["scan"], fx["landmarks"],
                         model=fx["model"], token=long_tok)
        ok(r.WhichOneof("msg") == "enrolled",
           "the whole 300-character admin token is accepted", str(r)[:200])
    finally:
        ok(s.stop() == 0, "server with a long admin token exits cleanly")
    try:
        Server(tmp=tempfile.mkdtemp(prefix="omote-harden-tok-"),
               env={"OMOTE_ADMIN_TOKEN": "y" * 1025})
        ok(False, "an admin token of 1025 characters is refused at start")
    except RuntimeError as e:
        ok("longer than 1024 characters" in str(e),
           "an admin token of 1025 characters is refused at start", str(e))


def modes(path):
    bad = []
    for root, dirs, files in os.walk(path):
        for d in dirs:
            m = stat.S_IMODE(os.stat(os.path.join(root, d)).st_mode)
            if m != 0o700:
                bad.append(f"{os.path.join(root, d)} {m:o}")
        for f in files:
            m = stat.S_IMODE(os.stat(os.path.join(root, f)).st_mode)
            if m != 0o600:
                bad.append(f"{os.path.join(root, f)} {m:o}")
    return bad


async def test_store_is_private():
    """Finding 6: biometric data is not world-readable: every file of the
    store 0600, every directory 0700, whatever the caller's umask."""
    if "pub" not in tok:
        return
    bad = modes(srv.store)
    ok(not bad and stat.S_IMODE(os.stat(srv.store).st_mode) == 0o700,
       "store files are 0600 and directories 0700", "\n".join(bad[:10]))
    old = os.umask(0o022)
    try:
        d = tempfile.mkdtemp(prefix="omote-harden-mode-")
        s = Server(tmp=d)
        r = await enroll(s, "m", fx["scan"], fx["landmarks"],
                         model=fx["model"])
        ok(r.WhichOneof("msg") == "enrolled", "enrolled under umask 022")
        ok(s.stop() == 0, "server exits cleanly")
        bad = modes(s.store)
        ok(not bad, "under umask 022 too", "\n".join(bad[:10]))
    finally:
        os.umask(old)


async def test_implausible_input():
    """Finding 9: numbers no head can have are refused naming the real
    culprit; messages are short and name their source once."""
    if not fx:
        return
    scan, lm = fx["scan"], fx["landmarks"]
    rows = lm.splitlines()
    i = next(k for k, l in enumerate(rows) if l.startswith("44\t"))
    f = rows[i].split("\t")
    wild = "\n".join(rows[:i] + ["\t".join(f[:2] + ["1e9", f[3]])] +
                     rows[i + 1:]) + "\n"
    await refused("a landmark column of 1e9 is refused", scan, wild,
                  pb.BAD_LANDMARKS, "col: 1e+09 is outside 0 .. 8192")
    wild = "\n".join(rows[:i] + ["\t".join(f[:2] + ["-1e9", f[3]])] +
                     rows[i + 1:]) + "\n"
    await refused("a landmark column of -1e9 is refused", scan, wild,
                  pb.BAD_LANDMARKS, "col: -1e+09 is outside 0 .. 8192")
    wild = "\n".join(rows[:i] + ["\t".join(f[:2] + ["500", f[3]])] +
                     rows[i + 1:]) + "\n"
    await refused("a landmark off the 64 x 56 scan is refused", scan, wild,
                  pb.BAD_LANDMARKS, "is outside the scan's 64 x 56 pixels")
    msg = await refused("a landmark at 1e308 gives a short message", scan,
                        "\n".join(rows[:i] + ["\t".join(f[:3] + ["1e308"])]
                                  + rows[i + 1:]) + "\n",
                        pb.BAD_LANDMARKS, "row: 1e+308 is outside")
    ok(len(msg) < 160, "... under 160 characters", f"{len(msg)}: {msg}")
    ok(not msg.startswith("landmarks: landmarks:"),
       "... naming its source once", msg)
    # mouth corners swapped left / right
    r43 = next(k for k, l in enumerate(rows) if l.startswith("43\t"))
    a, b = rows[r43].split("\t"), rows[i].split("\t")
    sw = list(rows)
    sw[r43] = "\t".join(a[:2] + b[2:])
    sw[i] = "\t".join(b[:2] + a[2:])
    await refused("swapped mouth corners are refused", scan,
                  "\n".join(sw) + "\n", pb.BAD_LANDMARKS,
                  "mouth_corner_l (col")
    # a model whose changes are x 1e30
    mrows = fx["model"].splitlines()
    hdr = next(k for k, l in enumerate(mrows) if l.startswith("index\t"))
    out = mrows[:hdr + 1]
    for l in mrows[hdr + 1:]:
        c = l.split("\t")
        out.append("\t".join(c[:5] + [repr(float(v) * 1e30)
                                      for v in c[5:23]] + c[23:]))
    await refused("a model with changes x 1e30 is refused", scan, lm,
                  pb.ENROLL_FAILED, "is outside -2 .. 2 (head-frame units",
                  model="\n".join(out) + "\n")
    # pitch 3e38 and 1e-38 name the pitch, not the landmarks
    z = np.full((56, 64), 80, np.float32)
    rgb = np.full((56, 64, 3), 0.5)
    for p in (3e38, 1e-38):
        await refused(f"a pitch of {p:g} mm is refused naming the pitch",
                      exr_bytes(z, rgb, p, 0), lm, pb.BAD_SCAN,
                      "attribute omoteRowPitch:")
    # a UTF-8 BOM at the start of the landmark TSV is accepted
    r = await enroll(srv, "bom", scan, "\ufeff" + lm, model=fx["model"])
    ok(r.WhichOneof("msg") == "enrolled",
       "landmarks starting with a UTF-8 BOM enrol", str(r)[:300])
    m = await refused("a broken scan's message names 'scan' once",
                      b"v/1\x01" + b"\0" * 64, lm, pb.BAD_SCAN, "scan")
    ok(not m.startswith("scan: scan:"), "... not 'scan: scan:'", m)


async def test_retried_enrolment_keeps_working_tokens():
    """Finding 10: Enroll with a request_id gets the same tokens when sent
    again (a client whose Enrolled reply was lost), so the retry ends with
    tokens that work; without one a re-enrolment rotates them."""
    global srv
    if not fx:
        return
    first = await enroll_rid("rt", "req-7f3a")
    again = await enroll_rid("rt", "req-7f3a")
    ok(first.WhichOneof("msg") == "enrolled" and
       again.WhichOneof("msg") == "enrolled", "both enrolments succeed")
    ok(first.enrolled.publish_token == again.enrolled.publish_token and
       first.enrolled.view_token == again.enrolled.view_token,
       "the retried Enroll gets the same tokens")
    v = await hello(srv, "rt", first.enrolled.view_token)
    env = await recv(v)
    ok(env.WhichOneof("msg") == "welcome",
       "the first reply's view token works after the retry", str(env))
    await v.close()
    other = await enroll_rid("rt", "req-other")
    ok(other.enrolled.view_token != first.enrolled.view_token,
       "another request id rotates the tokens")
    plain = await enroll(srv, "rt", fx["scan"], fx["landmarks"],
                         model=fx["model"])
    ok(plain.enrolled.view_token not in (first.enrolled.view_token,
                                         other.enrolled.view_token),
       "an Enroll without a request id makes new tokens")
    r = await enroll_rid("rt", "has space")
    ok(r.WhichOneof("msg") == "error" and r.error.code == pb.BAD_MESSAGE,
       "a request id with a space is refused", str(r))
    # and across a kill -9 after the store's rename: the retry's tokens are
    # the stored ones (the store's secret survives the restart)
    srv.kill9()
    srv = Server(tmp=tmp, store=srv.store)
    again = await enroll_rid("rt", "req-other")
    v = await hello(srv, "rt", other.enrolled.view_token)
    env = await recv(v, 30)
    ok(again.enrolled.view_token == other.enrolled.view_token and
       env.WhichOneof("msg") in ("welcome", "error") and
       (env.WhichOneof("msg") == "welcome" or env.error.code == pb.NOT_READY),
       "after kill -9 and a restart the retry gets the same tokens",
       str(env))
    await v.close()


async def enroll_rid(avatar, rid):
    ws = await connect(srv, "/v1/admin")
    try:
        await ws.send(envelope(enroll=pb.Enroll(
            admin_token=ADMIN_TOKEN, avatar=avatar, scan=fx["scan"],
            landmarks=fx["landmarks"], model=fx["model"], request_id=rid)))
        env = await recv(ws, 60)
        while env.WhichOneof("msg") == "progress":
            env = await recv(ws, 60)
        return env
    finally:
        await ws.close()


async def test_http_answers():
    """Finding 7: what lws dropped without a word gets a status."""
    check_http_answers(srv)


def cpu_s(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


async def test_fd_exhaustion():
    """Finding 2: with the open-file limit at 200, 260 TCP connections that
    never send a request: no busy loop, no log flood, /healthz answers, and
    the idle ones are closed after --handshake-timeout."""
    wrap = os.path.join(tmp, "nofile-200.sh")
    with open(wrap, "w") as f:
        f.write("#!/bin/sh\nulimit -Sn 200 && ulimit -Hn 200 && "
                f"exec '{omote_test.SERVER}' \"$@\"\n")
    os.chmod(wrap, 0o755)
    real, omote_test.SERVER = omote_test.SERVER, wrap
    try:
        s = Server(tmp=tempfile.mkdtemp(prefix="omote-harden-fd-"),
                   args=["--handshake-timeout", "3"])
    finally:
        omote_test.SERVER = real
    try:
        socks = []
        for _ in range(260):
            socks.append(socket.create_connection(("127.0.0.1", s.port)))
        log0, cpu0, t0 = len(s.log_text()), cpu_s(s.proc.pid), time.time()

        def health():
            try:
                return s.http("/healthz")[0] == 200
            except OSError:
                return False    # refused while every pending one is young
        # a health checker retries: once the silent ones are a second old,
        # a newcomer closes the oldest of them
        got = await wait_until(health, 20)
        t_health = time.time() - t0
        ok(got, "/healthz answers while 260 idle connections press on a "
           "200-descriptor limit")
        # the state: every idle socket closed by the server
        for k in socks:
            k.settimeout(30)
        closed = 0
        for k in socks:
            try:
                if k.recv(1) == b"":
                    closed += 1
            except ConnectionResetError:
                closed += 1
            except socket.timeout:
                pass
        dt = time.time() - t0
        cpu = cpu_s(s.proc.pid) - cpu0
        logged = len(s.log_text()) - log0
        ok(closed == 260, "every idle connection is closed by the server "
           "(evicted or timed out)", f"{closed} of 260")
        diag(f"260 idle connections, limit 200: /healthz 200 after "
             f"{t_health:.1f} s; all closed within {dt:.1f} s, "
             f"server CPU {cpu:.2f} s ({100 * cpu / dt:.0f} %), log "
             f"+{logged} bytes")
        ok(logged < 64 * 1024, "the log grew by less than 64 kB", logged)
        ok(s.alive(), "the server is alive")
        st, _ = s.http("/healthz")
        ok(st == 200, "/healthz answers afterwards", st)
        for k in socks:
            k.close()
    finally:
        ok(s.stop() == 0, "server with 200 descriptors exits cleanly")


async def test_emfile_pauses_accepting():
    """Finding 2, the accept() failure itself: the running server's soft
    open-file limit lowered (prlimit) to what it holds plus 8, then 40
    idle connections: accept() fails with EMFILE, and the server pauses
    accepting instead of spinning, logs it rate-limited, and accepts again
    once descriptors are free."""
    import resource
    s = Server(tmp=tempfile.mkdtemp(prefix="omote-harden-emfile-"))
    try:
        base = s.fds()
        soft, hard = resource.prlimit(s.proc.pid, resource.RLIMIT_NOFILE)
        try:
            resource.prlimit(s.proc.pid, resource.RLIMIT_NOFILE,
                             (base + 8, hard))
        except (PermissionError, OSError) as e:
            skip("accept pauses on EMFILE", f"prlimit: {e}")
            return
        log0, cpu0, t0 = len(s.log_text()), cpu_s(s.proc.pid), time.time()
        socks = [socket.create_connection(("127.0.0.1", s.port))
                 for _ in range(40)]
        # the state: the server has seen EMFILE (it says so in its log)
        saw = await wait_until(lambda: "Too many open files" in
                               s.log_text()[log0:], 20)
        ok(saw, "accept() failed with EMFILE and the server said so")
        await asyncio.sleep(2)     # a window to measure, not a wait
        dt = time.time() - t0
        cpu = cpu_s(s.proc.pid) - cpu0
        text = s.log_text()[log0:]
        lines = text.count("accept: Too many open files")
        diag(f"EMFILE for {dt:.1f} s: server CPU {cpu:.2f} s "
             f"({100 * cpu / dt:.0f} % of a core), {lines} log lines, "
             f"log +{len(text)} bytes")
        ok(cpu < 0.5 * dt, "no busy loop: under half a core while accept() "
           "fails", f"{cpu:.2f} s in {dt:.1f} s")
        ok(lines <= 10 * (dt + 1), "the EMFILE line is rate-limited",
           f"{lines} lines")
        for k in socks:
            k.close()
        resource.prlimit(s.proc.pid, resource.RLIMIT_NOFILE, (soft, hard))

        def health():
            try:
                return s.http("/healthz")[0] == 200
            except OSError:
                return False
        ok(await wait_until(health, 20), "accepting again once descriptors "
           "are free")
    finally:
        ok(s.stop() == 0, "server exits cleanly after EMFILE")


def ws_frame_head(n):
    """A masked binary client frame header for n payload bytes, its key."""
    key = os.urandom(4)
    if n < 126:
        head = bytes([0x82, 0x80 | n])
    elif n < 65536:
        head = bytes([0x82, 0x80 | 126]) + struct.pack(">H", n)
    else:
        head = bytes([0x82, 0x80 | 127]) + struct.pack(">Q", n)
    return head + key, key


def masked(data, key):
    a = np.frombuffer(data, np.uint8)
    k = np.resize(np.frombuffer(key, np.uint8), a.size)
    return (a ^ k).tobytes()


_uploads = {}


def upload_bytes(token, total, sent, scan_first=False):
    """The first `sent` bytes, as one masked client frame of the whole
    length, of an Envelope{Enroll} whose scan is `total` bytes: made once
    per kind (building 30 MiB in Python takes seconds on a busy host, more
    than the server's Hello deadline)."""
    k = (token, total, sent, scan_first)
    if k not in _uploads:
        inner = pb.Enroll(admin_token=token, avatar="big",
                          scan=bytes(total)).SerializeToString()
        if scan_first:      # fields out of order: the token after the scan
            inner = pb.Enroll(avatar="big",
                              scan=bytes(total)).SerializeToString() + \
                pb.Enroll(admin_token=token).SerializeToString()
        n, v = len(inner), b""
        while True:
            b = n & 0x7f
            n >>= 7
            v += bytes([b | (0x80 if n else 0)])
            if not n:
                break
        msg = bytes([12 << 3 | 2]) + v + inner
        head, key = ws_frame_head(len(msg))
        _uploads[k] = head + masked(msg[:sent], key)
    return _uploads[k]


async def unfinished_enroll(server, token, total, sent, scan_first=False):
    """An admin connection that sends `sent` bytes of a `total`-byte Enroll
    and stops there. Returns the connection."""
    data = upload_bytes(token, total, sent, scan_first)
    ws = await connect(server, "/v1/admin")
    ws.transport.write(data)
    return ws


async def closed_with(ws, code, contains, timeout=20):
    """The Error, or the close that follows it: a server that refuses an
    upload mid-way may reset the connection before the client, still
    sending, reads the Error. Then drops the connection without a close
    handshake (the client's unsent megabytes would delay it)."""
    good, what = await expect_error(ws, code, contains=contains,
                                    timeout=timeout)
    if not good and what.startswith("closed"):
        good = True
    ws.transport.abort()
    return good, what


async def test_memory_before_the_admin_token():
    """Finding 1: 20 connections to /v1/admin with a wrong token each send
    29 MiB of an unfinished Enroll: each is refused from its first bytes,
    and the server holds almost nothing. With the right token, what
    enrolments in flight hold is bounded by --max-enroll-total."""
    s = Server(tmp=tempfile.mkdtemp(prefix="omote-harden-mem-"),
               args=["--max-enroll-total", str(64 << 20)])
    try:
        upload_bytes("wrong-token", 30 << 20, 29 << 20)
        upload_bytes(ADMIN_TOKEN, 30 << 20, 29 << 20)
        upload_bytes(ADMIN_TOKEN, 1 << 20, 1 << 20, True)
        rss0 = s.rss_kb()
        conns = [await unfinished_enroll(s, "wrong-token", 30 << 20,
                                         29 << 20) for _ in range(20)]
        # the state: the server has read (and dropped) nearly all of it
        await wait_until(lambda: s.metric("omote_bytes_received_total") >=
                         20 * (28 << 20), 60)
        peak = s.rss_kb()
        # the rest of each message is dropped as it comes; unfinished, each
        # is closed at the Hello deadline (a finished one would get
        # BAD_TOKEN at its end: test_nul_in_strings)
        refused = 0
        for ws in conns:
            good, what = await closed_with(ws, pb.UNEXPECTED_MESSAGE,
                                           "no admin token within 5 s")
            refused += good
        grown = peak - rss0
        diag(f"20 x 29 MiB unauthenticated: RSS {rss0 / 1024:.1f} -> "
             f"{peak / 1024:.1f} MB (+{grown / 1024:.1f} MB), {refused} "
             f"closed at the deadline")
        ok(refused == 20, "every upload with a wrong admin token is dropped "
           "as it comes and closed at the Hello deadline", f"{refused} of 20")
        ok(grown < 16 * 1024, "the server held less than 16 MB for 20 "
           "unauthenticated 29 MiB uploads", f"+{grown / 1024:.1f} MB")
        # the token after the scan: judged whole, so at most 4 KiB
        ws = await unfinished_enroll(s, ADMIN_TOKEN, 1 << 20, 1 << 20,
                                     scan_first=True)
        good, what = await closed_with(ws, pb.TOO_LARGE,
                                       "before the admin token: at most "
                                       "4096")
        ok(good, "an admin message whose token is not first may not grow "
           "past 4 KiB", what)
        # the right token: three 30 MiB uploads, 64 MiB in flight at most
        rss0, b0 = s.rss_kb(), s.metric("omote_bytes_received_total")
        conns = [await unfinished_enroll(s, ADMIN_TOKEN, 30 << 20, 29 << 20)
                 for _ in range(3)]
        # whichever arrives last is refused: wait for that state
        # (how full the total was then depends on how far each had grown)
        got = await wait_until(lambda: "enrolments in flight hold" in
                               s.log_text(), 60)
        await wait_until(lambda: s.metric("omote_bytes_received_total") >=
                         b0 + 2 * (28 << 20), 60)
        grown = s.rss_kb() - rss0
        ok(got and s.log_text().count("enrolments in flight hold") == 1,
           "one of three concurrent 30 MiB enrolments is refused by "
           "--max-enroll-total 64 MiB (its Error goes out at its end)")
        diag(f"3 x 29 MiB authenticated, --max-enroll-total 64 MiB: RSS "
             f"+{grown / 1024:.1f} MB")
        # (not under ASan: its quarantine keeps freed buffers resident, as
        # test_faults' memory checks say)
        if not asan(s):
            ok(grown < 80 * 1024, "in-flight enrolments hold at most the "
               "total limit (+ slack)", f"+{grown / 1024:.1f} MB")
        for ws in conns:
            ws.transport.abort()
    finally:
        ok(s.stop() == 0, "server exits cleanly")


async def test_hello_deadline():
    """Finding 4: a client that answers pings but never says Hello (or
    sends no admin command) is closed after --hello-timeout; pending ones
    count against --max-pending."""
    s = Server(tmp=tempfile.mkdtemp(prefix="omote-harden-hello-"),
               args=["--hello-timeout", "1", "--max-pending", "3"])
    try:
        t0 = time.time()
        for path, what in (("/v1/avatars/x", "no Hello within 1 s"),
                           ("/v1/admin", "no admin token within 1 s")):
            ws = await connect(s, path)
            good, why = await expect_error(ws, pb.UNEXPECTED_MESSAGE,
                                           contains=what, timeout=30)
            ok(good, f"a silent session on {path} is closed: '{what}'",
               why)
            await ws.close()
        diag(f"silent sessions closed after {time.time() - t0:.1f} s "
             f"(two, --hello-timeout 1)")
        silent = [await connect(s, "/v1/avatars/x") for _ in range(3)]
        extra = await connect(s, "/v1/avatars/x")
        good, why = await expect_error(extra, pb.TOO_MANY_CONNECTIONS,
                                       contains="have not said Hello")
        ok(good, "a fourth session without Hello is refused at "
           "--max-pending 3", why)
        for ws in silent + [extra]:
            await ws.close()
    finally:
        ok(s.stop() == 0, "server exits cleanly")


async def test_protocol_edges():
    """Finding 8: StatsRequest before Hello, Hello.client over 64 bytes,
    seq at its end, MeshInit's uv convention."""
    if "view" not in tok:
        return
    ws = await connect(srv, "/v1/avatars/fx")
    await ws.send(envelope(stats_request=pb.StatsRequest()))
    good, what = await expect_error(ws, pb.UNEXPECTED_MESSAGE, close=1002,
                                    contains="before Hello")
    ok(good, "StatsRequest before Hello is UNEXPECTED_MESSAGE", what)
    ws = await connect(srv, "/v1/avatars/fx")
    await ws.send(envelope(hello=pb.Hello(version=1, role=pb.VIEWER,
                                          token=tok["view"],
                                          client="c" * 1000)))
    good, what = await expect_error(ws, pb.BAD_MESSAGE,
                                    contains="Hello.client is 1000 bytes")
    ok(good, "a 1,000-byte Hello.client is BAD_MESSAGE", what)
    # seq: 2^64 - 1, then 0 (unsequenced: applied), then 5 (dropped: no
    # wrap), then 0 again; counted by the server as applied
    p = await hello(srv, "fx", tok["pub"], role=pb.PUBLISHER)
    assert (await recv(p)).WhichOneof("msg") == "welcome"
    n0 = srv.metric("omote_emotions_total")
    for seq in (2 ** 64 - 1, 0, 5, 0):
        await p.send(envelope(emotion=pb.Emotion(seq=seq, weights=[0] * 6)))
    await wait_until(lambda: srv.metric("omote_emotions_total") >= n0 + 3)
    await p.send(envelope(stats_request=pb.StatsRequest()))
    st = await recv(p)
    ok(st.WhichOneof("msg") == "stats" and st.stats.emotions_received == 3,
       "after seq 2^64-1, seq 0 is applied and seq 5 is dropped (no wrap)",
       f"{srv.metric('omote_emotions_total') - n0} applied, {st}")
    await p.close()
    # MeshInit.uvs at pixel centres: (col + 0.5) / width, (row + 0.5) / h
    v = await hello(srv, "fx", tok["view"], mode=pb.MESH)
    env = await recv(v)
    while env.WhichOneof("msg") != "mesh_init":
        env = await recv(v)
    mi = env.mesh_init
    uv = np.frombuffer(mi.uvs, "<f4").reshape(-1, 2)
    cu = uv[:, 0] * mi.texture_width - 0.5
    cv = uv[:, 1] * mi.texture_height - 0.5
    ok(np.abs(cu - np.round(cu)).max() < 1e-3 and
       np.abs(cv - np.round(cv)).max() < 1e-3 and cu.min() >= 0 and
       cv.min() >= 0, "MeshInit.uvs are pixel centres, as omote.proto says",
       f"{uv[:3]}")
    await v.close()


async def test_stop():
    """And finding 8's last close status: at SIGTERM a viewer gets
    SHUTTING_DOWN, fatal, then close 1001 (going away), as omote.proto
    says (the others are checked where each error is made)."""
    v = None
    if "view" in tok:
        v = await hello(srv, "fx", tok["view"])
        w = await recv(v)
        ok(w.WhichOneof("msg") == "welcome", "a viewer before SIGTERM", w)
    srv.proc.send_signal(signal.SIGTERM)
    if v:
        env = await recv(v, 30)
        while env.WhichOneof("msg") != "error":
            env = await recv(v, 30)
        await asyncio.wait_for(v.wait_closed(), 30)
        ok(env.error.code == pb.SHUTTING_DOWN and env.error.fatal and
           v.close_code == 1001, "SIGTERM: SHUTTING_DOWN, fatal, close "
           "1001", f"{env.error} close {v.close_code}")
    ok(srv.stop() == 0, "server exits cleanly (0)")


run([test_enroll_fixture, test_decompression_bomb, test_biggest_scan_accepted,
     test_enrolment_leaves_a_worker,
     test_http_answers, test_fd_exhaustion, test_emfile_pauses_accepting,
     test_memory_before_the_admin_token, test_hello_deadline,
     test_protocol_edges,
     test_nul_in_strings, test_long_admin_token, test_store_is_private,
     test_implausible_input, test_retried_enrolment_keeps_working_tokens,
     test_stop])
