"""omote-server under faults (issue 8): viewers that stop reading, a
publisher that floods, slowloris clients, a burst of 10,000 connection
attempts, a full and a read-only store during enrolment, SIGTERM under load.
After each fault the server must still serve a well-behaved viewer, and no
acknowledged enrolment may be lost. Figures go to TAP diagnostics."""
import asyncio
import os
import socket
import subprocess
import tempfile
import time

import websockets

from omote_test import (Server, cleanup, connect, diag, enroll,
                        enroll_fixture, envelope,
                        head_fixture, hello, ok, pb, recv, run, skip)
from omote_test import wait_until

# The burst's size; tests/run.sh lowers it under the slow sanitizers.
BURST = int(os.environ.get("OMOTE_FAULT_BURST", "10000"))
tmp = tempfile.mkdtemp(prefix="omote-faults-")
srv = Server(tmp=tmp, args=["--max-publish-rate", "60",
                            "--write-timeout", "3000",
                            "--max-connections", "2048"])
fx = head_fixture(tmp, 64, 56)
tok = {}


def asan():
    with open(f"/proc/{srv.proc.pid}/maps") as f:
        return "libasan" in f.read()


async def welcome(server, avatar, token, mode=pb.MESH, wait=30):
    """A viewer's session and its first message; NOT_READY (a restarted
    server still precomputing) is retried for up to `wait` seconds."""
    deadline = time.time() + wait
    while True:
        v = await hello(server, avatar, token, mode=mode)
        try:
            env = await recv(v, 20)
        except websockets.ConnectionClosed:
            env = None
        if (env is None or env.WhichOneof("msg") != "error" or
                env.error.code != pb.NOT_READY or time.time() > deadline):
            return v, env
        await v.close()
        await asyncio.sleep(0.2)


async def served(what, server=None, avatar="fx", token=None):
    """A fresh viewer gets Welcome, MeshInit and a first output."""
    server = server or srv
    token = token or tok.get("view")
    if not token:
        st, body = server.http("/healthz")
        return ok(st == 200, f"still serving after {what}")
    t0 = time.time()
    v, first = await welcome(server, avatar, token)
    try:
        kinds = [first.WhichOneof("msg") if first else None]
        kinds += [(await recv(v)).WhichOneof("msg") for _ in range(2)]
        return ok(kinds == ["welcome", "mesh_init", "mesh_delta"],
                  f"a new viewer is served after {what}",
                  f"{kinds} after {time.time() - t0:.2f} s")
    except websockets.ConnectionClosed as e:
        return ok(False, f"a new viewer is served after {what}", str(e))
    finally:
        await v.close()


async def publisher(seq0):
    p = await hello(srv, "fx", tok["pub"], role=pb.PUBLISHER)
    w = await recv(p)
    assert w.WhichOneof("msg") == "welcome", w
    return p


async def test_fixture_enrols():
    t = await enroll_fixture(srv, fx, "fx", "fixture enrolled")
    if t:
        tok["pub"], tok["view"] = t


def stuck_socket():
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    s.connect(("127.0.0.1", srv.port))
    s.setblocking(False)
    return s


async def test_viewers_stop_reading():
    """Ten FRAME viewers stop reading (their TCP windows fill) while the
    publisher streams and asks nothing of them: a reading viewer keeps
    getting frames at the publisher's pace, the stuck ones are closed as
    slow consumers, memory stays bounded."""
    if "pub" not in tok:
        return
    rss0 = srv.rss_kb()
    slow0 = srv.metric("omote_slow_consumers_total")
    stuck = []
    for _ in range(10):
        ws = await websockets.connect(
            srv.url("/v1/avatars/fx"), sock=stuck_socket(),
            subprotocols=["omote.v1"], max_size=None, compression=None,
            ping_interval=None, max_queue=1, read_limit=4096,
            write_limit=4096)
        await ws.send(envelope(hello=pb.Hello(version=1, role=pb.VIEWER,
                                              token=tok["view"],
                                              mode=pb.FRAME)))
        stuck.append(ws)
    good = await hello(srv, "fx", tok["view"], mode=pb.FRAME)
    p = await publisher(0)
    got, lat = [], []

    async def reader():
        while True:
            env = await recv(good, 15)
            if env.WhichOneof("msg") == "frame":
                got.append(env.frame.seq)
                lat.append(time.time() * 1e6 - env.frame.client_time_us)
                if env.frame.seq == 150:
                    return

    async def pub():
        for s in range(1, 151):
            await p.send(envelope(emotion=pb.Emotion(
                seq=s, client_time_us=int(time.time() * 1e6),
                weights=[(s % 20) / 10, 0, 0, 0, 0, 0])))
            for ws in stuck:    # key frames: the whole grid each
                if ws.open:
                    try:
                        await asyncio.wait_for(ws.send(envelope(
                            key_frame_request=pb.KeyFrameRequest())), 0.01)
                    except (asyncio.TimeoutError,
                            websockets.ConnectionClosed):
                        pass
            await asyncio.sleep(1 / 40)

    await asyncio.gather(reader(), pub())
    # the state: the sweep has closed the ten (a generous bound)
    await wait_until(
        lambda: srv.metric("omote_slow_consumers_total") >= slow0 + 10, 60)
    lat.sort()
    p50 = lat[len(lat) // 2] / 1000 if lat else -1
    # its latency is a figure (diag below), not an assertion: a busy host
    # makes it what it likes; what the stuck ones must not do is stop it
    ok(got and got[-1] == 150, "the reading viewer ends on the last frame",
       f"{len(got)} frames")
    closed = srv.metric("omote_slow_consumers_total") - slow0
    ok(closed == 10, "the ten stuck viewers are closed as slow consumers",
       f"{closed:.0f} closed")
    rss1 = srv.rss_kb()
    diag(f"stuck viewers: reader got {len(got)} frames, p50 {p50:.1f} ms, "
         f"{closed:.0f} closed, RSS {rss0} -> {rss1} kB")
    if not asan():
        ok(rss1 - rss0 < 32768, "memory bounded with stuck viewers",
           f"{rss0} -> {rss1} kB")
    for ws in stuck:
        ws.transport.abort()
    await good.close()
    await p.close()
    await served("viewers that stopped reading")


async def test_publisher_flood():
    """A publisher sends 20,000 emotions as fast as it can and never reads
    its replies (rate-limit errors queue up unread): it is limited, not
    served at the others' expense, and the server stays small."""
    if "pub" not in tok:
        return
    rss0 = srv.rss_kb()
    rl0 = srv.metric('omote_errors_total{code="RATE_LIMITED"}') or 0
    p = await publisher(0)
    v = await hello(srv, "fx", tok["view"], mode=pb.BASIS)
    kinds = [(await recv(v)).WhichOneof("msg") for _ in range(2)]
    msg = envelope(emotion=pb.Emotion(seq=0, weights=[0, 0, 1, 0, 0, 0]))
    t0 = time.time()
    sent = 0
    for s in range(1, 20001):
        try:
            await asyncio.wait_for(p.send(envelope(emotion=pb.Emotion(
                seq=s, weights=[0, 0, (s % 20) / 10, 0, 0, 0]))), 2)
            sent += 1
        except (asyncio.TimeoutError, websockets.ConnectionClosed):
            break
    dt = time.time() - t0
    n_out = 0
    try:
        while True:
            env = await recv(v, 1.0)
            n_out += env.WhichOneof("msg") == "basis_weights"
    except (asyncio.TimeoutError, websockets.ConnectionClosed):
        pass
    rl = (srv.metric('omote_errors_total{code="RATE_LIMITED"}') or 0) - rl0
    rss1 = srv.rss_kb()
    diag(f"flood: {sent} emotions in {dt:.2f} s ({sent / dt:.0f}/s), "
         f"{rl:.0f} rate-limited, viewer got {n_out} outputs, "
         f"RSS {rss0} -> {rss1} kB")
    ok(kinds == ["welcome", "mesh_init"], "viewer joined during the flood")
    ok(rl > 0, "the flood is rate limited", f"{rl:.0f} RATE_LIMITED")
    ok(n_out <= 60 * dt + 70, "outputs follow the rate limit, not the flood",
       f"{n_out} outputs in {dt:.1f} s")
    if not asan():
        ok(rss1 - rss0 < 32768, "memory bounded under the flood",
           f"{rss0} -> {rss1} kB")
    p.transport.abort()
    await v.close()
    await served("a publisher flood")


async def test_slowloris():
    """Twenty clients send their HTTP upgrade request one byte a second.
    Others are served meanwhile; report when the server drops them."""
    req = (f"GET /v1/avatars/fx HTTP/1.1\r\nHost: 127.0.0.1:{srv.port}\r\n"
           "Upgrade: websocket\r\nConnection: Upgrade\r\n"
           "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
           "Sec-WebSocket-Protocol: omote.v1\r\n"
           "Sec-WebSocket-Version: 13\r\n\r\n").encode()
    conns = []
    for _ in range(20):
        r, w = await asyncio.open_connection("127.0.0.1", srv.port)
        conns.append((r, w))
    dropped_at = [None] * len(conns)
    t0 = time.time()
    served_ok = None
    for i in range(12):
        for k, (r, w) in enumerate(conns):
            if dropped_at[k] is not None:
                continue
            try:
                w.write(req[i:i + 1])
                await w.drain()
                if r.at_eof():
                    raise ConnectionResetError
            except (ConnectionError, OSError):
                dropped_at[k] = time.time() - t0
        if i == 3:
            served_ok = await served("slowloris clients (while they drip)")
        await asyncio.sleep(1)
    for k, (r, w) in enumerate(conns):
        if dropped_at[k] is None:
            try:
                data = await asyncio.wait_for(r.read(1), 0.2)
                if data == b"":
                    dropped_at[k] = time.time() - t0
            except (asyncio.TimeoutError, ConnectionError):
                pass
        w.close()
    n_dropped = sum(d is not None for d in dropped_at)
    diag(f"slowloris: {n_dropped} of {len(conns)} dripping clients dropped "
         f"by the server within {time.time() - t0:.0f} s" +
         (f" (first at {min(d for d in dropped_at if d is not None):.1f} s)"
          if n_dropped else ""))
    ok(served_ok, "others are served while slowloris clients drip")
    # the state: the door holds none of them any more
    await wait_until(lambda: srv.metric("omote_front_pending") == 0, 30)
    await served("slowloris clients")


async def test_connection_burst():
    """BURST (10,000) connection attempts as fast as loopback takes them, at most
    500 at once: a third plain TCP connect + close, a third a WebSocket
    handshake then an abort, a third a handshake and a bad message. The
    server survives, refuses cleanly and ends with no session or fd left."""
    fd0 = srv.fds()
    sem = asyncio.Semaphore(500)
    counts = {"tcp": 0, "ws": 0, "bad": 0, "failed": 0}

    async def one(i):
        async with sem:
            try:
                if i % 3 == 0:
                    r, w = await asyncio.open_connection("127.0.0.1",
                                                         srv.port)
                    w.close()
                    counts["tcp"] += 1
                    return
                ws = await connect(srv, "/v1/avatars/fx")
                if i % 3 == 1:
                    ws.transport.abort()
                    counts["ws"] += 1
                else:
                    await ws.send(b"\xff\x00garbage")
                    try:
                        await recv(ws, 5)
                    except (websockets.ConnectionClosed, Exception):
                        pass
                    await ws.close()
                    counts["bad"] += 1
            except (OSError, websockets.WebSocketException,
                    asyncio.TimeoutError):
                counts["failed"] += 1

    t0 = time.time()
    await asyncio.gather(*[one(i) for i in range(BURST)])
    dt = time.time() - t0
    ok(srv.alive(), f"the server survives {BURST} connection attempts")
    # the door closes a connection that sent nothing when it notices EOF
    # or at --handshake-timeout: wait for that state (a generous bound)
    await wait_until(lambda: srv.metric("omote_connections") == 0 and
                     srv.fds() <= fd0, 60)
    fd1 = srv.fds()
    diag(f"burst: {BURST} attempts in {dt:.1f} s ({BURST / dt:.0f}/s): "
         f"{counts}; fds {fd0} -> {fd1}")
    ok(srv.metric("omote_connections") == 0, "no session left after the burst")
    extra = ""
    if fd1 > fd0:
        fd_dir = f"/proc/{srv.proc.pid}/fd"
        extra = " ".join(sorted(os.readlink(os.path.join(fd_dir, n))
                                for n in os.listdir(fd_dir)))
    ok(fd1 <= fd0, "no fd left after the burst", f"{fd0} -> {fd1}: {extra}")
    await served(f"a burst of {BURST} connections")


def mount_tmpfs(path, size):
    os.makedirs(path, exist_ok=True)
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}",
                        "tmpfs", path], capture_output=True, text=True)
    return r.returncode == 0, r.stderr.strip()


def umount(path):
    subprocess.run(["umount", "-l", path], capture_output=True)


async def test_store_full_and_read_only():
    """A second server on a 2 MB tmpfs store: an avatar is enrolled, then the
    store is filled (ENOSPC), then remounted read-only (EROFS). Enrolments
    fail with STORE_FAILED and change nothing; the first avatar is still
    served, and after a restart on the same store it is intact."""
    if not fx:
        return
    store = os.path.join(tmp, "small-store")
    mounted, why = mount_tmpfs(store, "2m")
    if not mounted:
        skip("full and read-only store", f"cannot mount a tmpfs: {why}")
        return
    s2 = None
    try:
        s2 = Server(store=store, tmp=tmp)
        r = await enroll(s2, "keep", fx["scan"], fx["landmarks"],
                         model=fx["model"])
        ok(r.WhichOneof("msg") == "enrolled", "enrolled on the small store")
        keep = r.enrolled.view_token
        st = os.statvfs(store)
        free = st.f_bavail * st.f_frsize
        with open(os.path.join(store, "filler"), "wb") as f:
            try:
                f.write(b"\0" * max(free - 4096, 0))
            except OSError:
                pass
        r = await enroll(s2, "full", fx["scan"], fx["landmarks"],
                         model=fx["model"])
        code = r.error.code if r.WhichOneof("msg") == "error" else None
        ok(code == pb.STORE_FAILED and
           "No space left" in r.error.message,
           "a full store: STORE_FAILED, no space left", str(r))
        diag(f"full store: {r.error.message if code else r}")
        ok(not os.path.exists(os.path.join(store, "avatars", "full")),
           "nothing of the failed enrolment is left in the store")
        await served("a full store", s2, "keep", keep)
        os.unlink(os.path.join(store, "filler"))
        ro = subprocess.run(["mount", "-o", "remount,ro", store],
                            capture_output=True, text=True)
        if ro.returncode != 0:
            skip("read-only store", f"remount ro refused: {ro.stderr}")
        else:
            r = await enroll(s2, "ro", fx["scan"], fx["landmarks"],
                             model=fx["model"])
            code = r.error.code if r.WhichOneof("msg") == "error" else None
            ok(code == pb.STORE_FAILED, "a read-only store: STORE_FAILED",
               str(r))
            diag(f"read-only store: {r.error.message if code else r}")
            r = await enroll(s2, "keep", fx["scan"], fx["landmarks"],
                             model=fx["model"])
            ok(r.WhichOneof("msg") == "error",
               "re-enrolling on a read-only store fails ...")
            await served("a read-only store", s2, "keep", keep)
            subprocess.run(["mount", "-o", "remount,rw", store])
        ok(s2.stop() == 0, "clean shutdown of the small-store server")
        s2 = Server(store=store, tmp=tmp)
        await served("a restart on the small store (old tokens)", s2,
                     "keep", keep)
    finally:
        if s2:
            s2.stop()
        umount(store)


async def test_sigterm_under_load():
    """A third server with a publisher, twenty viewers and two streams of
    enrolments (distinct ids: a concurrent re-enrolment of one id rightly
    keeps only the last tokens); SIGTERM arrives mid-way. It exits 0 within 10 s, and after a
    restart every enrolment that was acknowledged is served with its token."""
    if not fx:
        return
    store = os.path.join(tmp, "term-store")
    s3 = Server(store=store, tmp=tmp)
    acked = {}
    r = await enroll(s3, "live", fx["scan"], fx["landmarks"],
                     model=fx["model"])
    acked["live"] = r.enrolled.view_token
    ptok = r.enrolled.publish_token
    stop = asyncio.Event()

    async def enroller(name):
        i = 0
        while not stop.is_set():
            i += 1
            try:
                r = await enroll(s3, f"{name}{i}", fx["scan"],
                                 fx["landmarks"], model=fx["model"])
                if r.WhichOneof("msg") == "enrolled":
                    acked[f"{name}{i}"] = r.enrolled.view_token
            except (websockets.WebSocketException, OSError,
                    asyncio.TimeoutError):
                return

    async def viewer():
        try:
            v = await hello(s3, "live", acked["live"], mode=pb.FRAME)
            while True:
                await recv(v, 30)
        except (websockets.WebSocketException, OSError,
                asyncio.TimeoutError):
            pass

    async def pub():
        try:
            p = await hello(s3, "live", ptok, role=pb.PUBLISHER)
            for s in range(1, 100000):
                await p.send(envelope(emotion=pb.Emotion(
                    seq=s, weights=[0, 0, 0, (s % 20) / 10, 0, 0])))
                await asyncio.sleep(1 / 30)
        except (websockets.WebSocketException, OSError):
            pass

    tasks = [asyncio.create_task(enroller("a")),
             asyncio.create_task(enroller("b")), asyncio.create_task(pub())]
    tasks += [asyncio.create_task(viewer()) for _ in range(20)]
    # SIGTERM mid-way: once all twenty view, the publisher publishes and
    # each stream of enrolments has had one acknowledged
    await wait_until(lambda: s3.metric("omote_viewers") == 20 and
                     s3.metric("omote_emotions_total") > 0 and
                     any(k.startswith("a") for k in acked) and
                     any(k.startswith("b") for k in acked), 120)
    t0 = time.time()
    rc = s3.stop()
    dt = time.time() - t0
    stop.set()
    await asyncio.gather(*tasks, return_exceptions=True)
    ok(rc == 0, "SIGTERM under load: clean exit", f"status {rc}")
    ok(dt < 10, "and within 10 s", f"{dt:.2f} s")
    s3 = Server(store=store, tmp=tmp)
    lost = []
    for avatar, view in acked.items():
        try:
            v, w = await welcome(s3, avatar, view)
            if not w or w.WhichOneof("msg") != "welcome":
                lost.append(f"{avatar} ({w.error.message if w else 'closed'})")
            await v.close()
        except (websockets.WebSocketException, OSError,
                asyncio.TimeoutError):
            lost.append(avatar)
    diag(f"SIGTERM under load: exit {rc} after {dt:.2f} s, "
         f"{len(acked)} acknowledged enrolments, lost {lost}")
    ok(not lost, "no acknowledged enrolment lost across SIGTERM",
       f"lost {lost}")
    if lost:
        diag("store: " + " ".join(sorted(os.listdir(os.path.join(store, "avatars")))))
        diag(s3.log_text()[-3000:])
    ok(s3.stop() == 0, "the restarted server stops cleanly")


async def test_shutdown_is_clean_after_every_fault():
    ok(srv.stop() == 0, "clean shutdown after every fault",
       srv.log_text()[-2000:])


run([test_fixture_enrols, test_viewers_stop_reading, test_publisher_flood,
     test_slowloris, test_connection_burst, test_store_full_and_read_only,
     test_sigterm_under_load, test_shutdown_is_clean_after_every_fault])
if not os.environ.get("KEEP"):
    cleanup(tmp)
