"""Connection scalability of omote-server (issue 6): a thousand viewers
connecting at once all get Welcome and their MeshInit while the server's own
memory stays flat (big messages go out in fragments from one shared buffer,
not copied per viewer by libwebsockets), the open-file limit is raised from
a low soft limit, --max-connections is kept below what the limit allows, and
permessage-deflate is negotiated only with --deflate."""
import asyncio
import os
import resource
import tempfile
import time

import websockets

import omote_test
from omote_test import (Server, cleanup, connect, diag, enroll, envelope,
                        expect_error, head_fixture, hello, ok, pb, recv, run,
                        skip)

# tests/run.sh may lower it under the slow sanitizers.
VIEWERS = int(os.environ.get("OMOTE_SCALE_VIEWERS", "1000"))
tmp = tempfile.mkdtemp(prefix="omote-scale-")
fx = head_fixture(tmp, 64, 56)
# This process needs a socket per viewer too.
_soft, _hard = resource.getrlimit(resource.RLIMIT_NOFILE)
resource.setrlimit(resource.RLIMIT_NOFILE, (_hard, _hard))


def low_nofile_server(soft, hard, args=()):
    """A server started (through sh's ulimit, exec'd: same pid) with a soft
    open-file limit of `soft` and a hard one of `hard`."""
    wrap = os.path.join(tmp, f"nofile-{soft}-{hard}.sh")
    with open(wrap, "w") as f:
        f.write(f"#!/bin/sh\nulimit -Sn {soft} && ulimit -Hn {hard} && "
                f"exec '{omote_test.SERVER}' \"$@\"\n")
    os.chmod(wrap, 0o755)
    real, omote_test.SERVER = omote_test.SERVER, wrap
    try:
        return Server(tmp=tmp, args=list(args))
    finally:
        omote_test.SERVER = real


def status_kb(pid, key):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1])
    return 0


async def enrol_fixture(srv, name):
    env = await enroll(srv, name, fx["scan"], fx["landmarks"])
    if env.WhichOneof("msg") != "enrolled":
        raise RuntimeError(f"enrol {name}: {env}")
    return env.enrolled


async def viewer(srv, avatar, token, out):
    """One BASIS viewer (the biggest set-up: the mesh and six fields):
    Welcome then MeshInit; records what arrived."""
    try:
        ws = await hello(srv, avatar, token, mode=pb.BASIS)
    except (OSError, asyncio.TimeoutError, websockets.WebSocketException) as e:
        out["failed"].append(f"connect: {e!r}")
        return None
    try:
        kinds = []
        for _ in range(2):
            env = await recv(ws, 60)
            kinds.append(env.WhichOneof("msg"))
            if kinds[-1] == "mesh_init":
                out["init_bytes"] = len(env.SerializeToString())
        if kinds == ["welcome", "mesh_init"]:
            out["ok"] += 1
        else:
            out["failed"].append(f"got {kinds}")
    except (asyncio.TimeoutError, websockets.WebSocketException) as e:
        out["failed"].append(f"recv: {e!r}")
    return ws


async def test_thousand_viewers():
    """VIEWERS viewers of one avatar connect at once to a server started
    with a soft open-file limit of 256 (hard 8192): every one gets Welcome
    and MeshInit, and the server's peak RSS grows by less than a quarter of
    VIEWERS MeshInits (lws copying each unsent remainder would be all of
    them; what is left is lws's and the session's own, ~15 KB a viewer,
    ~26 KB under ASan)."""
    if not fx:
        return skip("thousand viewers", "omote_fixture not built")
    # The finest view mesh, so that the MeshInit is several SRV_WRITE_CHUNKs
    # whatever the default budget makes of the fixture's small head.
    srv = low_nofile_server(256, 8192, ("--view-vertices", "0"))
    try:
        en = await enrol_fixture(srv, "many")
        hwm0 = status_kb(srv.proc.pid, "VmHWM")
        out = {"ok": 0, "failed": [], "init_bytes": 0}
        t0 = time.time()
        socks = await asyncio.gather(*[
            viewer(srv, "many", en.view_token, out) for _ in range(VIEWERS)])
        dt = time.time() - t0
        hwm1 = status_kb(srv.proc.pid, "VmHWM")
        conns = srv.metric("omote_connections")
        diag(f"{VIEWERS} viewers: {out['ok']} served in {dt:.2f} s, "
             f"MeshInit {out['init_bytes']} B, server VmHWM {hwm0} -> "
             f"{hwm1} kB, {conns:.0f} connections")
        ok(out["ok"] == VIEWERS, f"all {VIEWERS} viewers got Welcome and "
           "MeshInit", "\n".join(sorted(set(out["failed"]))[:5]))
        ok(conns == VIEWERS, "the server holds every one of them",
           f"{conns}")
        ok(out["init_bytes"] > 2 * 128 * 1024,
           "the MeshInit is big enough to go out in several fragments",
           f"{out['init_bytes']} B")
        growth = (hwm1 - hwm0) * 1024
        ok(growth < VIEWERS * out["init_bytes"] / 4,
           "server peak memory grew by less than a quarter of the MeshInits "
           "sent", f"{growth} B against {VIEWERS * out['init_bytes']} B")
        text = srv.log_text()
        ok("lws:" not in text, "no libwebsockets error in the log",
           "\n".join(l for l in text.splitlines() if "lws:" in l)[:800])
        await asyncio.gather(*[s.close() for s in socks if s])
    finally:
        ok(srv.stop() == 0, "server exits cleanly")


async def test_connection_limit_clamped():
    """With a hard open-file limit of 160, --max-connections 1000 is lowered
    to 96 with a warning, and the connections above it are refused with
    TOO_MANY_CONNECTIONS instead of failing in accept()."""
    srv = low_nofile_server(160, 160, ["--max-connections", "1000"])
    try:
        text = srv.log_text()
        ok("--max-connections 1000: the open-file limit is 160; using 96"
           in text, "the clamp is logged with both numbers",
           "\n".join(text.splitlines()[-5:]))
        socks = []
        for _ in range(96):
            socks.append(await connect(srv, "/v1/avatars/none"))
        extra = await connect(srv, "/v1/avatars/none")
        good, what = await expect_error(extra, pb.TOO_MANY_CONNECTIONS,
                                        contains="96 connections")
        ok(good, "connection 97 gets TOO_MANY_CONNECTIONS", what)
        for s in socks:
            await s.close()
    finally:
        ok(srv.stop() == 0, "server exits cleanly")


async def deflate_session(srv, avatar, token):
    """A viewer offering permessage-deflate: (negotiated?, message kinds)."""
    ws = await websockets.connect(
        srv.url(f"/v1/avatars/{avatar}"), subprotocols=["omote.v1"],
        max_size=None, compression="deflate", ping_interval=None,
        open_timeout=10, close_timeout=5)
    try:
        ext = ws.response_headers.get("Sec-WebSocket-Extensions", "") \
            if hasattr(ws, "response_headers") else \
            ws.response.headers.get("Sec-WebSocket-Extensions", "")
        await ws.send(envelope(hello=pb.Hello(version=1, role=pb.VIEWER,
                                              token=token, mode=pb.MESH,
                                              client="test_scale.py")))
        kinds = []
        for _ in range(2):
            env = await recv(ws, 30)
            kinds.append(env.WhichOneof("msg"))
        return "permessage-deflate" in ext, kinds
    finally:
        await ws.close()


async def test_deflate_fragmented_mesh_init_arrives_whole():
    """--deflate negotiates permessage-deflate and a fragmented MeshInit
    still arrives whole; without it the offer is declined."""
    if not fx:
        return skip("deflate", "omote_fixture not built")
    for flag in (True, False):
        srv = Server(tmp=tmp, args=["--deflate"] if flag else [])
        try:
            en = await enrol_fixture(srv, "pmd")
            neg, kinds = await deflate_session(srv, "pmd", en.view_token)
            ok(neg == flag, f"permessage-deflate negotiated: {neg} "
               f"({'with' if flag else 'without'} --deflate)")
            ok(kinds == ["welcome", "mesh_init"],
               f"Welcome and MeshInit arrive {'de' if flag else ''}"
               "compressed", f"{kinds}")
        finally:
            ok(srv.stop() == 0, "server exits cleanly")


run([test_thousand_viewers, test_connection_limit_clamped,
     test_deflate_fragmented_mesh_init_arrives_whole])
cleanup(tmp)
