"""Scale-out behind Debian's real HAProxy with deploy/haproxy.cfg: two
omote-server instances on loopback share one store; 20 avatars enrolled
through HAProxy; each avatar's publisher and viewers meet on one instance
(Welcome.server_id) and frames flow; when one instance stops, its avatars
move to the other, their clients reconnect and are served again, and no
enrolled avatar is lost."""
import asyncio
import os
import socket
import subprocess
import tempfile
import time
import urllib.error
import urllib.request

import websockets

from omote_test import (ADMIN_TOKEN, Server, cleanup, connect, diag,
                        end_process, enroll, envelope, head_fixture, hello, ok,
                        pb, recv, run, skip, web_root)

HAPROXY = os.environ.get("OMOTE_HAPROXY", "/usr/sbin/haproxy")
CFG = os.path.join(os.environ.get("OMOTE_SOURCE_ROOT", "."), "deploy",
                   "haproxy.cfg")
AVATARS = [f"avatar-{i:02d}" for i in range(20)]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def http_get(port, path):
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}{path}",
                                    timeout=5) as r:
            return r.status, r.read().decode()
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode()


class Balancer:
    """haproxy -db running deploy/haproxy.cfg; quacks like a Server for the
    omote_test helpers (url())."""

    def __init__(self, tmp, backends):
        self.port, self.stats = free_port(), free_port()
        env = dict(os.environ, OMOTE_LB_BIND=f"127.0.0.1:{self.port}",
                   OMOTE_LB_STATS=f"127.0.0.1:{self.stats}",
                   OMOTE_LB_MAXCONN="1000")
        for i, b in enumerate(backends):
            env[f"OMOTE_SERVER{i + 1}"] = f"127.0.0.1:{b}"
        self.log_path = os.path.join(tmp, "haproxy.log")
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen([HAPROXY, "-f", CFG, "-db"], env=env,
                                     stdout=self.log, stderr=self.log)

    def url(self, path):
        return f"ws://127.0.0.1:{self.port}{path}"

    def servers_up(self):
        """Names of the backend servers HAProxy's checks consider UP."""
        try:
            _, csv = http_get(self.stats, "/stats;csv")
        except OSError:
            return set()
        up = set()
        for line in csv.splitlines():
            f = line.split(",")
            if len(f) > 17 and f[0] == "omote" and f[17] == "UP" and \
                    f[1] not in ("BACKEND", "FRONTEND"):
                up.add(f[1])
        return up

    def wait_up(self, want, timeout=20):
        deadline = time.time() + timeout
        while time.time() < deadline:
            if self.servers_up() == want:
                return True
            time.sleep(0.2)
        return False

    def stop(self):
        end_process(self.proc, 10)
        self.log.close()

    def log_text(self):
        with open(self.log_path) as f:
            return f.read()


tmp = tempfile.mkdtemp(prefix="omote-it-lb-")
web_root(tmp)
store = os.path.join(tmp, "store")
ports = [free_port(), free_port()]
conf = os.path.join(tmp, "omote.conf")
with open(conf, "w") as f:
    f.write("# as deploy/omote.conf; --port on the command line wins\n"
            "port = 1\nworkers = 1\nfps = 24\nno-demo = true\n"
            "load-on-demand = true\nunload-idle = 2\n")
srvs = [Server(tmp=tmp, store=store, args=["--config", conf, "--port",
                                           str(p)]) for p in ports]
lb = Balancer(tmp, ports)
fx = head_fixture(tmp)
tokens = {}         # avatar -> (publish, view)
home = {}           # avatar -> server_id it was served from
clients = {}        # avatar -> [publisher, viewer FRAME, viewer MESH]
enrolled_on = {"i": 0}  # index in srvs of the instance /v1/admin goes to
seq = {"n": 0}
fps = set()         # Welcome.fps values seen


def server_id_of(srv):
    return f"{socket.gethostname()[:40]}-{srv.proc.pid}"


async def join(avatar, token, role, mode=pb.MESH, timeout=30):
    """Connects through HAProxy until Welcome, retrying what a real client
    retries: NOT_READY (the instance is loading the avatar from the store),
    SHUTTING_DOWN, and refused or dropped connections during a failover.
    Returns (ws, welcome)."""
    deadline = time.time() + timeout
    last = None
    while time.time() < deadline:
        ws = None
        try:
            ws = await hello(lb, avatar, token, role=role, mode=mode)
            env = await recv(ws)
            if env.WhichOneof("msg") == "welcome":
                return ws, env.welcome
            last = f"{pb.ErrorCode.Name(env.error.code)}: " \
                f"{env.error.message}"
            if env.error.code not in (pb.NOT_READY, pb.SHUTTING_DOWN):
                break
        except (OSError, asyncio.TimeoutError, websockets.WebSocketException,
                websockets.ConnectionClosed) as e:
            last = repr(e)
        if ws is not None:
            await ws.close()
        await asyncio.sleep(0.2)
    raise RuntimeError(f"{avatar}: no Welcome: {last}")


async def output_with_seq(ws, want, timeout=15):
    """Reads until a Frame or MeshDelta showing Emotion `want`."""
    deadline = time.time() + timeout
    while True:
        env = await recv(ws, max(0.1, deadline - time.time()))
        kind = env.WhichOneof("msg")
        if kind in ("frame", "mesh_delta") and \
                getattr(env, kind).seq >= want:
            return getattr(env, kind)


async def publish_and_see(avatar):
    """A new Emotion from the avatar's publisher reaches both viewers."""
    pub, vf, vm = clients[avatar]
    seq["n"] += 1
    n = seq["n"]
    await pub.send(envelope(emotion=pb.Emotion(
        seq=n, client_time_us=time.time_ns() // 1000,
        weights=[0, 0, 0, 0.2 + 0.01 * (n % 50), 0, 0.1])))
    f = await output_with_seq(vf, n)
    m = await output_with_seq(vm, n)
    return f.seq == n and m.seq == n


async def connect_all(avatar):
    """Publisher and two viewers; returns the set of server ids met."""
    pub_t, view_t = tokens[avatar]
    pub, w1 = await join(avatar, pub_t, pb.PUBLISHER)
    vf, w2 = await join(avatar, view_t, pb.VIEWER, pb.FRAME)
    vm, w3 = await join(avatar, view_t, pb.VIEWER, pb.MESH)
    clients[avatar] = [pub, vf, vm]
    fps.update({w1.fps, w2.fps, w3.fps})
    return {w1.server_id, w2.server_id, w3.server_id}


async def test_balancer_up():
    ok(lb.wait_up({"omote1", "omote2"}), "HAProxy checks /healthz and sees "
       "both instances UP", lb.log_text()[-2000:])
    st, body = http_get(lb.port, "/healthz")
    ok(st == 200 and body == "ok\n", "/healthz answers through HAProxy",
       f"{st} {body}")
    hidden = ["/metrics", "//metrics", "/./metrics", "/%6detrics",
              "/v1/../metrics", "/x/../metrics", "/metrics/"]
    direct = [srvs[0].http(p.replace("/v1/..", ""))[0] for p in hidden[:4]]
    through = {p: http_get(lb.port, p)[0] for p in hidden}
    ok(direct == [200] * 4 and set(through.values()) == {404},
       "/metrics is not reachable through the public frontend, however "
       "spelt (the server itself normalises the path)",
       f"direct {direct}, through HAProxy {through}")
    shown = {p: http_get(lb.port, p)[0] for p in
             ["/", "/index.html", "/vendor/three.module.js", "/healthz"]}
    ok(shown == {"/": 200, "/index.html": 200, "/vendor/three.module.js":
                 404, "/healthz": 200},
       "the web client's paths and /healthz pass (404 from the server for "
       "a file its test web root lacks)", str(shown))
    st, body = http_get(lb.stats, "/metrics")
    ok(st == 200 and "haproxy_backend_active_servers" in body,
       "HAProxy's own metrics are on the stats listener", str(st))


async def test_bad_config():
    bad = os.path.join(tmp, "bad.conf")
    with open(bad, "w") as f:
        f.write("fps = 24\nfsp = 25\n")
    r = subprocess.run([os.environ.get("OMOTE_SERVER", "omote-server"),
                        "--config", bad], capture_output=True, text=True,
                       timeout=10)
    ok(r.returncode == 2 and f"{bad}:2: unknown key 'fsp'" in r.stderr,
       "a config file with an unknown key is refused naming file and line",
       f"{r.returncode} {r.stderr}")


async def test_enroll_twenty():
    if not fx:
        skip("20 avatars enrol through HAProxy", "no omote_fixture helper")
        return
    for a in AVATARS:
        r = await enroll(lb, a, fx["scan"], fx["landmarks"],
                         model=fx["model"])
        if r.WhichOneof("msg") == "enrolled":
            tokens[a] = (r.enrolled.publish_token, r.enrolled.view_token)
        else:
            diag(f"{a}: {r}")
    ok(len(tokens) == 20, "20 avatars enrol through HAProxy",
       f"{len(tokens)} enrolled")
    profiles = os.listdir(os.path.join(store, "avatars"))
    ok(sorted(profiles) == AVATARS, "all 20 are in the one shared store",
       str(profiles))
    counts = [s.metric("omote_enrolments_total") for s in srvs]
    ok(sorted(counts) == [0, 20], "/v1/admin is routed to one instance",
       str(counts))
    enrolled_on["i"] = counts.index(20) if 20 in counts else 0
    e = srvs[enrolled_on["i"]]
    deadline = time.time() + 30
    while e.metric("omote_avatars") and time.time() < deadline:
        await asyncio.sleep(0.2)
    ok(e.metric("omote_avatars") == 0, "the enrolling instance unloads the "
       "avatars once idle (--unload-idle)", str(e.metric("omote_avatars")))


async def viewer_error(srv, avatar, token):
    """A direct viewer's first reply: 'welcome' or the Error code name,
    waiting out NOT_READY while the instance loads from the store."""
    for _ in range(100):
        ws = await hello(srv, avatar, token)
        env = await recv(ws)
        await ws.close()
        if env.WhichOneof("msg") == "welcome":
            return "welcome"
        if env.error.code != pb.NOT_READY:
            return pb.ErrorCode.Name(env.error.code)
        await asyncio.sleep(0.1)
    return "NOT_READY"


async def test_shared_store():
    """Enrol, re-enrol and delete on one instance directly; the other one
    follows the store on its next Hello."""
    if not fx:
        return
    a, b = srvs
    scan, lm, model = fx["scan"], fx["landmarks"], fx["model"]
    r1 = await enroll(a, "roaming", scan, lm, model=model)
    held = b.metric("omote_avatars") + b.metric("omote_avatars_loading")
    wrong = await viewer_error(b, "roaming", "0" * 32)
    after = b.metric("omote_avatars") + b.metric("omote_avatars_loading")
    ok(wrong == "UNKNOWN_AVATAR" and after == held, "a wrong token does not "
       "make an instance load an avatar from the store",
       f"{wrong}, avatars {held} -> {after}")
    got = await viewer_error(b, "roaming", r1.enrolled.view_token)
    ok(got == "welcome", "an avatar enrolled on one instance is served by "
       "the other from the store", got)
    r2 = await enroll(a, "roaming", scan, lm, model=model)
    old = await viewer_error(b, "roaming", r1.enrolled.view_token)
    new = await viewer_error(b, "roaming", r2.enrolled.view_token)
    ok(old == "BAD_TOKEN" and new == "welcome", "after a re-enrolment on one "
       "instance the other takes the new token and refuses the old",
       f"old: {old}, new: {new}")
    ws = await connect(a, "/v1/admin")
    await ws.send(envelope(delete=pb.Delete(admin_token=ADMIN_TOKEN,
                                            avatar="roaming")))
    d = await recv(ws)
    await ws.close()
    got = await viewer_error(b, "roaming", r2.enrolled.view_token)
    ok(d.WhichOneof("msg") == "deleted" and got == "UNKNOWN_AVATAR",
       "a deletion on one instance is seen by the other", f"{d} {got}")


async def routing():
    if len(tokens) < 20:
        return
    ids = {server_id_of(s): i for i, s in enumerate(srvs)}
    split = []
    for a in AVATARS:
        met = await connect_all(a)
        if len(met) != 1:
            split.append(f"{a}: {sorted(met)}")
        home[a] = min(met)
    ok(not split, "each avatar's publisher and viewers land on one instance",
       "\n".join(split))
    ok(fps == {24}, "both instances run with the fps of their --config file",
       str(fps))
    per = [sum(1 for a in AVATARS if home[a] == sid) for sid in ids]
    held = [s.metric("omote_avatars") for s in srvs]
    ok(held == per, "each instance holds only the avatars routed to it "
       "(--load-on-demand)", f"held {held}, routed {per}")
    ok(set(home.values()) <= set(ids) and all(n > 0 for n in per),
       f"the hash spreads avatars over both instances ({per[0]} + {per[1]})",
       str(home))
    # The same avatar again, on fresh connections: the same instance.
    again = []
    for a in AVATARS[:5]:
        ws, w = await join(a, tokens[a][1], pb.VIEWER)
        if w.server_id != home[a]:
            again.append(a)
        await ws.close()
    ok(not again, "reconnecting viewers land on the same instance", again)
    bad = [a for a in AVATARS if not await publish_and_see(a)]
    ok(not bad, "every avatar works end to end: an Emotion reaches its "
       "FRAME and MESH viewers", bad)


async def failover():
    if len(home) < 20:
        return
    # Stop the instance that enrolled them all: the other one has to read
    # the avatars it takes over from the store.
    gone = srvs[enrolled_on["i"]]
    stay = srvs[1 - enrolled_on["i"]]
    gone_id, stay_id = server_id_of(gone), server_id_of(stay)
    moved = [a for a in AVATARS if home[a] == gone_id]
    kept = [a for a in AVATARS if home[a] == stay_id]
    rc = gone.stop()
    ok(rc == 0, "the enrolling instance stops cleanly on SIGTERM", str(rc))
    for a in moved:
        for ws in clients[a]:
            await ws.close()
    t0 = time.time()
    split, wrong = [], []
    for a in moved:
        met = await connect_all(a)
        if len(met) != 1:
            split.append(f"{a}: {sorted(met)}")
        elif met != {stay_id}:
            wrong.append(a)
    diag(f"{len(moved)} avatars reconnected in {time.time() - t0:.1f} s")
    ok(not split and not wrong, f"its {len(moved)} avatars move to the "
       "other instance, publisher and viewers together",
       "\n".join(split + wrong))
    bad = [a for a in moved if not await publish_and_see(a)]
    ok(not bad, "moved avatars serve again end to end", bad)
    bad = [a for a in kept if not await publish_and_see(a)]
    ok(not bad, f"the {len(kept)} avatars already on the other instance "
       "kept their sessions and still work", bad)
    # deploy/haproxy.cfg names OMOTE_SERVER1/2 omote1/2: srvs[0] and srvs[1].
    ok(lb.wait_up({f"omote{2 - enrolled_on['i']}"}),
       "HAProxy marks the stopped instance down")
    lost = []
    for a in AVATARS:
        try:
            ws, w = await join(a, tokens[a][1], pb.VIEWER, timeout=10)
            await ws.close()
            if w.server_id != stay_id:
                lost.append(f"{a} on {w.server_id}")
        except RuntimeError as e:
            lost.append(str(e))
    ok(not lost, "no enrolled avatar is lost: all 20 serve from the "
       "remaining instance", "\n".join(lost))
    n = stay.metric("omote_avatars")
    ok(n == 20, "the remaining instance holds all 20 avatars", str(n))


async def test_scale_out():
    """One event loop for both steps: the sessions opened while checking
    the routing stay open across the failover."""
    try:
        await routing()
        await failover()
    finally:
        for a in AVATARS:
            for ws in clients.get(a, []):
                await ws.close()


async def test_clean_exit():
    rc = srvs[1 - enrolled_on["i"]].stop()
    ok(rc == 0, "the remaining instance, which took the load over, stops "
       "cleanly (exit 0; leak-free under ASan)", str(rc))


try:
    run([test_balancer_up, test_bad_config, test_enroll_twenty,
         test_shared_store, test_scale_out, test_clean_exit])
finally:
    for s in srvs:
        s.stop()
    lb.stop()
    cleanup(tmp)
