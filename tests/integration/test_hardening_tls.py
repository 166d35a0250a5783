"""Issue 23's HTTP answers (finding 7) and pre-handshake bounds (finding 2)
with --tls-cert: front.c terminates TLS itself, so what it answers and
bounds without TLS holds inside TLS too, and WebSocket sessions work
through its relay to lws. The certificate is made here (openssl) for
127.0.0.1 and trusted through SSL_CERT_FILE, so that the clients verify it
as a real one. No assertion depends on the host's speed."""
import asyncio
import http.client
import os
import shutil
import socket
import ssl
import subprocess
import tempfile
import time

import websockets

import omote_test

from http_answers import check_http_answers, raw_http, status, tls_socket
from omote_test import (Server, diag, enroll_fixture, envelope, expect_error,
                        head_fixture, hello, ok, pb, recv, run, skip,
                        small_socket, wait_until)

tmp = tempfile.mkdtemp(prefix="omote-tls-")
KEY, CERT = os.path.join(tmp, "k.pem"), os.path.join(tmp, "c.pem")


class TlsServer(Server):
    """omote-server with --tls-cert: https and wss on its port."""

    def __init__(self, args=(), **kw):
        super().__init__(args=["--tls-cert", CERT, "--tls-key", KEY, *args],
                         **kw)

    def url(self, path):
        return f"wss://127.0.0.1:{self.port}{path}"

    def http(self, path, method="GET"):
        c = http.client.HTTPSConnection("127.0.0.1", self.port, timeout=10,
                                        context=ssl.create_default_context())
        c.request(method, path)
        r = c.getresponse()
        body = r.read().decode("utf-8", "replace")
        c.close()
        return r.status, body


srv = None
BIG = os.urandom(2 << 20)     # a static file bigger than every buffer


async def test_certificate():
    global srv
    if not shutil.which("openssl"):
        skip("TLS hardening", "no openssl")
        return
    subprocess.run(["openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt",
                    "ec_paramgen_curve:prime256v1", "-nodes", "-keyout", KEY,
                    "-out", CERT, "-days", "1", "-subj", "/CN=127.0.0.1",
                    "-addext", "subjectAltName=IP:127.0.0.1"], check=True,
                   capture_output=True)
    os.environ["SSL_CERT_FILE"] = CERT     # the clients below verify it
    os.makedirs(os.path.join(tmp, "web"), exist_ok=True)
    with open(os.path.join(tmp, "web", "big.bin"), "wb") as f:
        f.write(BIG)
    srv = TlsServer(tmp=tmp)
    st, body = srv.http("/healthz")
    ok(st == 200 and body == "ok\n", "GET /healthz over https, the "
       "certificate verified", f"{st} {body!r}")


async def test_http_answers_inside_tls():
    """Finding 7 inside TLS: the same statuses as on plain HTTP."""
    if not srv:
        return
    check_http_answers(srv, tls=True)
    a = raw_http(srv, b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
    ok(status(a) == 400 and b"this port speaks TLS" in a,
       "plain HTTP to the TLS port is 400, saying so in plain HTTP", a)
    # a head split over many TLS records, one byte each: still judged
    s = tls_socket(srv.port)
    try:
        for b in b"HEAD /healthz HTTP/1.1\r\nHost: x\r\n\r\n":
            s.sendall(bytes([b]))
        got = s.recv(4096)
    finally:
        s.close()
    ok(status(got) == 200, "https: a head sent one byte a record is read "
       "whole", got)


async def test_sessions_through_the_relay():
    """wss sessions work through front.c's relay both ways: an enrolment
    of ~200 kB up, MeshInit and frames down, and a closed session leaves
    no relay behind."""
    if not srv:
        return
    fx = head_fixture(tmp, 64, 56)
    toks = await enroll_fixture(srv, fx, "fx", "wss: the fixture enrols "
                                "(its scan and model up through TLS)")
    ws = await hello(srv, "nobody", "0" * 32)
    good, what = await expect_error(ws, pb.UNKNOWN_AVATAR, 1008)
    ok(good, "wss: Hello for an unknown avatar gets its Error", what)
    if not toks:
        return
    pub, view = toks
    v = await hello(srv, "fx", view)
    kinds = []
    while "mesh_init" not in kinds:
        kinds.append((await recv(v, 60)).WhichOneof("msg"))
    p = await hello(srv, "fx", pub, role=pb.PUBLISHER)
    w = await recv(p)
    ok(w.WhichOneof("msg") == "welcome", "wss: a publisher's Welcome", w)
    await p.send(envelope(emotion=pb.Emotion(seq=7, client_time_us=7000,
                                             weights=[1, 0, 0, 0, 0, 0])))
    f = await recv(v, 60)
    while f.WhichOneof("msg") != "mesh_delta" or \
            f.mesh_delta.client_time_us != 7000:
        f = await recv(v, 60)
    ok(True, "wss: a viewer gets MeshInit, then the emotion's MeshDelta")
    # the log names the client's address, not the relay's socketpair
    port = v.transport.get_extra_info("sockname")[1]
    ok(f"(127.0.0.1:{port}): viewer of 'fx'" in srv.log_text(),
       "the session's log line names the client's address and port",
       [l for l in srv.log_text().splitlines() if "viewer of 'fx'" in l])
    await p.close()
    await v.close()
    # the one left is /metrics' own request
    gone = await wait_until(lambda: srv.metric("omote_tls_relays") == 1, 30)
    ok(gone, "every closed session's relay is gone",
       srv.metric("omote_tls_relays"))


async def test_stuck_viewer_closed_through_the_relay():
    """Back-pressure through the relay: a wss viewer that stops reading
    fills its TLS socket, the relay stops reading lws's end, lws finds the
    session unwritable, and the viewer is closed as a slow consumer after
    --write-timeout, as without TLS; another viewer is served meanwhile."""
    if not srv:
        return
    fx = head_fixture(tmp, 64, 56)
    s = TlsServer(tmp=tempfile.mkdtemp(prefix="omote-tls-slow-"),
                  args=["--write-timeout", "1000", "--send-buffer", "16384"])
    try:
        toks = await enroll_fixture(s, fx, "fx", "the fixture enrols")
        if not toks:
            return
        pub, view = toks
        raw = small_socket(s.port)
        raw.setblocking(True)
        stuck = await websockets.connect(
            s.url("/v1/avatars/fx"), sock=raw,
            ssl=ssl.create_default_context(), server_hostname="127.0.0.1",
            subprotocols=["omote.v1"], max_size=None, compression=None,
            ping_interval=None, max_queue=1, read_limit=4096,
            write_limit=4096)
        await stuck.send(envelope(hello=pb.Hello(
            version=1, role=pb.VIEWER, token=view, mode=pb.FRAME)))
        other = await hello(s, "fx", view, mode=pb.FRAME)
        p = await hello(s, "fx", pub, role=pb.PUBLISHER)
        await recv(p)
        before = s.metric("omote_slow_consumers_total")
        got, seq = 0, 1

        def closed():
            return s.metric("omote_slow_consumers_total") > before
        # publish (and ask the stuck one for key frames, the whole grid)
        # until the server has closed it: a state, with a generous bound
        deadline = time.monotonic() + 60
        while not closed() and time.monotonic() < deadline:
            seq += 1
            await p.send(envelope(emotion=pb.Emotion(
                seq=seq, weights=[(seq % 20) / 10, 0, 0, 0, 0, 0])))
            try:
                await asyncio.wait_for(stuck.send(envelope(
                    key_frame_request=pb.KeyFrameRequest())), 0.01)
            except (asyncio.TimeoutError, websockets.ConnectionClosed):
                pass
            env = await recv(other, 30)
            got += env.WhichOneof("msg") == "frame"
        ok(closed(), "wss: a viewer that stops reading is closed as a slow "
           "consumer through the relay", f"after {seq - 1} emotions")
        ok(got > 0, "the other wss viewer is served meanwhile", got)
        stuck.transport.abort()
        await other.close()
        await p.close()
    finally:
        ok(s.stop() == 0, "TLS server with --write-timeout 1000 exits cleanly")


async def test_big_download_through_the_relay():
    """A 2 MiB static file over https to a client with a 4 kB receive
    buffer: the relay keeps what TLS did not take yet and stops reading
    from lws meanwhile; every byte arrives, in order."""
    if not srv:
        return
    raw = small_socket(srv.port)
    raw.settimeout(60)
    s = ssl.create_default_context().wrap_socket(
        raw, server_hostname="127.0.0.1")
    try:
        s.sendall(b"GET /big.bin HTTP/1.1\r\nHost: x\r\n"
                  b"Connection: close\r\n\r\n")
        got = b""
        while True:
            b = s.recv(1 << 16)
            if not b:
                break
            got += b
    finally:
        s.close()
    head, _, body = got.partition(b"\r\n\r\n")
    ok(status(got) == 200 and body == BIG, "https: a 2 MiB file arrives "
       "whole and in order through the relay",
       f"{head[:80]!r}, {len(body)} of {len(BIG)} bytes")


async def test_pending_bounded_inside_tls():
    """Finding 2 with TLS: connections that never finish their handshake
    (no ClientHello, or TLS but no request head) count against
    --max-pending and are closed at --handshake-timeout, while /healthz
    still answers."""
    if not srv:
        return
    s = TlsServer(tmp=tempfile.mkdtemp(prefix="omote-tls-pend-"),
                  args=["--max-pending", "16", "--handshake-timeout", "3"])
    try:
        rss0 = s.rss_kb()
        quiet = [tls_socket(s.port) for _ in range(8)]  # TLS, then nothing
        silent = [socket.create_connection(("127.0.0.1", s.port))
                  for _ in range(40)]       # not even a ClientHello
        t0 = time.time()
        peak = []

        def health():
            try:
                good = s.http("/healthz")[0] == 200
            except OSError:
                return False    # refused while every pending one is young
            peak.append(s.metric("omote_front_pending"))
            return good
        ok(await wait_until(health, 30), "https /healthz answers beside "
           "48 connections with no head, --max-pending 16")
        closed = 0
        for k in silent + quiet:
            k.settimeout(30)
            try:
                if k.recv(1) == b"":
                    closed += 1
            except (ConnectionResetError, ssl.SSLError):
                closed += 1
            except socket.timeout:
                pass
        dt = time.time() - t0
        ok(closed == 48, "every connection without a head is closed by the "
           "server (evicted or timed out)", f"{closed} of 48")
        ok(max(peak) <= 16, "at most --max-pending connections are pending",
           peak)
        evicted = s.metric("omote_front_evicted_total")
        timed = s.metric("omote_front_timed_out_total")
        diag(f"48 idle (40 TCP, 8 TLS), --max-pending 16: all closed in "
             f"{dt:.1f} s, {evicted:.0f} evicted, {timed:.0f} timed out; "
             f"RSS {rss0 / 1024:.1f} -> {s.rss_kb() / 1024:.1f} MB")
        for k in silent + quiet:
            k.close()
        # a TLS connection that is all handshake and no head holds a TLS
        # session and its head buffer: what 15 of them cost (the 16th
        # place is for /metrics' own request)
        ok(await wait_until(lambda: s.metric("omote_front_pending") == 0,
                            30), "none pending once they are closed")
        rss1 = s.rss_kb()
        quiet = [tls_socket(s.port) for _ in range(15)]
        ok(await wait_until(lambda: s.metric("omote_front_pending") == 15,
                            30), "15 TLS connections without a head pending")
        diag(f"15 pending TLS connections: RSS +{(s.rss_kb() - rss1):.0f} kB "
             f"({(s.rss_kb() - rss1) / 15:.1f} kB each)")
        for k in quiet:
            k.close()
    finally:
        ok(s.stop() == 0, "TLS server with --max-pending 16 exits cleanly")


async def test_stop():
    if srv:
        ok(srv.stop() == 0, "clean stop", srv.log_text()[-1500:])


run([test_certificate, test_http_answers_inside_tls,
     test_sessions_through_the_relay, test_stuck_viewer_closed_through_the_relay,
     test_big_download_through_the_relay,
     test_pending_bounded_inside_tls,
     test_stop])
omote_test.cleanup(tmp)
