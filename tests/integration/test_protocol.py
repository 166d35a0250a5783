"""omote-server protocol: HTTP endpoints, Hello/Welcome, and every refusal
of bad input with its error code, message and close status, each followed
by a check that the server still serves a well-behaved viewer."""
import asyncio
import math
import struct

import websockets

from omote_test import (ADMIN_TOKEN, Server, cleanup, connect, diag, enroll,
                        envelope, expect_error, head_fixture, hello,
                        make_head, ok, pb, recv, run, skip, wait_until,
                        web_root)
import tempfile

tmp = tempfile.mkdtemp(prefix="omote-it-")
web_root(tmp)
srv = Server(tmp=tmp, args=["--max-viewers", "3", "--max-publish-rate", "20",
                            "--idle-timeout", "1"])
fix = {}


async def still_serves(what):
    """A viewer of the fixture gets its Welcome and first output."""
    if "view" not in fix:
        st, body = srv.http("/healthz")
        return ok(st == 200 and body == "ok\n", f"still serving after {what}")
    ws = await hello(srv, "fixture", fix["view"], mode=pb.BASIS)
    try:
        w = await recv(ws)
        init = await recv(ws)
        first = await recv(ws)
        return ok(w.WhichOneof("msg") == "welcome" and
                  init.WhichOneof("msg") == "mesh_init" and
                  first.WhichOneof("msg") == "basis_weights",
                  f"still serving after {what}")
    finally:
        await ws.close()


async def refused(name, path, payload, code, close, contains=None,
                  text=False):
    ws = await connect(srv, path)
    if payload is not None:
        await ws.send(payload)
    good, what = await expect_error(ws, code, close, contains)
    ok(good, name, what)
    await ws.close()


async def test_http_endpoints_answer():
    st, body = srv.http("/healthz")
    ok(st == 200 and body == "ok\n", "/healthz answers 200 ok", f"{st} {body}")
    st, body = srv.http("/metrics")
    ok(st == 200 and "# TYPE omote_connections gauge" in body and
       "omote_synth_seconds_bucket{le=\"+Inf\"}" in body and
       'omote_errors_total{code="BAD_TOKEN"}' in body,
       "/metrics is Prometheus text with the documented series", body[:300])
    st, body = srv.http("/")
    ok(st == 200 and "<title>omote</title>" in body, "/ serves the web root",
       f"{st} {body[:80]}")


async def test_bad_paths():
    await refused("bad avatar id refused before any lookup",
                  "/v1/avatars/Bad.Id", None, pb.BAD_AVATAR_ID, 1008,
                  "is not 1..64 of [a-z0-9_-]")
    await refused("65-character avatar id refused",
                  "/v1/avatars/" + "a" * 65, None, pb.BAD_AVATAR_ID, 1008)
    await refused("path outside /v1 refused", "/v2/x", None,
                  pb.BAD_AVATAR_ID, 1008, "expected /v1/avatars/<id>")
    await still_serves("bad paths")


async def test_bad_bytes():
    await refused("garbage bytes are BAD_MESSAGE, close 1007",
                  "/v1/avatars/fixture", b"\xff\xfe\x00garbage\x07\x08",
                  pb.BAD_MESSAGE, 1007, "do not decode")
    await refused("text message is BAD_MESSAGE, close 1003",
                  "/v1/avatars/fixture", "hello", pb.BAD_MESSAGE, 1003,
                  "text message")
    # Field 99, varint: a well-formed protobuf with no message we know.
    await refused("an Envelope of only an unknown field is refused",
                  "/v1/avatars/fixture", b"\x98\x06\x01", pb.BAD_MESSAGE,
                  1007, "unknown field 99 and no known message")
    # Hello with an unknown field 30 inside it: ignored (proto3's rule,
    # omote.proto), so the Hello is judged on what it says.
    inner = pb.Hello(version=1).SerializeToString() + b"\xf0\x01\x05"
    await refused("an unknown field inside Hello is ignored",
                  "/v1/avatars/fixture",
                  b"\x0a" + bytes([len(inner)]) + inner, pb.BAD_MESSAGE,
                  1007, "Hello.role 0")
    await refused("empty Envelope refused", "/v1/avatars/fixture", b"",
                  pb.BAD_MESSAGE, 1007, "no message")
    await refused("oversized message is TOO_LARGE, close 1009",
                  "/v1/avatars/fixture", b"\x00" * (70 << 10),
                  pb.TOO_LARGE, 1009, "before Hello: at most 4096")
    await still_serves("bad bytes")


async def test_message_out_of_state_refused():
    await refused("Emotion before Hello is UNEXPECTED_MESSAGE, close 1002",
                  "/v1/avatars/fixture",
                  envelope(emotion=pb.Emotion(weights=[0] * 6)),
                  pb.UNEXPECTED_MESSAGE, 1002, "must be Hello")
    await refused("Hello version 2 is BAD_VERSION",
                  "/v1/avatars/fixture",
                  envelope(hello=pb.Hello(version=2, role=pb.VIEWER)),
                  pb.BAD_VERSION, 1002, "version 2")
    await refused("unknown avatar is UNKNOWN_AVATAR",
                  "/v1/avatars/nobody",
                  envelope(hello=pb.Hello(version=1, role=pb.VIEWER,
                                          token="0" * 32)),
                  pb.UNKNOWN_AVATAR, 1008, "'nobody'")
    await refused("Hello without a role refused", "/v1/avatars/fixture",
                  envelope(hello=pb.Hello(version=1)), pb.BAD_MESSAGE, 1007,
                  "Hello.role")
    await refused("Hello on /v1/admin is UNEXPECTED_MESSAGE", "/v1/admin",
                  envelope(hello=pb.Hello(version=1, role=pb.VIEWER)),
                  pb.UNEXPECTED_MESSAGE, 1002,
                  "expected Enroll, Delete or Propose")
    await still_serves("bad state")


async def test_admin_refusals():
    scan, lm = make_head()
    await refused("wrong admin token is BAD_TOKEN, close 1008", "/v1/admin",
                  envelope(enroll=pb.Enroll(admin_token="nope",
                                            avatar="fixture", scan=scan,
                                            landmarks=lm)),
                  pb.BAD_TOKEN, 1008, "admin token")
    r = await enroll(srv, "Bad Id", scan, lm)
    ok(r.WhichOneof("msg") == "error" and r.error.code == pb.BAD_AVATAR_ID
       and not r.error.fatal, "enrol with a bad id refused, not fatal",
       str(r))
    r = await enroll(srv, "junk", b"not an exr file at all", lm)
    ok(r.WhichOneof("msg") == "error" and r.error.code == pb.BAD_SCAN,
       "enrol with a non-EXR scan is BAD_SCAN", str(r))
    r = await enroll(srv, "junk", scan, "index\tname\tcol\trow\n1\tN\t1\t2\n")
    ok(r.WhichOneof("msg") == "error" and r.error.code == pb.BAD_LANDMARKS,
       "enrol with bad landmarks is BAD_LANDMARKS", str(r))
    r = await enroll(srv, "junk", scan, lm, domain="polar")
    ok(r.WhichOneof("msg") == "error" and r.error.code == pb.BAD_MESSAGE and
       "polar" in r.error.message, "enrol with an unknown domain refused",
       str(r))
    await still_serves("admin refusals")


async def test_enroll_and_welcome():
    fx = head_fixture(tmp)
    if not fx:
        skip("fixture enrols", "omote_fixture not built (needs core warp)")
        return
    stages = []
    r = await enroll(srv, "fixture", fx["scan"], fx["landmarks"],
                     model=fx["model"], progress=stages)
    if not ok(r.WhichOneof("msg") == "enrolled", "fixture enrols", str(r)):
        return
    ok([s for s, _ in stages] == ["decode", "precompute", "basis", "store"]
       and all(a[1] < b[1] for a, b in zip(stages, stages[1:])),
       "Progress reports each stage before Enrolled", str(stages))
    e = r.enrolled
    ok(len(e.publish_token) == 32 and len(e.view_token) == 32 and
       e.publish_token != e.view_token and e.region_vertices > 0,
       "Enrolled carries two distinct 128-bit tokens", str(e))
    fix["pub"], fix["view"] = e.publish_token, e.view_token
    ws = await hello(srv, "fixture", fix["view"], mode=pb.FRAME)
    w = await recv(ws)
    ok(w.WhichOneof("msg") == "welcome" and w.welcome.cols == 128 and
       w.welcome.rows == 112 and abs(w.welcome.pitch_mm - 337.5 / 112) < 1e-4 and
       abs(w.welcome.range_unit_mm - 0.05) < 1e-7 and w.welcome.fps == 30
       and w.welcome.mode == pb.FRAME and w.welcome.avatar == "fixture",
       "Welcome describes the grid and units", str(w))
    f = await recv(ws)
    ok(f.WhichOneof("msg") == "frame" and f.frame.key and
       f.frame.width == 128 and f.frame.height == 112 and
       len(f.frame.range) == 128 * 112 * 2 and
       len(f.frame.rgb) == 128 * 112 * 3,
       "a FRAME viewer gets a full key frame first",
       f.WhichOneof("msg"))
    await ws.close()


async def test_tokens_and_roles():
    if "view" not in fix:
        return
    await refused("viewer with a wrong token is BAD_TOKEN",
                  "/v1/avatars/fixture",
                  envelope(hello=pb.Hello(version=1, role=pb.VIEWER,
                                          token="f" * 32)),
                  pb.BAD_TOKEN, 1008, "token")
    await refused("publisher with the view token is BAD_TOKEN",
                  "/v1/avatars/fixture",
                  envelope(hello=pb.Hello(version=1, role=pb.PUBLISHER,
                                          token=fix["view"])),
                  pb.BAD_TOKEN, 1008, "publish token")
    await refused("unknown mode is BAD_MODE", "/v1/avatars/fixture",
                  envelope(hello=pb.Hello(version=1, role=pb.VIEWER,
                                          token=fix["view"], mode=7)),
                  pb.BAD_MODE, 1008, "Hello.mode 7")
    v = await hello(srv, "fixture", fix["view"], mode=pb.BASIS)
    await recv(v)
    await v.send(envelope(emotion=pb.Emotion(seq=1, weights=[0] * 6)))
    good, what = await expect_error(v, pb.UNEXPECTED_MESSAGE, 1002,
                                    "only the publisher")
    ok(good, "Emotion from a viewer is UNEXPECTED_MESSAGE", what)
    p = await hello(srv, "fixture", fix["pub"], role=pb.PUBLISHER)
    w = await recv(p)
    ok(w.WhichOneof("msg") == "welcome" and w.welcome.role == pb.PUBLISHER,
       "publisher welcomed", str(w))
    await p.send(envelope(hello=pb.Hello(version=1, role=pb.PUBLISHER,
                                         token=fix["pub"])))
    good, what = await expect_error(p, pb.UNEXPECTED_MESSAGE, 1002)
    ok(good, "a second Hello is UNEXPECTED_MESSAGE", what)
    await still_serves("token and role refusals")


async def test_bad_weights_refused_publisher_still_served():
    if "pub" not in fix:
        return
    p = await hello(srv, "fixture", fix["pub"], role=pb.PUBLISHER)
    await recv(p)
    cases = [
        ("NaN", [0, 0, float("nan"), 0, 0, 0], "weights[2] (fear)"),
        ("inf", [float("inf"), 0, 0, 0, 0, 0], "weights[0] (anger)"),
        ("above 2", [0, 0, 0, 2.5, 0, 0], "within [-0.5, 2]"),
        ("below -0.5", [0, 0, 0, 0, -1, 0], "weights[4] (sadness)"),
        ("five weights", [0, 0, 0, 0, 0], "5 values, expected 6"),
    ]
    for i, (name, w, text) in enumerate(cases):
        await p.send(envelope(emotion=pb.Emotion(seq=i + 1, weights=w)))
        e = await recv(p)
        ok(e.WhichOneof("msg") == "error" and
           e.error.code == pb.BAD_WEIGHTS and not e.error.fatal and
           text in e.error.message,
           f"{name} weights are BAD_WEIGHTS, not fatal", str(e))
    await p.send(envelope(emotion=pb.Emotion(seq=10, weights=[0] * 6,
                                             transition_ms=20000)))
    e = await recv(p)
    ok(e.WhichOneof("msg") == "error" and e.error.code == pb.BAD_WEIGHTS and
       "transition_ms" in e.error.message, "transition above 10 s refused",
       str(e))
    await p.send(envelope(stats_request=pb.StatsRequest()))
    e = await recv(p)
    ok(e.WhichOneof("msg") == "stats", "publisher still served after "
       "bad weights (Stats)", str(e))
    # Rate limit: 20/s with bursts of 20: 40 at once must hit it.
    for i in range(40):
        await p.send(envelope(emotion=pb.Emotion(seq=100 + i,
                                                 weights=[0.1] * 6)))
    limited = False
    try:
        while True:
            e = await recv(p, 2)
            if e.WhichOneof("msg") == "error":
                limited |= e.error.code == pb.RATE_LIMITED and \
                    not e.error.fatal
    except asyncio.TimeoutError:
        pass
    ok(limited, "publisher above --max-publish-rate gets RATE_LIMITED")
    await p.close()
    await still_serves("bad weights")


async def test_takeover_and_limits():
    if "pub" not in fix:
        return
    alone = await hello(srv, "fixture", fix["pub"], role=pb.PUBLISHER,
                        ask_first=True)
    w = await recv(alone)
    ok(w.WhichOneof("msg") == "welcome",
       "ask_first with no publisher connected is a normal Hello",
       w.WhichOneof("msg"))
    await alone.close()
    await wait_until(lambda: srv.metric("omote_publishers") == 0)
    p1 = await hello(srv, "fixture", fix["pub"], role=pb.PUBLISHER,
                     client="device-one")
    await recv(p1)
    # another device asks first: refused, naming the publisher; p1 stays
    ask = await hello(srv, "fixture", fix["pub"], role=pb.PUBLISHER,
                      ask_first=True, client="device-two")
    good, what = await expect_error(ask, pb.PUBLISHER_EXISTS, 1008,
                                    "has a publisher ('device-one' from "
                                    "127.0.0.1, for ")
    ok(good, "a publisher that asks first is told that one is active "
       "(PUBLISHER_EXISTS, its client and address), fatal", what)
    v = await hello(srv, "fixture", fix["view"], mode=pb.BASIS)
    await recv(v)   # Welcome
    await p1.send(envelope(emotion=pb.Emotion(
        seq=7, weights=[0, 0, 0, 0.5, 0, 0])))
    seen = False
    try:
        while not seen:
            e = await recv(v, 10)
            seen = e.WhichOneof("msg") == "basis_weights" and \
                e.basis_weights.seq == 7
    except asyncio.TimeoutError:
        pass
    ok(seen, "the asking one changed nothing: the first publisher still "
       "drives the avatar")
    await v.close()
    # then it takes over explicitly
    p2 = await hello(srv, "fixture", fix["pub"], role=pb.PUBLISHER,
                     client="device-two")
    w = await recv(p2)
    good, what = await expect_error(p1, pb.TAKEN_OVER, 1008,
                                    "taken over by another publisher "
                                    "('device-two' from 127.0.0.1)")
    ok(good and w.WhichOneof("msg") == "welcome",
       "a publisher without ask_first takes over; the old one gets "
       "TAKEN_OVER naming the new one", what)
    await p2.close()
    viewers = []
    for _ in range(3):
        viewers.append(await hello(srv, "fixture", fix["view"],
                                   mode=pb.BASIS))
        await recv(viewers[-1])
    extra = await hello(srv, "fixture", fix["view"], mode=pb.BASIS)
    good, what = await expect_error(extra, pb.TOO_MANY_VIEWERS, 1008)
    ok(good, "viewer above --max-viewers is TOO_MANY_VIEWERS", what)
    n = srv.metric("omote_viewers")
    for v in viewers:
        await v.close()
    # the state: the server has seen the three go (a generous bound)
    await wait_until(lambda: srv.metric("omote_viewers") <= n - 3, 30)
    await still_serves("limits")


async def test_idle_timeout():
    """--idle-timeout 1: a silent peer is pinged after 1 s and dropped when
    it does not answer; a live client (websockets answers pings) stays."""
    import socket
    live = await connect(srv, "/v1/avatars/fixture")
    raw = socket.create_connection(("127.0.0.1", srv.port))
    raw.sendall(b"GET /v1/avatars/fixture HTTP/1.1\r\nHost: x\r\n"
                b"Upgrade: websocket\r\nConnection: Upgrade\r\n"
                b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                b"Sec-WebSocket-Protocol: omote.v1\r\n"
                b"Sec-WebSocket-Version: 13\r\n\r\n")
    raw.settimeout(8)
    head = raw.recv(4096)
    ok(b"101" in head.split(b"\r\n")[0], "raw upgrade accepted",
       head[:80])
    got, closed = b"", False
    try:
        while True:
            chunk = raw.recv(4096)
            if not chunk:
                closed = True
                break
            got += chunk
    except ConnectionResetError:
        closed = True
    except socket.timeout:
        pass
    raw.close()
    ok(got[:1] == b"\x89" and closed,
       "a silent peer is pinged, then closed", f"{got[:20]} closed={closed}")
    ok(live.open, "a client that answers pings stays connected")
    await live.close()


async def test_max_connections():
    small = Server(tmp=tmp, args=["--max-connections", "2"])
    a = await connect(small, "/v1/avatars/x")
    b = await connect(small, "/v1/avatars/x")
    c = await connect(small, "/v1/avatars/x")
    good, what = await expect_error(c, pb.TOO_MANY_CONNECTIONS, 1008)
    ok(good, "above --max-connections is TOO_MANY_CONNECTIONS", what)
    ok(a.open and b.open, "the connections within the limit are untouched")
    await a.close()
    await b.close()
    await wait_until(lambda: small.metric("omote_connections") == 0)
    d = await connect(small, "/v1/avatars/x")
    await d.send(envelope(hello=pb.Hello(version=1, role=pb.VIEWER)))
    good, what = await expect_error(d, pb.UNKNOWN_AVATAR, 1008)
    ok(good, "a slot frees when a connection closes", what)
    ok(small.stop() == 0, "clean stop")


async def test_metrics_count_errors():
    v = srv.metric('omote_errors_total{code="BAD_MESSAGE"}')
    ok(v is not None and v >= 5, "errors are counted by code in /metrics",
       str(v))


async def test_shutdown_is_clean():
    code = srv.stop()
    ok(code == 0, "SIGTERM shuts down cleanly (exit 0, no leaks)",
       srv.log_text()[-3000:])
    log = srv.log_text()
    ok("shutting down" in log and "stopped" in log,
       "shutdown is logged", log[-500:])


run([test_http_endpoints_answer, test_bad_paths, test_bad_bytes,
     test_message_out_of_state_refused, test_admin_refusals,
     test_enroll_and_welcome, test_tokens_and_roles,
     test_bad_weights_refused_publisher_still_served, test_takeover_and_limits,
     test_idle_timeout, test_max_connections, test_metrics_count_errors,
     test_shutdown_is_clean])
cleanup(tmp)
