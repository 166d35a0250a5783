#!/usr/bin/python3
"""Start-up with N stored avatars (issue 6: 100 avatars, serving within
1 s, all ready within 60 s) and the memory they take.

  /usr/bin/python3 tests/bench/startup.py BUILD [--avatars N] [--frame K]

Enrols the demo avatar once into a temporary store through omote-server,
copies its store directory under N ids, starts omote-server on that store
(port 0, loopback, --no-demo) and prints, as JSON: seconds to the first
/healthz answer, seconds until /metrics shows all N ready, the server's RSS
then, RSS per avatar (from an empty-store server's RSS), /metrics'
omote_avatar_bytes per avatar, and with --frame K, the RSS after K avatars
each had a FRAME viewer (the full-grid warp built) and per full warp.
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.request

SRC = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DEMO = os.path.join(SRC, "core", "data", "demo")


def rss_kb(pid):
    with open(f"/proc/{pid}/status") as f:
        return int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1))


class Server:
    """omote-server on port 0; the port is read from its first line."""

    def __init__(self, build, store, *args):
        self.t0 = time.monotonic()
        self.p = subprocess.Popen(
            [f"{build}/server/omote-server", "--port", "0", "--store", store,
             "--no-demo", *args],
            stdout=subprocess.PIPE, stderr=open(f"{store}.log", "a"),
            text=True, env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
        line = self.p.stdout.readline()
        while "listening on" not in line:
            line = self.p.stdout.readline()
            if not line:
                raise RuntimeError("omote-server did not start")
        self.port = int(re.search(r":(\d+)/", line).group(1))
        self.url = f"http://127.0.0.1:{self.port}"
        self.serving_s = None
        while time.monotonic() - self.t0 < 30:
            try:
                urllib.request.urlopen(self.url + "/healthz", timeout=1).read()
                self.serving_s = time.monotonic() - self.t0
                break
            except OSError:
                time.sleep(0.005)

    def metrics(self):
        text = urllib.request.urlopen(self.url + "/metrics", timeout=5).read().decode()
        return {m.group(1): float(m.group(2)) for m in
                re.finditer(r"^(omote_[a-z_]+) ([0-9.e+]+)$", text, re.M)}

    def wait(self, name, n, limit):
        while time.monotonic() - self.t0 < limit:
            if self.metrics().get(name, 0) >= n:
                return time.monotonic() - self.t0
            time.sleep(0.05)
        return None

    def stop(self):
        self.p.terminate()
        self.p.wait(timeout=20)


def main():
    build = sys.argv[1]
    n = int(sys.argv[sys.argv.index("--avatars") + 1]) if "--avatars" in sys.argv else 100
    k = int(sys.argv[sys.argv.index("--frame") + 1]) if "--frame" in sys.argv else 0
    tmp = tempfile.mkdtemp(prefix="omote-startup-")
    store = f"{tmp}/store"
    res = {"avatars": n}
    try:
        admin = f"{tmp}/admin-token"
        with open(admin, "w") as f:
            f.write(os.urandom(16).hex() + "\n")
        os.chmod(admin, 0o600)
        srv = Server(build, store, "--admin-token-file", admin)
        res["rss_empty_kb"] = rss_kb(srv.p.pid)
        r = subprocess.run(
            [f"{build}/clients/omote", "enroll", "--url",
             srv.url.replace("http", "ws"), "--avatar", "a000",
             "--scan", f"{DEMO}/scan.exr", "--landmarks", f"{DEMO}/landmarks.tsv",
             "--admin-token-file", admin], capture_output=True, text=True,
            check=True)
        view = re.search(r"view_token=([0-9a-f]+)", r.stdout).group(1)
        srv.stop()
        avatars = f"{store}/avatars"
        for i in range(1, n):
            shutil.copytree(f"{avatars}/a000", f"{avatars}/a{i:03d}")
        srv = Server(build, store, "--admin-token-file", admin)
        res["serving_s"] = round(srv.serving_s, 3)
        ready = srv.wait("omote_avatars", n, 300)
        res["all_ready_s"] = ready and round(ready, 2)
        time.sleep(0.5)
        res["rss_kb"] = rss_kb(srv.p.pid)
        res["rss_per_avatar_kb"] = round((res["rss_kb"] - res["rss_empty_kb"]) / n)
        res["metrics_bytes_per_avatar"] = round(srv.metrics()["omote_avatar_bytes"] / n)
        if k:
            viewers = [subprocess.Popen(
                [f"{build}/clients/omote", "view", "--url",
                 srv.url.replace("http", "ws"), "--avatar", f"a{i:03d}",
                 "--token", view, "--mode", "frame", "-o", f"{tmp}/v{i}",
                 "--count", "1", "--timeout", "120"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                for i in range(k)]
            for v in viewers:
                v.wait(timeout=180)
            srv.wait("omote_full_warps", k, 300)
            time.sleep(0.5)
            rss = rss_kb(srv.p.pid)
            res["frame_avatars"] = k
            res["rss_with_full_kb"] = rss
            res["rss_per_full_warp_kb"] = round((rss - res["rss_kb"]) / k)
            res["metrics_bytes_with_full"] = round(srv.metrics()["omote_avatar_bytes"])
        srv.stop()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
