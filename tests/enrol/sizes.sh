#!/bin/sh
# Scan size against enrolment (issue 21 item 5): the demo head imported at
# each size, enrolled with the server's default flags on loopback, one fresh
# server per size. Prints size, EXR bytes, view-mesh vertices, the server's
# enrolment time (decode + precompute, its log) and its resident memory
# before, at the peak and after.
#   sizes.sh OMOTE OMOTE-SERVER SOURCE-ROOT [COLSxROWS ...]
set -eu
omote=$1 server=$2 src=$3
shift 3
[ $# -gt 0 ] || set -- 256x225 512x450 1024x1024 2048x1800
tmp=$(mktemp -d)
trap 'kill "$pid" 2>/dev/null || true; rm -rf "$tmp"' EXIT
pid=
lps=$src/core/data/third_party/leeperrysmith
. "$src/tests/integration/lib.sh"
export OMOTE_ADMIN_TOKEN=sizes-admin-token-0123456789abcdef
printf 'scan\tEXR MB\tview vertices\tenrol ms\tRSS before MB\tpeak MB\tafter MB\n'
for size; do
	cols=${size%x*} rows=${size#*x}
	"$omote" import "$lps/LeePerrySmith.glb" --texture "$lps/Map-COL.jpg" \
		--flip-v --axis=-0.0868,0.3015 --yaw 0 --units 48 \
		--cols "$cols" --rows "$rows" \
		--landmarks-in "$src/core/data/gen/lps-landmarks-3d.tsv" \
		--landmarks-out "$tmp/lm.tsv" -o "$tmp/scan.exr" >/dev/null
	"$server" --port 0 --store "$tmp/store-$size" --no-demo \
		>"$tmp/out" 2>"$tmp/err" &
	pid=$!
	port=$(server_port "$tmp/out")
	before=$(awk '/VmRSS/ {print $2}' /proc/$pid/status)
	"$omote" enroll --url "ws://127.0.0.1:$port" --avatar "s$cols" \
		--scan "$tmp/scan.exr" --landmarks "$tmp/lm.tsv" >/dev/null
	sleep 0.2
	after=$(awk '/VmRSS/ {print $2}' /proc/$pid/status)
	peak=$(awk '/VmHWM/ {print $2}' /proc/$pid/status)
	line=$(grep "enrolled (" "$tmp/err" | tail -1)
	verts=$(echo "$line" | sed -n 's/.*enrolled (\([0-9]*\) vertices.*/\1/p')
	ms=$(echo "$line" | sed -n 's/.*moving, \([0-9]*\) ms).*/\1/p')
	bytes=$(stat -c %s "$tmp/scan.exr")
	printf '%s\t%.1f\t%s\t%s\t%.0f\t%.0f\t%.0f\n' "$size" \
		"$(echo "$bytes / 1048576" | bc -l)" "$verts" "$ms" \
		"$(echo "$before / 1024" | bc -l)" "$(echo "$peak / 1024" | bc -l)" \
		"$(echo "$after / 1024" | bc -l)"
	kill "$pid"
	wait "$pid" 2>/dev/null || true
	pid=
done
