#!/usr/bin/python3
"""Capacity of omote-server on loopback with `omote load`, server and load
generator sharing this machine's cores (the real set-up here). One server;
avatars (copies of the demo scan) are enrolled once and reused by every run.

  a  32 avatars, each a publisher at 30 Hz + 2 mesh viewers: p99 <= 40 ms
  b  1 avatar at 30 Hz, 500 mesh viewers: p99 <= 100 ms
  c  8 avatars at 30 Hz, 2 frame viewers each: p99 <= 60 ms
  d  basis: 1 avatar at 60 Hz, 2,000 viewers: p99 <= 50 ms
  knee   the largest N for (a) still meeting 40 ms (bisection, shorter
         runs; the answer confirmed at full length)
  sweep  1 avatar, 1..1,000 mesh viewers: latency percentiles against
         viewers (the plot) and server RSS against viewers (bytes per viewer)
  deflate  mesh and frame viewers with and without permessage-deflate:
         bytes on the wire and server CPU per output
  a-coeffs, knee-coeffs  (a) and its knee with COEFFS viewers (a frame is
         targets + one dgetrs: no Psi alpha, no raster; issue 24's target
         >= 1,000 avatars)
  b-coeffs  1 avatar at 30 Hz, 10,000 COEFFS viewers: p99 <= 100 ms
  (the COEFFS ones are not in the default --only; b-coeffs raises the
  server's --max-viewers and --max-connections)

--copies: enrol one avatar through the server and make the others copies
of its stored profile (loaded by restarting the server on its store), as
1,000 enrolments would take minutes of both cores.

A run passes with zero errors and failed connections, p99 within its target
and server RSS within +-5 % after warm-up. Every figure records the load
average before and after. Writes OUT/capacity.json, OUT/load-NAME.json (the
raw `omote load` reports) and OUT/capacity.svg.

usage: capacity.py BUILD_DIR OUT_DIR [--duration S] [--knee-duration S]
                   [--sweep-duration S] [--only a,b,c,d,knee,sweep,deflate]
                   (a-coeffs, knee-coeffs, b-coeffs: COEFFS, opt-in)
                   (c-spread: (c) with omote load --spread, not in the default)
                   (a-coeffs-spread: 1,000 avatars x 2 COEFFS viewers with
                    --spread, opt-in)
                   [--knee-range PASSING,FAILING] [--copies]
       capacity.py --replot OUT_DIR   (the SVG again from OUT_DIR/capacity.json)
"""
import json
import math
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

SRC = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCAN = f"{SRC}/core/data/demo/scan.exr"
LMS = f"{SRC}/core/data/demo/landmarks.tsv"
SCENARIOS = {  # avatars, viewers per avatar, mode, rate, p99 target (ms)
    "a": (32, 2, "mesh", 30, 40),
    "b": (1, 500, "mesh", 30, 100),
    "c": (8, 2, "frame", 30, 60),
    "d": (1, 2000, "basis", 60, 50),
    # (c) with the publishers spread over the period, as independent users
    # would be, instead of all at once (opt-in: --only c-spread)
    "c-spread": (8, 2, "frame", 30, 60),
    "a-coeffs": (32, 2, "coeffs", 30, 40),
    "b-coeffs": (1, 10000, "coeffs", 30, 100),
    # (a) at its 1,000-avatar target with the publishers spread over the
    # period as independent users would be (a-coeffs sends them all at once)
    "a-coeffs-spread": (1000, 2, "coeffs", 30, 40),
}
EXTRA = {"c-spread": ("--spread",), "a-coeffs-spread": ("--spread",)}
SWEEP = [1, 10, 100, 250, 500, 1000]
RSS_FLAT = 0.05


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


def workdir(out, prefix):
    """OUT_DIR made, a temporary directory and an admin token file in it."""
    os.makedirs(out, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix=prefix)
    admin = f"{tmp}/admin-token"
    with open(admin, "w") as f:
        f.write(os.urandom(16).hex() + "\n")
    os.chmod(admin, 0o600)
    return tmp, admin


def loadavg():
    return round(os.getloadavg()[0], 2)


class Server:
    def __init__(self, build, tmp, admin, args=()):
        self.port = free_port()
        self.url = f"ws://127.0.0.1:{self.port}"
        self.store = f"{tmp}/store-{self.port}"
        self.log = open(f"{tmp}/server-{self.port}.log", "w")
        self.cmd = [f"{build}/server/omote-server", "--port", str(self.port),
                    "--store", self.store, "--admin-token-file", admin,
                    "--no-demo", *args]
        self.start()

    def start(self):
        self.p = subprocess.Popen(
            self.cmd, stdout=self.log, stderr=subprocess.STDOUT,
            env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
        self.pid = self.p.pid
        t0 = time.monotonic()
        while time.monotonic() - t0 < 30:
            try:
                urllib.request.urlopen(
                    f"http://127.0.0.1:{self.port}/healthz", timeout=1).read()
                return
            except OSError:
                time.sleep(0.05)
        raise RuntimeError("the server did not start")

    def metrics(self, *names):
        """The named /metrics counters (None where absent)."""
        body = urllib.request.urlopen(f"http://127.0.0.1:{self.port}/metrics",
                                      timeout=5).read().decode()
        vals = {}
        for line in body.splitlines():
            k, _, v = line.partition(" ")
            if k in names:
                vals[k] = float(v)
        return [vals.get(n) for n in names]

    def stop(self, keep_log=False):
        self.p.terminate()
        self.p.wait(timeout=30)
        if not keep_log:
            self.log.close()

    def restart(self, avatars):
        """Again on the same store and port; returns once `avatars` are
        loaded (each stored avatar is read and precomputed on a worker)."""
        self.stop(keep_log=True)
        self.start()
        t0 = time.monotonic()
        while time.monotonic() - t0 < 600:
            n, = self.metrics("omote_avatars")
            if n is not None and n >= avatars:
                return
            time.sleep(0.2)
        raise RuntimeError(f"{avatars} stored avatars not loaded")


class Bench:
    def __init__(self, build, out, tmp, admin, copies=False):
        self.build, self.out, self.tmp, self.admin = build, out, tmp, admin
        self.tokens = f"{tmp}/tokens"
        self.enrolled = 0
        self.copies = copies

    def omote_load(self, srv, args, report):
        cmd = [f"{self.build}/clients/omote", "load", "--url", srv.url,
               "--server-pid", str(srv.pid), "--json", report, *args]
        r = subprocess.run(cmd, capture_output=True, text=True)
        try:
            with open(report) as f:
                return json.load(f), r
        except (OSError, ValueError):
            return None, r

    def enrol(self, srv, n):
        """At least n avatars enrolled on srv (tokens in self.tokens).
        --copies: one enrolled through the server, the others copies of
        its store directory (same scan and tokens), loaded by a restart:
        1,000 enrolments would be minutes of both cores."""
        if n <= self.enrolled:
            return
        if self.copies and self.enrolled:
            t0 = time.monotonic()
            with open(self.tokens) as f:
                first = f.readline().split()
            d = f"{srv.store}/avatars"
            with open(self.tokens, "a") as t:
                for i in range(self.enrolled, n):
                    shutil.copytree(f"{d}/{first[0]}", f"{d}/copy{i}")
                    t.write(f"copy{i} {first[1]}\n")
            srv.restart(n)
            print(f"# {n - self.enrolled} copies of avatar {first[0]} "
                  f"loaded in {time.monotonic() - t0:.1f} s", flush=True)
            self.enrolled = n
            return
        if self.copies:
            n_first, n = n, 1
        extra = f"{self.tmp}/tokens-{n}"
        t0 = time.monotonic()
        _, r = self.omote_load(
            srv, ["--avatars", str(n - self.enrolled), "--viewers", "0",
                  "--mode", "mesh", "--rate", "1", "--duration", "0.1",
                  "--ramp", "0", "--enroll", SCAN, "--landmarks", LMS,
                  "--prefix", f"cap{self.enrolled}-", "--keep",
                  "--save-tokens", extra, "--admin-token-file", self.admin],
            f"{self.tmp}/enrol.json")
        if not os.path.exists(extra):
            raise RuntimeError("enrolment failed:\n" + r.stderr[-2000:])
        with open(extra) as f, open(self.tokens, "a") as t:
            t.write(f.read())
        print(f"# enrolled {n - self.enrolled} avatars in "
              f"{time.monotonic() - t0:.1f} s", flush=True)
        self.enrolled = n
        if self.copies and n_first > n:
            self.enrol(srv, n_first)

    def run(self, srv, name, avatars, viewers, mode, rate, target, duration,
            extra=()):
        self.enrol(srv, avatars)
        rep = f"{self.out}/load-{name}.json"
        la0 = loadavg()
        counters = ("omote_frames_packed_total",
                    "omote_frame_packed_keys_total",
                    "omote_frames_computed_total")
        m0 = srv.metrics(*counters)
        ramp = max(1.0, (avatars * (viewers + 1)) / 500)
        d, r = self.omote_load(
            srv, ["--tokens", self.tokens, "--avatars", str(avatars),
                  "--viewers", str(viewers), "--mode", mode, "--rate",
                  str(rate), "--duration", str(duration), "--ramp",
                  str(ramp), *extra], rep)
        m1 = srv.metrics(*counters)
        res = {"name": name, "avatars": avatars, "viewers_per_avatar": viewers,
               "viewers": avatars * viewers, "mode": mode, "rate_hz": rate,
               "p99_target_ms": target, "duration_s": duration,
               "load_average": [la0, loadavg()], "exit": r.returncode,
               "server_counters": {
                   k.replace("omote_", "").replace("_total", ""):
                   (b - a if a is not None and b is not None else None)
                   for k, a, b in zip(counters, m0, m1)}}
        if d is None:
            res.update(passed=False, stderr=r.stderr[-1500:])
            print(f"# {name}: no report\n{r.stderr[-800:]}", flush=True)
            return res
        lat, rss = d["latency_ms"], d.get("server_rss_kb", {})
        res.update({
            "latency_ms": {k: lat[k] for k in ("count", "p50", "p90", "p99",
                                                "max")},
            "errors": d["errors"], "connections": d["connections"],
            "frames_skipped": d["frames_skipped"],
            "emotions_sent": d["emotions_sent"],
            "bytes_per_output": d["bytes_per_output"],
            "wire_bytes_per_output": d["wire_bytes_per_output"],
            "setup_bytes_per_viewer": d["setup_bytes_per_viewer"],
            "server_cpu_ms_per_output": d.get("server_cpu_ms_per_output"),
            "client_cpu_ms_per_output": d["client_cpu_ms_per_output"],
            "server_cpu_s": d.get("server_cpu_s"),
            "client_cpu_s": d["client_cpu_s"],
        })
        if rss:
            warm = rss["samples"][len(rss["samples"]) // 4:]
            res["server_rss_kb"] = {
                "first": rss["first"], "last": rss["last"], "min": rss["min"],
                "max": rss["max"], "mean": sum(warm) / len(warm),
                "max_deviation": rss["max_deviation"]}
        flat = bool(rss) and rss["max_deviation"] <= RSS_FLAT
        res["rss_flat"] = flat
        res["passed"] = (not d["errors"] and d["connections"]["failed"] == 0
                         and lat["count"] > 0 and lat["p99"] <= target
                         and flat)
        print(f"# {name}: {avatars} x ({viewers} {mode} viewers) at {rate} Hz,"
              f" {duration} s: p50 {lat['p50']:.1f} p90 {lat['p90']:.1f} p99 "
              f"{lat['p99']:.1f} max {lat['max']:.1f} ms (target {target}); "
              f"{d['connections']['failed']} failed connections, errors "
              f"{d['errors'] or 'none'}; {d['bytes_per_output']:.0f} B per "
              f"output; RSS {rss.get('first')}->{rss.get('last')} kB "
              f"(dev {100 * rss.get('max_deviation', 0):.2f} %); server CPU "
              f"{d.get('server_cpu_ms_per_output', 0):.2f} ms/output; "
              f"{res['server_counters']['frame_packed_keys']} keys in "
              f"{res['server_counters']['frames_packed']} PACKED outputs; load "
              f"{la0}->{res['load_average'][1]}: "
              f"{'PASS' if res['passed'] else 'FAIL'}", flush=True)
        return res


def knee(bench, srv, res, duration, knee_duration, bounds=None, base="a"):
    """Largest N for (a) (or scenario `base`) meeting its p99: bisection
    with shorter runs. bounds: (passing N, failing N) already known."""
    av, vp, mode, rate, target = SCENARIOS[base]
    a = next((r for r in res["runs"] if r["name"] == base), None)
    tag = "knee" if base == "a" else f"knee-{mode}"
    lo, hi, steps = 0, None, []
    if bounds:
        lo, hi = bounds
    elif a is not None:
        lo, hi = (32, None) if a["passed"] else (0, 32)
    while hi is None or hi - lo > max(1, lo // 8):
        n = lo * 2 if hi is None else (lo + hi) // 2
        n = min(max(n, 1), 1000)	# omote load's --avatars bound
        r = bench.run(srv, f"{tag}{n}", n, vp, mode, rate, target,
                      knee_duration)
        steps.append(r)
        if r["passed"]:
            lo = n
        else:
            hi = n
        if hi is None and lo >= (128 if base == "a" else 1000):
            break
        if hi is not None and lo >= 1000:
            break
    key = tag.replace("-", "_")
    res[f"{key}_steps"] = steps
    res[key] = lo or None
    if lo and lo != 32 and knee_duration < duration:
        res[f"{key}_confirm"] = bench.run(srv, f"{tag}{lo}-confirm", lo, vp,
                                          mode, rate, target, duration)
        if not res[f"{key}_confirm"]["passed"]:
            res[f"{key}_note"] = "the confirmation run at full length missed"
    print(f"# {tag}: {res[key]} avatars (bisection over "
          f"{[s['avatars'] for s in steps]})", flush=True)


def sweep(bench, srv, res, duration):
    pts = []
    for v in SWEEP:
        pts.append(bench.run(srv, f"sweep{v}", 1, v, "mesh", 30, 100,
                             duration))
    res["sweep"] = pts
    # memory per viewer: least squares of mean RSS against viewers
    xy = [(p["viewers"], p["server_rss_kb"]["mean"]) for p in pts
          if p.get("server_rss_kb")]
    if len(xy) >= 2:
        mx = sum(x for x, _ in xy) / len(xy)
        my = sum(y for _, y in xy) / len(xy)
        sxx = sum((x - mx) ** 2 for x, _ in xy)
        slope = sum((x - mx) * (y - my) for x, y in xy) / sxx
        res["rss_per_viewer_bytes"] = slope * 1024
        print(f"# memory per mesh viewer: {slope * 1024:.0f} B "
              f"(RSS slope over {[x for x, _ in xy]} viewers)", flush=True)


def deflate(bench, out, tmp, admin, res, duration):
    srv = Server(bench.build, tmp, admin, ["--deflate"])
    b = Bench(bench.build, out, tmp + "/pmd", admin)
    os.makedirs(tmp + "/pmd", exist_ok=True)
    try:
        rows = []
        for mode in ("mesh", "frame"):
            for flag in ((), ("--deflate",)):
                name = f"pmd-{mode}{'-deflate' if flag else ''}"
                rows.append(b.run(srv, name, 1, 2, mode, 30, 1e9, duration,
                                  flag))
        res["deflate"] = rows
    finally:
        srv.stop()


def svg(res, path):
    """p50/p90/p99 against viewers (log x): the sweep's lines, and the
    scenarios as labelled points."""
    W, H, L, B = 680, 420, 64, 56
    line = [p for p in res.get("sweep", []) if p.get("latency_ms", {}).get("count")]
    pts = [p for p in res.get("runs", []) if p.get("latency_ms", {}).get("count")]
    allp = line + pts
    if not allp:
        return
    xs = [math.log10(max(1, p["viewers"])) for p in allp]
    x0, x1 = min(xs), max(xs) + 1e-9
    # the targets too: a point under its target line should show both
    tgt = [p["p99_target_ms"] for p in pts if p.get("p99_target_ms", 0) < 1e6]
    ymax = max([p["latency_ms"]["p99"] for p in allp] + tgt) * 1.1 + 1
    log_y = ymax > 200	# milliseconds and seconds on one plot
    y_top = math.log10(ymax) if log_y else ymax

    def X(v):
        return L + (math.log10(max(1, v)) - x0) / (x1 - x0 + 1e-9) * (W - L - 110)

    def Y(v):
        u = math.log10(max(v, 0.1)) + 1 if log_y else v
        top = y_top + 1 if log_y else y_top
        return H - B - u / top * (H - B - 34)

    o = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" '
         f'font-family="sans-serif" font-size="12">',
         f'<text x="{W / 2}" y="18" text-anchor="middle">omote-server: emotion '
         f'to output latency against viewers (loopback, 2 shared cores)</text>',
         f'<line x1="{L}" y1="{H - B}" x2="{W - 100}" y2="{H - B}" stroke="black"/>',
         f'<line x1="{L}" y1="30" x2="{L}" y2="{H - B}" stroke="black"/>',
         f'<text x="{(W - 40) / 2}" y="{H - 14}" text-anchor="middle">viewers '
         f'(log scale); lines: 1 avatar, mesh, 30 Hz; points: scenarios</text>',
         f'<text x="16" y="{H / 2}" transform="rotate(-90 16 {H / 2})" '
         f'text-anchor="middle">ms{" (log scale)" if log_y else ""}</text>']
    step = next(m * 10 ** e for e in range(-1, 6) for m in (1, 2, 5)
                if m * 10 ** e >= ymax / 6)     # round numbers on a linear axis
    ticks = ([10 ** k for k in range(-1, int(y_top) + 1)] if log_y else
             [step * k for k in range(int(ymax / step) + 1)])
    for v in ticks:
        label = f"{v:g}" if log_y else f"{v:.0f}"
        o.append(f'<text x="{L - 6}" y="{Y(v) + 4:.1f}" text-anchor="end">'
                 f'{label}</text>')
        o.append(f'<line x1="{L}" y1="{Y(v):.1f}" x2="{W - 100}" y2="{Y(v):.1f}" '
                 f'stroke="#ddd"/>')
    for v in sorted({p["viewers"] for p in allp}):
        o.append(f'<text x="{X(v):.1f}" y="{H - B + 16}" text-anchor="middle">'
                 f'{v}</text>')
    cols = {"p50": "#1b9e77", "p90": "#d95f02", "p99": "#7570b3"}
    for i, (key, col) in enumerate(cols.items()):
        if line:
            pl = " ".join(f"{X(p['viewers']):.1f},{Y(p['latency_ms'][key]):.1f}"
                          for p in line)
            o.append(f'<polyline points="{pl}" fill="none" stroke="{col}" '
                     f'stroke-width="2"/>')
        for p in allp:
            o.append(f'<circle cx="{X(p["viewers"]):.1f}" '
                     f'cy="{Y(p["latency_ms"][key]):.1f}" r="3" fill="{col}">'
                     f'<title>{p["name"]} {key} {p["latency_ms"][key]:.1f} ms'
                     f'</title></circle>')
        o.append(f'<text x="{L + 12}" y="{44 + 16 * i}" fill="{col}">{key}</text>')
    for p in pts:
        o.append(f'<text x="{X(p["viewers"]) + 5:.1f}" '
                 f'y="{Y(p["latency_ms"]["p99"]) - 6:.1f}" font-size="10">'
                 f'({p["name"]}) {p["mode"]}</text>')
        t = p["p99_target_ms"]
        o.append(f'<line x1="{X(p["viewers"]) - 6:.1f}" y1="{Y(t):.1f}" '
                 f'x2="{X(p["viewers"]) + 6:.1f}" y2="{Y(t):.1f}" stroke="red">'
                 f'<title>{p["name"]} target {t} ms</title></line>')
    o.append(f'<text x="{L + 12}" y="{44 + 16 * 3}" fill="red">target</text>')
    o.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(o) + "\n")


def main():
    argv = sys.argv[1:]
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv else 2
    if argv[0] == "--replot":
        with open(f"{argv[1]}/capacity.json") as f:
            svg(json.load(f), f"{argv[1]}/capacity.svg")
        return 0

    def opt(name, default):
        return type(default)(argv[argv.index(name) + 1]) if name in argv else default

    if len(argv) < 2 or argv[1].startswith("--"):
        print("capacity.py: BUILD_DIR and OUT_DIR come first (--help)",
              file=sys.stderr)
        return 2
    build, out = argv[0], argv[1]
    dur = opt("--duration", 60)
    kdur = opt("--knee-duration", 20)
    sdur = opt("--sweep-duration", 15)
    only = opt("--only", "a,b,c,d,knee,sweep,deflate").split(",")
    kr = opt("--knee-range", "")
    bounds = tuple(int(x) for x in kr.split(",")) if kr else None
    tmp, admin = workdir(out, "omote-capacity-")
    res = {"cores": os.cpu_count(), "duration_s": dur,
           "knee_duration_s": kdur, "sweep_duration_s": sdur, "runs": [],
           "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    try:
        big = ("--max-viewers", "10000", "--max-connections", "10100") \
            if "b-coeffs" in only else ()
        srv = Server(build, tmp, admin, big)
        bench = Bench(build, out, tmp, admin, "--copies" in argv)
        try:
            if bench.copies and ("knee" in only or "knee-coeffs" in only):
                bench.enrol(srv, 1000)	# the bisection's whole range
            # c last: its avatars' full-grid FRAME warps are dropped
            # --frame-idle (60 s) after it, which would fall into the RSS
            # window of the next run
            for name in [s for s in ("a", "b", "d", "a-coeffs", "b-coeffs",
                                     "a-coeffs-spread", "c", "c-spread")
                          if s in only]:
                res["runs"].append(bench.run(srv, name, *SCENARIOS[name], dur,
                                             EXTRA.get(name, ())))
            if "knee" in only:
                knee(bench, srv, res, dur, kdur, bounds)
            if "knee-coeffs" in only:
                knee(bench, srv, res, dur, kdur, bounds, base="a-coeffs")
            if "sweep" in only:
                sweep(bench, srv, res, sdur)
        finally:
            srv.stop()
        if "deflate" in only:
            deflate(bench, out, tmp, admin, res, sdur)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        with open(f"{out}/capacity.json", "w") as f:
            json.dump(res, f, indent=1)
        svg(res, f"{out}/capacity.svg")
    return 0


if __name__ == "__main__":
    sys.exit(main())
