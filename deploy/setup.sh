#!/bin/sh
# Installs every Debian 12 package omote needs to build, test and run, then
# configures the build directory. Idempotent; run as root (or with sudo).
#   deploy/setup.sh [BUILDDIR]      (default: build)
#   deploy/setup.sh --runtime       only what a built omote-server needs to run
#                                   (the container's runtime stage); no build dir
set -eu

PKGS="build-essential pkg-config meson ninja-build clang valgrind
libwebsockets-dev libprotobuf-c-dev protobuf-c-compiler
libopenexr-dev liblapacke-dev libopenblas-dev liburing-dev libev-dev
libwebsockets-evlib-ev
libpng-dev libjpeg-dev libjansson-dev libssl-dev zlib1g-dev liblzma-dev
python3 python3-numpy python3-scipy python3-websockets python3-protobuf
protobuf-compiler chromium haproxy curl python3-yaml ffmpeg"

# The shared libraries omote-server links (Debian 12 names; checked against
# the binary by tests/integration/test_manifests.py; libjansson and liblzma
# for Propose's mesh import and face model), lws's libev plugin (dlopened:
# the server's loop is libev's epoll), and curl for the container's health
# check.
RUNTIME_PKGS="libwebsockets17 libprotobuf-c1 libopenexr-3-1-30 libimath-3-1-29
liblapacke libopenblas0-pthread liburing2 libssl3 zlib1g libjpeg62-turbo
libjansson4 liblzma5
libev4 libwebsockets-evlib-ev
ca-certificates curl"

runtime=false
if [ "${1:-}" = "--runtime" ]; then
	runtime=true
	PKGS=$RUNTIME_PKGS
fi

need=""
for p in $PKGS; do
	dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" ||
		need="$need $p"
done
# Node.js may come from elsewhere (with npm bundled); Debian's npm then conflicts.
if ! $runtime; then
	command -v node >/dev/null 2>&1 || need="$need nodejs"
	command -v npm >/dev/null 2>&1 || need="$need npm"
fi
if [ -n "$need" ]; then
	SUDO=""
	[ "$(id -u)" -eq 0 ] || SUDO=sudo
	echo "setup: installing:$need" >&2
	$SUDO apt-get update -q
	# shellcheck disable=SC2086
	DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends $need
fi

$runtime && exit 0

top=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
cd "$top"
if [ ! -f "$build/build.ninja" ]; then
	meson setup "$build" --buildtype=debugoptimized
fi
