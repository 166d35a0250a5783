#!/usr/bin/python3
"""The README's pictures of the default model on the demo avatar.

  core/data/pictures/expressions.png  neutral + the six expressions at 1.0,
      front (top row) and turned 40 degrees (bottom row), like the thesis's
      figures 29-30; order: neutral anger disgust fear happiness sadness surprise
  core/data/pictures/demo-landmarks-render.png  the 59 points on the 3-D view
      (reference points red, mouth slit yellow, others cyan)
  core/data/pictures/intensity.png    each expression (rows, same order, no
      neutral) at 0.25 0.5 0.75 1.0 1.25 1.5 1.75 (columns), like figures 31-36

With --avatar ict, the open-eyed synthetic avatar instead (core/data/ict):
  core/data/pictures/ict-expressions.png  the same grid, and below it the
      eyes and brows of each front view, enlarged (lids and brows in
      surprise and fear)

Runs `omote synth` and `omote render` (OMOTE=path, default build/clients/omote)
and tiles the views with numpy (core/data/gen/png.py).
Usage: core/data/make-pictures.py [--landmarks-only | --avatar ict]
"""
import os
import subprocess
import sys
import tempfile

import numpy as np

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "../.."))
sys.path.insert(0, os.path.join(TOP, "core/data/gen"))
import png  # noqa: E402

OMOTE = os.environ.get("OMOTE", os.path.join(TOP, "build/clients/omote"))
DATA = os.path.join(TOP, "core/data")
EXPR = ["anger", "disgust", "fear", "happiness", "sadness", "surprise"]
SIZE = 512
CROP = {0: (130, 20), 40: (75, 20)}     # view yaw -> left, top of the head
CW, CH = 250, 300


def run(*args):
    r = subprocess.run([OMOTE, *args], stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE, text=True)
    if r.returncode:
        sys.exit(f"make-pictures: omote {args[0]} failed:\n{r.stderr}")


AVATAR = "demo"
EYES = (95, 255)        # ict's brows and eyes in a front view at 768: top, left


def view(tmp, weights, yaw, name, size=None):
    """A view cropped to the head (size None: SIZE, CROP) or uncropped."""
    scan = os.path.join(DATA, AVATAR, "scan.exr")
    if weights:
        scan = os.path.join(tmp, name + ".exr")
        if os.path.exists(scan):
            weights = ""
    if weights:
        run("synth", "--scan", os.path.join(DATA, AVATAR, "scan.exr"),
            "--landmarks", os.path.join(DATA, AVATAR, "landmarks.tsv"),
            "--weights", weights, "-o", scan)
    out = os.path.join(tmp, f"{name}_{yaw}.png")
    run("render", scan, "-o", out, "--size", str(size or SIZE), "--yaw", str(yaw))
    if size:
        return png.read(out)
    x, y = CROP[yaw]
    return png.read(out)[y:y + CH, x:x + CW]


def grid(rows, gap=4, half=False):
    """Tiles the views; half: each averaged 2 x 2 (keeps the file small)."""
    if half:
        rows = [[im.reshape(CH // 2, 2, CW // 2, 2, 3).mean((1, 3)).astype(np.uint8)
                 for im in row] for row in rows]
    th, tw = rows[0][0].shape[:2]
    h = len(rows) * th + (len(rows) + 1) * gap
    w = len(rows[0]) * tw + (len(rows[0]) + 1) * gap
    out = np.full((h, w, 3), 255, np.uint8)
    for i, row in enumerate(rows):
        for j, im in enumerate(row):
            y, x = gap + i * (th + gap), gap + j * (tw + gap)
            out[y:y + th, x:x + tw] = im
    return out


def ict_pictures(pics, tmp):
    """The expression grid of the ict avatar, its brows and eyes below."""
    rows = []
    for yaw in (0, 40):
        rows.append([view(tmp, "", yaw, "neutral")] +
                    [view(tmp, f"{e}=1", yaw, e) for e in EXPR])
    t, l = EYES
    rows.append([view(tmp, "", 0, "neutral", 768)[t:t + CH, l:l + CW]] +
                [view(tmp, f"{e}=1", 0, e, 768)[t:t + CH, l:l + CW] for e in EXPR])
    png.write(os.path.join(pics, "ict-expressions.png"), grid(rows))


def main():
    global AVATAR
    pics = os.path.join(DATA, "pictures")
    os.makedirs(pics, exist_ok=True)
    if "--avatar" in sys.argv:
        AVATAR = sys.argv[sys.argv.index("--avatar") + 1]
        if AVATAR != "ict":
            sys.exit(f"make-pictures: --avatar '{AVATAR}': only ict has pictures of its own")
        with tempfile.TemporaryDirectory() as tmp:
            ict_pictures(pics, tmp)
        return
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "landmarks.png")
        run("render", os.path.join(DATA, "demo/scan.exr"), "--landmarks",
            os.path.join(DATA, "demo/landmarks.tsv"), "-o", out, "--size", "1024")
        png.write(os.path.join(pics, "demo-landmarks-render.png"),
                  png.read(out)[150:560, 300:720])
        if "--landmarks-only" in sys.argv:
            return
        rows = []
        for yaw in (0, 40):
            rows.append([view(tmp, "", yaw, "neutral")] +
                        [view(tmp, f"{e}=1", yaw, e) for e in EXPR])
        png.write(os.path.join(pics, "expressions.png"), grid(rows))
        steps = [0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75]
        rows = [[view(tmp, f"{e}={s}", 0, f"{e}{s}") for s in steps] for e in EXPR]
        png.write(os.path.join(pics, "intensity.png"), grid(rows, half=True))


if __name__ == "__main__":
    main()
