"""Helpers for the omote-server integration tests (TAP output).

Starts the real server on 127.0.0.1 with port 0 and reads the port it prints,
writes fixture scans (a small synthetic head as an uncompressed OpenEXR file,
written here independently of core's encoder), and speaks omote.v1 through
python3-websockets with the classes protoc generated from proto/omote.proto:
an independent client of the wire contract.
"""
import asyncio
import math
import os
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import traceback

import numpy as np
import websockets

import omote_pb2 as pb

SERVER = os.environ.get("OMOTE_SERVER", "omote-server")
ADMIN_TOKEN = "integration-admin-token-0123456789"

# ---------------------------------------------------------------- TAP --------

_count = 0
_failed = 0


def ok(cond, name, detail=""):
    global _count, _failed
    _count += 1
    if not cond:
        _failed += 1
    print(("ok" if cond else "not ok") + f" {_count} - {name}")
    if not cond and detail:
        for line in str(detail).splitlines():
            print("# " + line)
    sys.stdout.flush()
    return cond


def diag(msg):
    for line in str(msg).splitlines():
        print("# " + line)
    sys.stdout.flush()


def run(tests):
    """Runs async test functions in order; an exception fails that test."""
    for t in tests:
        t0 = time.time()
        try:
            asyncio.run(asyncio.wait_for(t(), 120))
        except Exception:
            ok(False, t.__name__ + " raised", traceback.format_exc())
        diag(f"{t.__name__}: {time.time() - t0:.2f} s")
    print(f"1..{_count}")
    sys.exit(1 if _failed else 0)


# ---------------------------------------------------------------- server -----

def end_process(proc, timeout):
    """SIGTERM (unless it has exited), and SIGKILL when it has not exited
    `timeout` seconds later; returns its exit status, -9 when killed."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            return -9
    return proc.returncode


class Server:
    """One omote-server process; stop() checks it exits cleanly."""

    def __init__(self, store=None, args=(), env=None, tmp=None, bare=False):
        self.tmp = tmp or tempfile.mkdtemp(prefix="omote-it-")
        self.store = store or os.path.join(self.tmp, "store")
        self.log_path = os.path.join(self.tmp, f"server-{time.time_ns()}.log")
        e = dict(os.environ)
        if not bare:
            e["OMOTE_ADMIN_TOKEN"] = ADMIN_TOKEN
        e.update(env or {})
        self.log = open(self.log_path, "w")
        argv = [SERVER, "--port", "0", *args]
        if not bare:    # bare: the defaults, demo included
            argv += ["--store", self.store, "--no-demo", "--web-root",
                     os.path.join(self.tmp, "web")]
        self.proc = subprocess.Popen(
            argv,
            stdout=subprocess.PIPE, stderr=self.log, env=e, text=True)
        self.lines = []
        self.port = None
        deadline = time.time() + 20
        while time.time() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.lines.append(line.rstrip("\n"))
            m = re.search(r"listening on https?://127\.0\.0\.1:(\d+)/", line)
            if m:
                self.port = int(m.group(1))
                if bare:    # the web client line follows
                    self.lines.append(self.proc.stdout.readline().rstrip())
                break
        if self.port is None:
            self.proc.kill()
            raise RuntimeError("server did not start:\n" + self.log_text())
        # Keep draining stdout so the server never blocks on it.
        threading.Thread(target=self._drain, daemon=True).start()

    def _drain(self):
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def log_text(self):
        if not self.log.closed:
            self.log.flush()
        with open(self.log_path) as f:
            return f.read()

    def url(self, path):
        return f"ws://127.0.0.1:{self.port}{path}"

    def alive(self):
        return self.proc.poll() is None

    def kill9(self):
        self.proc.kill()
        self.proc.wait()
        self.log.close()

    def stop(self):
        """SIGTERM; returns the exit status (0 = clean, leak-free under ASan)."""
        status = end_process(self.proc, 30)
        self.log.close()
        return status

    def fds(self):
        return len(os.listdir(f"/proc/{self.proc.pid}/fd"))

    def rss_kb(self):
        with open(f"/proc/{self.proc.pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
        return 0

    def http(self, path):
        """GET path; returns (status, body)."""
        import http.client
        c = http.client.HTTPConnection("127.0.0.1", self.port, timeout=10)
        c.request("GET", path)
        r = c.getresponse()
        body = r.read().decode("utf-8", "replace")
        c.close()
        return r.status, body

    def metric(self, name):
        """Value of one sample line of /metrics ('name' or 'name{...}')."""
        _, body = self.http("/metrics")
        for line in body.splitlines():
            if line.startswith(name + " "):
                return float(line.split()[-1])
        return None


# ---------------------------------------------------------------- wire -------

def envelope(**kw):
    env = pb.Envelope()
    for k, v in kw.items():
        getattr(env, k).CopyFrom(v)
    return env.SerializeToString()


async def connect(server, path):
    return await websockets.connect(
        server.url(path), subprotocols=["omote.v1"], max_size=None,
        compression=None, ping_interval=None, open_timeout=10,
        close_timeout=5)


async def recv(ws, timeout=10):
    data = await asyncio.wait_for(ws.recv(), timeout)
    env = pb.Envelope()
    env.ParseFromString(data)
    return env


async def until_output(ws, kinds, seq, handle=None, timeout=30):
    """Reads a viewer's messages until an output of `kinds` (a message name
    or a tuple of them) shows Emotion `seq`; each such output goes to
    handle(output) first. An Error raises. Returns (output, the size of its
    envelope)."""
    if isinstance(kinds, str):
        kinds = (kinds,)
    while True:
        env = await recv(ws, timeout)
        k = env.WhichOneof("msg")
        if k == "error":
            raise AssertionError(str(env.error))
        if k in kinds:
            m = getattr(env, k)
            if handle:
                handle(m)
            if m.seq == seq:
                return m, env.ByteSize()


async def expect_error(ws, code, close=None, contains=None, timeout=10):
    """Reads until an Error; checks its code, message and the close status.
    Returns (ok, description)."""
    try:
        env = await recv(ws, timeout)
        while env.WhichOneof("msg") != "error":
            env = await recv(ws, timeout)
    except websockets.ConnectionClosed as e:
        return False, f"closed ({e.code}) before an Error"
    err = env.error
    what = (f"Error {pb.ErrorCode.Name(err.code)} fatal={err.fatal} "
            f"'{err.message}'")
    if err.code != code:
        return False, what + f", expected {pb.ErrorCode.Name(code)}"
    if contains and contains not in err.message:
        return False, what + f", expected to contain '{contains}'"
    if close is not None:
        try:
            await asyncio.wait_for(ws.wait_closed(), timeout)
        except asyncio.TimeoutError:
            return False, what + ", not closed"
        if ws.close_code != close:
            return False, what + f", closed with {ws.close_code}, " \
                f"expected {close}"
    return True, what


async def hello(server, avatar, token, role=pb.VIEWER, mode=pb.MESH,
                max_fps=0, ask_first=False, client="omote_test.py"):
    ws = await connect(server, f"/v1/avatars/{avatar}")
    await ws.send(envelope(hello=pb.Hello(version=1, role=role, token=token,
                                          mode=mode, max_fps=max_fps,
                                          client=client,
                                          ask_first=ask_first)))
    return ws


async def enroll(server, avatar, scan, landmarks, domain="", model="",
                 token=ADMIN_TOKEN, progress=None):
    """Enrols; returns the reply Envelope (enrolled or error). Progress
    messages on the way are appended to `progress` (a list) if given."""
    ws = await connect(server, "/v1/admin")
    try:
        await ws.send(envelope(enroll=pb.Enroll(
            admin_token=token, avatar=avatar, scan=scan,
            landmarks=landmarks, domain=domain, model=model)))
        env = await recv(ws, 60)
        while env.WhichOneof("msg") == "progress":
            if progress is not None:
                progress.append((env.progress.stage, env.progress.fraction))
            env = await recv(ws, 60)
        return env
    finally:
        await ws.close()


async def enroll_fixture(server, fx, avatar, what, domain=""):
    """Enrols the head fixture `fx` (head_fixture's files) as `avatar`,
    checked as `what`; returns (publish_token, view_token), or None with
    the check skipped when the fixture helper was not built."""
    if not fx:
        skip(what, "omote_fixture not built")
        return None
    r = await enroll(server, avatar, fx["scan"], fx["landmarks"],
                     domain=domain, model=fx["model"])
    ok(r.WhichOneof("msg") == "enrolled", what, str(r))
    return (r.enrolled.publish_token, r.enrolled.view_token)


# ---------------------------------------------------------------- fixture ----

def exr_header(cols, rows, pitch, top_y, compression=0):
    """The header of a scanline OpenEXR scan (Z float, R G B half, the
    omote attributes), up to the chunk offset table. compression: 0 none,
    3 ZIP (16 lines a chunk)."""
    def attr(name, typ, data):
        return name.encode() + b"\0" + typ.encode() + b"\0" + \
            struct.pack("<i", len(data)) + data

    chans = b""
    for name, ptype in (("B", 1), ("G", 1), ("R", 1), ("Z", 2)):
        chans += name.encode() + b"\0" + struct.pack("<iB3xii", ptype, 0, 1, 1)
    chans += b"\0"
    box = struct.pack("<iiii", 0, 0, cols - 1, rows - 1)
    hdr = struct.pack("<ii", 20000630, 2)
    hdr += attr("channels", "chlist", chans)
    hdr += attr("compression", "compression", bytes([compression]))
    hdr += attr("dataWindow", "box2i", box)
    hdr += attr("displayWindow", "box2i", box)
    hdr += attr("lineOrder", "lineOrder", b"\0")
    hdr += attr("omoteRowPitch", "float", struct.pack("<f", pitch))
    hdr += attr("omoteTopY", "float", struct.pack("<f", top_y))
    hdr += attr("pixelAspectRatio", "float", struct.pack("<f", 1.0))
    hdr += attr("screenWindowCenter", "v2f", struct.pack("<ff", 0, 0))
    hdr += attr("screenWindowWidth", "float", struct.pack("<f", 1.0))
    return hdr + b"\0"


def exr_bytes(z, rgb, pitch, top_y):
    """An uncompressed scanline OpenEXR file: Z float, R G B half, plus the
    omote attributes. z is rows x cols, rgb rows x cols x 3 (linear)."""
    rows, cols = z.shape
    hdr = exr_header(cols, rows, pitch, top_y)
    line_size = cols * (2 * 3 + 4)
    table_end = len(hdr) + 8 * rows
    offsets = [table_end + r * (8 + line_size) for r in range(rows)]
    out = [hdr, struct.pack(f"<{rows}Q", *offsets)]
    for r in range(rows):
        out.append(struct.pack("<ii", r, line_size))
        for c in (2, 1, 0):     # B, G, R
            out.append(rgb[r, :, c].astype("<f2").tobytes())
        out.append(z[r].astype("<f4").tobytes())
    return b"".join(out)


def make_head(cols=128, rows=112, seed=0):
    """A synthetic head on a cylinder grid: an egg-shaped profile with a
    nose, brows and a chin, coloured by height and angle. Returns
    (exr bytes, landmark TSV text). Row pitch 2 mm: 224 mm of head."""
    pitch = 2.0
    top_y = 110.0
    c = np.arange(cols)
    r = np.arange(rows)
    theta = (c - cols / 2) * 2 * math.pi / cols
    y = top_y - r * pitch
    T, Y = np.meshgrid(theta, y)
    base = 80 + 15 * np.cos(T) - 0.002 * Y * Y
    nose = 18 * np.exp(-((T / 0.12) ** 2) - (((Y + 5) / 18) ** 2))
    brow = 4 * np.exp(-(((np.abs(T) - 0.35) / 0.2) ** 2) -
                      (((Y - 30) / 5) ** 2))
    chin = 5 * np.exp(-((T / 0.5) ** 2) - (((Y + 75) / 10) ** 2))
    z = (base + nose + brow + chin).astype(np.float32)
    rng = np.random.default_rng(seed)
    z += rng.normal(0, 0.05, z.shape).astype(np.float32)
    rgb = np.stack([0.55 + 0.2 * np.cos(T), 0.4 + 0.001 * Y,
                    0.35 + 0.1 * np.sin(3 * T)], axis=-1).clip(0, 1)

    def col(th):
        return th * cols / (2 * math.pi) + cols / 2

    def row(yy):
        return (top_y - yy) / pitch

    pts = {
        "N": (col(0), row(-20)),
        "M_r": (col(-0.16), row(18)),
        "M_l": (col(0.16), row(18)),
        "E_r": (col(-1.45), row(10)),
        "E_l": (col(1.45), row(10)),
        "mouth_corner_r": (col(-0.32), row(-45)),
        "mouth_corner_l": (col(0.32), row(-45)),
        "slit_upper_20": (col(-0.19), row(-44)),
        "slit_upper_40": (col(-0.06), row(-43.5)),
        "slit_upper_60": (col(0.06), row(-43.5)),
        "slit_upper_80": (col(0.19), row(-44)),
    }
    index = {"mouth_corner_r": 43, "mouth_corner_l": 44, "slit_upper_20": 45,
             "slit_upper_40": 47, "slit_upper_60": 49, "slit_upper_80": 51,
             "N": 55, "M_r": 56, "M_l": 57, "E_r": 58, "E_l": 59}
    lines = ["# synthetic head for omote integration tests",
             "index\tname\tcol\trow"]
    for name, i in sorted(index.items(), key=lambda kv: kv[1]):
        cc, rr = pts[name]
        lines.append(f"{i}\t{name}\t{cc:.3f}\t{rr:.3f}")
    return exr_bytes(z, rgb, pitch, top_y), "\n".join(lines) + "\n"


FIXTURE = os.environ.get("OMOTE_FIXTURE")


def head_fixture(tmp, cols=128, rows=112):
    """The synthetic head of tests/unit/head_fixture.h, written by the
    omote_fixture helper: dict with scan (EXR bytes), landmarks and model
    (TSV text) and dir. None when the helper is not built."""
    if not FIXTURE:
        return None
    d = os.path.join(tmp, f"head-{cols}x{rows}")
    os.makedirs(d, exist_ok=True)
    subprocess.run([FIXTURE, "head", d, str(cols), str(rows)], check=True)
    return dict(avatar_files(d), dir=d, cols=cols, rows=rows)


def avatar_files(d, model=None):
    """An avatar's enrolment files in folder d: dict with scan (scan.exr's
    bytes), landmarks (landmarks.tsv) and model (model, default
    d/model.tsv)."""
    with open(os.path.join(d, "scan.exr"), "rb") as f:
        scan = f.read()
    with open(os.path.join(d, "landmarks.tsv")) as f:
        lm = f.read()
    with open(model or os.path.join(d, "model.tsv")) as f:
        text = f.read()
    return {"scan": scan, "landmarks": lm, "model": text}


# omote-server's default --view-vertices: the MESH/BASIS view mesh budget.
VIEW_VERTICES = 2900


def reference(fx, weights, domain="image", view=VIEW_VERTICES):
    """core's own synthesis of `weights` (omote_fixture synth): dict of
    numpy arrays range (rows x cols, mm), rgb (rows x cols x 3, linear) and
    mesh (V x 3 displacement, mm, at the vertices of the view mesh of at
    most `view` vertices)."""
    out = os.path.join(fx["dir"], "ref")
    subprocess.run([FIXTURE, "synth", fx["dir"], domain,
                    *[repr(float(w)) for w in weights], out, str(view)],
                   check=True)
    rows, cols = fx["rows"], fx["cols"]
    return {
        "range": np.fromfile(out + ".range", "<f4").reshape(rows, cols),
        "rgb": np.fromfile(out + ".rgb", "<f4").reshape(rows, cols, 3),
        "mesh": np.fromfile(out + ".mesh", "<f4").reshape(-1, 3),
    }


def srgb8(linear):
    """Linear [0, 1] -> sRGB 8-bit, the standard curve."""
    l = np.clip(linear, 0, 1)
    s = np.where(l <= 0.0031308, 12.92 * l, 1.055 * l ** (1 / 2.4) - 0.055)
    return np.round(s * 255).astype(np.int32)


def skip(name, why):
    global _count
    _count += 1
    print(f"ok {_count} - {name} # SKIP {why}")
    sys.stdout.flush()


def web_root(tmp):
    d = os.path.join(tmp, "web")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "index.html"), "w") as f:
        f.write("<!doctype html><title>omote</title>\n")
    return d


def small_socket(port, rcvbuf=4096):
    """A socket connected to the server with a tiny receive buffer: a
    viewer that stops reading fills its TCP window at once."""
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.connect(("127.0.0.1", port))
    s.setblocking(False)
    return s


async def send_together(ws, payloads):
    """Sends binary messages in one TCP write (masked client frames built
    here), so that the server reads them in one go: a test that needs
    several messages to arrive "at once" then does not depend on how fast
    the host runs the client."""
    out = []
    for data in payloads:
        key = os.urandom(4)
        n = len(data)
        head = bytes([0x82])
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 65536:
            head += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack(">Q", n)
        masked = bytes(b ^ key[i & 3] for i, b in enumerate(data))
        out.append(head + key + masked)
    ws.transport.write(b"".join(out))
    await ws.ensure_open()


async def wait_until(cond, timeout=30.0):
    """Polls cond() until it is true: a test waits for the state it checks,
    never for a fixed time. False if `timeout` passes first (a generous
    bound, for a host that is very slow, not a figure)."""
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            return False
        await asyncio.sleep(0.02)
    return True


async def wait_metric(server, name, value, timeout=10.0):
    """Polls a metric until it equals value; False if timeout passes."""
    return await wait_until(lambda: server.metric(name) == value, timeout)


async def wait_metric_above(server, name, value, timeout=4.0):
    """Polls a metric until it exceeds value or timeout passes; returns it."""
    deadline = time.monotonic() + timeout
    while server.metric(name) <= value and time.monotonic() < deadline:
        await asyncio.sleep(0.1)
    return server.metric(name)


def cleanup(tmp):
    shutil.rmtree(tmp, ignore_errors=True)
