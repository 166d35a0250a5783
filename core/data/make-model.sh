#!/bin/sh
# Builds the default expression model from the ICT Face Model:
#   core/data/gen/ict_dataset.py  -> a dataset of 3-D landmark files (temporary)
#   omote analyze                 -> core/data/default-model.tsv + core/data/plots/*.svg
#   tests/fidelity (calibration people) -> each expression's gauge and size
# Usage: core/data/make-model.sh [ICT_DIR] [OUT_MODEL] [PLOTS_DIR]
#   (defaults: core/data/third_party/ict-facekit, core/data/default-model.tsv,
#   core/data/plots). Needs a built omote (OMOTE=path, default build/clients/omote)
#   and the fidelity evaluator built beside it (FIDELITY=path, default
#   build/tests/fidelity), which sizes each expression's motion.
#   POINTS=N (default 59): the model's points, the thesis's 59 and the first
#   N - 59 extra standard points (core/data/spec/extra-points.tsv; 100 and
#   160 measured, tests/fidelity/README.md).
# Without arguments (the product's data) it also re-makes the denser
# core/data/dense-model.tsv (POINTS=100; its plots are not kept), so that one
# run keeps both models on the same recipes; DENSE=0 leaves it out.
# Same seed, same numpy: same bytes (tests/data/model-determinism.sh checks it).
set -eu
nargs=$#
top=$(cd "$(dirname "$0")/../.." && pwd)
ict=${1:-$top/core/data/third_party/ict-facekit}
model=${2:-$top/core/data/default-model.tsv}
plots=${3:-$top/core/data/plots}
omote=${OMOTE:-$top/build/clients/omote}
case $omote in /*) ;; *) omote=$(pwd)/$omote ;; esac
fidelity=${FIDELITY:-$(dirname "$omote")/../tests/fidelity}
points=${POINTS:-59}
case $fidelity in /*) ;; *) fidelity=$(pwd)/$fidelity ;; esac
[ -x "$fidelity" ] || { echo "make-model: no fidelity evaluator at $fidelity (ninja -C build tests/fidelity)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM

/usr/bin/python3 "$top/core/data/gen/ict_dataset.py" "$tmp/ict" \
	--ict "$ict" --points "$points"
cd "$tmp"
"$omote" analyze ict -o model.tsv --plots plots --frame rigid
# analyze records where and when it ran; the product file records how it
# was made instead, so that the same seed gives the same bytes anywhere.
sed -e 's|^# source: .*|# source: core/data/make-model.sh (core/data/gen/ict_dataset.py, ICT-FaceKit, MIT; see core/data/gen/README.md)|' \
	-e '/^# date: /d' model.tsv >raw.tsv
# The head frame's gauge: the rigid registration onto the mean neutral
# turns the head a little with every expression (0.2 degrees on data whose
# head did not turn: hardly a point is still in the ICT shapes), the same
# way in every trial, so each expression's change is moved by the rigid
# motion (rotation and translation, least squares at the points) that brings
# it onto the true motion of six calibration people (ICT seeds [21, k]; the
# fidelity test's held-out people are [20, k]), averaged over them
# (fidelity --gauge-out; tests/fidelity/README.md).
/usr/bin/python3 "$top/tests/fidelity/people.py" cal --omote "$omote" \
	--people 6 --calibration --ict "$ict" >cal.txt 2>cal-import.txt
"$fidelity" --model raw.tsv --gauge-out gauge.tsv $(cat cal.txt) >/dev/null
{
	grep '^#' raw.tsv
	echo "# gauge: each expression's change moved by the rigid motion that brings it onto the true motion of six calibration people (tests/fidelity/fidelity.c --gauge-out)"
	grep -v '^#' gauge.tsv
} >gauged.tsv
# Motion at the right size: the warp interpolates under the motion between
# its points, so each expression is scaled by the warp's fitted scale on the
# same calibration people, the factor that minimises its raw error
# (calibrate.py).
"$fidelity" --model gauged.tsv --json cal.json $(cat cal.txt) >/dev/null
/usr/bin/python3 "$top/core/data/gen/calibrate.py" gauged.tsv cal.json "$model"
mkdir -p "$plots"
# One subject's trials stand for all (the thesis's figure 14 shows one too).
for f in plots/change_*.svg plots/mean_*.svg plots/neutral_subjects.svg \
	 plots/neutral_trials_ict01.svg; do
	sed -e "s|$tmp/||g" "$f" >"$plots/${f#plots/}"
done
if [ "$nargs" -eq 0 ] && [ "$points" = 59 ] && [ "${DENSE:-1}" != 0 ]; then
	cd "$top"
	POINTS=100 sh "$top/core/data/make-model.sh" "$ict" \
		"$top/core/data/dense-model.tsv" "$tmp/dense-plots"
fi
