# Shared by the shell tests that run omote-server (source it; POSIX sh):
# TAP's check of a status, and the wait for a server's port.
n=0 failed=0

ok() {	# ok STATUS NAME [DETAIL]: DETAIL is shown when STATUS is not 0
	n=$((n + 1))
	if [ "$1" -eq 0 ]; then echo "ok $n - $2"; else
		failed=$((failed + 1)); echo "not ok $n - $2"
		[ $# -gt 2 ] && printf '%s\n' "$3" | sed 's/^/# /'
	fi
}

# server_port OUT: waits (10 s at most) until the server whose stdout is the
# file OUT says it listens, and prints its port (nothing when it never did)
server_port() {
	for _ in $(seq 100); do
		grep -q 'listening on' "$1" 2>/dev/null && break
		sleep 0.1
	done
	sed -n 's|.*listening on http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$1" | head -1
}
