#!/bin/sh
# The fidelity harness (tests/fidelity/README.md): makes held-out people with
# people.py, imports them with omote import, and runs the evaluator.
# Usage: run.sh OMOTE FIDELITY OUT PEOPLE COLS ROWS [fidelity options...]
#               [--then fidelity options...]
#   e.g. run.sh build/clients/omote build/tests/fidelity /tmp/fid 8 512 450 \
#            --model core/data/default-model.tsv --json /tmp/fid/fidelity.json
#   Each --then starts another evaluation on the same people (another model,
#   e.g. the denser core/data/dense-model.tsv, with its own thresholds).
# As a test (meson test fidelity) it prints TAP: a line per evaluation, ok
# when every threshold given holds.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
omote=$(realpath "$1") fidelity=$(realpath "$2") out=$3 people=$4 cols=$5 rows=$6
shift 6
mkdir -p "$out"
/usr/bin/python3 "$here/people.py" "$out" --omote "$omote" --people "$people" \
	--cols "$cols" --rows "$rows" >"$out/people.txt" 2>"$out/import.txt" || {
	cat "$out/import.txt" >&2
	echo "1..1"
	echo "not ok 1 - fidelity: making the held-out people failed"
	exit 1
}
# the evaluations' options, one file each, an option a line
k=1
: >"$out/args1"
for a do
	if [ "$a" = --then ]; then
		k=$((k + 1))
		: >"$out/args$k"
	else
		printf '%s\n' "$a" >>"$out/args$k"
	fi
done
echo "1..$k"
status=0
for j in $(seq 1 "$k"); do
	set --
	while IFS= read -r a; do
		set -- "$@" "$a"
	done <"$out/args$j"
	if "$fidelity" "$@" $(cat "$out/people.txt") >"$out/table$j.txt"; then
		sed 's/^/# /' "$out/table$j.txt"
		echo "ok $j - fidelity within its thresholds ($people people, $cols x $rows): $*"
	else
		sed 's/^/# /' "$out/table$j.txt"
		echo "not ok $j - fidelity: a threshold missed (see above): $*"
		status=1
	fi
done
exit $status
