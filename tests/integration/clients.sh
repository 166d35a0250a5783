#!/usr/bin/env bash
# Integration tests of the omote network commands against the real
# omote-server on loopback (TAP): enrol -> stream -> view round trip,
# record/replay timing, reconnection after a server restart, omote load.
#   clients.sh OMOTE OMOTE-SERVER SOURCE-ROOT
set -u
omote=$1 server=$2 src=$3
scan=$src/core/data/demo/scan.exr
lm=$src/core/data/demo/landmarks.tsv
tmp=$(mktemp -d)
srv_pid=
. "$src/tests/integration/lib.sh"

cleanup() {
	[ -n "$srv_pid" ] && kill "$srv_pid" 2>/dev/null && wait "$srv_pid" 2>/dev/null
	jobs -p | xargs -r kill 2>/dev/null
	[ -n "${KEEP_TMP:-}" ] || rm -rf "$tmp"
}
trap cleanup EXIT

# start_server PORT STORE [ARGS...]: sets srv_pid, port, demo_token
start_server() {
	local out=$tmp/server.$RANDOM.out p=$1 st=$2
	shift 2
	# 7>&-: the fifo of the reconnection test must reach EOF when we close it
	"$server" --port "$p" --store "$st" "$@" >"$out" 2>"$out.err" 7>&- &
	srv_pid=$!
	port=$(server_port "$out")
	demo_token=$(sed -n 's|.*token=\([0-9a-f]*\).*|\1|p' "$out" | head -1)
	[ -n "$port" ]
}

stop_server() {
	kill "$srv_pid" 2>/dev/null
	wait "$srv_pid" 2>/dev/null
	srv_pid=
}

export OMOTE_ADMIN_TOKEN
OMOTE_ADMIN_TOKEN=$(od -An -tx1 -N16 /dev/urandom | tr -d ' \n')
store=$tmp/store
start_server 0 "$store"
ok $? "server starts" "$(cat "$tmp"/server.*.err 2>/dev/null | tail -5)"
url=ws://127.0.0.1:$port

# --- every command has --help
for c in enroll stream view record replay load; do
	"$omote" "$c" --help >"$tmp/help" 2>&1
	ok $? "omote $c --help" "$(cat "$tmp/help")"
done

# --- enrol
"$omote" enroll --url "$url" --avatar rt --scan "$scan" --landmarks "$lm" \
	>"$tmp/enrol" 2>"$tmp/enrol.err"
ok $? "enroll prints tokens" "$(cat "$tmp/enrol.err")"
pub=$(sed -n 's/^publish_token=//p' "$tmp/enrol")
view=$(sed -n 's/^view_token=//p' "$tmp/enrol")
[ ${#pub} -eq 32 ] && [ ${#view} -eq 32 ]
ok $? "publish and view tokens are 32 hex digits" "$(cat "$tmp/enrol")"

OMOTE_ADMIN_TOKEN=0123456789abcdef0123456789abcdef "$omote" enroll --url "$url" \
	--avatar rt2 --scan "$scan" --landmarks "$lm" >/dev/null 2>"$tmp/err"
[ $? -eq 1 ] && grep -q BAD_TOKEN "$tmp/err"
ok $? "enroll with a wrong admin token fails with BAD_TOKEN" "$(cat "$tmp/err")"
env -u OMOTE_ADMIN_TOKEN "$omote" enroll --url "$url" --avatar x --scan "$scan" \
	--landmarks "$lm" 2>"$tmp/err"
[ $? -eq 2 ] && grep -q 'never the command line' "$tmp/err"
ok $? "enroll without an admin token explains where it comes from" "$(cat "$tmp/err")"
echo "not an exr" >"$tmp/bad.exr"
"$omote" enroll --url "$url" --avatar x --scan "$tmp/bad.exr" --landmarks "$lm" \
	2>"$tmp/err"
[ $? -ne 0 ] && grep -q 'bad.exr' "$tmp/err"
ok $? "enroll refuses a broken scan before uploading" "$(cat "$tmp/err")"

# --- stream -> view round trip, each output mode
# view_streamed MODE NAME WEIGHTS [VIEW-ARGS]: a viewer saves 2 outputs in
# $tmp/NAME, the second one of WEIGHTS streamed once it is in; st and vst
# are the stream's and the viewer's exit statuses
view_streamed() {
	local mode=$1 name=$2 weights=$3 vpid
	shift 3
	"$omote" view --url "$url" --avatar rt --token "$view" --mode "$mode" "$@" \
		-o "$tmp/$name" --count 2 --timeout 30 >"$tmp/$name.out" \
		2>"$tmp/$name.err" &
	vpid=$!
	for _ in $(seq 100); do	# the key frame first: the viewer is in
		[ -s "$tmp/$name.out" ] && break
		sleep 0.1
	done
	"$omote" stream --url "$url" --avatar rt --token "$pub" \
		--weights "$weights" 2>"$tmp/stream.err"
	st=$?
	wait $vpid
	vst=$?
}
for mode in mesh frame basis coeffs; do
	view_streamed $mode view-$mode happiness=1,surprise=0.5
	ok $st "stream --weights ($mode)" "$(cat "$tmp/stream.err")"
	[ $vst -eq 0 ]
	ok $? "view --mode $mode saves 2 outputs" \
		"$(cat "$tmp/view-$mode.out" "$tmp/view-$mode.err")"
	last=$(tail -1 "$tmp/view-$mode.out")
	file=${last##* }
	seq=$(echo "$last" | sed -n 's/.* seq \([0-9]*\) .*/\1/p')
	[ -n "$seq" ] && [ "$seq" -ge 1 ] && [ -s "$file" ]
	ok $? "the $mode output of the streamed emotion was saved" "$last"
done
head -c4 "$(tail -1 "$tmp/view-frame.out" | awk '{print $NF}')" | od -An -tx1 | grep -q '76 2f 31 01'
ok $? "frame output is an OpenEXR file"
# COEFFS evaluates Psi alpha itself: its PLY of the same emotion holds the
# MESH stream's vertices within 0.01 mm (MESH quantises to 0.01 mm steps)
/usr/bin/python3 - "$(tail -1 "$tmp/view-mesh.out" | awk '{print $NF}')" \
	"$(tail -1 "$tmp/view-coeffs.out" | awk '{print $NF}')" >"$tmp/ply.out" 2>&1 <<'PY'
import sys, numpy as np
def verts(path):
    b = open(path, "rb").read()
    head, body = b.split(b"end_header\n", 1)
    n = int(head.split(b"element vertex ")[1].split()[0])
    return np.frombuffer(body[:n * 20], "<f4").reshape(n, 5)
m, c = verts(sys.argv[1]), verts(sys.argv[2])
e = np.abs(m[:, :3].astype(float) - c[:, :3]).max()
print(f"max {e:.5f} mm over {len(m)} vertices")
sys.exit(0 if m.shape == c.shape and e <= 0.01 and
         np.array_equal(m[:, 3:], c[:, 3:]) else 1)
PY
ok $? "view --mode coeffs writes MESH's mesh within 0.01 mm" "$(cat "$tmp/ply.out")"
# --png's front view draws the closed eyes FRAME opens (MeshInit.eyes): the
# light grey sclera (luma > 100, channels within 30; skin is redder) in a
# streamed surprise, none in the state before it (happiness 1, surprise 0.5:
# the lids do not rise), COEFFS as MESH
for mode in mesh coeffs; do
	view_streamed $mode eyes-$mode surprise=1 --png
done
/usr/bin/python3 - "$tmp/eyes-mesh" "$tmp/eyes-coeffs" >"$tmp/png.out" 2>&1 <<'PY'
import sys, os, zlib, numpy as np
def png(path):
    b = open(path, "rb").read()
    w, h = int.from_bytes(b[16:20], "big"), int.from_bytes(b[20:24], "big")
    data, i = b"", 8
    while i < len(b):
        n = int.from_bytes(b[i:i + 4], "big")
        if b[i + 4:i + 8] == b"IDAT":
            data += b[i + 8:i + 8 + n]
        i += 12 + n
    raw, out, prev = zlib.decompress(data), np.zeros((h, w * 3), int), np.zeros(w * 3, int)
    for y in range(h):
        f, row = raw[y * (w * 3 + 1)], np.frombuffer(raw, np.uint8, w * 3, y * (w * 3 + 1) + 1).astype(int)
        cur = row.copy()
        for x in range(w * 3):
            a = cur[x - 3] if x >= 3 else 0
            c = prev[x - 3] if x >= 3 else 0
            p = [0, a, prev[x], (a + prev[x]) // 2][f] if f < 4 else \
                min((a, prev[x], c), key=lambda q: abs(a + prev[x] - c - q))
            cur[x] = (row[x] + p) & 255
        out[y], prev = cur, cur
    return out.reshape(h, w, 3)
def sclera(img):
    l = img @ [0.2126, 0.7152, 0.0722]
    return int(((l > 100) & (img.max(2) - img.min(2) < 30)).sum())
pics = {d: sorted(f for f in os.listdir(d) if f.endswith(".png")) for d in sys.argv[1:]}
m0, m1 = (png(os.path.join(sys.argv[1], f)) for f in pics[sys.argv[1]])
c1 = png(os.path.join(sys.argv[2], pics[sys.argv[2]][-1]))
n0, n1, nc = sclera(m0), sclera(m1), sclera(c1)
print(f"sclera px: MESH before {n0}, in surprise {n1}, COEFFS {nc}")
sys.exit(0 if n0 < 5 and n1 > 30 and abs(nc - n1) <= 0.2 * n1 else 1)
PY
ok $? "view --png draws the eyes FRAME opens (MESH, COEFFS)" \
	"$(cat "$tmp/png.out" "$tmp"/eyes-*.out "$tmp"/eyes-*.err)"

"$omote" stream --url "$url" --avatar rt --token "$view" --weights happiness=1 \
	2>"$tmp/err"
[ $? -eq 1 ] && grep -q BAD_TOKEN "$tmp/err"
ok $? "publishing with the view token is refused" "$(cat "$tmp/err")"

# --- stream --stdin: good and bad lines
printf '%s\n' '{"happiness":0.5}' 'nonsense' '{"joy":1}' '{"surprise":1,"t":0.1}' |
	"$omote" stream --url "$url" --avatar rt --token "$pub" --stdin --log-sends \
	>"$tmp/s.out" 2>"$tmp/s.err"
st=$?
[ $st -eq 0 ] && [ "$(grep -c '^sent seq' "$tmp/s.out")" -eq 2 ] &&
	grep -q 'stdin:2: not JSON' "$tmp/s.err" && grep -q 'stdin:3: unknown key "joy"' "$tmp/s.err"
ok $? "stream --stdin skips bad lines with their numbers" "$(cat "$tmp/s.out" "$tmp/s.err")"
printf '%s\n' '{"happiness":0.5}' '{"happiness":5}' '{"surprise":1}' |
	"$omote" stream --url "$url" --avatar rt --token "$pub" --stdin --strict --log-sends \
	>"$tmp/s.out" 2>"$tmp/s.err"
[ $? -eq 1 ] && grep -q 'stdin:2: happiness: 5 is outside' "$tmp/s.err" &&
	! grep -q 'line 3' "$tmp/s.out"
ok $? "stream --strict stops at a bad line" "$(cat "$tmp/s.out" "$tmp/s.err")"

# --- how a session ends: --timeout, Ctrl-C, a refused or silent server
"$omote" view --url "$url" --avatar rt --token "$view" --mode basis -o "$tmp/to" \
	--count 1000 --timeout 1.5 >"$tmp/to.out" 2>"$tmp/to.err"
[ $? -eq 1 ] && grep -q 'timed out after [0-9]* of 1000 outputs' "$tmp/to.err"
ok $? "view --timeout ends with status 1 and says how far it got" "$(cat "$tmp/to.err")"
"$omote" view --url "$url" --avatar rt --token "$view" --mode basis -o "$tmp/int" \
	>"$tmp/int.out" 2>"$tmp/int.err" &
vpid=$!
for _ in $(seq 300); do grep -q '^saved' "$tmp/int.out" 2>/dev/null && break; sleep 0.1; done
kill -INT $vpid
wait $vpid
[ $? -eq 0 ] && grep -q '^saved' "$tmp/int.out" && [ ! -s "$tmp/int.err" ]
ok $? "view stops quietly with status 0 on SIGINT" "$(cat "$tmp/int.out" "$tmp/int.err")"
mkfifo "$tmp/ififo"
"$omote" stream --url "$url" --avatar rt --token "$pub" --stdin --log-sends \
	<"$tmp/ififo" >"$tmp/is.out" 2>"$tmp/is.err" &
spid=$!
exec 8>"$tmp/ififo"
echo '{"sadness":0.2}' >&8
for _ in $(seq 300); do grep -q 'line 1' "$tmp/is.out" 2>/dev/null && break; sleep 0.1; done
kill -INT $spid
wait $spid
st=$?
exec 8>&-
[ $st -eq 1 ] && grep -q 'line 1' "$tmp/is.out" && [ ! -s "$tmp/is.err" ]
ok $? "stream --stdin stops with status 1 on SIGINT" "$(cat "$tmp/is.out" "$tmp/is.err")"
# port 1: nothing listens there, the connection is refused
"$omote" enroll --url ws://127.0.0.1:1 --avatar x --scan "$scan" --landmarks "$lm" \
	>/dev/null 2>"$tmp/err"
[ $? -eq 1 ] && [ "$(wc -l <"$tmp/err")" -eq 1 ] && ! grep -q reconnecting "$tmp/err"
ok $? "enroll to a refused port fails at once with one message" "$(cat "$tmp/err")"
"$omote" view --url ws://127.0.0.1:1 --avatar rt --token "$view" -o "$tmp/nr" \
	--no-reconnect >/dev/null 2>"$tmp/err"
[ $? -eq 1 ] && [ "$(wc -l <"$tmp/err")" -eq 1 ] && ! grep -q reconnecting "$tmp/err"
ok $? "view --no-reconnect to a refused port fails with one message" "$(cat "$tmp/err")"
"$omote" view --url ws://127.0.0.1:1 --avatar rt --token "$view" -o "$tmp/nr" \
	--timeout 1 >/dev/null 2>"$tmp/err"
[ $? -eq 1 ] && grep -q '; reconnecting$' "$tmp/err" &&
	[ "$(tail -1 "$tmp/err")" = "omote view: timed out after 0 of 0 outputs" ]
ok $? "view to a refused port retries until its --timeout" "$(cat "$tmp/err")"
# a server that takes the TCP connection and never answers; it prints its
# port, then a line per connection
exec 8> >(exec /usr/bin/python3 -c '
import socket, sys, threading
s = socket.socket(); s.bind(("127.0.0.1", 0)); s.listen(8)
print(s.getsockname()[1], flush=True)
conns = []
def serve():
    while True:
        conns.append(s.accept()); print("accepted", flush=True)
threading.Thread(target=serve, daemon=True).start()
sys.stdin.read()' >"$tmp/silent.port")
for _ in $(seq 50); do [ -s "$tmp/silent.port" ] && break; sleep 0.1; done
"$omote" enroll --url "ws://127.0.0.1:$(head -1 "$tmp/silent.port")" --avatar x \
	--scan "$scan" --landmarks "$lm" --timeout 1 >/dev/null 2>"$tmp/err"
[ $? -eq 1 ] && [ "$(cat "$tmp/err")" = "omote enroll: no answer from the server in time" ]
ok $? "enroll --timeout gives up on a silent server" "$(cat "$tmp/err")"
"$omote" enroll --url "ws://127.0.0.1:$(head -1 "$tmp/silent.port")" --avatar x \
	--scan "$scan" --landmarks "$lm" --timeout 20 >/dev/null 2>"$tmp/err" &
epid=$!
# connected: its handler is in place (a background job starts with SIGINT
# ignored, and the handler comes just before the connection)
for _ in $(seq 300); do
	[ "$(grep -c accepted "$tmp/silent.port")" -ge 2 ] && break
	sleep 0.1
done
kill -INT $epid
wait $epid
rc=$?
exec 8>&-	# the silent server exits when its stdin closes
[ $rc -eq 1 ] && [ ! -s "$tmp/err" ]
ok $? "enroll stops quietly with status 1 on SIGINT" "$(cat "$tmp/err")"

# --- record / replay timing. No timed assertion: a busy host may run
# either late by any amount. Record: each line is written only once the one
# before is in the file, so that its stamp's distance from the first lies
# between bounds this script sees (written .. seen in the file), which a
# slow host only widens; a wrong unit or a doubled gap falls outside.
# Replay: no line is sent before its time (no load can cause that), in
# order, ending with the last, and the server counts every one; how late
# each was is printed, not checked.
/usr/bin/python3 - "$omote" "$tmp/rec.jsonl" >"$tmp/rec.check" 2>&1 <<'PY'
import json, os, subprocess, sys, time
plan = [0.0, 0.15, 0.2, 0.45, 0.5, 0.8]
out = sys.argv[2]
p = subprocess.Popen([sys.argv[1], 'record', '-o', out], stdin=subprocess.PIPE)
def lines():
    try:
        return open(out).read().count('\n')
    except FileNotFoundError:
        return 0
def seen(n):	# the state: n lines are in the file (a generous bound)
    end = time.monotonic() + 60
    while lines() < n and time.monotonic() < end:
        time.sleep(0.002)
    return time.monotonic()
# two warm-up lines first: the first line a process parses is slow
for i in range(2):
    p.stdin.write(b'{"anger":0.1}\n'); p.stdin.flush()
    seen(i + 1)
t0 = time.monotonic() + 0.05
wrote, saw = [], []
for i, t in enumerate(plan):
    time.sleep(max(0, t0 + t - time.monotonic()))
    wrote.append(time.monotonic())
    p.stdin.write(b'{"happiness":%.2f}\n' % (i / 5)); p.stdin.flush()
    saw.append(seen(3 + i))
p.stdin.close(); p.wait()
ts = [json.loads(l)['t'] for l in open(out)][2:]
slack = 0.002	# the stamps' rounding
bad = [i for i in range(1, len(plan)) if not
       (wrote[i] - saw[0] - slack <= ts[i] - ts[0] <= saw[i] - wrote[0] + slack)]
err = [round((ts[i] - ts[0]) - (wrote[i] - wrote[0]), 4) for i in range(len(ts))]
print('recorded', ts, 'error against the writes (figures)', err, 'out of bounds', bad)
sys.exit(0 if p.returncode == 0 and len(ts) == len(plan) and not bad else 1)
PY
ok $? "record stamps lines between when they were written and seen" "$(cat "$tmp/rec.check")"
sed 's/^/# /' "$tmp/rec.check"	# the figures
emotions() {
	/usr/bin/python3 -c 'import sys, urllib.request
for l in urllib.request.urlopen(sys.argv[1] + "/metrics", timeout=10).read().decode().splitlines():
    if l.startswith("omote_emotions_total "): print(int(float(l.split()[1])))' \
		"http://127.0.0.1:$port"
}
e0=$(emotions)
"$omote" replay "$tmp/rec.jsonl" --url "$url" --avatar rt --token "$pub" --log-sends \
	>"$tmp/replay.out" 2>"$tmp/replay.err"
ok $? "replay publishes the recording" "$(cat "$tmp/replay.err")"
e1=$(emotions)
/usr/bin/python3 - "$tmp/rec.jsonl" "$tmp/replay.out" "$e0" "$e1" >"$tmp/rep.check" 2>&1 <<'PY'
import json, sys
ts = [json.loads(l)['t'] for l in open(sys.argv[1])]
sent = [l.split() for l in open(sys.argv[2]) if l.startswith('sent')]
seq = [int(f[2]) for f in sent]
line = [int(f[4]) for f in sent]
at = [float(f[6]) for f in sent]
late = [round(a - ts[l - 1], 4) for a, l in zip(at, line)]
counted = int(sys.argv[4]) - int(sys.argv[3])
print('recorded', ts, 'sent lines', line, 'at', at, 'late by (figures)', late,
      'server counted', counted)
good = (sent and line[-1] == len(ts) and
        all(a < b for a, b in zip(seq, seq[1:])) and
        all(a < b for a, b in zip(line, line[1:])) and
        min(late) > -0.001 and counted == len(sent))
sys.exit(0 if good else 1)
PY
ok $? "replay sends in order, none before its time, through the last; the server counts each" "$(cat "$tmp/rep.check")"
sed 's/^/# /' "$tmp/rep.check"

# --- omote load (basis: the server's cheapest output, so that an
# unoptimised sanitizer build of the server still keeps up)
"$omote" load --url "$url" --avatars 1 --viewers 2 --mode basis --rate 10 --duration 2 \
	--ramp 0.5 --enroll "$scan" --landmarks "$lm" --json "$tmp/load.json" \
	--server-pid "$srv_pid" >"$tmp/load.out" 2>"$tmp/load.err"
ok $? "load with 1 enrolled avatar x 2 viewers" "$(cat "$tmp/load.out" "$tmp/load.err")"
/usr/bin/python3 - "$tmp/load.json" >"$tmp/load.check" 2>&1 <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
print(json.dumps(r))
good = (r['connections']['made'] == 3 and r['connections']['failed'] == 0 and
        r['emotions_sent'] > 10 and r['frames_received'] > 0 and
        r['latency_ms']['count'] > 0 and 0 < r['latency_ms']['p50'] <= r['latency_ms']['p99'] <=
        r['latency_ms']['max'] and r['errors'] == {} and r['bytes_per_s']['received'] > 0 and
        r['passed'])
# BasisWeights are tens of bytes; the set-up (Welcome + MeshInit) megabytes
cost = (0 < r['bytes_per_output'] < 200 and r['viewers_set_up'] == 2 and
        r['setup_bytes_per_viewer'] > 100000 and r['server_cpu_s'] >= 0 and
        r['client_cpu_s'] >= 0 and not r['deflate_offered'])
rss = r.get('server_rss_kb', {})
rss_ok = (rss.get('min', 0) > 1000 and rss['min'] <= rss['first'] <= rss['max'] and
          len(rss['samples']) >= 1 and 0 <= rss['max_deviation'] < 1)
print('cost', cost, 'rss', rss_ok)
sys.exit(0 if good and cost and rss_ok else 1)
PY
ok $? "load report is sane (frames > 0, latency > 0, bytes per output and set-up, server RSS and CPU)" "$(cat "$tmp/load.check")"
# --spread: publisher k of 3 starts k/3 of the 100 ms period after the
# first (timers never fire early: a lower bound only); by default together
"$omote" load --url "$url" --avatars 3 --viewers 1 --mode basis --rate 10 --duration 1 \
	--ramp 0.3 --enroll "$scan" --landmarks "$lm" --prefix spread- --spread \
	--json "$tmp/spread.json" >"$tmp/load.out" 2>"$tmp/load.err" &&
	/usr/bin/python3 - "$tmp/spread.json" "$tmp/load.json" >"$tmp/load.check" 2>&1 <<'PY'
import json, sys
r, together = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
s = r['publisher_start_ms']
print(s, r['spread'], together['spread'], together['publisher_start_ms'])
sys.exit(0 if r['spread'] and not together['spread'] and len(s) == 3 and
         s[0] == 0 and s[0] < s[1] < s[2] and s[1] >= 33.0 and s[2] >= 66.0 and
         together['publisher_start_ms'] == [0] and r['passed'] else 1)
PY
ok $? "load --spread starts publisher k of 3 k/3 of a period after the first" "$(cat "$tmp/load.out" "$tmp/load.err" "$tmp/load.check")"
echo "demo $demo_token" >"$tmp/tokens"
"$omote" load --url "$url" --avatars 1 --viewers 1 --mode basis --rate 20 --duration 1 \
	--ramp 0.2 --tokens "$tmp/tokens" --max-p99-ms 0.001 >"$tmp/load.out" 2>&1
[ $? -eq 1 ] && grep -q 'FAIL: p99' "$tmp/load.out"
ok $? "load --max-p99-ms 0.001 fails" "$(cat "$tmp/load.out")"
# COEFFS outputs are measured from their wire bytes (load_wire.c: seq and
# client time read without unpacking), one in 1,024 (the first included)
# unpacked whole as a check (a bad one counts as UNDECODABLE); the avatar
# has the default model's 100 points (core/model.h), 12 B a point and 40 of
# the rest: 1,240 B
"$omote" load --url "$url" --avatars 1 --viewers 2 --mode coeffs --rate 20 --duration 1 \
	--ramp 0.2 --tokens "$tmp/tokens" --json "$tmp/coeffs.json" >"$tmp/load.out" 2>&1 &&
	/usr/bin/python3 - "$tmp/coeffs.json" >"$tmp/load.check" 2>&1 <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
lat = r['latency_ms']
print(lat, r['bytes_per_output'], r['frames_received'], r['frames_stale'], r['errors'],
      r['outputs_decoded'])
sys.exit(0 if lat['count'] > 10 and 0 < lat['p50'] <= lat['max'] and
         1200 < r['bytes_per_output'] < 1300 and r['errors'] == {} and
         r['outputs_decoded'] >= 1 and
         r['viewers_set_up'] == 2 and r['passed'] else 1)
PY
ok $? "load --mode coeffs measures COEFFS outputs (seq and time from the wire)" "$(cat "$tmp/load.out" "$tmp/load.check")"
# both receive paths measure the same outputs: io_uring's multishot
# receives (the default, once a viewer has its MeshInit) and epoll's
for recv in uring plain; do
	"$omote" load --url "$url" --avatars 1 --viewers 2 --mode coeffs --rate 20 \
		--duration 1 --ramp 0.2 --tokens "$tmp/tokens" --recv $recv \
		--json "$tmp/recv.json" >"$tmp/load.out" 2>&1 &&
		/usr/bin/python3 - "$tmp/recv.json" $recv >"$tmp/load.check" 2>&1 <<'PY'
import json, sys
r, recv = json.load(open(sys.argv[1])), sys.argv[2]
u = r.get('uring')
print(r['recv'], u, r['latency_ms'], r['errors'])
sys.exit(0 if r['recv'] == recv and r['latency_ms']['count'] > 10 and
         r['errors'] == {} and r['connections']['failed'] == 0 and
         (recv == 'plain' or (u['viewers'] == 2 and u['cqes'] > 10)) else 1)
PY
	ok $? "load --recv $recv receives every viewer's outputs" "$(cat "$tmp/load.out" "$tmp/load.check")"
done
# the publishers' sends: due together (not --spread), 3 emotions a tick
# go in one io_uring submission (--send batch, the default), or a send()
# each; the outputs are the same
for send in batch plain; do
	"$omote" load --url "$url" --avatars 3 --viewers 1 --mode coeffs --rate 20 \
		--duration 1 --ramp 0.3 --enroll "$scan" --landmarks "$lm" \
		--prefix send- --send $send --json "$tmp/send.json" \
		>"$tmp/load.out" 2>&1 &&
		/usr/bin/python3 - "$tmp/send.json" $send >"$tmp/load.check" 2>&1 <<'PY'
import json, sys
r, send = json.load(open(sys.argv[1])), sys.argv[2]
b = r['send']
print(b, r['emotions_sent'], r['latency_ms'], r['errors'])
ok = (r['latency_ms']['count'] > 10 and r['errors'] == {} and
      r['connections']['failed'] == 0 and r['emotions_sent'] > 10)
if send == 'batch':
    ok = ok and (b['sends'] > 10 and b['enters'] < b['sends'] and
                 b['short'] == 0 and b['failed'] == 0)
else:
    ok = ok and b == 'plain'
sys.exit(0 if ok else 1)
PY
	ok $? "load --send $send: every publisher's emotions sent and shown" "$(cat "$tmp/load.out" "$tmp/load.check")"
done
"$omote" load --url "$url" --avatars 1 --viewers 1 --mode coeffs --rate 1 \
	--duration 1 --tokens "$tmp/tokens" --send uring >/dev/null 2>"$tmp/err"
[ $? -eq 2 ] && grep -q -- '--send uring: batch or plain' "$tmp/err"
ok $? "load --send rejects a path it does not know, naming it" "$(cat "$tmp/err")"
"$omote" load --url "$url" --avatars 1 --viewers 1 --mode coeffs --rate 1 \
	--duration 1 --tokens "$tmp/tokens" --recv epoll >/dev/null 2>"$tmp/err"
[ $? -eq 2 ] && grep -q -- '--recv epoll: auto, uring or plain' "$tmp/err"
ok $? "load --recv rejects a path it does not know, naming it" "$(cat "$tmp/err")"
"$omote" load --url ws://192.0.2.1:80 --avatars 1 --viewers 1 --mode mesh --rate 1 \
	--duration 1 --tokens "$tmp/tokens" >/dev/null 2>"$tmp/err"
[ $? -eq 2 ] && grep -q 'not a loopback address' "$tmp/err"
ok $? "load refuses a non-loopback target" "$(cat "$tmp/err")"
"$omote" load --url "$url" --avatars 1 --viewers 1 --mode basis --rate 1 \
	--duration 1 --tokens "$tmp/tokens" --server-pid 999999999 >/dev/null 2>"$tmp/err"
[ $? -eq 2 ] && grep -q -- '--server-pid 999999999: no such process' "$tmp/err"
ok $? "load refuses a --server-pid that is not running" "$(cat "$tmp/err")"
# the handshake's Sec-WebSocket-Accept is checked (omote load frames
# WebSocket itself): a server answering with the wrong one gets no session
exec 7> >(exec /usr/bin/python3 "$src/tests/integration/wrong_accept.py" >"$tmp/wrong.port")
for _ in $(seq 50); do [ -s "$tmp/wrong.port" ] && break; sleep 0.1; done
"$omote" load --url "ws://127.0.0.1:$(head -1 "$tmp/wrong.port")" --avatars 1 --viewers 1 \
	--mode basis --rate 5 --duration 0.5 --ramp 0 --tokens "$tmp/tokens" >"$tmp/load.out" 2>"$tmp/err"
rc=$?
exec 7>&-	# the fake server exits when its stdin closes
[ $rc -eq 1 ] && grep -q 'connections: 0 made, 2 failed' "$tmp/load.out" &&
	[ "$(grep -c 'handshake: Sec-WebSocket-Accept missing or not the key' "$tmp/err")" -eq 2 ]
ok $? "load refuses a handshake whose Sec-WebSocket-Accept is not the key's" "$(cat "$tmp/load.out" "$tmp/err")"
# permessage-deflate goes through lws's framing: offered, declined by a
# server without --deflate, and the run still measures
"$omote" load --url "$url" --avatars 1 --viewers 1 --mode basis --rate 20 --duration 1 \
	--ramp 0.2 --tokens "$tmp/tokens" --deflate --json "$tmp/deflate.json" \
	>"$tmp/load.out" 2>&1 &&
	/usr/bin/python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); sys.exit(0 if r["deflate_offered"] and r["latency_ms"]["count"] > 0 else 1)' "$tmp/deflate.json"
ok $? "load --deflate runs through libwebsockets' framing" "$(cat "$tmp/load.out")"
# the server pings viewers idle for --idle-timeout and drops them a timeout
# later without a pong: load's own framing must answer pings, each of the
# ~5 a viewer gets in its 5.7 s. An output read with its ping before the
# pong went out used to empty the pong (lws drops an empty one): 1 run in
# 4-17 failed here, more often on a busy machine (wsclient_raw.c)
"$server" --port 0 --store "$tmp/idle-store" --no-demo --idle-timeout 1 \
	>"$tmp/idle.out" 2>&1 7>&- &
idle_pid=$!
idle_port=$(server_port "$tmp/idle.out")
"$omote" load --url "ws://127.0.0.1:$idle_port" --avatars 1 --viewers 2 --mode basis \
	--rate 2 --duration 4 --ramp 0.2 --enroll "$scan" --landmarks "$lm" \
	>"$tmp/load.out" 2>&1
grep -q 'connections: 3 made, 0 failed' "$tmp/load.out"
ok $? "load answers the server's pings (idle timeout 1 s, 4 s run)" "$(cat "$tmp/load.out")"
kill "$idle_pid"; wait "$idle_pid" 2>/dev/null

# --- reconnection after the server restarts (same port, same store)
# --count 4: at most 2 outputs (the state on joining, line 1) arrive before
# the restart, so at least 2 must come after it.
"$omote" view --url "$url" --avatar rt --token "$view" --mode basis -o "$tmp/rc" \
	--count 4 --timeout 300 >"$tmp/rc.out" 2>"$tmp/rc.err" &
vpid=$!
mkfifo "$tmp/fifo"
"$omote" stream --url "$url" --avatar rt --token "$pub" --stdin --log-sends \
	<"$tmp/fifo" >"$tmp/rs.out" 2>"$tmp/rs.err" &
spid=$!
exec 7>"$tmp/fifo"
trap '' PIPE	# a stream that died must fail a check, not kill the script
echo '{"sadness":0.5}' >&7
# the viewer must have its first output before the restart: else, on a slow
# machine, its first connection is what the restart breaks and its later
# one is no reconnection
for _ in $(seq 300); do
	grep -q 'line 1' "$tmp/rs.out" 2>/dev/null && grep -q '^saved' "$tmp/rc.out" 2>/dev/null &&
		break
	sleep 0.1
done
stop_server
start_server "$port" "$store" --no-demo	# less to precompute again
ok $? "server restarts on port $port"
# both say so once they are back (the stream then resends line 1)
for _ in $(seq 1800); do
	grep -q reconnected "$tmp/rs.err" && grep -q reconnected "$tmp/rc.err" && break
	sleep 0.1
done
# each line once the viewer has saved an output since the last one (its
# first on the new connection comes with MeshInit, megabytes): no line is
# published while it is not there to see it; it stops at its --count
saved() { grep -c '^saved' "$tmp/rc.out"; }
k=$(saved)
for w in 1.5 1.0 0.5; do
	for _ in $(seq 600); do
		[ "$(saved)" -gt "$k" ] || ! kill -0 $vpid 2>/dev/null && break
		sleep 0.1
	done
	k=$(saved)
	echo "{\"sadness\":$w}" >&7
done
exec 7>&-
wait $spid
st=$?
[ $st -eq 0 ] && grep -q 'reconnected' "$tmp/rs.err" && grep -q 'line 4' "$tmp/rs.out"
ok $? "stream reconnects after the restart and publishes" "$(cat "$tmp/rs.out" "$tmp/rs.err")"
wait $vpid
st=$?
[ $st -eq 0 ] && grep -q 'reconnected' "$tmp/rc.err"
ok $? "view reconnects after the restart and keeps saving" "$(cat "$tmp/rc.out" "$tmp/rc.err")"

stop_server
echo "1..$n"
[ $failed -eq 0 ]
