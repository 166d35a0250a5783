#!/usr/bin/python3
"""Held-out people for the fidelity harness, imported as scans.

For each person k (an ICT-FaceKit identity draw from numpy's default_rng
seeded with [HELD_OUT_SEED, k], a seed core/data/gen/ict_dataset.py never
uses for the default model) writes into OUT/pK/:

  head.obj    the person's face, head and neck (ICT vertices 0..11247), cm
  lm3d.tsv    the 59 points on it and the 101 extra standard points after
              them (the vertices of ict_dataset.py), cm
  scan.exr    `omote import head.obj` (axis and yaw given, 10 mm per cm)
  lm.tsv      the 160 points as image landmarks of the scan
  truth.tsv   every face vertex (0..9408), the point it is (1..160, else 0),
              its position in the scan's frame (mm) and its
              true displacement (mm) in each of the six FACS prototypes at
              intensity 1.0 (the recipes of ict_dataset.py, both sides alike)

Usage: people.py OUT --omote OMOTE [--people N] [--cols C] [--rows R] [--ict DIR]
                 [--calibration]   (seed [21, k]: core/data/make-model.sh's)
"""
import argparse
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "core", "data", "gen"))
import ict_dataset as ict  # noqa: E402

HELD_OUT_SEED = 20        # ict_dataset.py draws its subjects from seed 1996
CALIBRATION_SEED = 21     # core/data/make-model.sh's calibration people
EXPRESSIONS = ["anger", "disgust", "fear", "happiness", "sadness", "surprise"]


def axis_of(head):
    """x, z of the vertical axis: the centre of the upper half's x/z box."""
    up = head[head[:, 1] > np.median(head[:, 1])]
    return ((up[:, 0].min() + up[:, 0].max()) / 2, (up[:, 2].min() + up[:, 2].max()) / 2)


def holes(faces, v):
    """The mesh's boundary loops (ordered vertex ids) but the lowest, the
    neck's cut: the eye openings and the mouth, which the eyeballs and the
    mouth socket (not part of the identity model) would close."""
    count = {}
    for f in faces:
        for i in range(len(f)):
            e = (min(f[i], f[i - 1]), max(f[i], f[i - 1]))
            count[e] = count.get(e, 0) + 1
    adj = {}
    for (a, b), c in count.items():
        if c == 1:
            adj.setdefault(a, []).append(b)
            adj.setdefault(b, []).append(a)
    loops, seen = [], set()
    for start in sorted(adj):
        if start in seen:
            continue
        loop, prev, cur = [], None, start
        while cur not in seen:
            seen.add(cur)
            loop.append(cur)
            nxt = [x for x in adj[cur] if x != prev and x not in seen]
            prev, cur = cur, (nxt[0] if nxt else start)
        loops.append(loop)
    loops.sort(key=lambda loop: v[loop, 1].mean())
    return loops[1:]


def all_points(data):
    """(names, ICT vertices) of all the points, the 59 and every extra one:
    a model of fewer uses the first of them."""
    neutral, _, expr, lm68 = data
    pts = ict.choose_vertices(neutral, expr, lm68)
    return ict.point_set(neutral, lm68, pts, len(ict.landmark_order()) + ict.EXTRA_MAX)


def write_person(out, k, data, points, faces, omote, cols, rows, seed=HELD_OUT_SEED):
    neutral, ids, expr, lm68 = data
    rng = np.random.default_rng([seed, k])
    head = neutral + np.tensordot(rng.normal(0, 1, len(ids)), ids, 1)
    order, vid = points
    d = os.path.join(out, f"p{k}")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "head.obj"), "w") as f:
        f.write(f"# held-out ICT-FaceKit person {k} (tests/fidelity/people.py, seed [{seed}, {k}]), cm\n")
        for p in head:
            f.write(f"v {p[0]:.6f} {p[1]:.6f} {p[2]:.6f}\n")
        for face in faces:
            f.write("f " + " ".join(str(i + 1) for i in face) + "\n")
        # the eyes and the mouth closed by a fan to each hole's centre
        for j, loop in enumerate(holes(faces, head)):
            p = head[loop].mean(0)
            f.write(f"v {p[0]:.6f} {p[1]:.6f} {p[2]:.6f}\n")
            for a, b in zip(loop, loop[1:] + loop[:1]):
                f.write(f"f {a + 1} {b + 1} {len(head) + j + 1}\n")
    ict.write_landmarks_3d(
        os.path.join(d, "lm3d.tsv"), f"the {len(order)} points of held-out "
        f"person {k} (ICT vertices of ict_dataset.py), cm", order,
        [head[v] for v in vid])
    ax, az = axis_of(head)
    subprocess.run([omote, "import", os.path.join(d, "head.obj"), "-o", os.path.join(d, "scan.exr"),
                    f"--axis={ax:.6f},{az:.6f}", "--yaw", "0", "--units", "10",
                    "--cols", str(cols), "--rows", str(rows),
                    # holes kept as they are: the ICT head ends under the
                    # chin, which is no hole to fill, and the truth is the
                    # mesh's own vertices, not an interpolated rim
                    "--holes", "0",
                    "--landmarks-in", os.path.join(d, "lm3d.tsv"),
                    "--landmarks-out", os.path.join(d, "lm.tsv")],
                   check=True, stdout=subprocess.DEVNULL)
    # yaw 0: the scan's frame is the mesh's, shifted to the axis, in mm
    xyz = (head[:ict.FACE] - (ax, 0, az)) * 10.0
    disp = [ict.prototype_displacement(e, expr)[:ict.FACE] * 10.0 for e in EXPRESSIONS]
    point = {v: i + 1 for i, v in enumerate(vid)}   # vertex -> point index
    with open(os.path.join(d, "truth.tsv"), "w") as f:
        f.write(f"# face vertices of held-out person {k} in the scan's frame and their true "
                f"displacement at intensity 1.0, mm (tests/fidelity/people.py)\n")
        f.write("vertex\tpoint\tx\ty\tz\t" + "\t".join(f"{e}_d{c}" for e in EXPRESSIONS for c in "xyz") + "\n")
        for i in range(ict.FACE):
            row = [f"{v:.4f}" for v in xyz[i]]
            for e in range(len(EXPRESSIONS)):
                row += [f"{v:.4f}" for v in disp[e][i]]
            f.write(f"{i}\t{point.get(i, 0)}\t" + "\t".join(row) + "\n")
    return d


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--omote", required=True)
    ap.add_argument("--people", type=int, default=8)
    ap.add_argument("--first", type=int, default=1)
    ap.add_argument("--cols", type=int, default=512)
    ap.add_argument("--rows", type=int, default=450)
    ap.add_argument("--ict", default=ict.default_ict())
    ap.add_argument("--calibration", action="store_true",
                    help=f"people of seed [{CALIBRATION_SEED}, k] (make-model.sh's), not the held-out ones")
    a = ap.parse_args()
    data = ict.load(a.ict)
    _, faces = ict.load_obj(a.ict)
    faces = [f for f in faces if max(f) < ict.NV]
    points = all_points(data)
    for k in range(a.first, a.first + a.people):
        print(write_person(a.out, k, data, points, faces, a.omote, a.cols, a.rows,
                           CALIBRATION_SEED if a.calibration else HELD_OUT_SEED))


if __name__ == "__main__":
    main()
