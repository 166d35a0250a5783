"""omote-server with its defaults: serves the built-in demo avatar (core/data/
demo) and prints a web client URL with a fresh publish token; the avatar
answers NOT_READY until its precompute (on the workers, not blocking
connections) is done. Also --help and --version."""
import asyncio
import os
import re
import subprocess
import tempfile

from omote_test import (SERVER, Server, cleanup, diag, envelope, hello, ok,
                        pb, recv, run, skip)

tmp = tempfile.mkdtemp(prefix="omote-it-")
root = os.environ.get("OMOTE_SOURCE_ROOT", "")
have_demo = os.path.exists(os.path.join(root, "core/data/demo/scan.exr"))


async def test_help_version():
    h = subprocess.run([SERVER, "--help"], capture_output=True, text=True)
    ok(h.returncode == 0 and "--max-message" in h.stdout and
       "--admin-token-file" in h.stdout, "--help lists the options")
    v = subprocess.run([SERVER, "--version"], capture_output=True, text=True)
    ok(v.returncode == 0 and v.stdout.startswith("omote-server "),
       "--version", v.stdout)
    b = subprocess.run([SERVER, "--port", "x"], capture_output=True,
                       text=True)
    ok(b.returncode == 2 and "--port x" in b.stderr,
       "a bad option value is refused with a message", b.stderr)


async def test_demo_prints_url_then_streams_after_not_ready():
    if not have_demo:
        skip("the demo avatar is served", "core/data/demo not in the tree")
        return
    # No store, no token: the defaults, with HOME pointing at a scratch dir.
    env = {"HOME": tmp, "XDG_STATE_HOME": ""}
    env_all = dict(os.environ, **env)
    env_all.pop("OMOTE_ADMIN_TOKEN", None)
    srv = Server(tmp=tmp, bare=True, env=env)
    url = next((l for l in srv.lines if "web client" in l), "")
    m = re.search(r"http://127\.0\.0\.1:(\d+)/\?avatar=demo&token=([0-9a-f]{32})&view=[0-9a-f]{32}$",
                  url)
    ok(m and int(m.group(1)) == srv.port,
       "prints the web client URL with a fresh token", "\n".join(srv.lines))
    if not m:
        srv.stop()
        return
    token = m.group(2)
    ok(any("admin token in" in l for l in srv.lines) and
       os.path.exists(os.path.join(tmp, ".local/state/omote/admin-token")),
       "without a token it makes one in the default store and says where",
       "\n".join(srv.lines))
    ws = await hello(srv, "demo", token, mode=pb.FRAME)
    env = await recv(ws)
    if env.WhichOneof("msg") == "error":
        ok(env.error.code == pb.NOT_READY and env.error.fatal,
           "the demo answers NOT_READY while it precomputes", str(env))
        await ws.wait_closed()
        ok(ws.close_code == 1013, "NOT_READY closes with 1013 (try again)",
           str(ws.close_code))
    else:
        skip("NOT_READY while precomputing", "precompute already done")
    st, body = srv.http("/healthz")
    ok(st == 200, "/healthz answers while the demo precomputes")
    for _ in range(600):
        ws = await hello(srv, "demo", token, mode=pb.FRAME)
        env = await recv(ws)
        if env.WhichOneof("msg") == "welcome":
            break
        await ws.close()
        await asyncio.sleep(0.2)
    w = env.welcome
    ok(w.cols == 512 and w.rows == 450, "demo: Welcome 512 x 450", str(env))
    f = await recv(ws, 60)
    ok(f.WhichOneof("msg") == "frame" and f.frame.key and
       len(f.frame.range) == 512 * 450 * 2, "demo: a key frame follows")
    await ws.close()
    m = await mesh_init(srv, token)
    ok(m is not None and len(m.crease.eyes) == 2,
       "demo: a MESH viewer's MeshInit carries both eyes' lid crease",
       str(m.crease) if m else "no MeshInit")
    if m is not None:
        chin_checked(m, "demo")
    ok(srv.stop() == 0, "clean stop", srv.log_text()[-1500:])


def chin_checked(m, what):
    """MeshInit.chin: the chin tip's pixel under the slit and its drop at
    weight 1 of each expression: surprise's (its jaw, AU26) over 5 mm, the
    others' under it (its bytes printed: omote.proto's budget)."""
    c = m.chin
    slit = max(m.slit.rows) if m.slit.rows else None
    d = list(c.drop_mm)
    ok(m.HasField("chin") and len(d) == 6 and slit is not None and
       c.row > slit + 10 and d[5] > 5 and max(d[:5]) < d[5],
       "%s: the MESH MeshInit carries the chin tip, under the slit, "
       "dropping in surprise" % what,
       "%s; slit's lowest row %s" % (c, slit))
    print("# %s: MeshInit.chin %d bytes (the field), at pixel (%.1f, %.1f), "
          "drops %s mm, MeshInit %d bytes" %
          (what, len(c.SerializeToString()) + 3, c.column, c.row,
           " ".join("%.2f" % x for x in d), m.ByteSize()))


async def mesh_init(srv, token):
    """The MeshInit a MESH viewer of the demo gets, once its precompute is
    done (None if none comes)."""
    for _ in range(600):
        ws = await hello(srv, "demo", token, mode=pb.MESH)
        env = await recv(ws, 60)
        if env.WhichOneof("msg") == "welcome":
            break
        await ws.close()
        await asyncio.sleep(0.2)
    else:
        return None
    env = await recv(ws, 60)
    await ws.close()
    return env.mesh_init if env.WhichOneof("msg") == "mesh_init" else None


async def test_no_folds_sends_no_crease():
    if not have_demo:
        skip("--no-folds: no crease in MeshInit", "core/data/demo missing")
        return
    env = {"HOME": tmp, "XDG_STATE_HOME": ""}
    srv = Server(tmp=tmp, bare=True, env=env, args=["--no-folds"])
    url = next((l for l in srv.lines if "web client" in l), "")
    m = re.search(r"token=([0-9a-f]{32})", url)
    ok(m, "--no-folds: prints the web client URL", "\n".join(srv.lines))
    if m:
        mi = await mesh_init(srv, m.group(1))
        ok(mi is not None and mi.vertex_count > 0 and
           not mi.HasField("crease"),
           "--no-folds: the MESH viewer's MeshInit has no crease",
           str(mi.crease) if mi else "no MeshInit")
        # FRAME draws the teeth with or without folds: the chin stays
        if mi is not None:
            chin_checked(mi, "--no-folds")
    ok(srv.stop() == 0, "--no-folds: clean stop", srv.log_text()[-1500:])


async def test_tls_serves_https_and_wss():
    import shutil
    import ssl
    import websockets
    from omote_test import expect_error
    if not shutil.which("openssl"):
        skip("https and wss with --tls-cert/--tls-key", "no openssl")
        return
    key, cert = os.path.join(tmp, "k.pem"), os.path.join(tmp, "c.pem")
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048",
                    "-nodes", "-keyout", key, "-out", cert, "-days", "1",
                    "-subj", "/CN=localhost"], check=True,
                   capture_output=True)
    srv = Server(tmp=tmp, args=["--tls-cert", cert, "--tls-key", key])
    ctx = ssl._create_unverified_context()
    import http.client
    c = http.client.HTTPSConnection("127.0.0.1", srv.port, context=ctx,
                                    timeout=10)
    c.request("GET", "/healthz")
    r = c.getresponse()
    ok(r.status == 200 and r.read() == b"ok\n", "/healthz over https")
    ws = await websockets.connect(
        f"wss://127.0.0.1:{srv.port}/v1/avatars/nobody", ssl=ctx,
        subprotocols=["omote.v1"])
    await ws.send(envelope(hello=pb.Hello(version=1, role=pb.VIEWER,
                                          token="0" * 32)))
    good, what = await expect_error(ws, pb.UNKNOWN_AVATAR, 1008)
    ok(good, "omote.v1 over wss", what)
    ok(srv.stop() == 0, "clean stop")


run([test_help_version, test_demo_prints_url_then_streams_after_not_ready,
     test_no_folds_sends_no_crease, test_tls_serves_https_and_wss])
cleanup(tmp)
