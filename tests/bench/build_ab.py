"""Two builds' servers and load clients against each other, in one run.

  build_ab.py OLD_BUILD NEW_BUILD OUT_DIR AVATARS ROUNDS DURATION [omote load args]

Two servers, OLD_BUILD's and NEW_BUILD's omote-server, loaded at once with
AVATARS copies of one enrolled avatar each (capacity.py's Bench, --copies),
then ROUNDS rounds of capacity.py's a-coeffs run (AVATARS x (30 Hz + 2
COEFFS viewers), DURATION s), old then new, each with its own build's
`omote load` (extra arguments passed to every run, e.g. --recv uring). On a
shared machine the ratio of the two is the figure, not either absolute.
Prints one line per run and writes OUT_DIR/build_ab.json. Copy the two
builds' server/omote-server and clients/omote aside first if you rebuild
meanwhile (a build directory with those two is enough).
"""
import json
import os
import sys
import threading

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import capacity  # noqa: E402


def main():
    argv = sys.argv[1:]
    if len(argv) < 6 or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv and argv[0] in ("-h", "--help") else 2
    old, new, out = argv[0], argv[1], argv[2]
    n, rounds, dur = int(argv[3]), int(argv[4]), float(argv[5])
    extra = tuple(argv[6:])
    sides = {}
    for name, build in (("old", old), ("new", new)):
        tmp, admin = capacity.workdir(f"{out}/{name}",
                                      f"omote-build-ab-{name}-")
        srv = capacity.Server(build, tmp, admin)
        sides[name] = (srv, capacity.Bench(build, f"{out}/{name}", tmp,
                                           admin, copies=True))
    runs = []
    try:
        ts = [threading.Thread(target=b.enrol, args=(s, n))
              for s, b in sides.values()]
        for t in ts:
            t.start()
        for t in ts:
            t.join()
        for r in range(rounds):
            for name in ("old", "new"):
                srv, bench = sides[name]
                res = bench.run(srv, f"a{n}-{name}-{r}", n, 2, "coeffs", 30,
                                40, dur, extra)
                res.update(side=name, round=r)
                runs.append(res)
                lat = res.get("latency_ms", {})
                us = {k: 1e3 * (res.get(f"{k}_cpu_ms_per_output") or 0)
                      for k in ("server", "client")}
                print(f"## {name} {r}: {lat.get('count')} outputs, p50 "
                      f"{lat.get('p50')} p99 {lat.get('p99')} ms; server "
                      f"{us['server']:.2f} us/output, load client "
                      f"{us['client']:.2f}; load average "
                      f"{res['load_average']}", flush=True)
    finally:
        for srv, _ in sides.values():
            srv.stop()
        with open(f"{out}/build_ab.json", "w") as f:
            json.dump(runs, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
