"""Issue 23's finding 10 from the command line: `omote enroll` sends an
Enroll.request_id of its own (random per run) and the same one again when
it reconnects, so that a retry after the server's reply was lost (the
server killed -9 after storing the enrolment, before the reply reached the
client) ends with the lost reply's tokens, which work. A proxy between the
CLI and the real server holds that reply back. No timed assertion."""
import asyncio
import os
import tempfile

from omote_test import (ADMIN_TOKEN, Server, cleanup, head_fixture, hello,
                        ok, pb, recv, run, skip, wait_until)

tmp = tempfile.mkdtemp(prefix="omote-retry-")
srv = Server(tmp=tmp)
fx = head_fixture(tmp, 64, 56)


async def lost_reply_proxy(target, lost):
    """A TCP proxy to target["server"] that, on its first connection, holds
    back the Enrolled reply (parsed from the server's WebSocket frames),
    keeps it in `lost`, kills the server -9 and drops the client: the
    enrolment is stored, its reply never arrives. Later connections go
    through untouched, to whatever target["server"] is then."""
    conns = [0]

    async def pipe(r, w):
        try:
            while True:
                b = await r.read(65536)
                if not b:
                    break
                w.write(b)
                await w.drain()
        except (ConnectionError, OSError):
            pass
        w.close()

    async def frames(sr, cw):
        head = await sr.readuntil(b"\r\n\r\n")
        cw.write(head)
        while True:
            h = await sr.readexactly(2)
            n, ext = h[1] & 127, b""
            if n >= 126:
                ext = await sr.readexactly(2 if n == 126 else 8)
                n = int.from_bytes(ext, "big")
            payload = await sr.readexactly(n)
            env = pb.Envelope()
            env.ParseFromString(payload)
            if env.WhichOneof("msg") == "enrolled":
                lost.append(env.enrolled)
                target["server"].kill9()
                cw.transport.abort()
                return
            cw.write(h + ext + payload)
            await cw.drain()

    async def handle(cr, cw):
        conns[0] += 1
        sr, sw = await asyncio.open_connection(
            "127.0.0.1", target["server"].port)
        down = frames(sr, cw) if conns[0] == 1 else pipe(sr, cw)
        try:
            await asyncio.gather(pipe(cr, sw), down)
        except (asyncio.IncompleteReadError, ConnectionError, OSError):
            pass
        cw.close()
        sw.close()

    proxy = await asyncio.start_server(handle, "127.0.0.1", 0)
    return proxy, conns


async def test_cli_enroll_retry_after_lost_reply():
    """Finding 10 from the CLI: omote enroll sends a request id of its own
    and the same one again when it reconnects, so that when the server is
    killed (-9) after storing the enrolment and before its reply reaches
    the client, the retry on the restarted server prints the lost reply's
    tokens, and they work."""
    global srv
    cli = os.environ.get("OMOTE_CLI")
    if not fx or not cli:
        skip("omote enroll retries after a lost reply", "no CLI or fixture")
        return
    files = {}
    for k, data in (("scan.exr", fx["scan"]), ("lm.tsv", fx["landmarks"]),
                    ("model.tsv", fx["model"])):
        files[k] = os.path.join(tmp, "cli-" + k)
        with open(files[k], "wb") as f:
            f.write(data if isinstance(data, bytes) else data.encode())
    target, lost = {"server": srv}, []
    proxy, conns = await lost_reply_proxy(target, lost)
    port = proxy.sockets[0].getsockname()[1]
    env = dict(os.environ, OMOTE_ADMIN_TOKEN=ADMIN_TOKEN)
    p = await asyncio.create_subprocess_exec(
        cli, "enroll", "--url", f"ws://127.0.0.1:{port}", "--avatar", "cli",
        "--scan", files["scan.exr"], "--landmarks", files["lm.tsv"],
        "--model", files["model.tsv"], "--timeout", "100", env=env,
        stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)
    # the state: the reply was lost and the server killed; restart it on
    # the same store while the CLI backs off
    ok(await wait_until(lambda: lost, 60), "the first reply is held back "
       "and the server killed -9 after storing the enrolment")
    srv = Server(tmp=tmp, store=srv.store)
    target["server"] = srv
    out, err = await p.communicate()
    proxy.close()
    toks = dict(l.split("=", 1) for l in out.decode().split() if "=" in l)
    ok(p.returncode == 0 and conns[0] >= 2 and
       b"reconnecting" in err, "omote enroll reconnects and enrols again",
       f"status {p.returncode}, {conns[0]} connections, {err.decode()!r}")
    ok(lost and toks.get("publish_token") == lost[0].publish_token and
       toks.get("view_token") == lost[0].view_token, "the tokens printed "
       "are the lost reply's (the same request id)", f"{toks} {lost}")
    v = await hello(srv, "cli", toks.get("view_token", ""))
    w = await recv(v, 30)
    while w.WhichOneof("msg") == "error" and w.error.code == pb.NOT_READY:
        await v.close()
        v = await hello(srv, "cli", toks["view_token"])
        w = await recv(v, 30)
    ok(w.WhichOneof("msg") == "welcome", "the printed view token works",
       str(w))
    await v.close()
    pub = await hello(srv, "cli", toks.get("publish_token", ""),
                      role=pb.PUBLISHER)
    w = await recv(pub, 30)
    ok(w.WhichOneof("msg") == "welcome", "the printed publish token works",
       str(w))
    await pub.close()


async def test_stop():
    ok(srv.stop() == 0, "clean stop", srv.log_text()[-1500:])


run([test_cli_enroll_retry_after_lost_reply, test_stop])
cleanup(tmp)
