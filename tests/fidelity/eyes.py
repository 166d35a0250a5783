#!/usr/bin/python3
"""How the lids and the skin around the eyes move (issue 20 item 6).

For each built-in avatar (demo: closed eyes; ict: open eyes) and each of
surprise, fear, anger and happiness at 1.0, runs `omote synth` with the
default model and measures against neutral:

* at the points: the vertical move (mm, + up) of the brow's middle
  (points 2/5), the upper lid (11/14) and the lower lid (12/15), and the
  lids' opening (upper minus lower);
* in the displacement field (`--displacement`), down the upper lid point's
  column: the vertical move of the lid fold (halfway from the brow to the
  upper lid), of the upper lid, of the eyeball (halfway between the lids)
  and of the lower lid, means of both eyes. The eyeball's move is what the
  iris does: when it follows the upper lid, the eye does not open, it moves;
* ict only, on a front render (`omote render`, 1024 px): the eye's
  aperture (the extent of the eye pixels down the iris's centre
  column, px) and the visible sclera and iris (px), means of both eyes;
* demo only (closed eyes: core/warp/eyeball.c opens them), on the synth's
  own scan: the aperture (the longest run of eyeball pixels down the
  column halfway between the eye's corners, scan rows, and in mm) and the
  eyeball's sclera and iris/pupil pixels within 10 mm of the lid line,
  means of both eyes; the neutral's too (weights 0), and whether the
  neutral is the scan's own colour, byte for byte.

Prints a table (and --json FILE writes it); --check makes it a test
(TAP): on ict the aperture must widen in surprise and fear and narrow in
happiness by at least MIN_PX, surprise must show MIN_SCLERA more sclera,
the eyeball must move less than half the upper lid in surprise, and on the
demo the lid fold must carry at least a third of the brow's rise in
surprise; the demo's closed eyes must open by DEMO_MIN_ROWS in surprise and
fear, no wider than the model's own lids (its neutral opening plus the
rise, + 0.5 mm), and show sclera and iris there, none at neutral (whose
colour is the scan's) nor in anger and happiness (their lids come down). With --no-eyes
(the warp before core/warp/eyes.c) the aperture, sclera and eyeball checks
fail.

Usage: eyes.py [--omote build/clients/omote] [--out DIR] [--json FILE]
               [--check] [--model M.tsv] [--no-eyes]
               [--picture OUT.png [--avatar ict|demo]]
"""
import argparse
import contextlib
import io
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.join(HERE, "..", "..")
sys.path.insert(0, os.path.join(TOP, "core", "data", "gen"))
sys.path.insert(0, os.path.join(TOP, "tests", "integration"))
import png  # noqa: E402
from exr import read_exr_float  # noqa: E402

DATA = os.path.join(TOP, "core", "data")
EXPR = ["surprise", "fear", "anger", "happiness"]
BROW, LID_UP, LID_LO = (2, 5), (11, 14), (12, 15)
SIZE = 1024
MIN_PX = 6.0          # aperture change, px of the 1024 px front view
MIN_SCLERA = 0.8      # surprise's sclera gain, of the neutral's
DEMO_MIN_ROWS = 10    # the demo's aperture in surprise, fear: scan rows
DEMO_MIN_PX = 40      # and its sclera, iris pixels per eye
EYE_IDS = ((56, 10), (57, 13))   # inner corner (M_r, M_l), outer corner


def omote(args, *argv):
    r = subprocess.run([args.omote, *argv], stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE, text=True)
    if r.returncode:
        sys.exit(f"eyes.py: omote {argv[0]} failed:\n{r.stderr}")


def points(path):
    """index -> (source, target) in domain coordinates (mm), and s_c, s_r."""
    out, sc = {}, None
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                w = line.split()
                sc = (float(w[w.index("s_c") + 1]), float(w[w.index("s_r") + 1]))
                continue
            w = line.split("\t")
            if w[0] == "index":
                continue
            v = [float(x) for x in w[2:8]]
            out[int(w[0])] = (np.array(v[:3]), np.array(v[3:]))
    return out, sc


def up(pts, ids):
    """Mean upward move (mm) of the points ids."""
    return float(np.mean([-(pts[i][1][1] - pts[i][0][1]) for i in ids]))


def field(pts, sc, disp):
    """Upward moves in the displacement field down the upper lid's column."""
    dy = disp["dy"]
    res = {"fold": [], "upper": [], "eyeball": [], "lower": []}
    for b, u, lo in zip(BROW, LID_UP, LID_LO):
        col = int(round(pts[u][0][0] / sc[0]))
        rb, ru, rl = (pts[i][0][1] / sc[1] for i in (b, u, lo))
        at = {"fold": (rb + ru) / 2, "upper": ru, "eyeball": (ru + rl) / 2,
              "lower": rl}
        for k, r in at.items():
            r0 = int(np.floor(r))
            t = r - r0
            v = (1 - t) * dy[r0, col] + t * dy[r0 + 1, col]
            res[k].append(-float(v))
    return {k: float(np.mean(v)) for k, v in res.items()}


def classes(img):
    """Masks of sclera (bright, grey) and iris (dark) pixels."""
    a = img.astype(int)
    sat = a.max(2) - a.min(2)
    sclera = (a.min(2) > 150) & (sat < 60)
    iris = a.max(2) < 110
    return sclera, iris


def eye_boxes(neutral):
    """Per eye (left half, right half of the image): the sclera's bounding
    box in the neutral front view, widened, and the iris's centre column."""
    sclera, iris = classes(neutral)
    sclera[SIZE // 2:] = False          # the teeth
    ys, xs = np.nonzero(sclera)
    boxes = []
    for half in (xs < SIZE // 2, xs >= SIZE // 2):
        y0, y1 = ys[half].min() - 12, ys[half].max() + 12
        x0, x1 = xs[half].min() - 4, xs[half].max() + 4
        m = np.zeros_like(iris)
        m[y0:y1, x0:x1] = iris[y0:y1, x0:x1]
        iy, ix = np.nonzero(m)
        boxes.append((y0, y1, x0, x1, int(round(np.median(ix)))))
    return boxes


def aperture(img, boxes):
    """Mean over the eyes: aperture at the iris column (px), sclera and
    iris areas (px)."""
    sclera, iris = classes(img)
    ap, sa, ia = [], [], []
    for y0, y1, x0, x1, cx in boxes:
        eye = (sclera | iris)[y0 - 20:y1 + 20, cx - 1:cx + 2].any(1)
        # the eye pixels' extent in the iris's column, top to bottom (the
        # longest run alone broke where a lash's or the pupil's pixel
        # fell outside both classes: a widened eye measured 3.5 px
        # narrower than neutral)
        rows = np.nonzero(eye)[0]
        ap.append(int(rows[-1] - rows[0] + 1) if len(rows) else 0)
        sa.append(int(sclera[y0:y1, x0:x1].sum()))
        ia.append(int(iris[y0:y1, x0:x1].sum()))
    return float(np.mean(ap)), float(np.mean(sa)), float(np.mean(ia))


def landmarks(path):
    """index -> (col, row) of an image landmark TSV."""
    out = {}
    with open(path) as f:
        for line in f:
            w = line.rstrip("\n").split("\t")
            if line.startswith("#") or w[0] == "index":
                continue
            out[int(w[0])] = np.array([float(w[2]), float(w[3])])
    return out


def scan_rgb(path):
    d = read_exr_float(path)
    return np.stack([d["R"], d["G"], d["B"]], 2)


def eyeball(rgb):
    """Masks of the synthesised eyeball's sclera (bright, grey) and iris
    (dark brown, greener than the lashes' and the skin's shadows: green
    over half the red) or pupil (black) pixels on a scan's linear colour."""
    mx, mn = rgb.max(2), rgb.min(2)
    sclera = (mn > 0.12) & (mx - mn < 0.25 * mx)
    iris = (mx < 0.16) & ((rgb[..., 1] > 0.48 * rgb[..., 0]) | (mx < 0.03))
    return sclera, iris


def demo_eyes(rgb, lm, sc):
    """Mean over the eyes: aperture (scan rows), sclera and iris pixels."""
    sclera, iris = eyeball(rgb)
    ap, sa, ia = [], [], []
    for inner, outer in EYE_IDS:
        a, b = lm[inner], lm[outer]
        c0, c1 = int(np.floor(min(a[0], b[0]))), int(np.ceil(max(a[0], b[0])))
        rmid = (a[1] + b[1]) / 2
        r0 = int(np.floor(rmid - 10 / sc[1]))
        r1 = int(np.ceil(rmid + 10 / sc[1]))
        box = np.s_[r0:r1 + 1, c0:c1 + 1]
        col = int(round((a[0] + b[0]) / 2))
        best = run = 0
        for e in (sclera | iris)[r0:r1 + 1, col - 1:col + 2].any(1):
            run = run + 1 if e else 0
            best = max(best, run)
        ap.append(best)
        sa.append(int(sclera[box].sum()))
        ia.append(int(iris[box].sum()))
    return float(np.mean(ap)), float(np.mean(sa)), float(np.mean(ia))


def measure(args, tmp, avatar):
    scan = os.path.join(DATA, avatar, "scan.exr")
    lm = os.path.join(DATA, avatar, "landmarks.tsv")
    rows = []
    neutral = os.path.join(tmp, f"{avatar}-neutral.png")
    omote(args, "render", scan, "-o", neutral, "--size", str(SIZE))
    nimg = png.read(neutral)
    boxes = eye_boxes(nimg) if avatar == "ict" else None
    base = aperture(nimg, boxes) if boxes else None
    no_eyes = ["--no-eyes"] if args.no_eyes else []
    if avatar == "demo":
        lms = landmarks(lm)
        out = os.path.join(tmp, "demo-neutral")
        omote(args, "synth", "--scan", scan, "--landmarks", lm, "--model",
              args.model, "--weights", "surprise=0", "-o", out + ".exr",
              "--points", out + ".tsv", *no_eyes)
        sc = points(out + ".tsv")[1]
        n_rgb = scan_rgb(out + ".exr")
        dbase = demo_eyes(n_rgb, lms, sc)
        same = bool(np.array_equal(n_rgb, scan_rgb(scan)))
    for e in EXPR:
        out = os.path.join(tmp, f"{avatar}-{e}")
        omote(args, "synth", "--scan", scan, "--landmarks", lm,
              "--model", args.model, "--weights", f"{e}=1", "-o",
              out + ".exr", "--displacement", out + "-d.exr",
              "--points", out + ".tsv", *no_eyes)
        pts, sc = points(out + ".tsv")
        row = {"avatar": avatar, "expression": e,
               "brow": up(pts, BROW), "lid_upper": up(pts, LID_UP),
               "lid_lower": up(pts, LID_LO)}
        row["opening"] = row["lid_upper"] - row["lid_lower"]
        row["field"] = field(pts, sc, read_exr_float(out + "-d.exr"))
        if boxes:
            omote(args, "render", out + ".exr", "-o", out + ".png",
                  "--size", str(SIZE))
            a = aperture(png.read(out + ".png"), boxes)
            row["aperture_px"] = a[0] - base[0]
            row["sclera_px"] = a[1] - base[1]
            row["iris_px"] = a[2] - base[2]
            row["neutral"] = {"aperture_px": base[0], "sclera_px": base[1],
                              "iris_px": base[2]}
        if avatar == "demo":
            a = demo_eyes(scan_rgb(out + ".exr"), lms, sc)
            row["eye_rows"], row["eye_mm"] = a[0], a[0] * sc[1]
            # the model's own lids: its neutral opening plus the rise
            row["model_mm"] = float(np.mean(
                [pts[lo][0][1] - pts[u][0][1] for u, lo in zip(LID_UP, LID_LO)]
            )) + row["opening"]
            row["sclera_px"], row["iris_px"] = a[1], a[2]
            row["neutral"] = {"eye_rows": dbase[0], "sclera_px": dbase[1],
                              "iris_px": dbase[2], "scan_colour": same}
        rows.append(row)
    return rows


def table(rows):
    print("avatar expression | points (mm up): brow lid_up lid_lo opening | "
          "field (mm up): fold lid_up eyeball lid_lo | ict render vs "
          "neutral: aperture sclera iris (px)")
    for r in rows:
        f = r["field"]
        s = (f"{r['avatar']:5} {r['expression']:10} | {r['brow']:5.2f} "
             f"{r['lid_upper']:5.2f} {r['lid_lower']:5.2f} {r['opening']:5.2f} | "
             f"{f['fold']:5.2f} {f['upper']:5.2f} {f['eyeball']:5.2f} "
             f"{f['lower']:5.2f}")
        if "aperture_px" in r:
            s += (f" | {r['aperture_px']:+5.1f} {r['sclera_px']:+6.0f} "
                  f"{r['iris_px']:+6.0f}")
        if "eye_rows" in r:
            s += (f" | scan: aperture {r['eye_rows']:.1f} rows "
                  f"({r['eye_mm']:.1f} mm), sclera {r['sclera_px']:.0f}, "
                  f"iris {r['iris_px']:.0f} px")
        print(s)
    d = [r["neutral"] for r in rows if "eye_rows" in r]
    if d:
        print(f"demo neutral: aperture {d[0]['eye_rows']:.0f} rows, sclera "
              f"{d[0]['sclera_px']:.0f} px, iris {d[0]['iris_px']:.0f} px, "
              f"the scan's colour: {d[0]['scan_colour']}")
    n = [r["neutral"] for r in rows if "aperture_px" in r]
    if n:
        print(f"ict neutral: aperture {n[0]['aperture_px']:.0f} px, sclera "
              f"{n[0]['sclera_px']:.0f} px, iris {n[0]['iris_px']:.0f} px")


def check(rows):
    by = {(r["avatar"], r["expression"]): r for r in rows}
    tests = [
        ("ict: surprise widens the eye",
         by["ict", "surprise"]["aperture_px"] >= MIN_PX),
        ("ict: fear widens the eye", by["ict", "fear"]["aperture_px"] >= MIN_PX),
        ("ict: happiness narrows the eye",
         by["ict", "happiness"]["aperture_px"] <= -MIN_PX),
        ("ict: surprise shows sclera above the iris",
         by["ict", "surprise"]["sclera_px"] >=
         MIN_SCLERA * by["ict", "surprise"]["neutral"]["sclera_px"]),
        ("ict: the eyeball moves less than half the upper lid in surprise",
         abs(by["ict", "surprise"]["field"]["eyeball"]) <
         0.5 * by["ict", "surprise"]["field"]["upper"]),
        ("ict: the upper lid still moves as its points do in surprise "
         "(field within 0.05 mm)",
         abs(by["ict", "surprise"]["field"]["upper"] -
             by["ict", "surprise"]["lid_upper"]) < 0.05),
        ("demo: the lid fold carries a third of the brow's rise in surprise",
         by["demo", "surprise"]["field"]["fold"] >=
         by["demo", "surprise"]["brow"] / 3),
    ]
    dn = by["demo", "surprise"]["neutral"]
    tests.append(("demo: neutral shows no eyeball and is the scan's colour",
                  dn["eye_rows"] == 0 and dn["sclera_px"] == 0 and
                  dn["iris_px"] == 0 and dn["scan_colour"]))
    for e in ("surprise", "fear"):
        r = by["demo", e]
        tests.append((f"demo: {e} opens the closed eyes "
                      f"(>= {DEMO_MIN_ROWS} rows of eyeball)",
                      r["eye_rows"] >= DEMO_MIN_ROWS))
        tests.append((f"demo: {e} opens no wider than the model's lids "
                      f"({r['model_mm']:.1f} mm)",
                      r["eye_mm"] <= r["model_mm"] + 0.5))
        tests.append((f"demo: {e} shows sclera and iris "
                      f"(>= {DEMO_MIN_PX} px each)",
                      r["sclera_px"] >= DEMO_MIN_PX and
                      r["iris_px"] >= DEMO_MIN_PX))
    for e in ("anger", "happiness"):
        r = by["demo", e]
        tests.append((f"demo: {e} (lids down) shows no eyeball",
                      r["eye_rows"] == 0 and r["sclera_px"] == 0 and
                      r["iris_px"] == 0))
    print(f"1..{len(tests)}")
    bad = 0
    for k, (name, good) in enumerate(tests, 1):
        print(f"{'ok' if good else 'not ok'} {k} - {name}")
        bad += not good
    return bad


def picture(args, tmp):
    """An avatar's eyes, front views cropped to the brows and eyes: the
    warp without core/warp/eyes.c and eyeball.c (top) and with them
    (bottom); ict's box from its neutral sclera, the demo's (closed eyes)
    from where its surprise changed between the two."""
    rows, renders = [], {}
    for no_eyes in (True, False):
        args.no_eyes = no_eyes
        d = os.path.join(tmp, "before" if no_eyes else "after")
        os.makedirs(d, exist_ok=True)
        measure(args, d, args.avatar)
        if args.avatar == "demo":
            for e in EXPR:
                out = os.path.join(d, f"demo-{e}")
                omote(args, "render", out + ".exr", "-o", out + ".png",
                      "--size", str(SIZE))
        renders[no_eyes] = d
    if args.avatar == "ict":
        b = eye_boxes(png.read(os.path.join(renders[True], "ict-neutral.png")))
        y0, y1 = b[0][0] - 80, b[0][1] + 12
        x0, x1 = b[0][2] - 25, b[1][3] + 25
    else:
        a, b = (png.read(os.path.join(renders[k], "demo-surprise.png"))
                .astype(int) for k in (True, False))
        ys, xs = np.nonzero(np.abs(a - b).max(2) > 24)
        y0, y1 = ys.min() - 90, ys.max() + 30
        x0, x1 = xs.min() - 40, xs.max() + 40
    for no_eyes in (True, False):
        d = renders[no_eyes]
        rows.append(np.concatenate(
            [png.read(os.path.join(d, f"{args.avatar}-{e}.png"))[y0:y1, x0:x1]
             for e in ["neutral"] + EXPR], 1))
    gap = np.full((4, rows[0].shape[1], 3), 255, np.uint8)
    png.write(args.picture, np.concatenate([rows[0], gap, rows[1]], 0))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--omote", default=os.path.join(TOP, "build", "clients",
                                                    "omote"))
    ap.add_argument("--model", default=os.path.join(DATA, "default-model.tsv"))
    ap.add_argument("--no-eyes", action="store_true",
                    help="omote synth --no-eyes (the eyeball moves with the "
                    "lids, as before core/warp/eyes.c)")
    ap.add_argument("--out", help="keep the scans and renders here")
    ap.add_argument("--json")
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--avatar", choices=["ict", "demo"], default="ict",
                    help="--picture's avatar (default ict)")
    ap.add_argument("--picture", help="write an avatar's eyes with --no-eyes (top "
                    "row) and without (bottom) as PNG: neutral and EXPR")
    args = ap.parse_args()
    tmp = args.out or tempfile.mkdtemp(prefix="omote-eyes-")
    os.makedirs(tmp, exist_ok=True)
    if args.picture:
        picture(args, tmp)
        return
    rows = measure(args, tmp, "demo") + measure(args, tmp, "ict")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    if not args.check:
        table(rows)
        return
    bad = check(rows)
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        table(rows)
    for line in buf.getvalue().splitlines():
        print("# " + line)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
