#!/usr/bin/python3
"""Real-style heads for the enrolment tests (issue 21): held-out ICT people as
scanners and game heads deliver them, with holes.

For each person k (an ICT-FaceKit identity draw from numpy's default_rng
seeded with [20, k]: core/data/gen/ict_dataset.py draws the default model's
subjects from seed 1996, so these are people the model never saw) writes
into OUT/pK/:

  head.obj / head.ply / head.glb  the face, head and neck (ICT vertices
              0..11247), cm, WITHOUT the eyeballs and the mouth socket: the
              eye openings and the gap between the lips stay holes
  lm3d.tsv    the 59 points on it (the vertices of ict_dataset.py), cm

Usage: heads.py OUT [--people N] [--first K] [--formats obj,ply,glb]
"""
import argparse
import json
import lzma
import os
import struct
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "core", "data", "gen"))
import ict_dataset as ict  # noqa: E402

ICT = os.path.join(HERE, "..", "..", "core", "data", "third_party", "ict-facekit")
HELD_OUT_SEED = 20


def faces_of(ictdir):
    """The neutral mesh's faces (0-based), those of vertices 0..11247."""
    faces = []
    path = os.path.join(ictdir, "generic_neutral_mesh.obj")
    opener = (lambda: open(path)) if os.path.exists(path) else \
        (lambda: lzma.open(path + ".xz", "rt"))
    with opener() as f:
        for line in f:
            if line.startswith("f "):
                faces.append([int(c.split("/")[0]) - 1 for c in line.split()[1:]])
    return [f for f in faces if max(f) < ict.NV]


def triangles(faces):
    return np.array([(f[0], f[i], f[i + 1]) for f in faces for i in range(1, len(f) - 1)], np.uint32)


def write_obj(path, head, faces, k):
    with open(path, "w") as f:
        f.write(f"# held-out ICT-FaceKit person {k} (tests/enrol/heads.py), cm, no eyeballs\n")
        for p in head:
            f.write(f"v {p[0]:.6f} {p[1]:.6f} {p[2]:.6f}\n")
        for face in faces:
            f.write("f " + " ".join(str(i + 1) for i in face) + "\n")


def skin(head):
    """A plain per-vertex colour: skin, the lips redder (for PLY colours)."""
    c = np.tile([200, 150, 130], (len(head), 1))
    return c.astype(np.uint8)


def write_ply(path, head, tri, k):
    col = skin(head)
    hdr = ("ply\nformat binary_little_endian 1.0\n"
           f"comment held-out ICT-FaceKit person {k}, cm\n"
           f"element vertex {len(head)}\nproperty float x\nproperty float y\nproperty float z\n"
           "property uchar red\nproperty uchar green\nproperty uchar blue\n"
           f"element face {len(tri)}\nproperty list uchar int vertex_indices\nend_header\n")
    with open(path, "wb") as f:
        f.write(hdr.encode())
        for p, c in zip(head.astype("<f4"), col):
            f.write(p.tobytes() + c.tobytes())
        for t in tri:
            f.write(struct.pack("<B3i", 3, *t))


def write_glb(path, head, tri):
    pos = head.astype("<f4").tobytes()
    idx = tri.astype("<u4").tobytes()
    bin_ = pos + idx
    bin_ += b"\0" * (-len(bin_) % 4)
    lo, hi = head.min(0).tolist(), head.max(0).tolist()
    doc = {
        "asset": {"version": "2.0", "generator": "tests/enrol/heads.py"},
        "buffers": [{"byteLength": len(bin_)}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": len(pos)},
                        {"buffer": 0, "byteOffset": len(pos), "byteLength": len(idx)}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": len(head), "type": "VEC3",
                       "min": lo, "max": hi},
                      {"bufferView": 1, "componentType": 5125, "count": tri.size, "type": "SCALAR"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0,
    }
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    with open(path, "wb") as f:
        f.write(struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(js) + 8 + len(bin_)))
        f.write(struct.pack("<I4s", len(js), b"JSON") + js)
        f.write(struct.pack("<I4s", len(bin_), b"BIN\0") + bin_)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--people", type=int, default=10)
    ap.add_argument("--first", type=int, default=1)
    ap.add_argument("--formats", default="obj")
    a = ap.parse_args()
    neutral, ids, expr, lm68 = ict.load(ICT)
    faces = faces_of(ICT)
    tri = triangles(faces)
    pts = ict.choose_vertices(neutral, expr, lm68)
    order = [l.split("\t")[1] for l in ict.LANDMARKS.strip().splitlines()]
    for k in range(a.first, a.first + a.people):
        rng = np.random.default_rng([HELD_OUT_SEED, k])
        head = neutral + np.tensordot(rng.normal(0, 1, len(ids)), ids, 1)
        d = os.path.join(a.out, f"p{k}")
        os.makedirs(d, exist_ok=True)
        fm = a.formats.split(",")
        if "obj" in fm:
            write_obj(os.path.join(d, "head.obj"), head, faces, k)
        if "ply" in fm:
            write_ply(os.path.join(d, "head.ply"), head, tri, k)
        if "glb" in fm:
            write_glb(os.path.join(d, "head.glb"), head, tri)
        ict.write_landmarks_3d(
            os.path.join(d, "lm3d.tsv"), f"the 59 points of held-out person "
            f"{k} (ICT vertices of ict_dataset.py), cm", order,
            [head[pts[n]] for n in order])
        print(d)


if __name__ == "__main__":
    main()
