#!/bin/sh
# One short libFuzzer run as a meson test (suite 'fuzz'): the target explores
# from its checked-in seeds into a scratch corpus that is thrown away, so CI
# never writes into the source tree. A crash leaves its reproducer in the
# build directory (crash-*) and fails the test: libFuzzer's own exit status
# for one is 77, which meson reads as "skipped", hence -error_exitcode.
#   run_short.sh TARGET SEED-DIR SECONDS
# SEED-DIR.dict, when it exists, is the target's dictionary.
set -eu
target=$1 seeds=$2 secs=$3
dict=
[ -f "${seeds%/}.dict" ] && dict="-dict=${seeds%/}.dict"
scratch=$(mktemp -d "${TMPDIR:-/tmp}/omote-fuzz-XXXXXX")
trap 'rm -rf "$scratch"' EXIT
exec_dir=$(pwd)
"$target" -max_total_time="$secs" -rss_limit_mb=2048 -timeout=20 -error_exitcode=1 \
	-print_final_stats=1 -artifact_prefix="$exec_dir/" $dict \
	"$scratch" "$seeds"
