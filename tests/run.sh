#!/usr/bin/env bash
# The whole test suite, as CI runs it: installs what is missing (deploy/setup.sh),
# then builds and tests in several configurations and ends with one line
# "N passed, N failed" summed over all of them from meson's test logs.
#   tests/run.sh            every job
#   tests/run.sh quick      only the first job (gcc, -Dwerror=true)
set -u
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
which=${1:-all}

sh deploy/setup.sh build >/dev/null || { echo "setup failed"; echo "0 passed, 1 failed"; exit 1; }

logs=()
status=0
job() {	# job NAME MESON-SETUP-ARGS... -- MESON-TEST-ARGS...
	local name=$1; shift
	local setup=() testargs=()
	while [ $# -gt 0 ] && [ "$1" != "--" ]; do setup+=("$1"); shift; done
	[ $# -gt 0 ] && shift
	testargs=("$@")
	local dir="build-ci-$name"
	echo "=== job $name: meson setup ${setup[*]}; meson test ${testargs[*]}"
	local t0=$SECONDS
	if [ ! -f "$dir/build.ninja" ]; then
		meson setup "$dir" "${setup[@]}" >"$dir.setup.log" 2>&1 ||
			{ cat "$dir.setup.log"; status=1; return; }
	fi
	if ! ninja -C "$dir" >"$dir.build.log" 2>&1; then
		tail -50 "$dir.build.log"; status=1; return
	fi
	meson test -C "$dir" --print-errorlogs "${testargs[@]}" || status=1
	logs+=("$dir/meson-logs/testlog.json")
	echo "=== job $name took $((SECONDS - t0)) s"
}

export ASAN_OPTIONS=abort_on_error=1:detect_leaks=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
export OPENBLAS_NUM_THREADS=1

job gcc --buildtype=debugoptimized -Dwerror=true --
if [ "$which" = all ]; then
	job asan --buildtype=debug -Db_sanitize=address,undefined -Db_lundef=false -- \
		--suite unit --suite integration
fi

python3 - "${logs[@]}" <<'PY'
import json, sys
passed = failed = skipped = 0
for path in sys.argv[1:]:
    try:
        lines = open(path).read().splitlines()
    except OSError:
        failed += 1
        continue
    for line in lines:
        r = json.loads(line).get("result")
        if r in ("OK", "EXPECTEDFAIL"):
            passed += 1
        elif r == "SKIP":
            skipped += 1
        else:
            failed += 1
print(f"{passed} passed, {failed} failed, {skipped} skipped")
sys.exit(1 if failed else 0)
PY
rc=$?
[ $status -eq 0 ] || rc=1
exit $rc
