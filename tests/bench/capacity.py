#!/usr/bin/python3
"""Capacity of omote-server on loopback with `omote load`, server and load
generator sharing this machine's cores (the real set-up here). Each
scenario enrols its avatars (the demo scan), runs for --duration seconds,
and records latency percentiles, errors, server RSS (sampled each second),
bytes per frame sent in steady state (from /metrics, after warm-up), the
memory per avatar and per viewer. Then the knee of (a), and start-up with
100 stored avatars. Writes JSON and an SVG plot (p50/p90/p99 against
viewer count).
usage: capacity.py BUILD_DIR OUT_DIR [--duration S] [--only a,b,c,d,knee,startup]
       capacity.py --replot OUT_DIR   (the SVG again from OUT_DIR/load-*.json,
                                       e.g. after an interrupted run)
"""
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

SRC = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCAN = f"{SRC}/core/data/demo/scan.exr"
LMS = f"{SRC}/core/data/demo/landmarks.tsv"
SCENARIOS = {  # avatars, viewers per avatar, mode, rate, p99 target
    "a": (32, 2, "mesh", 30, 40),
    "b": (1, 500, "mesh", 30, 100),
    "c": (8, 2, "frame", 30, 60),
    "d": (1, 2000, "basis", 60, 50),
}


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


def rss_kb(pid):
    with open(f"/proc/{pid}/status") as f:
        return int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1))


class Server:
    def __init__(self, build, store, admin):
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.t0 = time.monotonic()
        self.log = open(f"{store}.log", "a")
        self.p = subprocess.Popen(
            ["nice", f"{build}/server/omote-server", "--port", str(self.port),
             "--store", store, "--admin-token-file", admin,
             "--max-viewers", "2000", "--max-connections", "4096"],
            stdout=self.log, stderr=subprocess.STDOUT,
            env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
        self.pid = self.p.pid
        self.serving_s = None
        while time.monotonic() - self.t0 < 30:
            try:
                urllib.request.urlopen(self.url + "/healthz", timeout=1).read()
                self.serving_s = time.monotonic() - self.t0
                break
            except OSError:
                time.sleep(0.02)

    def metrics(self):
        text = urllib.request.urlopen(self.url + "/metrics", timeout=5).read().decode()
        out = {}
        for line in text.splitlines():
            m = re.match(r"^(omote_[a-z_]+) ([0-9.e+]+)$", line)
            if m:
                out[m.group(1)] = float(m.group(2))
        return out

    def wait_ready(self, n, limit):
        while time.monotonic() - self.t0 < limit:
            try:
                if self.metrics().get("omote_avatars", 0) >= n:
                    return time.monotonic() - self.t0
            except OSError:
                pass
            time.sleep(0.2)
        return None

    def stop(self):
        self.p.terminate()
        self.p.wait(timeout=20)


def run_load(build, srv, admin, name, avatars, viewers, mode, rate, p99,
             duration, out, keep=False):
    """One `omote load` run; samples RSS and /metrics meanwhile."""
    rep = f"{out}/load-{name}.json"
    rss, marks = [], {}
    done = threading.Event()
    before = rss_kb(srv.pid)

    def sample():
        t0 = None
        while not done.is_set():
            try:
                r = rss_kb(srv.pid)
                m = srv.metrics()
            except OSError:     # a busy server answers late
                continue
            pub = m.get("omote_publishers", 0)
            if pub >= avatars and t0 is None:
                t0 = time.monotonic()
            if t0 is not None:
                el = time.monotonic() - t0
                rss.append((el, r))
                # steady window: from 25 % to 90 % of the run
                if el >= 0.25 * duration and "start" not in marks:
                    marks["start"] = m
                if el <= 0.9 * duration:
                    marks["end"] = m
            time.sleep(1.0)

    th = threading.Thread(target=sample)
    th.start()
    cmd = ["nice", f"{build}/clients/omote", "load",
           "--url", srv.url.replace("http", "ws"), "--avatars", str(avatars),
           "--viewers", str(viewers), "--mode", mode, "--rate", str(rate),
           "--duration", str(duration), "--ramp", "3",
           "--enroll", SCAN, "--landmarks", LMS, "--prefix", f"{name}-",
           "--admin-token-file", admin, "--json", rep]
    if keep:
        cmd.append("--keep")
    t0 = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True)
    done.set()
    th.join()
    wall = time.monotonic() - t0
    res = {"name": name, "avatars": avatars, "viewers_per_avatar": viewers,
           "mode": mode, "rate_hz": rate, "p99_target_ms": p99,
           "duration_s": duration, "wall_s": wall, "exit": r.returncode,
           "load_average": os.getloadavg()[0], "rss_before_kb": before}
    try:
        with open(rep) as f:
            res["load"] = json.load(f)
    except (OSError, ValueError):
        res["load"] = None
        res["stderr"] = r.stderr[-2000:]
    warm = [k for t, k in rss if 0.25 * duration <= t <= 0.9 * duration]
    if warm:
        res["rss_kb"] = {"min": min(warm), "max": max(warm),
                         "first": warm[0], "last": warm[-1],
                         "drift": (warm[-1] - warm[0]) / warm[0]}
    a, b = marks.get("start"), marks.get("end")
    if a and b and b["omote_frames_sent_total"] > a["omote_frames_sent_total"]:
        res["bytes_per_frame_sent"] = (
            (b["omote_bytes_sent_total"] - a["omote_bytes_sent_total"]) /
            (b["omote_frames_sent_total"] - a["omote_frames_sent_total"]))
    lat = (res["load"] or {}).get("latency_ms", {})
    errs = (res["load"] or {}).get("errors", {})
    res["p99_ms"] = lat.get("p99")
    res["passed"] = (res["load"] is not None and not errs and
                     lat.get("p99") is not None and lat["p99"] <= p99 and
                     res["load"]["connections"]["failed"] == 0)
    print(f"# {name}: {avatars} x ({viewers} {mode} viewers) at {rate} Hz: "
          f"p50 {lat.get('p50', float('nan')):.1f} p99 "
          f"{lat.get('p99', float('nan')):.1f} ms (target {p99}), errors "
          f"{errs or 'none'}, B/frame {res.get('bytes_per_frame_sent', 0):.0f}, "
          f"RSS {res.get('rss_kb', {})}, load avg {res['load_average']:.1f}",
          flush=True)
    return res


def svg(runs, path):
    """p50/p90/p99 against total viewers, log x, one point per run."""
    pts = [(r["avatars"] * r["viewers_per_avatar"], r["load"]["latency_ms"], r["name"])
           for r in runs if r.get("load") and r["load"]["latency_ms"].get("count")]
    pts.sort(key=lambda p: (p[0], p[1]["p99"]))
    W, H, L, B = 640, 400, 60, 50
    import math
    xs = [math.log10(max(1, p[0])) for p in pts] or [0, 1]
    ymax = max([p[1]["p99"] for p in pts] + [1]) * 1.1
    x0, x1 = min(xs), max(xs) + 1e-9

    def X(v):
        return L + (math.log10(max(1, v)) - x0) / (x1 - x0 + 1e-9) * (W - L - 20)

    def Y(v):
        return H - B - v / ymax * (H - B - 30)

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" '
           f'font-family="sans-serif" font-size="12">',
           f'<text x="{W / 2}" y="18" text-anchor="middle">omote-server latency '
           f'(emotion to output) against viewers, loopback, 2 shared cores</text>',
           f'<line x1="{L}" y1="{H - B}" x2="{W - 20}" y2="{H - B}" stroke="black"/>',
           f'<line x1="{L}" y1="30" x2="{L}" y2="{H - B}" stroke="black"/>',
           f'<text x="{W / 2}" y="{H - 12}" text-anchor="middle">viewers (all avatars, log scale)</text>',
           f'<text x="16" y="{H / 2}" transform="rotate(-90 16 {H / 2})" text-anchor="middle">ms</text>']
    for k in range(5):
        v = ymax * k / 4
        out.append(f'<text x="{L - 6}" y="{Y(v) + 4}" text-anchor="end">{v:.0f}</text>')
    for n, _, name in pts:
        out.append(f'<text x="{X(n)}" y="{H - B + 16}" text-anchor="middle">{n}</text>')
    for key, col in (("p50", "#1b9e77"), ("p90", "#d95f02"), ("p99", "#7570b3")):
        line = " ".join(f"{X(n):.1f},{Y(l[key]):.1f}" for n, l, _ in pts)
        out.append(f'<polyline points="{line}" fill="none" stroke="{col}" stroke-width="2"/>')
        for n, l, name in pts:
            out.append(f'<circle cx="{X(n):.1f}" cy="{Y(l[key]):.1f}" r="3" fill="{col}">'
                       f'<title>{name} {key} {l[key]:.1f} ms</title></circle>')
        i = ("p50", "p90", "p99").index(key)
        out.append(f'<text x="{W - 90}" y="{40 + 16 * i}" fill="{col}">{key}</text>')
    for n, l, name in pts:
        out.append(f'<text x="{X(n):.1f}" y="{Y(l["p99"]) - 8:.1f}" text-anchor="middle" '
                   f'font-size="10">{name}</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def replot(out):
    import glob
    runs = []
    for path in sorted(glob.glob(f"{out}/load-*.json")):
        with open(path) as f:
            d = json.load(f)
        name = os.path.basename(path)[5:-5]
        runs.append({"name": f"{name} ({d['mode']})", "avatars": d["avatars"],
                     "viewers_per_avatar": d["viewers_per_avatar"], "load": d})
    svg(runs, f"{out}/capacity.svg")
    return 0


def main():
    if sys.argv[1] == "--replot":
        return replot(sys.argv[2])
    build, out = sys.argv[1], sys.argv[2]
    dur = int(sys.argv[sys.argv.index("--duration") + 1]) if "--duration" in sys.argv else 60
    only = (sys.argv[sys.argv.index("--only") + 1].split(",")
            if "--only" in sys.argv else ["a", "b", "c", "d", "knee", "startup"])
    os.makedirs(out, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="omote-capacity-")
    admin = f"{tmp}/admin-token"
    with open(admin, "w") as f:
        f.write(os.urandom(16).hex() + "\n")
    os.chmod(admin, 0o600)
    res = {"cores": os.cpu_count(), "duration_s": dur, "runs": [], "knee": None}
    try:
        srv = Server(build, f"{tmp}/store", admin)
        srv.wait_ready(1, 120)          # the demo avatar
        res["rss_idle_kb"] = rss_kb(srv.pid)
        for name in [s for s in "abcd" if s in only]:
            res["runs"].append(run_load(build, srv, admin, name,
                                        *SCENARIOS[name], dur, out))
        if "knee" in only:
            a = next((r for r in res["runs"] if r["name"] == "a"), None)
            ns = [16, 8, 4] if a is None or not a["passed"] else [48, 64]
            for n in ns:
                r = run_load(build, srv, admin, f"a{n}", n, 2, "mesh", 30, 40,
                             dur, out)
                res["runs"].append(r)
                if r["passed"] == (a is None or not a["passed"]):
                    break
            ok = [r["avatars"] for r in res["runs"]
                  if r["name"].startswith("a") and r["passed"]]
            res["knee"] = max(ok) if ok else None
        # memory: RSS per avatar from 100 stored avatars, start-up time
        if "startup" in only:
            r0 = rss_kb(srv.pid)
            t0 = time.monotonic()
            r = subprocess.run(
                ["nice", f"{build}/clients/omote", "load", "--url",
                 srv.url.replace("http", "ws"), "--avatars", "100",
                 "--viewers", "0", "--mode", "basis", "--rate", "1",
                 "--duration", "1", "--enroll", SCAN, "--landmarks", LMS,
                 "--prefix", "s-", "--keep", "--admin-token-file", admin],
                capture_output=True, text=True)
            res["enrol_100_s"] = time.monotonic() - t0
            r1 = rss_kb(srv.pid)
            res["rss_per_avatar_kb"] = (r1 - r0) / 100
            res["rss_101_avatars_kb"] = r1
            srv.stop()
            srv = Server(build, f"{tmp}/store", admin)
            res["startup_serving_s"] = srv.serving_s
            res["startup_all_ready_s"] = srv.wait_ready(101, 300)
            res["startup_rss_kb"] = rss_kb(srv.pid)
            print(f"# 100 stored avatars: serving {srv.serving_s} s, all ready "
                  f"{res['startup_all_ready_s']} s, RSS {res['startup_rss_kb']} kB, "
                  f"{res['rss_per_avatar_kb']:.0f} kB per avatar", flush=True)
        srv.stop()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    with open(f"{out}/capacity.json", "w") as f:
        json.dump(res, f, indent=1)
    svg(res["runs"], f"{out}/capacity.svg")
    return 0


if __name__ == "__main__":
    sys.exit(main())
