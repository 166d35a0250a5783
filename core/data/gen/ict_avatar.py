#!/usr/bin/python3
"""The open-eyed ICT head for the `ict` built-in avatar (core/data/make-ict.sh).

The ICT Face Model's generic neutral head (MIT, core/data/third_party/
ict-facekit), eyeballs, teeth and gums included, written as an OBJ whose
every face takes one flat, plainly SYNTHETIC colour from a palette texture:
skin, lips, brows, sclera, iris, teeth, gums. No part of it is a photograph:
the lips and brows are the faces inside the 68 landmarks' outer lip contour
and near their brow lines. The eyelashes and the eye's blend, occlusion and
tear-film shells (transparent overlays in the original) are left out.

Writes into OUT/:
  head.obj     vertices (cm), palette UVs, the kept faces
  palette.png  the colours, one 16 x 16 cell each
  lm3d.tsv     the 59 points on it (the vertices of ict_dataset.py), cm
and prints the mesh's axis as "X,Z" (the centre of the upper half's x/z box,
as tests/fidelity/people.py gives it) for omote import's --axis.

With --truth EXPRESSION the head (and its points) wear that expression's
FACS prototype as ict_dataset.py's recipe makes it (prototype_displacement:
both sides alike, no jitter), the colours staying on the same faces: the
ICT *truth* that the warp of the neutral `ict` avatar approximates, to be
imported as make-ict.sh does and rendered and classified beside it (does
the recipe itself read as the expression, or does the warp lose it?).

Usage: ict_avatar.py OUT [--ict DIR] [--truth EXPRESSION]
"""
import argparse
import io
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import ict_dataset as ict  # noqa: E402
import png  # noqa: E402

# name, sRGB colour: synthetic, chosen to read as a face at a glance
PALETTE = [
    ("skin", (206, 160, 134)),
    ("lips", (168, 84, 82)),
    ("brows", (84, 60, 44)),
    ("sclera", (236, 234, 228)),
    ("iris", (86, 62, 40)),
    ("pupil", (18, 14, 12)),
    ("teeth", (232, 226, 210)),
    ("gums", (150, 62, 70)),
]
MATERIAL = {"M_Face": "skin", "M_BackHead": "skin", "M_ScleraLeft": "sclera",
            "M_ScleraRight": "sclera", "M_IrisLeft": "iris", "M_IrisRight": "iris",
            "M_Teeth": "teeth", "M_GumsTongue": "gums"}
# left out: M_EyeLashes, M_EyeOcclusion, M_EyeBlend, M_LacrimalFluid
CELL = 16
IRIS_CM, PUPIL_CM = 0.6, 0.25


def read_mesh(folder):
    """Vertices (cm) and (material, 0-based vertex ids) per face."""
    v, faces, mtl = [], [], None
    for line in io.StringIO(ict.read_bytes(folder, "generic_neutral_mesh.obj").decode()):
        if line.startswith("v "):
            v.append(line.split()[1:4])
        elif line.startswith("usemtl "):
            mtl = line.split()[1]
        elif line.startswith("f "):
            faces.append((mtl, [int(c.split("/")[0]) - 1 for c in line.split()[1:]]))
    return np.array(v, float), faces


def inside(poly, p):
    """Whether the 2-D points p lie inside the polygon poly (even-odd rule)."""
    res = np.zeros(len(p), bool)
    for a, b in zip(poly, np.roll(poly, -1, 0)):
        cross = (a[1] > p[:, 1]) != (b[1] > p[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            x = a[0] + (p[:, 1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
        res ^= cross & (p[:, 0] < x)
    return res


def near_polyline(line, p, r):
    """Whether the 3-D points p lie within r of the polyline."""
    d = np.full(len(p), np.inf)
    for a, b in zip(line[:-1], line[1:]):
        t = np.clip(((p - a) @ (b - a)) / ((b - a) @ (b - a)), 0, 1)
        d = np.minimum(d, np.linalg.norm(p - (a + t[:, None] * (b - a)), axis=1))
    return d < r


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--ict", default=ict.default_ict())
    ap.add_argument("--truth", choices=ict.EXPRESSIONS[1:],
                    help="bake this expression's prototype into the head")
    a = ap.parse_args()
    v, faces = read_mesh(a.ict)
    neutral, _, expr, lm68 = ict.load(a.ict)
    if len(v) < ict.NV or not np.allclose(v[:ict.NV], neutral):
        sys.exit("ict_avatar: the neutral mesh and the model's vertices differ")
    L = v[lm68]
    index = {name: i for i, (name, _) in enumerate(PALETTE)}

    # The iris materials are whole spheres inside the sclera shells (the iris
    # is in their texture), so the front of each sclera shell is painted: an
    # iris of 6 mm radius round the eyeball's axis (+z through its centre)
    # with a pupil of 2.5 mm.
    iris = {}
    for m, side in (("M_IrisLeft", "M_ScleraLeft"), ("M_IrisRight", "M_ScleraRight")):
        ids = sorted({j for mm, f in faces if mm == m for j in f})
        if not ids:
            sys.exit(f"ict_avatar: no {m} faces in the mesh")
        iris[side] = (v[ids].mean(0), IRIS_CM)
    kept = []
    for m, f in faces:
        if m not in MATERIAL:
            continue
        c = MATERIAL[m]
        if m in iris:
            ic, r = iris[m]
            p = v[f].mean(0)
            d = np.linalg.norm(p[:2] - ic[:2])
            if p[2] > ic[2] and d < r:
                c = "pupil" if d < PUPIL_CM else "iris"
        kept.append((c, f))
    if not any(c == "sclera" for c, _ in kept) or not any(c == "iris" for c, _ in kept):
        sys.exit("ict_avatar: no eyeball faces (materials M_Sclera*, M_Iris*) in the mesh")
    centre = np.array([v[f].mean(0) for _, f in kept])
    front = centre[:, 2] > L[48, 2] - 1.0
    lips = inside(L[48:60, :2], centre[:, :2]) & front
    brows = (near_polyline(L[17:22], centre, 0.45) | near_polyline(L[22:27], centre, 0.45))
    colour = []
    for i, (c, _) in enumerate(kept):
        if c == "skin" and lips[i]:
            c = "lips"
        elif c == "skin" and brows[i]:
            c = "brows"
        colour.append(index[c])

    if a.truth:     # the head's own vertices; eyeballs and teeth stay
        v = v.copy()
        v[:ict.NV] += ict.prototype_displacement(a.truth, expr)
    os.makedirs(a.out, exist_ok=True)
    img = np.zeros((CELL, CELL * len(PALETTE), 3), np.uint8)
    for i, (_, rgb) in enumerate(PALETTE):
        img[:, i * CELL:(i + 1) * CELL] = rgb
    png.write(os.path.join(a.out, "palette.png"), img)
    with open(os.path.join(a.out, "head.obj"), "w") as f:
        f.write("# ICT Face Model generic neutral head (MIT, USC ICT) with synthetic flat colours "
                "(core/data/gen/ict_avatar.py), cm\n")
        for p in v:
            f.write(f"v {p[0]:.6f} {p[1]:.6f} {p[2]:.6f}\n")
        for i in range(len(PALETTE)):
            f.write(f"vt {(i + 0.5) / len(PALETTE):.6f} 0.5\n")
        for (_, face), c in zip(kept, colour):
            f.write("f " + " ".join(f"{j + 1}/{c + 1}" for j in face) + "\n")
    pts = ict.choose_vertices(neutral, expr, lm68)
    with open(os.path.join(a.out, "lm3d.tsv"), "w") as f:
        f.write("# the 59 points on the ICT generic neutral head (vertices of core/data/gen/ict_dataset.py), cm\n")
        f.write("index\tname\tx\ty\tz\n")
        for i, n in enumerate(ict.landmark_order()):
            p = v[pts[n]]
            f.write(f"{i + 1}\t{n}\t{p[0]:.6f}\t{p[1]:.6f}\t{p[2]:.6f}\n")
    head = neutral      # the neutral's axis: the truth is imported alike
    up = head[head[:, 1] > np.median(head[:, 1])]
    print(f"{(up[:, 0].min() + up[:, 0].max()) / 2:.6f},{(up[:, 2].min() + up[:, 2].max()) / 2:.6f}")


if __name__ == "__main__":
    main()
