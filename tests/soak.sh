#!/usr/bin/env bash
# Soak test (not in CI): finds the load knee of a local omote-server with
# `omote load`, then holds 70 % of it for 30 minutes in one-minute rounds and
# prints, every minute, the server's RSS and open fds and the latency
# percentiles of that minute; ends with the growth over the run.
#   tests/soak.sh [BUILD-DIR] [MINUTES] [MODE]     (default build 30 mesh)
# Needs BUILD-DIR/server/omote-server, BUILD-DIR/clients/omote (with `load`)
# and BUILD-DIR/tests/omote_fixture. Runs nice'd; loopback only.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$top/build}" && pwd)
minutes=${2:-30}
mode=${3:-mesh}
server=$build/server/omote-server
omote=$build/clients/omote
fixture=$build/tests/omote_fixture
rate=30		# emotions per second per publisher
avatars=4
py=/usr/bin/python3

for f in "$server" "$omote" "$fixture"; do
	[ -x "$f" ] || { echo "soak: $f is not built" >&2; exit 2; }
done
if ! "$omote" load --help >/dev/null 2>&1; then
	echo "soak: this omote has no working 'load' command yet" >&2
	exit 2
fi

tmp=$(mktemp -d /tmp/omote-soak-XXXXXX)
pid=
cleanup() {
	[ -n "$pid" ] && kill -TERM "$pid" 2>/dev/null && wait "$pid" || true
	rm -rf "$tmp"
}
trap cleanup EXIT
export OMOTE_ADMIN_TOKEN=soak-admin-token-0123456789abcdef
export OPENBLAS_NUM_THREADS=1

nice -n 10 "$server" --port 0 --store "$tmp/store" --no-demo \
	--max-connections 20000 --max-viewers 20000 >"$tmp/server.out" \
	2>"$tmp/server.log" &
pid=$!
port=
for _ in $(seq 100); do
	port=$(sed -n 's|.*listening on http://127\.0\.0\.1:\([0-9]*\)/.*|\1|p' \
		"$tmp/server.out" | head -1)
	[ -n "$port" ] && break
	sleep 0.1
done
[ -n "$port" ] || { echo "soak: server did not start" >&2; cat "$tmp/server.log"; exit 1; }
url=ws://127.0.0.1:$port
echo "soak: server pid $pid on port $port, store $tmp/store"

"$fixture" head "$tmp" 128 112
# enrol the avatars; `omote load --tokens` reads lines "ID PUBLISH_TOKEN"
: >"$tmp/tokens"
for i in $(seq 0 $((avatars - 1))); do
	nice -n 10 "$omote" enroll --url "$url" --avatar "soak-$i" \
		--scan "$tmp/scan.exr" --landmarks "$tmp/landmarks.tsv" \
		--model "$tmp/model.tsv" >"$tmp/enroll.out" 2>&1 ||
		{ cat "$tmp/enroll.out"; exit 1; }
	echo "soak-$i $(sed -n 's/^publish_token=//p' "$tmp/enroll.out")" \
		>>"$tmp/tokens"
done

# run_load VIEWERS SECONDS -> $tmp/last.json; prints "p50 p90 p99 delivered"
run_load() {
	nice -n 10 "$omote" load --url "$url" --avatars "$avatars" \
		--viewers "$1" --mode "$mode" --rate "$rate" --duration "$2" \
		--ramp 2 --tokens "$tmp/tokens" --json "$tmp/last.json" \
		>"$tmp/last.out" 2>&1 || true
	$py - "$tmp/last.json" "$1" "$2" <<'PY'
import json, sys
try:
    j = json.load(open(sys.argv[1]))
except (OSError, ValueError):
    print("nan nan nan 0")
    sys.exit()
v, d = int(sys.argv[2]), float(sys.argv[3])
want = j["avatars"] * v * j["rate_hz"] * d
l = j["latency_ms"]
print(f'{l["p50"]:.2f} {l["p90"]:.2f} {l["p99"]:.2f} '
      f'{j["frames_received"] / want if want else 0:.3f}')
PY
}

rss_kb() { awk '/^VmRSS/ { print $2 }' "/proc/$pid/status"; }
fds() { ls "/proc/$pid/fd" | wc -l; }

# The knee: the last step whose p99 stays under 250 ms with at least 90 %
# of the frames delivered (latest-wins skips the rest); a busy machine moves
# it, so the script reports the steps it measured.
echo "soak: finding the knee ($avatars avatars, $rate Hz, mode $mode)"
knee=0
for v in 1 2 5 10 25 50 100 200 400 800 1600; do
	read -r p50 p90 p99 got < <(run_load "$v" 8)
	echo "  $avatars x $v viewers: p50 $p50 p90 $p90 p99 $p99 ms, delivered $got"
	if $py -c "import sys; sys.exit(0 if $p99 < 250 and $got >= 0.9 else 1)" \
		2>/dev/null; then
		knee=$v
	else
		break
	fi
done
[ "$knee" -gt 0 ] || { echo "soak: no step met the latency bound"; exit 1; }
soak=$(( (knee * 7 + 5) / 10 ))
[ "$soak" -ge 1 ] || soak=1
echo "soak: knee $avatars x $knee viewers; soaking at $avatars x $soak (70 %) for $minutes min"

printf '%6s %9s %5s %8s %8s %8s %9s\n' minute rss_kB fds p50_ms p90_ms p99_ms delivered
first_rss=$(rss_kb) first_fds=$(fds)
rss_log=()
for m in $(seq 1 "$minutes"); do
	read -r p50 p90 p99 got < <(run_load "$soak" 58)
	r=$(rss_kb) f=$(fds)
	rss_log+=("$r")
	printf '%6d %9d %5d %8s %8s %8s %9s\n' "$m" "$r" "$f" "$p50" "$p90" "$p99" "$got"
done
last_fds=$(fds)
# growth: mean RSS of the last third against the first third of the rounds
$py - "$first_rss" "$first_fds" "$last_fds" "${rss_log[@]}" <<'PY'
import sys
rss0, fd0, fd1 = (int(x) for x in sys.argv[1:4])
r = [int(x) for x in sys.argv[4:]]
k = max(1, len(r) // 3)
a, b = sum(r[:k]) / k, sum(r[-k:]) / k
print(f"soak: RSS {rss0} kB before, first third {a:.0f} kB, last third "
      f"{b:.0f} kB ({(b - a) / a * 100:+.1f} %); fds {fd0} -> {fd1}")
PY
kill -TERM "$pid"
wait "$pid" && echo "soak: server exited cleanly" || echo "soak: server exit status $?"
pid=
