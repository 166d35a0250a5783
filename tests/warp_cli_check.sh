#!/usr/bin/env bash
# omote synth and omote render on the synthetic head's files: they run, write
# what they promise, and refuse bad input with a message naming the problem.
# usage: warp_cli_check.sh OMOTE WARP_FIXTURE    (TAP on stdout)
set -u
omote=$1 fixture=$2
src=$(cd "$(dirname "$0")/.." && pwd)
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
n=0 failed=0
check() {	# check NAME COMMAND...: the command must succeed
	local name=$1; shift
	n=$((n + 1))
	if "$@" >"$dir/out" 2>&1; then echo "ok $n - $name"
	else echo "not ok $n - $name"; sed 's/^/# /' "$dir/out"; failed=1; fi
}
refuses() {	# refuses NAME TEXT COMMAND...: fails, stderr contains TEXT
	local name=$1 text=$2; shift 2
	n=$((n + 1))
	if ! "$@" >"$dir/out" 2>&1 && grep -qF -- "$text" "$dir/out"; then
		echo "ok $n - $name"
	else echo "not ok $n - $name"; sed 's/^/# /' "$dir/out"; failed=1; fi
}

"$fixture" write "$dir" || { echo "1..0 # fixture failed"; exit 1; }
s=(--scan "$dir/scan.exr" --landmarks "$dir/landmarks.tsv" --model "$dir/model.tsv")

check "synth writes scan, displacement, points" \
	"$omote" synth "${s[@]}" --weights surprise=1,happiness=0.5 -o "$dir/out.exr" \
	--displacement "$dir/d.exr" --points "$dir/p.tsv"
check "outputs exist" test -s "$dir/out.exr" -a -s "$dir/d.exr" -a -s "$dir/p.tsv"
check "points file: header with s_c, 59 rows" bash -c \
	"grep -q '^# .*s_c [0-9.]* s_r [0-9.]*' '$dir/p.tsv' &&
	 test \$(grep -vc '^#' '$dir/p.tsv') -eq 60"
check "synth cartesian, no slit" \
	"$omote" synth "${s[@]}" --weights fear=0.25 -o "$dir/c.exr" --domain cartesian --no-slit
check "synth --no-folds: another frame than with folds" bash -c \
	"'$omote' synth ${s[*]} --weights surprise=1,happiness=0.5 -o '$dir/plain.exr' \
	 --no-folds && ! cmp -s '$dir/out.exr' '$dir/plain.exr'"
check "synth with a faded slit" \
	"$omote" synth "${s[@]}" --weights surprise=1 --slit-fade 0.25 -o "$dir/f.exr"
refuses "slit fade out of range" "slit fade 0.7 is outside" \
	"$omote" synth "${s[@]}" --weights surprise=1 --slit-fade 0.7 -o "$dir/x.exr"
check "synth measured" "$omote" synth --scan "$dir/scan.exr" \
	--landmarks "$dir/landmarks59.tsv" --model "$dir/model.tsv" --measured \
	--weights anger=1 -o "$dir/m.exr"
check "render with landmarks" "$omote" render "$dir/out.exr" -o "$dir/v.png" \
	--yaw 30 --pitch 10 --size 200 --landmarks "$dir/landmarks.tsv" --labels
check "render writes a PNG" bash -c "head -c 8 '$dir/v.png' | od -An -c | grep -q 'P   N   G'"
check "synth --help" "$omote" synth --help
check "render --help" "$omote" render --help
refuses "weight out of range" "weight happiness: 2.5 is outside" \
	"$omote" synth "${s[@]}" --weights happiness=2.5 -o "$dir/x.exr"
refuses "unknown expression" "unknown expression 'joy'" \
	"$omote" synth "${s[@]}" --weights joy=1 -o "$dir/x.exr"
refuses "bad domain" "--domain: 'polar'" \
	"$omote" synth "${s[@]}" --weights fear=1 --domain polar -o "$dir/x.exr"
refuses "missing model" "none.tsv: No such file" \
	"$omote" synth --scan "$dir/scan.exr" --landmarks "$dir/landmarks.tsv" \
	--model "$dir/none.tsv" --weights fear=1 -o "$dir/x.exr"
refuses "measured needs 59 points" "required points missing" \
	"$omote" synth "${s[@]}" --measured --weights fear=1 -o "$dir/x.exr"
# the demo with the denser 100-point model: its extra points are placed
# from the model like the thesis's standard points
demo=(--scan "$src/core/data/demo/scan.exr" --landmarks "$src/core/data/demo/landmarks.tsv"
      --model "$src/core/data/dense-model.tsv")
check "synth with the 100-point model: 100 point rows" bash -c \
	"'$omote' synth ${demo[*]} --weights happiness=1 -o '$dir/dense.exr' \
	 --points '$dir/dp.tsv' && test \$(grep -vc '^#' '$dir/dp.tsv') -eq 101 &&
	 grep -q '^100	cheek_6_l	' '$dir/dp.tsv'"
refuses "measured with the 100-point model needs its 100 points" \
	"(--measured needs all 100 of the model's)" \
	"$omote" synth "${demo[@]}" --measured --weights fear=1 -o "$dir/x.exr"
refuses "required flags" "are required" "$omote" synth --scan "$dir/scan.exr"
refuses "render needs -o" "need one SCAN.exr" "$omote" render "$dir/scan.exr"
echo "1..$n"
exit $failed
