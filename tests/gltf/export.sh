#!/usr/bin/env bash
# omote export end to end (TAP), in three modes:
#   export.sh cli OMOTE FIXTURE       refusals and their messages, sizes
#   export.sh validate OMOTE FIXTURE  Khronos glTF-Validator: 0 errors and
#                                     0 warnings for the synthetic head and,
#                                     once it is there, the demo avatar
#   export.sh browser OMOTE FIXTURE   three.js in headless Chromium (see
#                                     browser.mjs); screenshots are kept in
#                                     ./gltf-browser of the build directory
# FIXTURE is the warp_fixture program (the synthetic head as files).
set -u
mode=$1 omote=$2 fixture=$3
here=$(cd "$(dirname "$0")" && pwd)
. "$here/../tap.sh"
tmp=$(mktemp -d /tmp/omote-test-export-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
"$fixture" write "$tmp" || { echo "not ok 1 - fixture"; exit 1; }
syn=(--scan "$tmp/scan.exr" --landmarks "$tmp/landmarks.tsv" --model "$tmp/model.tsv")
data=$(cd "$here/../../core/data" && pwd)
demo=false
[ -f "$data/demo/scan.exr" ] && [ -f "$data/demo/landmarks.tsv" ] &&
	[ -f "$data/default-model.tsv" ] && demo=true

# npm ci once per change of package-lock.json; the validator and browser
# tests may start at the same time, hence the lock.
npm_setup() {
	command -v node >/dev/null && command -v npm >/dev/null ||
		{ echo "1..0 # SKIP node or npm not installed"; exit 0; }
	(
		flock 9
		stamp=$here/node_modules/.package-lock.json
		if [ ! -f "$stamp" ] || [ "$here/package-lock.json" -nt "$stamp" ]; then
			npm ci --prefix "$here" --no-audit --no-fund \
				--loglevel=error >&2
		fi
	) 9>"${TMPDIR:-/tmp}/omote-gltf-npm.lock" ||
		{ echo "not ok 1 - npm ci in tests/gltf"; exit 1; }
}

# export NAME ARGS...: writes $tmp/NAME.glb, the report goes to the TAP log
export_glb() {
	local name=$1; shift
	"$omote" export "$@" -o "$tmp/$name.glb" >"$tmp/$name.out" 2>"$tmp/$name.err"
	local rc=$?
	sed "s/^/# $name: /" "$tmp/$name.out" "$tmp/$name.err"
	return $rc
}

case $mode in
cli)
	ok "synthetic head exports" export_glb syn "${syn[@]}"
	ok "it reports its size" contains "$tmp/syn.out" "vertices"
	ok "and writes the file" test -s "$tmp/syn.glb"
	ok "with the mouth's interior" contains "$tmp/syn.out" "the mouth's interior (teeth, lips' seal):"
	ok "asset carries the scan's credit and the model's provenance" \
		/usr/bin/python3 - "$tmp/syn.glb" <<'PY'
import json, struct, sys
b = open(sys.argv[1], "rb").read()
n = struct.unpack("<I", b[12:16])[0]
a = json.loads(b[20:20 + n])["asset"]
assert a["copyright"] == "omote synthetic test head", a
assert a["extras"]["credit"] == a["copyright"], a
assert a["extras"]["model"].startswith("model.tsv: synthetic model"), a
PY
	ok "--decimate fits the budget" export_glb dec "${syn[@]}" --decimate 5000
	ok "with a coarser grid" contains "$tmp/dec.out" "(grid step 3)"
	ok "--help exits 0 and explains the targets" \
		bash -c '"$0" export --help | grep -q "anger"' "$omote"
	"$omote" export "${syn[@]}" -o "$tmp/x.glb" --domain image 2>"$tmp/e1"
	ok "--domain image is refused (exit 2)" test $? -eq 2
	ok "saying what it would lose" contains "$tmp/e1" "not linear in the weights"
	"$omote" export "${syn[@]}" -o "$tmp/x.glb" --domain polar 2>"$tmp/e2"
	ok "an unknown domain is refused" contains "$tmp/e2" "--domain: 'polar' is not cartesian"
	"$omote" export "${syn[@]}" 2>"$tmp/e3"
	ok "-o is required" contains "$tmp/e3" "-o AVATAR.glb is required"
	"$omote" export --scan "$tmp/scan.exr" -o "$tmp/x.glb" 2>"$tmp/e4"
	ok "--scan needs --landmarks" contains "$tmp/e4" "--scan and --landmarks go together"
	"$omote" export "${syn[@]}" -o "$tmp/x.glb" --decimate 10 2>"$tmp/e5"
	ok "a budget too small is refused" contains "$tmp/e5" "a budget of 10 vertices is below"
	"$omote" export "${syn[@]}" -o "$tmp/x.glb" --decimate -3 2>"$tmp/e6"
	ok "a negative budget is refused" contains "$tmp/e6" "--decimate: '-3' is not a whole number"
	"$omote" export --scan "$tmp/none.exr" --landmarks "$tmp/landmarks.tsv" \
		--model "$tmp/model.tsv" -o "$tmp/x.glb" 2>"$tmp/e7"
	ok "a missing scan is named" contains "$tmp/e7" "$tmp/none.exr"
	ok "no file is left by a failed run" test ! -e "$tmp/x.glb"
	if $demo; then
		ok "the demo avatar exports by default" export_glb demo
		ok "the demo avatar exports decimated" export_glb demo-web --decimate 20000
	fi
	;;
validate)
	npm_setup
	export_glb syn "${syn[@]}" && export_glb syn-web "${syn[@]}" --decimate 8000 ||
		{ echo "not ok 1 - export"; exit 1; }
	files=("$tmp/syn.glb" "$tmp/syn-web.glb")
	if $demo; then
		export_glb demo && export_glb demo-web --decimate 20000 ||
			{ echo "not ok 1 - demo export"; exit 1; }
		files+=("$tmp/demo.glb" "$tmp/demo-web.glb")
	else
		echo "# the demo avatar or the default model is not there yet: synthetic head only"
	fi
	exec node "$here/validate.mjs" "${files[@]}"
	;;
browser)
	npm_setup
	if $demo; then
		export_glb web --decimate 20000
	else
		echo "# the demo avatar or the default model is not there yet: synthetic head"
		export_glb web "${syn[@]}"
	fi || { echo "not ok 1 - export"; exit 1; }
	mkdir -p gltf-browser
	exec node "$here/browser.mjs" "$tmp/web.glb" gltf-browser
	;;
esac
tap_done
