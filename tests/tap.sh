# TAP helpers for bash tests (source it): `ok WHAT COMMAND...` runs one
# check, `contains FILE TEXT` is a check that shows the file when it fails,
# `tap_done` prints the plan and exits 1 when any check failed.
n=0 failed=0
ok() {	# ok DESCRIPTION COMMAND...
	local what=$1; shift
	n=$((n + 1))
	if "$@"; then
		echo "ok $n - $what"
	else
		echo "not ok $n - $what"
		failed=$((failed + 1))
	fi
}
contains() { grep -qF -- "$2" "$1" || { echo "# $1 lacks: $2"; sed 's/^/#   /' "$1" | head -20; false; }; }
tap_done() { echo "1..$n"; [ "$failed" -eq 0 ]; exit $?; }
