#!/bin/sh
# Builds the default expression model from the ICT Face Model:
#   core/data/gen/ict_dataset.py  -> a dataset of 3-D landmark files (temporary)
#   omote analyze                 -> core/data/default-model.tsv + core/data/plots/*.svg
# Usage: core/data/make-model.sh [SHARED_DIR] [OUT_MODEL] [PLOTS_DIR]
#   (defaults: $OMOTE_SHARED_DIR or ../shared, core/data/default-model.tsv,
#   core/data/plots). Needs a built omote (OMOTE=path, default build/clients/omote).
# Same seed, same numpy: same bytes (tests/data/model-determinism.sh checks it).
set -eu
top=$(cd "$(dirname "$0")/../.." && pwd)
shared=${1:-${OMOTE_SHARED_DIR:-$top/../shared}}
model=${2:-$top/core/data/default-model.tsv}
plots=${3:-$top/core/data/plots}
omote=${OMOTE:-$top/build/clients/omote}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM

/usr/bin/python3 "$top/core/data/gen/ict_dataset.py" "$tmp/ict" \
	--ict "$shared/data/ict-facekit"
# Relative paths only, so that nothing machine-specific lands in the model.
cd "$tmp"
"$omote" analyze ict -o model.tsv --plots plots
mkdir -p "$plots"
cp model.tsv "$model"
cp plots/*.svg "$plots/"
