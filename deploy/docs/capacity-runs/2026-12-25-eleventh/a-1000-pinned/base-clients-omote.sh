#!/bin/sh
exec taskset -c 1 /tmp/b0/clients/omote "$@"
