#!/usr/bin/env python3
"""The fan-out's io_uring batches against its plain path, in one run.

  fanout_ab.py BUILD_DIR OUT_DIR [--rounds N] [--duration S]
               [--b-viewers V] [--a-avatars N,N,...] [--only b,a]
               [--vary server|client|send|threads|build] [--threads T]
               [--recv auto|uring|plain] [--base BASE_BUILD_DIR]
               [--vary env --env NAME=VALUE]

One server (capacity.py's Server and Bench), restarted on the same store
with OMOTE_IO_URING=0 (the plain path: one lws_write() per viewer) and
without it (server/fanout.h), alternately, N rounds: on a shared machine
the ratio of the two is the figure, not either absolute. Scenarios: b, one
avatar and V COEFFS viewers at 30 Hz (capacity.py's b-coeffs); a, for each
N, N avatars x (30 Hz + 2 COEFFS viewers) (a-coeffs), on copies of one
enrolled avatar. Prints one line per run and writes OUT_DIR/fanout_ab.json
(each run's capacity.py result, with its path and round).

--vary client: the server stays on its io_uring fan-out (started once) and
`omote load` alternates instead: --recv plain (epoll, a recv() per
arrival) and --recv uring (multishot receives, clients/wsclient_uring.c).

--vary send: as client, but `omote load` alternates --send plain (a
send() per publisher's emotion) and --send batch (the emotions of a
wake-up in one io_uring submission, clients/wsclient_batch.c); --recv R
is passed to every run (default: omote load's auto).

--vary threads: both paths batch over io_uring; the server is restarted
with OMOTE_FANOUT_THREADS=0 (path "service": the batches submitted on the
lws service thread, as before the fan-out threads) and with
OMOTE_FANOUT_THREADS=T (--threads T, default 1; path "threads": handed to
T fan-out threads, each with its own ring). Each run also reports the CPU
seconds of the service thread and of the fan-out threads
(/proc/PID/task/*/stat), over the whole run (the viewers' connecting
included).

--vary build --base BASE_BUILD_DIR: two builds, each with its own
omote-server and omote load (BASE_BUILD_DIR/server/omote-server and
BASE_BUILD_DIR/clients/omote: a copy of an older build's two binaries
will do), alternately on the same store and defaults: path "base" runs
BASE_BUILD_DIR's, path "new" BUILD_DIR's (which enrols the avatars).

--vary env --env NAME=VALUE: one build, the server restarted without
NAME in its environment (path "base") and with NAME=VALUE (path "env"),
alternately: a tunable of the server's against its default.
"""
import json
import os
import shutil
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import capacity  # noqa: E402


FANOUT = ("omote_fanout_sends_total", "omote_fanout_enters_total",
          "omote_fanout_short_total")


def thread_cpu(pid):
    """CPU seconds of the server's threads: the service thread (the main
    one), the fan-out threads (named omote-fanout), the rest."""
    tick = os.sysconf("SC_CLK_TCK")
    cpu = {"service": 0.0, "fanout": 0.0, "other": 0.0}
    try:
        tids = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return cpu
    for tid in tids:
        try:
            with open(f"/proc/{pid}/task/{tid}/stat") as f:
                st = f.read()
        except OSError:
            continue
        comm = st[st.index("(") + 1:st.rindex(")")]
        f = st[st.rindex(")") + 2:].split()
        sec = (int(f[11]) + int(f[12])) / tick
        key = ("service" if tid == str(pid) else
               "fanout" if comm.startswith("omote-fanout") else "other")
        cpu[key] += sec
    return cpu


class ThreadSampler:
    """thread_cpu() every 0.2 s while a run goes on; window(d): what each
    thread used in the last d seconds of it (omote load's measured window
    ends when it exits; the viewers' connecting comes before)."""

    def __init__(self, pid):
        self.pid, self.samples = pid, []
        self.done = threading.Event()
        self.t = threading.Thread(target=self.loop, daemon=True)
        self.t.start()

    def loop(self):
        while True:
            self.samples.append((time.monotonic(), thread_cpu(self.pid)))
            if self.done.wait(0.2):
                return

    def window(self, d):
        self.done.set()
        self.t.join()
        t1, c1 = self.samples[-1]
        t0, c0 = min(self.samples, key=lambda s: abs(s[0] - (t1 - d)))
        return round(t1 - t0, 2), {k: round(c1[k] - c0[k], 2) for k in c0}


def per_thread(res):
    """The service and fan-out threads' us per output in the window."""
    n = res.get("latency_ms", {}).get("count")
    span, cpu = res.get("thread_cpu_window_s"), res.get("thread_cpu_s")
    dur = res.get("duration_s")
    if not (n and span and cpu and dur):
        return ""
    rate = n / dur	# outputs a second over the run
    return (f" (us per output: service {1e6 * cpu['service'] / span / rate:.2f}"
            f", fan-out {1e6 * cpu['fanout'] / span / rate:.2f})")


def summary(res):
    """One line: the ratios' inputs (CPU per output, both processes)."""
    lat = res.get("latency_ms", {})
    us = {k: 1000 * (res.get(f"{k}_cpu_ms_per_output") or 0)
          for k in ("server", "client")}
    rss = res.get("server_rss_kb", {})
    print(f"## {res['name']}: {lat.get('count', 0)} outputs, p50 "
          f"{lat.get('p50', 0):.1f} p99 {lat.get('p99', 0):.1f} ms; server "
          f"{us['server']:.2f} us/output ({res.get('server_cpu_s')} s), load "
          f"client {us['client']:.2f} us/output ({res.get('client_cpu_s')}"
          f" s); RSS {rss.get('last')} kB; fan-out {res['fanout']}; "
          f"receives {res.get('recv')} {res.get('uring') or ''}; threads "
          f"CPU-s {res.get('thread_cpu_s')} in the last "
          f"{res.get('thread_cpu_window_s')} s{per_thread(res)}; load average "
          f"{res['load_average']}", flush=True)


def main():
    argv = sys.argv[1:]
    if len(argv) < 2 or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv and argv[0] in ("-h", "--help") else 2

    def opt(name, default):
        return type(default)(argv[argv.index(name) + 1]) \
            if name in argv else default

    build, out = argv[0], argv[1]
    if not os.path.isdir(build):
        print(f"fanout_ab.py: no build directory {build}", file=sys.stderr)
        return 2
    rounds = opt("--rounds", 2)
    dur = opt("--duration", 20)
    bv = opt("--b-viewers", 10000)
    aa = [int(x) for x in opt("--a-avatars", "128,256,512").split(",")]
    only = opt("--only", "b,a").split(",")
    vary = opt("--vary", "server")
    threads = opt("--threads", 1)
    recv = opt("--recv", "")
    base = opt("--base", "")
    env_name, _, env_val = opt("--env", "").partition("=")
    if vary not in ("server", "client", "send", "threads", "build", "env"):
        print("fanout_ab.py: --vary server, client, send, threads, build or "
              "env", file=sys.stderr)
        return 2
    if vary == "env" and not env_name:
        print("fanout_ab.py: --vary env needs --env NAME=VALUE",
              file=sys.stderr)
        return 2
    if vary == "build" and not all(
            os.access(f"{base}/{b}", os.X_OK)
            for b in ("server/omote-server", "clients/omote")):
        print("fanout_ab.py: --vary build needs --base BASE_BUILD_DIR with "
              "server/omote-server and clients/omote", file=sys.stderr)
        return 2
    paths = ("service", "threads") if vary == "threads" else \
        ("plain", "batch") if vary == "send" else \
        ("base", "new") if vary == "build" else \
        ("base", "env") if vary == "env" else ("plain", "uring")
    tmp, admin = capacity.workdir(out, "omote-fanout-ab-")
    runs = []
    env0 = {k: os.environ.get(k)
            for k in ("OMOTE_IO_URING", "OMOTE_FANOUT_THREADS", env_name)
            if k}
    try:
        big = ("--max-viewers", str(bv + 100), "--max-connections",
               str(bv + 200))
        srv = capacity.Server(build, tmp, admin, big)
        bench = capacity.Bench(build, out, tmp, admin, copies=True)
        try:
            bench.enrol(srv, max(aa) if "a" in only else 1)
            for r in range(rounds):
                for path in paths:
                    extra = ()
                    if vary == "send":
                        extra = ("--send", path) + \
                            (("--recv", recv) if recv else ())
                    elif vary == "client":
                        extra = ("--recv", path)
                    elif vary == "threads":
                        os.environ["OMOTE_FANOUT_THREADS"] = \
                            "0" if path == "service" else str(threads)
                    elif vary == "build":
                        b = base if path == "base" else build
                        srv.cmd[0] = f"{b}/server/omote-server"
                        bench.build = b
                    elif vary == "env":
                        if path == "env":
                            os.environ[env_name] = env_val
                        else:
                            os.environ.pop(env_name, None)
                    elif path == "plain":
                        os.environ["OMOTE_IO_URING"] = "0"
                    else:
                        os.environ.pop("OMOTE_IO_URING", None)
                    if vary not in ("client", "send"):	# one server
                        srv.restart(bench.enrolled)
                    todo = []
                    if "b" in only:
                        todo.append((f"b-{path}-{r}", 1, bv))
                    if "a" in only:
                        todo += [(f"a{n}-{path}-{r}", n, 2) for n in aa]
                    for name, av, vp in todo:
                        m0 = srv.metrics(*FANOUT)
                        ts = ThreadSampler(srv.pid)
                        res = bench.run(srv, name, av, vp, "coeffs", 30,
                                        100 if av == 1 else 40, dur, extra)
                        span, tcpu = ts.window(dur)
                        m1 = srv.metrics(*FANOUT)
                        try:
                            with open(f"{out}/load-{name}.json") as f:
                                d = json.load(f)
                        except (OSError, ValueError):
                            d = {}
                        res.update(path=path, round=r, varied=vary,
                                   thread_cpu_s=tcpu,
                                   thread_cpu_window_s=span,
                                   recv=d.get("recv"), uring=d.get("uring"),
                                   fanout={
                            k[len("omote_fanout_"):-len("_total")]: b - a
                            for k, a, b in zip(FANOUT, m0, m1)})
                        runs.append(res)
                        summary(res)
        finally:
            srv.stop()
    finally:
        for k, v in env0.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        shutil.rmtree(tmp, ignore_errors=True)
        with open(f"{out}/fanout_ab.json", "w") as f:
            json.dump(runs, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
