#!/bin/sh
# The default model is reproducible: the ICT dataset generator with its fixed
# seed gives the same bytes twice, `omote analyze` then gives the same model
# twice, and that model is the committed core/data/default-model.tsv.
# Usage: model-determinism.sh OMOTE SRCDIR SHARED_DIR   (TAP output)
set -u
omote=$1 src=$2 shared=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
echo "1..3"
gen() {
	/usr/bin/python3 "$src/core/data/gen/ict_dataset.py" "$tmp/$1" \
		--ict "$shared/data/ict-facekit" >/dev/null
}
if [ ! -d "$shared/data/ict-facekit" ]; then
	echo "1..0 # SKIP no $shared/data/ict-facekit"; exit 0
fi
gen a && gen b
if diff -r "$tmp/a" "$tmp/b" >/dev/null; then echo "ok 1 - dataset is deterministic"
else echo "not ok 1 - dataset is deterministic"; fi
(cd "$tmp" && "$omote" analyze a -o ma.tsv >/dev/null 2>&1 &&
	"$omote" analyze b -o mb.tsv >/dev/null 2>&1)
if [ -s "$tmp/ma.tsv" ] && sed 's/\bb\b/a/g' "$tmp/mb.tsv" | cmp -s "$tmp/ma.tsv" -; then
	echo "ok 2 - model is deterministic"
else echo "not ok 2 - model is deterministic"; fi
(cd "$tmp" && mv a ict && "$omote" analyze ict -o model.tsv --plots plots >/dev/null 2>&1)
if cmp -s "$tmp/model.tsv" "$src/core/data/default-model.tsv"; then
	echo "ok 3 - committed default-model.tsv is what make-model.sh builds"
else echo "not ok 3 - committed default-model.tsv is what make-model.sh builds"; fi
