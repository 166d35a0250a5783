#!/usr/bin/python3
"""Before and after pictures of the fold shading (core/folds.h).

  core/data/pictures/folds.png  one row per expression at 1.0 (anger
      disgust fear happiness sadness surprise): without folds, with folds
      (front, cropped to the face), and the change of brightness between
      them (grey: none, darker: the folds, lighter: stretched skin; x4)

Runs `omote synth` with and without --no-folds and `omote render`
(OMOTE=path, default build/clients/omote), tiled with make-pictures.py's grid.
Usage: core/data/make-folds-pictures.py [DIR]   (DIR: keep every view there)
"""
import importlib.util
import os
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location(
    "make_pictures", os.path.join(HERE, "make-pictures.py"))
mp = importlib.util.module_from_spec(spec)
spec.loader.exec_module(mp)
png = mp.png


def view(tmp, expr, folds):
    name = f"{expr}-{'folds' if folds else 'plain'}"
    scan = os.path.join(tmp, name + ".exr")
    mp.run("synth", "--scan", os.path.join(mp.DATA, "demo/scan.exr"),
           "--landmarks", os.path.join(mp.DATA, "demo/landmarks.tsv"),
           "--weights", f"{expr}=1", "-o", scan,
           *([] if folds else ["--no-folds"]))
    out = os.path.join(tmp, name + ".png")
    mp.run("render", scan, "-o", out, "--size", str(mp.SIZE))
    x, y = mp.CROP[0]
    return png.read(out)[y:y + mp.CH, x:x + mp.CW]


def main():
    keep = sys.argv[1] if len(sys.argv) > 1 else None
    with tempfile.TemporaryDirectory() as tmp:
        rows = []
        for e in mp.EXPR:
            plain = view(keep or tmp, e, False)
            folds = view(keep or tmp, e, True)
            d = folds.astype(int).sum(2) - plain.astype(int).sum(2)
            diff = np.clip(128 + 4 * d / 3, 0, 255).astype(np.uint8)
            rows.append([plain, folds, np.repeat(diff[:, :, None], 3, 2)])
        png.write(os.path.join(mp.DATA, "pictures/folds.png"), mp.grid(rows))


if __name__ == "__main__":
    main()
