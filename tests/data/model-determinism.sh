#!/bin/sh
# The default model is reproducible: the ICT dataset generator with its fixed
# seed gives the same bytes twice, `omote analyze` then gives the same model
# twice, and that model is the committed core/data/default-model.tsv.
# Usage: model-determinism.sh OMOTE SRCDIR SHARED_DIR   (TAP output)
set -u
omote=$1 src=$2 shared=$3
if [ ! -d "$shared/data/ict-facekit" ]; then
	echo "1..0 # SKIP no $shared/data/ict-facekit"; exit 0
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
echo "1..3"
for k in 1 2; do
	mkdir "$tmp/$k"
	/usr/bin/python3 "$src/core/data/gen/ict_dataset.py" "$tmp/$k/ict" \
		--ict "$shared/data/ict-facekit" >/dev/null
	# As make-model.sh does: relative paths, so runs can be compared.
	(cd "$tmp/$k" && "$omote" analyze ict -o model.tsv --plots plots \
		>/dev/null 2>"$tmp/$k/err") || cat "$tmp/$k/err" | sed 's/^/# /'
done
if diff -r "$tmp/1/ict" "$tmp/2/ict" >/dev/null; then
	echo "ok 1 - dataset is deterministic"
else
	echo "not ok 1 - dataset is deterministic"
fi
if [ -s "$tmp/1/model.tsv" ] && cmp -s "$tmp/1/model.tsv" "$tmp/2/model.tsv"; then
	echo "ok 2 - model is deterministic"
else
	echo "not ok 2 - model is deterministic"
fi
if cmp -s "$tmp/1/model.tsv" "$src/core/data/default-model.tsv"; then
	echo "ok 3 - committed default-model.tsv is what make-model.sh builds"
else
	echo "not ok 3 - committed default-model.tsv is what make-model.sh builds"
fi
