#!/bin/sh
# the "base" build of this run: the same binaries as "new", each on its own core
exec taskset -c 0 /tmp/b0/server/omote-server "$@"
