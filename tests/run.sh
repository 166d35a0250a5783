#!/usr/bin/env bash
# The whole test suite, as CI runs it: installs what is missing (deploy/setup.sh),
# then builds and tests in several configurations and ends with one line
# "N passed, N failed" summed over all of them from meson's test logs.
#   tests/run.sh            every job
#   tests/run.sh quick      only the first job (gcc, -Dwerror=true)
#   tests/run.sh JOB...     the named jobs (gcc asan tsan valgrind release fuzz)
# Jobs keep their build directories (build-ci-JOB) between runs; remove one to
# configure it afresh.
# OMOTE_CI_LANES=N (default 2) runs up to N jobs at once, each taking the
# next job in the order above when it finishes one: the gcc job's browser
# and integration tests run one at a time (is_parallel: false) and leave a
# core idle, which the next jobs' builds and tests fill. Each job's output is
# printed whole when it ends (its start at once); 1 runs them one after the
# other with the output as it comes.
set -u
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
which="${*:-all}"

sh deploy/setup.sh build >/dev/null || { echo "setup failed"; echo "0 passed, 1 failed"; exit 1; }

results=$(mktemp)	# a line per job: "log PATH" or "fail NAME"
trap 'rm -f "$results" "$results.next"' EXIT
job() {	# [VAR=value] job NAME MESON-SETUP-ARGS... -- MESON-TEST-ARGS...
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
			{ cat "$dir.setup.log"; echo "fail $name" >>"$results"; return; }
	fi
	if ! ninja -C "$dir" >"$dir.build.log" 2>&1; then
		tail -50 "$dir.build.log"; echo "fail $name" >>"$results"; return
	fi
	# meson names the log after a test setup: testlog-valgrind.json
	local log="$dir/meson-logs/testlog.json" a
	for a in "${testargs[@]}"; do
		case $a in --setup=*) log="$dir/meson-logs/testlog-${a#--setup=}.json" ;; esac
	done
	rm -f "$log"
	meson test -C "$dir" --print-errorlogs "${testargs[@]}" ||
		echo "fail $name" >>"$results"
	# a suite with no tests yet (meson: "No suitable tests defined")
	# writes no log; a failure is caught by meson's status above
	if [ -f "$log" ]; then
		echo "log $log" >>"$results"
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

run_job() {	# run_job NAME: the job of that name with its settings
	case $1 in
	gcc) job gcc --buildtype=debugoptimized -Dwerror=true -- ;;
	# (test_faults.py's 10,000-connection burst is 2,000 under the sanitizers:
	# each attempt costs them ten times as much; the gcc job runs it whole)
	asan) OMOTE_FAULT_BURST=2000 \
		job asan --buildtype=debug -Db_sanitize=address,undefined -Db_lundef=false -- \
			--suite unit --suite integration ;;
	# ThreadSanitizer on what has threads: the server's worker pool and service
	# thread, through the server's integration tests and the envelope replay.
	# lws and OpenBLAS are not instrumented; tests/tsan.supp silences their
	# frames only.
	tsan) TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$top/tests/tsan.supp" \
		OMOTE_FAULT_BURST=2000 \
		CC=clang job tsan --buildtype=debug -Db_sanitize=thread -Db_lundef=false -- \
			server-protocol server-stream server-store server-cycles server-fcodec \
			server-basis server-basis-thread server-queue envelope_regress store_par ;;
	# (envelope_regress keeps a worker pool alive across inputs, like a fuzzer:
	# its threads are never joined, which valgrind reports as possibly lost)
	valgrind) job valgrind --buildtype=debug -- --setup=valgrind --suite unit --no-suite threads ;;
	# Release: the same code with asserts compiled out; the network suites ran
	# above (three times), so this one keeps CI within its half hour.
	release) job release --buildtype=release -Db_ndebug=true -- \
			--no-suite integration --no-suite browser ;;
	# A short libFuzzer run of every target from its seeds (tests/fuzz).
	fuzz) CC=clang job fuzz --buildtype=debugoptimized -Dfuzz=true \
			-Db_sanitize=address,undefined -Db_lundef=false -- --suite fuzz ;;
	esac
}

all_jobs="gcc asan tsan valgrind release fuzz"
[ "$which" = quick ] && which=gcc
queue=()
for j in $all_jobs; do
	case " $which " in *" all "*|*" $j "*) queue+=("$j") ;; esac
done
for j in $which; do
	case " all $all_jobs " in *" $j "*) ;;
	*) echo "tests/run.sh: unknown job '$j' (quick, or some of: $all_jobs)"
	   echo "0 passed, 1 failed"; exit 2 ;;
	esac
done
lanes=${OMOTE_CI_LANES:-2}
[[ $lanes =~ ^[1-9][0-9]*$ ]] || { echo "OMOTE_CI_LANES='$lanes' is not a positive count"; exit 2; }
t_all=$SECONDS
if [ "$lanes" -eq 1 ] || [ ${#queue[@]} -le 1 ]; then
	for j in "${queue[@]}"; do run_job "$j"; done
else
	# lane: takes the next job of the queue (a counter under a lock) until
	# none is left; a job's output goes to build-ci-JOB.out, printed whole
	# under the lock when the job ends so that no two jobs' lines mix
	echo 0 >"$results.next"
	lane() {
		local i j
		while :; do
			i=$(flock "$results.next" sh -c 'read -r i <"$1" && echo $((i + 1)) >"$1" && echo "$i"' sh "$results.next")
			[ "$i" -lt ${#queue[@]} ] || return 0
			j=${queue[$i]}
			flock "$results.next" echo "=== job $j started (lane $1, $((SECONDS - t_all)) s in)"
			run_job "$j" >"build-ci-$j.out" 2>&1 </dev/null
			flock "$results.next" cat "build-ci-$j.out"
		done
	}
	pids=()
	for ((l = 1; l <= lanes; l++)); do lane "$l" & pids+=($!); done
	for p in "${pids[@]}"; do wait "$p"; done
fi
echo "=== all jobs took $((SECONDS - t_all)) s"

logs=() status=0
while read -r kind what; do
	case $kind in
	log) logs+=("$what") ;;
	fail) status=1 ;;
	esac
done <"$results"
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
