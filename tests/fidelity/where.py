#!/usr/bin/python3
"""Where a warp's error lies, from `fidelity --dump OUT.tsv` (README.md,
"What limits the ceiling").

Per expression: each face region's share of the squared error after the
fitted scale (and the region's own shape error in brackets), the share of
the domain components (column, row, range: the image domain's in-surface
and depth motion), the share within 3 mm of the eye and mouth openings,
and the shape error without the vertices below a height (the throat and
under the chin, where no point is).

Usage: where.py DUMP.tsv [--warp ceiling] [--below -70]
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import people  # noqa: E402

ict = people.ict
EXPR = people.EXPRESSIONS
REGIONS = ["brow/forehead", "lids", "nose", "cheek", "lips", "jaw/chin", "side"]


def regions(neutral, v):
    """A region per ICT vertex, from its place on the generic head (cm)."""
    x, y, _ = neutral[v].T
    ax = np.abs(x)
    r = np.full(len(v), "cheek", dtype=object)
    r[y < -3.8] = "jaw/chin"
    r[((x / 3.0) ** 2 + ((y + 2.2) / 1.6) ** 2) < 1] = "lips"
    r[(ax < 1.6) & (y > -0.5) & (y <= 5.8)] = "nose"
    r[(y > 3.5) & (y <= 5.8) & (ax >= 1.6) & (ax < 5.5)] = "lids"
    r[y > 5.8] = "brow/forehead"
    r[ax >= 6.5] = "side"
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dump")
    ap.add_argument("--warp", default="ceiling")
    ap.add_argument("--below", type=float, default=-70.0, help="mm")
    ap.add_argument("--ict", default=ict.default_ict())
    a = ap.parse_args()
    d = np.genfromtxt(a.dump, delimiter="\t", names=True, dtype=None, encoding=None)
    d = d[d["warp"] == a.warp]
    if not len(d):
        sys.exit(f"where.py: {a.dump}: no rows of warp {a.warp}")
    neutral = ict.load(a.ict)[0]
    _, faces = ict.load_obj(a.ict)
    rims = neutral[np.concatenate(people.holes([f for f in faces if max(f) < ict.NV], neutral))]
    verts, inv = np.unique(d["vertex"], return_inverse=True)
    reg = regions(neutral, verts)[inv]
    rim = np.array([np.sqrt(((rims - neutral[v]) ** 2).sum(1)).min() * 10 for v in verts])[inv] < 3
    t = np.stack([d["tx"], d["ty"], d["tz"]], 1)
    m = np.stack([d["mx"], d["my"], d["mz"]], 1)
    dt = np.stack([d["dtc"], d["dtr"], d["dtrho"]], 1)
    dm = np.stack([d["dmc"], d["dmr"], d["dmrho"]], 1)
    print(f"{a.warp}: share of the squared error (region shape error); domain components; "
          f"< 3 mm from an opening; shape error with y >= {a.below:g} mm, without")
    print(f"{'':10s}" + "".join(f"{r:>15s}" for r in REGIONS) +
          f"{'col':>6s}{'row':>6s}{'range':>6s}{'rims':>6s}{'cut':>7s}{'all':>7s}")
    for e in EXPR:
        share = {r: 0.0 for r in REGIONS}
        own = {r: 0.0 for r in REGIONS}
        comp, near, tot, cut, full = np.zeros(3), 0.0, 0.0, [], []
        for p in np.unique(d["person"]):
            s = (d["expr"] == e) & (d["person"] == p)
            mm, tv = m[s], t[s]
            sc = (mm * tv).sum() / (mm * mm).sum()
            err = ((sc * mm - tv) ** 2).sum(1)
            tt = (tv ** 2).sum()
            tot += err.sum() / tt
            full.append(np.sqrt(err.sum() / tt))
            for r in REGIONS:
                k = reg[s] == r
                share[r] += err[k].sum() / tt
                own[r] += (tv[k] ** 2).sum() / tt
            comp += ((sc * dm[s] - dt[s]) ** 2).sum(0) / tt
            near += err[rim[s]].sum() / tt
            k = d["y"][s] >= a.below
            mk, tk = mm[k], tv[k]
            mt, m2, t2 = (mk * tk).sum(), (mk * mk).sum(), (tk * tk).sum()
            cut.append(np.sqrt(max(0.0, 1 - mt * mt / (m2 * t2))))
        c = comp / comp.sum() * 100
        print(f"{e:10s}" + "".join(
            f"{share[r] / tot * 100:5.0f}% ({np.sqrt(share[r] / own[r]) if own[r] else 0:4.2f})"
            for r in REGIONS) + "".join(f"{x:5.0f}%" for x in c) +
            f"{near / tot * 100:5.0f}%{np.mean(cut):7.3f}{np.mean(full):7.3f}")


if __name__ == "__main__":
    main()
