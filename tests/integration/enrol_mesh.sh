#!/usr/bin/env bash
# Enrolment from a mesh against the real omote-server on loopback (TAP;
# issue 21): held-out ICT heads without eyeballs, with the lips apart
# (tests/enrol/heads.py), as OBJ, glb and PLY, each enrolled with
# `omote enroll --mesh` (landmarks proposed, preview written) and streamed
# to a FRAME viewer; the demo's glb with its texture; --landmarks
# overriding the proposal; scans of 256 x 225 and 1024 x 1024 enrolled with
# the server's default flags.
#   enrol_mesh.sh OMOTE OMOTE-SERVER SOURCE-ROOT
set -u
omote=$1 server=$2 src=$3
tmp=$(mktemp -d)
srv_pid=
. "$src/tests/integration/lib.sh"

cleanup() {
	[ -n "$srv_pid" ] && kill "$srv_pid" 2>/dev/null && wait "$srv_pid" 2>/dev/null
	[ -n "${KEEP_TMP:-}" ] || rm -rf "$tmp"
}
trap cleanup EXIT

export OMOTE_ADMIN_TOKEN
OMOTE_ADMIN_TOKEN=$(od -An -tx1 -N16 /dev/urandom | tr -d ' \n')
"$server" --port 0 --store "$tmp/store" --no-demo >"$tmp/server.out" \
	2>"$tmp/server.err" &
srv_pid=$!
port=$(server_port "$tmp/server.out")
[ -n "$port" ]
ok $? "server starts" "$(tail -5 "$tmp/server.err")"
url=ws://127.0.0.1:$port

/usr/bin/python3 "$src/tests/enrol/heads.py" "$tmp/heads" --first 4 --people 1 \
	--formats obj,ply,glb >/dev/null
ok $? "heads.py writes a held-out ICT head as OBJ, PLY and glb"

# stream_to_frame AVATAR ENROL-OUTPUT [MODE]: one viewer (FRAME unless
# MODE), one emotion, the viewer's last output saved
stream_to_frame() {
	local av=$1 out=$2 mode=${3:-frame} pub view vpid last file
	pub=$(sed -n 's/^publish_token=//p' "$out")
	view=$(sed -n 's/^view_token=//p' "$out")
	"$omote" view --url "$url" --avatar "$av" --token "$view" --mode "$mode" \
		-o "$tmp/view-$av" --count 2 --timeout 30 >"$tmp/view-$av.out" \
		2>"$tmp/view-$av.err" &
	vpid=$!
	for _ in $(seq 100); do
		[ -s "$tmp/view-$av.out" ] && break
		sleep 0.1
	done
	"$omote" stream --url "$url" --avatar "$av" --token "$pub" \
		--weights surprise=1 2>"$tmp/stream-$av.err" || return 1
	wait $vpid || return 1
	last=$(tail -1 "$tmp/view-$av.out")
	file=${last##* }
	[ -s "$file" ] || return 1
	[ "$mode" != frame ] || head -c4 "$file" | od -An -tx1 | grep -q '76 2f 31 01'
}

for fmt in obj glb ply; do
	"$omote" enroll --url "$url" --avatar "ict-$fmt" \
		--mesh "$tmp/heads/p4/head.$fmt" --preview "$tmp/preview-$fmt.png" \
		--landmarks-out "$tmp/lm-$fmt.tsv" >"$tmp/enrol-$fmt" \
		2>"$tmp/enrol-$fmt.err"
	ok $? "enroll --mesh head.$fmt (eye holes, lips apart) prints tokens" \
		"$(cat "$tmp/enrol-$fmt.err")"
	grep -q 'holes filled' "$tmp/enrol-$fmt.err" &&
		grep -q 'landmarks proposed' "$tmp/enrol-$fmt.err"
	ok $? "... its holes were filled and its landmarks proposed" \
		"$(cat "$tmp/enrol-$fmt.err")"
	[ "$(grep -c '^[0-9]' "$tmp/lm-$fmt.tsv")" -eq 11 ] &&
		head -c8 "$tmp/preview-$fmt.png" | od -An -tx1 | grep -q '89 50 4e 47'
	ok $? "... 11 points kept, a PNG preview written" "$(cat "$tmp/lm-$fmt.tsv")"
	stream_to_frame "ict-$fmt" "$tmp/enrol-$fmt"
	ok $? "... a streamed emotion reaches a FRAME viewer" \
		"$(cat "$tmp/view-ict-$fmt.err" "$tmp/stream-ict-$fmt.err" 2>/dev/null)"
done

lps=$src/core/data/third_party/leeperrysmith
"$omote" enroll --url "$url" --avatar lps --mesh "$lps/LeePerrySmith.glb" \
	--texture "$lps/Map-COL.jpg" --flip-v >"$tmp/enrol-lps" 2>"$tmp/enrol-lps.err"
ok $? "enroll --mesh LeePerrySmith.glb --texture (no units: set by the face)" \
	"$(cat "$tmp/enrol-lps.err")"
grep -q 'mm per unit instead' "$tmp/enrol-lps.err"
ok $? "... its unit was corrected by the face model's size" "$(cat "$tmp/enrol-lps.err")"
stream_to_frame lps "$tmp/enrol-lps"
ok $? "... and it streams"

# --landmarks overrides the proposal: the demo's own points on the demo cast
"$omote" enroll --url "$url" --avatar lps-hand --mesh "$lps/LeePerrySmith.glb" \
	--texture "$lps/Map-COL.jpg" --flip-v --axis=-0.0868,0.3015 --yaw 0 \
	--units 48 --landmarks "$src/core/data/demo/landmarks.tsv" \
	--landmarks-out "$tmp/lm-hand.tsv" >"$tmp/enrol-hand" 2>"$tmp/enrol-hand.err"
[ $? -eq 0 ] && ! grep -q 'landmarks proposed' "$tmp/enrol-hand.err" &&
	cmp -s "$tmp/lm-hand.tsv" "$src/core/data/demo/landmarks.tsv"
ok $? "enroll --mesh --landmarks uses the given points" "$(cat "$tmp/enrol-hand.err")"

# a mesh that is not a head is refused before anything is uploaded
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n' >"$tmp/bad.obj"
"$omote" enroll --url "$url" --avatar bad --mesh "$tmp/bad.obj" 2>"$tmp/bad.err"
[ $? -eq 1 ] && grep -q 'bad.obj:4: vertex index out of range' "$tmp/bad.err"
ok $? "enroll --mesh refuses a bad mesh with its line" "$(cat "$tmp/bad.err")"

# any reasonable scan size with the default flags
for size in 256x225 1024x1024; do
	"$omote" import "$lps/LeePerrySmith.glb" --texture "$lps/Map-COL.jpg" \
		--flip-v --axis=-0.0868,0.3015 --yaw 0 --units 48 \
		--cols "${size%x*}" --rows "${size#*x}" \
		--landmarks-in "$src/core/data/gen/lps-landmarks-3d.tsv" \
		--landmarks-out "$tmp/lm-$size.tsv" -o "$tmp/scan-$size.exr" >/dev/null
	"$omote" enroll --url "$url" --avatar "s$size" --scan "$tmp/scan-$size.exr" \
		--landmarks "$tmp/lm-$size.tsv" >"$tmp/enrol-$size" 2>"$tmp/enrol-$size.err"
	ok $? "a $size scan enrols with the server's defaults" "$(cat "$tmp/enrol-$size.err")"
	# (MESH: the view mesh is what the budget is about; a FRAME of a
	# megapixel scan takes its own full-grid warp, minutes under ASan)
	stream_to_frame "s$size" "$tmp/enrol-$size" mesh
	ok $? "... and streams its view mesh" \
		"$(cat "$tmp/view-s$size.err" "$tmp/stream-s$size.err" 2>/dev/null)"
done

echo "1..$n"
[ "$failed" -eq 0 ]
