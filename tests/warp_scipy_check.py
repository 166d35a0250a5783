#!/usr/bin/python3
"""Cross-check of the warp against an independent RBF implementation.

With the slit off and every kernel width r_i = R, the warp's displacement is
scipy.interpolate.RBFInterpolator(kernel='inverse_quadratic', epsilon=1/R,
degree=-1) fitted to q - p: scipy's kernel 1/(1 + (d/R)^2) is R^2 times ours,
which only rescales the coefficients. The points come from `omote synth
--points`, the displacements from the precomputed Psi path (warp_fixture).
usage: warp_scipy_check.py OMOTE WARP_FIXTURE
"""
import os
import subprocess
import sys
import tempfile

import numpy as np
from scipy.interpolate import RBFInterpolator

R = 14.0
WEIGHTS = [0.5, 0.25, 0.75, 1.0, 0.3, 1.25]


def read_tsv(path):
    rows = [l.rstrip("\n").split("\t") for l in open(path) if not l.startswith("#")]
    head, body = rows[0], rows[1:]
    return head, body


def main():
    omote, fixture = sys.argv[1], sys.argv[2]
    with tempfile.TemporaryDirectory() as d:
        subprocess.run([fixture, "write", d], check=True)
        names = ["anger", "disgust", "fear", "happiness", "sadness", "surprise"]
        weights = ",".join(f"{n}={w}" for n, w in zip(names, WEIGHTS))
        subprocess.run([omote, "synth", "--scan", f"{d}/scan.exr",
                        "--landmarks", f"{d}/landmarks.tsv",
                        "--model", f"{d}/model.tsv", "--weights", weights,
                        "--no-slit", "--r-fixed", str(R),
                        "--points", f"{d}/points.tsv", "-o", f"{d}/out.exr"],
                       check=True)
        subprocess.run([fixture, "samples", d, str(R)] + [str(w) for w in WEIGHTS],
                       check=True)
        head, body = read_tsv(f"{d}/points.tsv")
        col = {h: i for i, h in enumerate(head)}
        src = np.array([[float(r[col[k]]) for k in ("sx", "sy", "sz")] for r in body])
        dst = np.array([[float(r[col[k]]) for k in ("tx", "ty", "tz")] for r in body])
        radii = np.array([float(r[col["r"]]) for r in body])
        head, body = read_tsv(f"{d}/samples.tsv")
        s = np.array([[float(x) for x in r] for r in body])
    assert len(src) == 59, len(src)
    assert np.allclose(radii, R), radii
    rbf = RBFInterpolator(src, dst - src, kernel="inverse_quadratic",
                          epsilon=1.0 / R, degree=-1)
    ref = rbf(s[:, 1:4])
    err = np.abs(ref - s[:, 4:7]).max()
    big = np.abs(ref).max()
    print(f"# {len(s)} pixels: max |omote - scipy| = {err:.3g} mm "
          f"(largest displacement {big:.3g} mm)")
    ok = err < 1e-4 and big > 1.0
    print(("ok" if ok else "not ok") + " 1 - displacement equals scipy RBFInterpolator")
    print("1..1")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
