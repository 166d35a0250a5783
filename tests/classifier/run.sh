#!/usr/bin/env bash
# Renders every expression of every built-in avatar (avatars.tsv) at one
# intensity from the front and +-20 degrees of yaw with the project's own
# renderer, then judges them with open-source expression classifiers in
# Debian's chromium (classify.mjs) and prints the table. Writes OUT/
# renders/*.png, renders.tsv, results.json, table.md and sheet.png.
#   run.sh [--model M.tsv] [--intensity X] [--out DIR] [--omote EXE]
#          [--avatars A.tsv] [--yaw DEG] [--no-human] [--expect E.tsv]
#          [--expressions LIST]
# --model      expression model (default: omote synth's default model)
# --intensity  weight of each expression (default 1.0)
# --out        output folder (default: a new one under /tmp, kept)
# --omote      the omote command (default: build/clients/omote here)
# --yaw        the side views' yaw (default 20: views -20, 0, +20)
# --avatars    the avatars (default avatars.tsv here: name, scan, landmarks)
# --no-human   face-api alone (about half the time)
# --expressions  comma-separated expressions to judge (default all six:
#              anger,disgust,fear,happiness,sadness,surprise); neutral is
#              always rendered (it frames the views and is human's base)
# --expect     TAP test instead of the table: each line of E.tsv (see
#              expected.tsv) must be recognised; the table is '#' comments
set -u
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
model= intensity=1.0 out= omote=$src/build/clients/omote avatars=$here/avatars.tsv
yaw=20 expect= human=
all_expressions="anger disgust fear happiness sadness surprise"
expressions=$all_expressions
usage() { sed -n '2,23s/^# \{0,1\}//p' "$0" >&2; exit 2; }
while [ $# -gt 0 ]; do
	case $1 in
	--model) model=${2:?--model needs a file}; shift 2 ;;
	--intensity) intensity=${2:?--intensity needs a number}; shift 2 ;;
	--out) out=${2:?--out needs a folder}; shift 2 ;;
	--omote) omote=${2:?--omote needs a program}; shift 2 ;;
	--avatars) avatars=${2:?--avatars needs a file}; shift 2 ;;
	--yaw) yaw=${2:?--yaw needs degrees}; shift 2 ;;
	--no-human) human=--no-human; shift ;;
	--expect) expect=${2:?--expect needs a file}; shift 2 ;;
	--expressions) expressions=$(echo "${2:?--expressions needs a list}" | tr , ' '); shift 2 ;;
	-h|--help) usage ;;
	*) echo "run.sh: unknown option '$1'" >&2; usage ;;
	esac
done
fail() {	# fail MESSAGE: a TAP bail-out under --expect, else an error
	if [ -n "$expect" ]; then echo "Bail out! $1"; else echo "run.sh: $1" >&2; fi
	exit 1
}
skip() {	# skip MESSAGE: the test cannot run on this machine
	if [ -n "$expect" ]; then echo "1..0 # SKIP $1"; exit 0; fi
	echo "run.sh: $1" >&2; exit 1
}
[[ $intensity =~ ^-?[0-9]+(\.[0-9]+)?$ ]] || fail "--intensity '$intensity' is not a number"
[[ $yaw =~ ^[0-9]+(\.[0-9]+)?$ ]] || fail "--yaw '$yaw' is not a number of degrees"
[ -x "$omote" ] || fail "no omote program at $omote (build first, or give --omote)"
[ -z "$model" ] || [ -r "$model" ] || fail "cannot read the model $model"
[ -r "$avatars" ] || fail "cannot read the avatar list $avatars"
[ -z "$expect" ] || [ -r "$expect" ] || fail "cannot read the expectations $expect"
[ -n "$expressions" ] || fail "--expressions: no expression given"
for e in $expressions; do
	case " $all_expressions " in *" $e "*) ;;
	*) fail "--expressions: unknown expression '$e' (one of: $all_expressions)" ;; esac
done
command -v node >/dev/null && [ -x /usr/bin/chromium ] ||
	skip "node or /usr/bin/chromium missing (deploy/setup.sh installs them)"
if [ ! -d "$here/node_modules/@vladmandic/face-api" ] ||
   [ ! -d "$here/node_modules/@vladmandic/human" ] ||
   [ ! -d "$here/node_modules/playwright-core" ]; then
	(cd "$here" && npm ci --no-audit --no-fund --prefer-offline >/dev/null 2>&1) ||
		skip "npm ci failed in tests/classifier (offline before the first install?)"
fi
[ -n "$out" ] || out=$(mktemp -d /tmp/omote-classifier.XXXXXX)
mkdir -p "$out/renders" || fail "cannot make $out/renders"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

: >"$out/renders.tsv"
lineno=0
while IFS=$'\t' read -r name scan landmarks rest; do
	lineno=$((lineno + 1))
	case $name in ''|'#'*) continue ;; esac
	where="$avatars:$lineno"
	[ -n "${landmarks:-}" ] || fail "$where: expected name, scan, landmarks"
	[[ $name =~ ^[A-Za-z0-9_-]+$ ]] || fail "$where: avatar name '$name' is not [A-Za-z0-9_-]"
	case $scan in /*) ;; *) scan=$src/$scan ;; esac
	case $landmarks in /*) ;; *) landmarks=$src/$landmarks ;; esac
	[ -r "$scan" ] || fail "$where: cannot read $scan"
	[ -r "$landmarks" ] || fail "$where: cannot read $landmarks"
	for e in neutral $expressions; do
		if [ "$e" = neutral ]; then
			exr=$scan
		else
			exr=$work/$name-$e.exr
			"$omote" synth --scan "$scan" --landmarks "$landmarks" \
				${model:+--model "$model"} --weights "$e=$intensity" \
				-o "$exr" >"$work/log" 2>&1 ||
				fail "$where: omote synth $e=$intensity failed: $(tail -n 3 "$work/log")"
		fi
		for y in "-$yaw" 0 "$yaw"; do
			png=$out/renders/$name-$e-yaw$y.png
			"$omote" render "$exr" -o "$png" --yaw "$y" >"$work/log" 2>&1 ||
				fail "$where: omote render $e --yaw $y failed: $(tail -n 3 "$work/log")"
			printf '%s\t%s\t%s\t%s\n' "$name" "$e" "$y" "$png" >>"$out/renders.tsv"
		done
		[ "$e" = neutral ] || rm -f "$exr"
	done
done <"$avatars"
[ -s "$out/renders.tsv" ] || fail "$avatars: no avatars"
echo "# model: ${model:-default}, intensity $intensity, views -$yaw, 0, +$yaw; out $out" |
	if [ -n "$expect" ]; then cat; else sed 's/^# //'; fi
exec node "$here/classify.mjs" "$out" $human ${expect:+--expect "$expect" --tap}
