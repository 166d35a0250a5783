#!/usr/bin/env bash
# The whole test suite, as CI runs it: installs what is missing (deploy/setup.sh),
# then builds and tests in several configurations and ends with one line
# "N passed, N failed" summed over all of them from meson's test logs.
#   tests/run.sh            every job
#   tests/run.sh quick      only the first job (gcc, -Dwerror=true)
#   tests/run.sh JOB...     the named jobs (gcc asan tsan valgrind release fuzz)
# Jobs keep their build directories (build-ci-JOB) between runs; remove one to
# configure it afresh.
set -u
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
which="${*:-all}"

sh deploy/setup.sh build >/dev/null || { echo "setup failed"; echo "0 passed, 1 failed"; exit 1; }

logs=()
status=0
job() {	# [VAR=value] job NAME MESON-SETUP-ARGS... -- MESON-TEST-ARGS...
	local name=$1; shift
	local setup=() testargs=()
	while [ $# -gt 0 ] && [ "$1" != "--" ]; do setup+=("$1"); shift; done
	[ $# -gt 0 ] && shift
	testargs=("$@")
	case " $which " in *" all "*|*" $name "*) ;; *) return ;; esac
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
	# meson names the log after a test setup: testlog-valgrind.json
	local log="$dir/meson-logs/testlog.json" a
	for a in "${testargs[@]}"; do
		case $a in --setup=*) log="$dir/meson-logs/testlog-${a#--setup=}.json" ;; esac
	done
	rm -f "$log"
	meson test -C "$dir" --print-errorlogs "${testargs[@]}" || status=1
	# a suite with no tests yet (meson: "No suitable tests defined")
	# writes no log; a failure is caught by meson's status above
	if [ -f "$log" ]; then
		logs+=("$log")
	else
		echo "=== job $name: no tests in ${testargs[*]}"
	fi
	echo "=== job $name took $((SECONDS - t0)) s"
}

# Sanitizer reports must fail the test that triggered them: meson 1.0.1 sets
# none of these. Each program gets a non-zero exit and a stack trace.
export ASAN_OPTIONS=abort_on_error=1:detect_leaks=1:print_stacktrace=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
export OPENBLAS_NUM_THREADS=1

[ "$which" = quick ] && which=gcc
job gcc --buildtype=debugoptimized -Dwerror=true --
# (test_faults.py's 10,000-connection burst is 2,000 under the sanitizers:
# each attempt costs them ten times as much; the gcc job runs it whole)
OMOTE_FAULT_BURST=2000 \
job asan --buildtype=debug -Db_sanitize=address,undefined -Db_lundef=false -- \
	--suite unit --suite integration
# ThreadSanitizer on what has threads: the server's worker pool and service
# thread, through the server's integration tests and the envelope replay.
# lws and OpenBLAS are not instrumented; tests/tsan.supp silences their
# frames only.
TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$top/tests/tsan.supp" \
OMOTE_FAULT_BURST=2000 \
CC=clang job tsan --buildtype=debug -Db_sanitize=thread -Db_lundef=false -- \
	server-protocol server-stream server-store server-cycles server-fcodec \
	server-basis server-basis-thread server-queue envelope_regress store_par
# (envelope_regress keeps a worker pool alive across inputs, like a fuzzer:
# its threads are never joined, which valgrind reports as possibly lost)
job valgrind --buildtype=debug -- --setup=valgrind --suite unit --no-suite threads
# Release: the same code with asserts compiled out; the network suites ran
# above (three times), so this one keeps CI within its half hour.
job release --buildtype=release -Db_ndebug=true -- \
	--no-suite integration --no-suite browser
# A short libFuzzer run of every target from its seeds (tests/fuzz).
CC=clang job fuzz --buildtype=debugoptimized -Dfuzz=true \
	-Db_sanitize=address,undefined -Db_lundef=false -- --suite fuzz

python3 - "${logs[@]}" <<'PY'
import json, sys
passed = failed = skipped = 0
bad = []
for path in sys.argv[1:]:
    try:
        lines = open(path).read().splitlines()
    except OSError:
        failed += 1
        bad.append(f"{path}: no log")
        continue
    for line in lines:
        t = json.loads(line)
        r = t.get("result")
        if r in ("OK", "EXPECTEDFAIL"):
            passed += 1
        elif r == "SKIP":
            skipped += 1
        else:
            failed += 1
            bad.append(f"{path.split('/')[0]}: {t.get('name')} ({r})")
# the failures' names come last, beside the summary, where a truncated log
# still shows them
for b in bad:
    print("FAILED", b)
print(f"{passed} passed, {failed} failed, {skipped} skipped")
sys.exit(1 if failed else 0)
PY
rc=$?
[ $status -eq 0 ] || rc=1
exit $rc
