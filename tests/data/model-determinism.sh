#!/bin/sh
# The default model is reproducible: the ICT dataset generator with its fixed
# seed gives the same bytes twice, core/data/make-model.sh then gives the same
# model and plots twice, and that model is the committed
# core/data/default-model.tsv; and core/data/make-demo.sh rebuilds the
# committed demo avatar (the same EXR bytes, the same landmarks), and
# core/data/make-ict.sh the committed ict avatar, while its TRUTH=anger (the
# recipe's prototype baked into the head) moves the face.
# Usage: model-determinism.sh OMOTE SRCDIR   (TAP output)
set -u
omote=$(cd "$(dirname "$1")" && pwd)/$(basename "$1") src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
echo "1..6"
for k in 1 2; do
	/usr/bin/python3 "$src/core/data/gen/ict_dataset.py" "$tmp/ds$k" \
		>/dev/null
	OMOTE=$omote sh "$src/core/data/make-model.sh" "" \
		"$tmp/model$k.tsv" "$tmp/plots$k" >/dev/null 2>"$tmp/err$k" ||
		sed 's/^/# /' "$tmp/err$k"
done
if diff -r "$tmp/ds1" "$tmp/ds2" >/dev/null; then
	echo "ok 1 - dataset is deterministic"
else
	echo "not ok 1 - dataset is deterministic"
fi
if [ -s "$tmp/model1.tsv" ] && cmp -s "$tmp/model1.tsv" "$tmp/model2.tsv" &&
   diff -r "$tmp/plots1" "$tmp/plots2" >/dev/null; then
	echo "ok 2 - model and plots are deterministic"
else
	echo "not ok 2 - model and plots are deterministic"
fi
if cmp -s "$tmp/model1.tsv" "$src/core/data/default-model.tsv"; then
	echo "ok 3 - committed default-model.tsv is what make-model.sh builds"
else
	echo "not ok 3 - committed default-model.tsv is what make-model.sh builds"
fi
# same AVATAR OUT: the avatar built into OUT is the committed one (the
# EXR's bytes, the landmarks' rows)
same() {
	grep -v '^#' "$2/$1/landmarks.tsv" >"$tmp/a" 2>/dev/null &&
	grep -v '^#' "$src/core/data/$1/landmarks.tsv" >"$tmp/b" &&
	cmp -s "$2/$1/scan.exr" "$src/core/data/$1/scan.exr" &&
	cmp -s "$tmp/a" "$tmp/b"
}
n=4
for av in demo ict; do
	OMOTE=$omote sh "$src/core/data/make-$av.sh" "" "$tmp/$av" \
		>/dev/null 2>"$tmp/err" || sed 's/^/# /' "$tmp/err"
	if same $av "$tmp/$av"; then r=ok; else r="not ok"; fi
	echo "$r $n - make-$av.sh rebuilds the committed $av avatar"
	n=$((n + 1))
done
# the truth's face moves, and with it the mouth's enrolled points
TRUTH=anger OMOTE=$omote sh "$src/core/data/make-ict.sh" "" "$tmp/truth" \
	>/dev/null 2>"$tmp/err" || sed 's/^/# /' "$tmp/err"
if [ -s "$tmp/truth/ict/scan.exr" ] &&
   ! cmp -s "$tmp/truth/ict/scan.exr" "$src/core/data/ict/scan.exr" &&
   ! { same ict "$tmp/truth" || cmp -s "$tmp/a" "$tmp/b"; }; then
	echo "ok 6 - TRUTH=anger make-ict.sh bakes the prototype into the head"
else
	echo "not ok 6 - TRUTH=anger make-ict.sh bakes the prototype into the head"
fi
