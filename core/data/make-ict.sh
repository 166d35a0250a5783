#!/bin/sh
# Builds the open-eyed `ict` avatar from the ICT Face Model's generic neutral
# head (MIT), eyeballs included, in plainly synthetic flat colours:
#   OUT/ict/scan.exr       512 x 450 cylindrical scan, mm, credit attribute
#   OUT/ict/landmarks.tsv  its 59 image landmarks
#   OUT/pictures/ict-landmarks.png  the colour image with them marked
# Usage: core/data/make-ict.sh [ICT_DIR] [OUT]
#   (defaults: core/data/third_party/ict-facekit; OUT = core/data)
# Needs a built omote (OMOTE=path, default build/clients/omote) and python3
# with numpy (PYTHON, default /usr/bin/python3).
# TRUTH=EXPRESSION bakes that expression's prototype (the recipe of
# core/data/gen/ict_dataset.py) into the head: the ICT truth, e.g.
#   TRUTH=anger core/data/make-ict.sh core/data/third_party/ict-facekit /tmp/t
# then omote render /tmp/t/ict/scan.exr beside a warp of the neutral avatar.
#
# The mesh, palette and 3-D points come from core/data/gen/ict_avatar.py;
# 10 mm per cm (the model's unit), yaw 0 (it looks along +z), the axis the
# generator prints (the centre of the upper half's x/z box).
set -eu
top=$(cd "$(dirname "$0")/../.." && pwd)
ict=${1:-$top/core/data/third_party/ict-facekit}
out=${2:-core/data}
omote=${OMOTE:-$top/build/clients/omote}
py=${PYTHON:-/usr/bin/python3}
case $omote in /*) ;; *) omote=$(pwd)/$omote ;; esac
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

cd "$top"
axis=$("$py" core/data/gen/ict_avatar.py "$tmp" --ict "$ict" ${TRUTH:+--truth "$TRUTH"})
mkdir -p "$out/ict" "$out/pictures"
"$omote" import "$tmp/head.obj" --texture "$tmp/palette.png" \
	--axis="$axis" --yaw 0 --units 10 \
	--credit "ICT Face Model generic neutral head (USC Institute for Creative Technologies, MIT licence) in synthetic flat colours; converted by omote import" \
	--landmarks-in "$tmp/lm3d.tsv" \
	--landmarks-out "$out/ict/landmarks.tsv" \
	--preview "$out/pictures/ict-landmarks.png" \
	-o "$out/ict/scan.exr"
# the same comment on every machine: name the generator, not the temp folder
sed -i "1s|$tmp/lm3d.tsv|core/data/gen/ict_avatar.py's lm3d.tsv|" "$out/ict/landmarks.tsv"
