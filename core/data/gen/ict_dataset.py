#!/usr/bin/python3
"""Generates the analysis dataset of the default expression model from the ICT Face Model.

Writes DATASET/<subject>/<expression>/<trial>.tsv: 3-D landmark files (index
name x y z, mm) of the 59 points, and with --points N of the first N - 59
extra standard points after them too, the layout `omote analyze` reads. Every
choice (which ICT vertex is which point, what each expression is made of,
the variation, the noise, the seed) is here and in README.md next to it.

Usage: ict_dataset.py OUT_DIR [--ict DIR] [--subjects N] [--seed S] [--points N]
       ict_dataset.py --print-vertices [--points N] [--ict DIR]
       ict_dataset.py --print-extra [--ict DIR]
"""
import argparse
import io
import json
import lzma
import math
import os
import sys

import numpy as np

NV = 11248              # face + head/neck: the vertices the delta files cover
FACE = 9409             # vertices 0..9408 are the face proper
EXPRESSIONS = ["neutral", "anger", "disgust", "fear", "happiness", "sadness", "surprise"]

# FACS prototypes (AU -> ICT shapes with a factor, from ICT's README
# mapping; a shape with _L/_R versions is applied to both sides), with each
# AU's weight at full intensity. AU10 departs from that mapping: ICT's
# mouthShrugUpper lifts only the middle of the upper lip (5.7 mm, no
# furrow), mouthUpperUp (ARKit's upper lip raiser) lifts it at the sides
# too (7 mm) and deepens the nasolabial furrow, FACS's AU10; baked into
# the ICT head, disgust with it reads disgusted 0.95 to face-api, with
# mouthFrown (AU15) instead sad 0.41 (core/data/gen/recipes-log.md).
AU = {
    1: [("browInnerUp", 1.0)], 2: [("browOuterUp", 1.0)], 4: [("browDown", 1.0)],
    5: [("eyeWide", 1.0)], 6: [("cheekSquint", 1.0)], 7: [("eyeSquint", 1.0)],
    9: [("noseSneer", 1.0)], 10: [("mouthUpperUp", 1.0)],
    12: [("mouthSmile", 1.0)], 15: [("mouthFrown", 1.0)],
    16: [("mouthLowerDown", 1.0)], 17: [("mouthShrugLower", 1.0)],
    20: [("mouthStretch", 1.0)],
    # lip pressor: ICT's mouthPress alone (anger's until 2026-12-25; with a
    # 0.3 inward roll of both lips, the AU23 of before, its truth read angry
    # 0.45, without 0.52)
    24: [("mouthPress", 1.0)],
    # lips part over the teeth (anger's, EMFACS's 10+25 of 4+5+7+10+23+25):
    # the lower lip lowered with the jaw still, the upper one raised a
    # little, so the frame's teeth (core/warp/teeth.c) show between them;
    # with AU9 at 0.5 instead of 1.0 the cheeks and the mouth no longer
    # move as disgust's do at 0.7 (the demo read disgusted 0.86, angry 0.13)
    25: [("mouthLowerDown", 0.6), ("mouthUpperUp", 0.3)],
    26: [("jawOpen", 1.0)],
}
PROTOTYPE = {
    "happiness": {6: 0.8, 12: 1.0},
    "sadness": {1: 1.0, 4: 1.0, 15: 1.0, 17: 1.0},
    "surprise": {1: 1.0, 2: 1.0, 5: 0.8, 26: 0.45},
    "fear": {1: 1.0, 2: 0.0, 4: 0.8, 5: 1.0, 20: 1.2, 16: 0.5, 26: 0.1},
    "anger": {4: 1.2, 7: 1.0, 9: 0.6, 25: 1.0},
    "disgust": {9: 1.0, 10: 0.5, 17: 0.7, 7: 0.8},
}
SUBJECT_INTENSITY_SD = 0.15     # per subject and expression: overall scale
TRIAL_JITTER_SD = 0.08          # per trial and shape: relative weight jitter
ASYMMETRY_SD = 0.07             # per subject and expression: L = w(1+a), R = w(1-a)
POSE_DEG_SD = (8.0, 5.0, 3.0)   # yaw, pitch, roll per trial
POSE_SHIFT_SD_MM = 30.0         # translation per trial and axis
NOISE_SD_MM = 0.5               # per coordinate: a person clicking markers
SEED = 1996


TOP = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", ".."))
ICT_IN_REPO = os.path.join(TOP, "core", "data", "third_party", "ict-facekit")


def default_ict():
    """The in-repo copy of ICT-FaceKit (core/data/third_party/ict-facekit)."""
    return ICT_IN_REPO


def read_bytes(ict, name):
    """A file of the ICT folder, or its xz-compressed copy NAME.xz."""
    path = os.path.join(ict, name)
    if os.path.exists(path):
        with open(path, "rb") as f:
            return f.read()
    if os.path.exists(path + ".xz"):
        with lzma.open(path + ".xz") as f:
            return f.read()
    sys.exit(f"ict_dataset: no {path} (nor {path}.xz)")


def load_obj(ict):
    """Vertices (cm) and faces (0-based vertex ids) of the generic neutral head."""
    v, faces = [], []
    for line in io.StringIO(read_bytes(ict, "generic_neutral_mesh.obj").decode()):
        if line.startswith("v "):
            v.append(line.split()[1:4])
        elif line.startswith("f "):
            faces.append([int(c.split("/")[0]) - 1 for c in line.split()[1:]])
    return np.array(v, float), faces


def load(ict):
    v, _ = load_obj(ict)
    neutral = v[:NV]
    ids = np.frombuffer(read_bytes(ict, "identity_deltas_20x11248x3_f32le.bin"),
                        "<f4").reshape(20, NV, 3).astype(float)
    expr = np.frombuffer(read_bytes(ict, "expr_deltas_11248x3_f32le.bin"),
                         "<f4").reshape(-1, NV, 3).astype(float)
    names = read_bytes(ict, "expr_names.txt").decode().split()
    lm68 = json.loads(read_bytes(ict, "vertex_indices.json"))["idx_to_landmark_verts"]
    return neutral, ids, dict(zip(names, expr)), lm68


def prototype_weights(expression, shapes, intensity=1.0):
    """ICT shape name -> weight of the FACS prototype at `intensity`, both
    sides alike, no jitter: the truth the fidelity harness compares with."""
    w = {}
    for au, base in PROTOTYPE.get(expression, {}).items():
        for shape, factor in AU[au]:
            for name in ((shape + "_L", shape + "_R") if shape + "_L" in shapes else (shape,)):
                w[name] = w.get(name, 0) + base * factor * intensity
    return w


def prototype_displacement(expression, expr, intensity=1.0):
    """The true displacement (cm, NV x 3) of the prototype."""
    d = np.zeros((NV, 3))
    w = prototype_weights(expression, expr, intensity)
    for shape in sorted(w):
        d += w[shape] * expr[shape]
    return d


def landmark_order():
    return [l.split("\t")[1] for l in LANDMARKS.strip().splitlines()]


def write_landmarks_3d(path, comment, names, points, digits=6):
    """An omote 3-D landmark file: '# comment', the header, and one row per
    name (index from 1) with its point's x y z."""
    with open(path, "w") as f:
        f.write(f"# {comment}\n")
        f.write("index\tname\tx\ty\tz\n")
        for i, (n, p) in enumerate(zip(names, points)):
            f.write(f"{i + 1}\t{n}\t{p[0]:.{digits}f}\t{p[1]:.{digits}f}\t"
                    f"{p[2]:.{digits}f}\n")


def choose_vertices(v, expr, lm68):
    """One ICT vertex per point (0-based ids into the neutral mesh)."""
    L = v[lm68]
    face = v[:FACE]

    def nearest(p):                     # the face vertex nearest a 3-D point
        return int(np.argmin(((face - p) ** 2).sum(1)))

    def surface(x, y, near):            # the frontmost vertex above (x, y)
        d2 = (face[:, 0] - x) ** 2 + (face[:, 1] - y) ** 2
        ok = (np.abs(face[:, 2] - near) < 2.0) & (d2 < 0.16)
        return int(np.argmax(np.where(ok, face[:, 2] - 3 * d2, -1e9)))

    def mid(a, b):
        return nearest((L[a] + L[b]) / 2)

    def below(pid, cm):
        p = v[pts[pid]]
        return surface(p[0], p[1] - cm, p[2])

    # The lips' inner edges: upper-lip vertices barely move with jawOpen,
    # lower-lip ones follow the jaw.
    jaw_dy = expr["jawOpen"][:FACE, 1]

    def slit(frac, upper):
        a, b = L[48], L[54]
        x = a[0] + frac * (b[0] - a[0])
        # the inner lip line at x, from the 68 inner-lip landmarks
        inner = L[[60, 61, 62, 63, 64]] if upper else L[[60, 67, 66, 65, 64]]
        y = np.interp(x, inner[:, 0], inner[:, 1])
        z = np.interp(x, inner[:, 0], inner[:, 2])
        ok = (np.abs(face[:, 0] - x) < 0.25) & (np.abs(face[:, 1] - y) < 0.4) & \
             (np.abs(face[:, 2] - z) < 0.35) & \
             ((jaw_dy > -1.2) if upper else (jaw_dy < -1.8))
        score = np.where(ok, (-face[:, 1] if upper else face[:, 1]) - 2 * np.abs(face[:, 0] - x), -1e9)
        assert ok.any(), (frac, upper)
        return int(np.argmax(score))

    pts = {}
    pts.update(brow_inner_r=lm68[21], brow_mid_r=lm68[19], brow_outer_r=lm68[17],
               brow_inner_l=lm68[22], brow_mid_l=lm68[24], brow_outer_l=lm68[26])
    pts.update(forehead_r=below("brow_mid_r", -2.0), forehead_l=below("brow_mid_l", -2.0))
    g = (L[21] + L[22]) / 2
    pts["glabella"] = surface(g[0], g[1], g[2])
    pts.update(eye_outer_r=lm68[36], lid_upper_r=mid(37, 38), lid_lower_r=mid(40, 41),
               eye_outer_l=lm68[45], lid_upper_l=mid(43, 44), lid_lower_l=mid(46, 47))
    pts.update(infraorbital_r=below("lid_lower_r", 1.5), infraorbital_l=below("lid_lower_l", 1.5))
    pts.update(ala_r=lm68[31], ala_l=lm68[35], nose_tip=lm68[30])
    pts.update(cheekbone_r=surface(L[36][0], L[36][1] - 1.5, L[36][2]),
               cheekbone_l=surface(L[45][0], L[45][1] - 1.5, L[45][2]))
    pts.update(cheek_mid_r=surface((L[31][0] + L[2][0]) / 2, L[33][1], L[31][2] - 1),
               cheek_mid_l=surface((L[35][0] + L[14][0]) / 2, L[33][1], L[35][2] - 1))
    pts.update(cheek_low_r=surface(0.25 * L[48][0] + 0.75 * L[4][0], L[48][1], L[4][2] + 1),
               cheek_low_l=surface(0.25 * L[54][0] + 0.75 * L[12][0], L[54][1], L[12][2] + 1))
    n1 = (L[31] + L[48]) / 2
    n2 = (L[35] + L[54]) / 2
    pts.update(nasolabial_r=surface(n1[0] - 0.3, n1[1], n1[2]),
               nasolabial_l=surface(n2[0] + 0.3, n2[1], n2[2]))
    pts.update(chin_tip=lm68[8], jaw_r=lm68[5], jaw_l=lm68[11])
    ph = (L[33] + L[51]) / 2
    pts["philtrum"] = surface(ph[0], ph[1], ph[2])
    pts.update(lip_upper_top=lm68[51], lip_upper_outer_r=mid(49, 50),
               lip_upper_outer_l=mid(52, 53), lip_lower_bottom=lm68[57],
               lip_lower_outer_r=mid(58, 59), lip_lower_outer_l=mid(55, 56))
    # mentolabial: the deepest midline point between the lower lip and chin
    m = (np.abs(face[:, 0]) < 0.15) & (face[:, 1] < L[57][1] - 0.3) & \
        (face[:, 1] > L[57][1] - 2.0) & (face[:, 2] > 8)
    pts["mentolabial"] = int(np.argmax(np.where(m, -face[:, 2], -1e9)))
    cb = (v[lm68[8]] + v[pts["mentolabial"]]) / 2
    pts["chin_boss"] = surface(cb[0], cb[1], cb[2])
    pts.update(modiolus_r=surface(L[48][0] - 1.0, L[48][1], L[48][2]),
               modiolus_l=surface(L[54][0] + 1.0, L[54][1], L[54][2]))
    pts.update(mouth_corner_r=lm68[48], mouth_corner_l=lm68[54])
    for k, frac in ((20, 0.2), (40, 0.4), (60, 0.6), (80, 0.8)):
        pts[f"slit_upper_{k}"] = slit(frac, True)
        pts[f"slit_lower_{k}"] = slit(frac, False)
    pts.update(depressor_r=below("mouth_corner_r", 1.5), depressor_l=below("mouth_corner_l", 1.5))
    pts.update(N=lm68[33], M_r=lm68[39], M_l=lm68[42])
    # Beside the ear hole: the vertex nearest the tragus, in front of the
    # canal (found by position on the generic head; the 68 have no ears).
    allv = v[:NV]
    pts["E_r"] = int(np.argmin(((allv - (-7.7, 2.3, 1.2)) ** 2).sum(1)))
    pts["E_l"] = int(np.argmin(((allv - (7.7, 2.3, 1.2)) ** 2).sum(1)))
    return pts


# The extra standard points (issue 20, item 4): beyond the thesis's 59, over
# the brows, forehead, nose, cheeks, around the mouth, chin and jaw. Chosen
# by farthest-point sampling on the generic head, so that every prefix of
# the list is spread evenly: the first N of them (N = POINT_SETS[k] - 59)
# make a denser model. Pairs (..._r then its mirror ..._l) are never split.
EXTRA_MAX = 101                  # 59 + 101 = 160 = OM_POINT_MAX
POINT_SETS = (59, 100, 160)      # the sets measured (tests/fidelity/README.md)


def _inside(poly, xy):
    """Even-odd rule: which of xy (n x 2) lie inside polygon poly (m x 2)."""
    x, y = xy[:, 0], xy[:, 1]
    res = np.zeros(len(xy), bool)
    for a, b in zip(poly, np.roll(poly, -1, 0)):
        cross = (a[1] > y) != (b[1] > y)
        t = (y - a[1]) / np.where(b[1] == a[1], 1e-12, b[1] - a[1])
        res ^= cross & (x < a[0] + t * (b[0] - a[0]))
    return res


def _poly_dist(poly, xy):
    """Distance of each of xy to the closed polygon's edges."""
    d = np.full(len(xy), 1e9)
    for a, b in zip(poly, np.roll(poly, -1, 0)):
        ab = b - a
        t = np.clip(((xy - a) @ ab) / max(ab @ ab, 1e-12), 0, 1)
        d = np.minimum(d, np.linalg.norm(xy - (a + t[:, None] * ab), axis=1))
    return d


# How far below the chin tip an extra point may go (cm), and the half-width
# of the skin under the chin and the jaw it may take there: the jaw drop of
# surprise and fear moves the skin under the chin and the throat, which the
# scan sees and no thesis point reaches (tests/fidelity/README.md, "Where
# the extra points go"); deeper, a point placed from the model's neutral can
# fall off a scan's data.
UNDER_CHIN = 3.0
UNDER_CHIN_HALF_WIDTH = 4.5


def extra_pool(v, lm68):
    """Face vertices an extra point may take: frontmost (a cylinder scan
    sees them; nothing within 3 mm across is 2 mm in front), at most
    UNDER_CHIN below the chin tip and 4 cm above the brows, inside the jaw
    contour (0.6 cm in; under the chin, where the contour narrows, within
    UNDER_CHIN_HALF_WIDTH of the midline less the same 0.6) or the brows'
    span, and at least 4.5 mm from the eyes' and 3 mm from the lips'
    outlines (the lids and the red of the lips are the thesis's points' and
    the slit's)."""
    L = v[lm68]
    face = v[:FACE]
    xy = face[:, :2]
    front = np.ones(len(face), bool)
    by_x = np.argsort(face[:, 0], kind="stable")
    xs = face[by_x, 0]
    for s in range(0, len(face), 500):
        rows = by_x[s:s + 500]
        # only vertices within 3 mm in x can be within 3 mm across
        lo, hi = np.searchsorted(xs, [xs[s] - 0.3, xs[rows.size + s - 1] + 0.3])
        near = by_x[lo:hi]
        d2 = ((xy[rows, None, :] - xy[None, near, :]) ** 2).sum(2)
        zmax = np.where(d2 < 0.09, face[None, near, 2], -1e9).max(1)
        front[rows] = face[rows, 2] > zmax - 0.2
    contour = L[0:17]
    ok = front & (face[:, 1] > L[8, 1] - UNDER_CHIN) & (face[:, 1] < L[17:27, 1].max() + 4.0)
    cx = np.maximum(np.interp(face[:, 1], contour[8::-1, 1], -contour[8::-1, 0]),
                    UNDER_CHIN_HALF_WIDTH)
    ok &= np.abs(face[:, 0]) < np.where(face[:, 1] < contour[0, 1], cx - 0.6,
                                        abs(L[17, 0]) + 0.2)
    for idx, margin in ((range(36, 42), 0.45), (range(42, 48), 0.45), (range(48, 60), 0.3)):
        poly = L[list(idx)][:, :2]
        ok &= ~(_inside(poly, xy) | (_poly_dist(poly, xy) < margin))
    return ok


def _region(p, L):
    """The group of an extra point at p (cm) on the generic head."""
    x, y = abs(p[0]), p[1]
    brow = np.array([[abs(q[0]), q[1]] for q in L[17:22]])
    brow_y = np.interp(x, brow[::-1, 0], brow[::-1, 1])
    lips = L[48:60][:, :2]
    if y > brow_y + 0.7:
        return "forehead"
    if y > brow_y - 0.7 and x < abs(L[17, 0]) + 0.3:
        return "brow"
    if x < abs(L[31, 0]) + 0.25 and L[33, 1] - 0.1 < y < L[27, 1] + 0.3:
        return "nose"
    if y > L[36, 1]:                    # between the eye and the brow
        return "nose" if x < abs(L[39, 0]) - 0.3 else "eye"
    if y > L[57, 1] - 0.6 and (_inside(lips, p[None, :2])[0] or
                               _poly_dist(lips, p[None, :2])[0] < 1.3):
        return "mouth"
    if y < L[57, 1] - 0.3 and x < abs(L[48, 0]) + 0.8:
        return "chin"
    if y < L[48, 1] - 0.3:
        return "jaw"
    return "cheek"


def extra_points(v, lm68, pts):
    """[(name, group, vertex)] of the EXTRA_MAX extra points, in order."""
    face = v[:FACE]
    L = v[lm68]
    chosen = [pts[n] for n in landmark_order()]
    cand = np.where(extra_pool(v, lm68) & (face[:, 0] <= 0.05))[0]
    mind = np.min(np.linalg.norm(face[cand][:, None] - v[chosen][None], axis=2), 1)
    out, count = [], {}
    while len(out) < EXTRA_MAX:
        i = int(cand[int(np.argmax(mind))])
        group = _region(face[i], L)
        count[group] = count.get(group, 0) + 1
        k = count[group]
        if face[i, 0] < -0.25:
            m = face[i] * (-1, 1, 1)
            j = int(np.argmin(((face - m) ** 2).sum(1)))
            assert np.linalg.norm(face[j] - m) < 0.01, (i, j)
            new = [(f"{group}_{k}_r", group, i), (f"{group}_{k}_l", group, j)]
        else:
            new = [(f"{group}_{k}", group, i)]
        if len(out) + len(new) > EXTRA_MAX:
            # the last place takes a midline point, not half a pair
            count[group] -= 1
            mind[cand == i] = 0
            continue
        out += new
        for _, _, n in new:
            mind = np.minimum(mind, np.linalg.norm(face[cand] - face[n], axis=1))
    assert len(out) == EXTRA_MAX, len(out)
    return out


def point_set(v, lm68, pts, count):
    """(names, vertex ids) of the first `count` points: the 59, then extras."""
    order = landmark_order()
    if count == len(order):
        return order, [pts[n] for n in order]
    extra = extra_points(v, lm68, pts)
    if not len(order) <= count <= len(order) + len(extra):
        sys.exit(f"ict_dataset: --points {count}: 59 .. {len(order) + len(extra)}")
    last = extra[count - len(order) - 1][0]
    if last.endswith("_r"):
        sys.exit(f"ict_dataset: --points {count} splits the pair {last} / "
                 f"{last[:-1]}l: take {count - 1} or {count + 1}")
    extra = extra[:count - len(order)]
    return order + [n for n, _, _ in extra], [pts[n] for n in order] + [i for _, _, i in extra]


def rotation(yaw, pitch, roll):
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cr, sr = math.cos(roll), math.sin(roll)
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rx = np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]])
    rz = np.array([[cr, -sr, 0], [sr, cr, 0], [0, 0, 1]])
    return ry @ rx @ rz


def shape_weights(expression, scale, asym, rng, shapes):
    """ICT shape name -> weight for one trial."""
    w = {}
    for au, base in PROTOTYPE.get(expression, {}).items():
        val = base * scale * (1 + rng.normal(0, TRIAL_JITTER_SD))
        for shape, factor in AU[au]:
            if shape + "_L" in shapes:
                w[shape + "_L"] = w.get(shape + "_L", 0) + val * factor * (1 + asym)
                w[shape + "_R"] = w.get(shape + "_R", 0) + val * factor * (1 - asym)
            else:
                w[shape] = w.get(shape, 0) + val * factor
    return {k: min(max(x, 0.0), 1.2) for k, x in w.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?")
    ap.add_argument("--ict", default=default_ict())
    ap.add_argument("--subjects", type=int, default=36)
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--print-vertices", action="store_true")
    ap.add_argument("--points", type=int, default=59,
                    help="points per file: the thesis's 59, then extra standard "
                         "points (59 .. 160, a pair never split; 100 and 160 measured)")
    ap.add_argument("--print-extra", action="store_true",
                    help="print the extra points as core/data/spec/extra-points.tsv")
    ap.add_argument("--print-extra-c", action="store_true",
                    help="print them as the rows of core/scan/layout.c's table")
    a = ap.parse_args()
    neutral, ids, expr, lm68 = load(a.ict)
    pts = choose_vertices(neutral, expr, lm68)
    names = list(pts)
    order = landmark_order()
    assert sorted(order) == sorted(names), set(order) ^ set(names)
    if a.print_extra_c:
        where = {"forehead": "forehead", "brow": "brow", "eye": "between eye and brow",
                 "nose": "nose", "cheek": "cheek", "mouth": "around the mouth",
                 "chin": "chin", "jaw": "jaw"}
        for i, (n, g, k) in enumerate(extra_points(neutral, lm68, pts), len(order) + 1):
            side = " right" if n.endswith("_r") else " left" if n.endswith("_l") else ", midline"
            print(f'\t{{ {i}, "{n}", "{g}", OM_ENROLL_STD,\n\t  "extra: {where[g]}{side} (ICT vertex {k})" }},')
        return
    if a.print_extra:
        print("# The extra standard points after the thesis's 59 (issue 20): core/data/gen/ict_dataset.py --print-extra.")
        print("# Farthest-point order on the ICT generic head (every prefix is spread over the face); a model of n points")
        print("# has the 59 and the first n - 59 of these. std: placed from the standard neutral parameters, never enrolled.")
        print("# vertex: the ICT vertex (0-based) of generic_neutral_mesh.obj; x y z its position there, cm.")
        print("index\tname\tgroup\tenroll\tvertex\tx\ty\tz")
        for i, (n, g, k) in enumerate(extra_points(neutral, lm68, pts), len(order) + 1):
            p = neutral[k]
            print(f"{i}\t{n}\t{g}\tstd\t{k}\t{p[0]:.2f}\t{p[1]:.2f}\t{p[2]:.2f}")
        return
    order, vid = point_set(neutral, lm68, pts, a.points)
    vid = np.array(vid)
    if a.print_vertices:
        for i, (n, k) in enumerate(zip(order, vid), 1):
            p = neutral[k]
            print(f"{i}\t{n}\t{k}\t{p[0]:.2f}\t{p[1]:.2f}\t{p[2]:.2f}")
        return
    if not a.out:
        ap.error("OUT_DIR is required")
    rng = np.random.default_rng(a.seed)
    # the extra points' noise from a stream of its own: the thesis's 59
    # get the same bytes whatever --points is
    rng_extra = np.random.default_rng([a.seed, 1])
    n59 = len(landmark_order())
    for s in range(a.subjects):
        c = rng.normal(0, 1, len(ids))
        head = neutral + np.tensordot(c, ids, 1)            # cm
        subject = f"ict{s + 1:02d}"
        for e in EXPRESSIONS:
            scale = max(0.6, min(1.4, 1 + rng.normal(0, SUBJECT_INTENSITY_SD)))
            asym = rng.normal(0, ASYMMETRY_SD)
            for t in range(1, 4):
                w = shape_weights(e, scale, asym, rng, expr)
                p = head[vid].copy()
                for shape in sorted(w):
                    p += w[shape] * expr[shape][vid]
                r = rotation(*np.radians(rng.normal(0, POSE_DEG_SD)))
                shift = rng.normal(0, POSE_SHIFT_SD_MM, 3)
                mm = (p * 10.0) @ r.T + shift
                mm[:n59] += rng.normal(0, NOISE_SD_MM, (n59, 3))
                mm[n59:] += rng_extra.normal(0, NOISE_SD_MM, (len(mm) - n59, 3))
                d = os.path.join(a.out, subject, e)
                os.makedirs(d, exist_ok=True)
                with open(os.path.join(d, f"{t}.tsv"), "w") as f:
                    f.write(f"# ICT-FaceKit synthetic subject {subject}, {e}, trial {t} "
                            f"(core/data/gen/ict_dataset.py, seed {a.seed})\n")
                    f.write("index\tname\tx\ty\tz\n")
                    for i, n in enumerate(order):
                        f.write(f"{i + 1}\t{n}\t{mm[i, 0]:.3f}\t{mm[i, 1]:.3f}\t{mm[i, 2]:.3f}\n")


LANDMARKS = """
1	brow_inner_r
2	brow_mid_r
3	brow_outer_r
4	brow_inner_l
5	brow_mid_l
6	brow_outer_l
7	forehead_r
8	forehead_l
9	glabella
10	eye_outer_r
11	lid_upper_r
12	lid_lower_r
13	eye_outer_l
14	lid_upper_l
15	lid_lower_l
16	infraorbital_r
17	infraorbital_l
18	ala_r
19	ala_l
20	nose_tip
21	cheekbone_r
22	cheekbone_l
23	cheek_mid_r
24	cheek_mid_l
25	cheek_low_r
26	cheek_low_l
27	nasolabial_r
28	nasolabial_l
29	chin_tip
30	jaw_r
31	jaw_l
32	chin_boss
33	philtrum
34	lip_upper_top
35	lip_upper_outer_r
36	lip_upper_outer_l
37	lip_lower_bottom
38	lip_lower_outer_r
39	lip_lower_outer_l
40	mentolabial
41	modiolus_r
42	modiolus_l
43	mouth_corner_r
44	mouth_corner_l
45	slit_upper_20
46	slit_lower_20
47	slit_upper_40
48	slit_lower_40
49	slit_upper_60
50	slit_lower_60
51	slit_upper_80
52	slit_lower_80
53	depressor_r
54	depressor_l
55	N
56	M_r
57	M_l
58	E_r
59	E_l
"""

if __name__ == "__main__":
    main()
