#!/usr/bin/env python3
"""The fan-out's io_uring batches against its plain path, in one run.

  fanout_ab.py BUILD_DIR OUT_DIR [--rounds N] [--duration S]
               [--b-viewers V] [--a-avatars N,N,...] [--only b,a]
               [--vary server|client]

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
"""
import json
import os
import shutil
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import capacity  # noqa: E402


FANOUT = ("omote_fanout_sends_total", "omote_fanout_enters_total",
          "omote_fanout_short_total")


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
          f"receives {res.get('recv')} {res.get('uring') or ''}; load "
          f"average {res['load_average']}", flush=True)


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
    if vary not in ("server", "client"):
        print("fanout_ab.py: --vary server or client", file=sys.stderr)
        return 2
    tmp, admin = capacity.workdir(out, "omote-fanout-ab-")
    runs = []
    env0 = os.environ.get("OMOTE_IO_URING")
    try:
        big = ("--max-viewers", str(bv + 100), "--max-connections",
               str(bv + 200))
        srv = capacity.Server(build, tmp, admin, big)
        bench = capacity.Bench(build, out, tmp, admin, copies=True)
        try:
            bench.enrol(srv, max(aa) if "a" in only else 1)
            for r in range(rounds):
                for path in ("plain", "uring"):
                    extra = ()
                    if vary == "client":
                        extra = ("--recv", path)
                    elif path == "plain":
                        os.environ["OMOTE_IO_URING"] = "0"
                    else:
                        os.environ.pop("OMOTE_IO_URING", None)
                    if vary == "server":	# the client's: one server
                        srv.restart(bench.enrolled)
                    todo = []
                    if "b" in only:
                        todo.append((f"b-{path}-{r}", 1, bv))
                    if "a" in only:
                        todo += [(f"a{n}-{path}-{r}", n, 2) for n in aa]
                    for name, av, vp in todo:
                        m0 = srv.metrics(*FANOUT)
                        res = bench.run(srv, name, av, vp, "coeffs", 30,
                                        100 if av == 1 else 40, dur, extra)
                        m1 = srv.metrics(*FANOUT)
                        try:
                            with open(f"{out}/load-{name}.json") as f:
                                d = json.load(f)
                        except (OSError, ValueError):
                            d = {}
                        res.update(path=path, round=r, varied=vary,
                                   recv=d.get("recv"), uring=d.get("uring"),
                                   fanout={
                            k[len("omote_fanout_"):-len("_total")]: b - a
                            for k, a, b in zip(FANOUT, m0, m1)})
                        runs.append(res)
                        summary(res)
        finally:
            srv.stop()
    finally:
        if env0 is None:
            os.environ.pop("OMOTE_IO_URING", None)
        else:
            os.environ["OMOTE_IO_URING"] = env0
        shutil.rmtree(tmp, ignore_errors=True)
        with open(f"{out}/fanout_ab.json", "w") as f:
            json.dump(runs, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
