#!/usr/bin/python3
"""omote's per-frame synthesis against the same warp done the way a Python
user would, in one run, on the same points and grid (the demo avatar's
region, no slit, every r_i = R so that scipy's single epsilon fits):

  omote      bench_synth: alpha by dgetrs on the LU factors, Psi alpha
             (float32 Psi, AVX2; and half precision with --half)
  scipy      RBFInterpolator(kernel='inverse_quadratic', epsilon=1/R,
             degree=-1) fitted and evaluated per frame
  numpy      Psi (n x 59 float32) precomputed once; per frame
             alpha = lu_solve(K, q - p), disp = Psi @ alpha

CPU time of this thread (time.thread_time), medians; OPENBLAS_NUM_THREADS=1
keeps everyone on one core. Prints a table and, with --json F, writes it.
usage: side_by_side.py BENCH_SYNTH [--json F] [--frames N]
"""
import json
import os
import subprocess
import sys
import tempfile
import time

os.environ["OPENBLAS_NUM_THREADS"] = "1"
import numpy as np  # noqa: E402  (after the thread setting)
from scipy.interpolate import RBFInterpolator  # noqa: E402
from scipy.linalg import lu_factor, lu_solve  # noqa: E402

R = 14.0


def timed(fn, n):
    ts, out = [], None
    for _ in range(n):
        t0 = time.thread_time()
        out = fn()
        ts.append(time.thread_time() - t0)
    return float(np.median(ts)), out


def omote(bench, d, frames, half):
    args = [bench, "--no-slit", "--r-fixed", str(R), "--frames", str(frames)]
    if half:
        args.append("--half")
    else:
        args += ["--dump", d]
    r = subprocess.run(args, check=True, capture_output=True, text=True)
    return json.loads(r.stdout)


def main():
    bench = sys.argv[1]
    out_json = sys.argv[sys.argv.index("--json") + 1] if "--json" in sys.argv else None
    frames = int(sys.argv[sys.argv.index("--frames") + 1]) if "--frames" in sys.argv else 51
    with tempfile.TemporaryDirectory() as d:
        om = omote(bench, d, frames, False)
        om_h = omote(bench, d, frames, True)
        grid = np.fromfile(f"{d}/grid.f32", dtype=np.float32).reshape(-1, 3)
        ref = np.fromfile(f"{d}/disp.f32", dtype=np.float32).reshape(-1, 3)
        rows = [l.rstrip("\n").split("\t") for l in open(f"{d}/points.tsv")]
        pts = np.array([[float(x) for x in r] for r in rows[1:]])
    src, dst = pts[:, 0:3], pts[:, 3:6]
    n = len(grid)
    g64 = grid.astype(np.float64)
    eps = 1.0 / R

    def scipy_frame():
        rbf = RBFInterpolator(src, dst - src, kernel="inverse_quadratic",
                              epsilon=eps, degree=-1)
        return rbf(g64)

    def kern(a, b):
        d2 = ((a[:, None, :] - b[None, :, :]) ** 2).sum(-1)
        return 1.0 / (1.0 + eps * eps * d2)

    def numpy_pre():
        psi = np.empty((n, len(src)), dtype=np.float32)
        for i in range(0, n, 16384):
            psi[i:i + 16384] = kern(g64[i:i + 16384], src)
        return psi, lu_factor(kern(src, src))

    t_scipy, disp_scipy = timed(scipy_frame, 3)
    t_np_pre, (psi, lu) = timed(numpy_pre, 1)

    def numpy_frame():
        alpha = lu_solve(lu, dst - src).astype(np.float32)
        return psi @ alpha

    t_np, disp_np = timed(numpy_frame, frames)
    err_scipy = float(np.abs(disp_scipy - ref).max())
    err_np = float(np.abs(disp_np - ref).max())
    t_om = om["displacement_ms"] / 1e3
    t_om_h = om_h["displacement_ms"] / 1e3
    res = {
        "grid_points": n, "R": R, "frames": frames,
        "load_average": os.getloadavg()[0],
        "omote_ms": t_om * 1e3, "omote_half_ms": t_om_h * 1e3,
        "omote_precompute_ms": om["precompute_ms"],
        "scipy_rbf_ms": t_scipy * 1e3, "numpy_psi_ms": t_np * 1e3,
        "numpy_precompute_ms": t_np_pre * 1e3,
        "scipy_over_omote": t_scipy / t_om, "numpy_over_omote": t_np / t_om,
        "numpy_over_omote_half": t_np / t_om_h,
        "max_abs_diff_scipy_mm": err_scipy, "max_abs_diff_numpy_mm": err_np,
        "largest_move_mm": float(np.abs(ref).max()),
    }
    print(f"# {n} grid points, 59 centres, R = {R}, one core, medians "
          f"(load average {res['load_average']:.1f})")
    print(f"{'method':34} {'ms / frame':>11} {'x omote':>8}")
    print(f"{'omote (float Psi, AVX2)':34} {t_om * 1e3:11.3f} {1:8.2f}")
    print(f"{'omote (half Psi, F16C)':34} {t_om_h * 1e3:11.3f} {t_om_h / t_om:8.2f}")
    print(f"{'numpy, precomputed Psi (float32)':34} {t_np * 1e3:11.3f} {t_np / t_om:8.2f}")
    print(f"{'scipy RBFInterpolator per frame':34} {t_scipy * 1e3:11.3f} {t_scipy / t_om:8.1f}")
    print(f"# precompute: omote {om['precompute_ms']:.0f} ms (with slit bound, "
          f"quads), numpy Psi {t_np_pre * 1e3:.0f} ms")
    print(f"# max |omote - scipy| {err_scipy:.2g} mm, |omote - numpy| "
          f"{err_np:.2g} mm (largest move {res['largest_move_mm']:.3g} mm)")
    if out_json:
        with open(out_json, "w") as f:
            json.dump(res, f, indent=1)
    return 0 if err_scipy < 1e-3 and err_np < 1e-3 else 1


if __name__ == "__main__":
    sys.exit(main())
