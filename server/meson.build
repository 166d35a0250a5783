# omote-server: lws event loop, sessions and rooms, worker pool, store.
# server
server_src = files(
	'admin.c',
	'auth.c',
	'codec.c',
	'conffile.c',
	'engine.c',
	'http.c',
	'log.c',
	'main.c',
	'metrics.c',
	'room.c',
	'session.c',
	'share.c',
	'store.c',
	'worker.c',
	'ws.c',
)

server_exe = executable('omote-server', server_src,
	dependencies: [config_dep, core_dep, proto_dep, lws_dep, uring_dep,
		       crypto_dep, thread_dep, m_dep],
	install: true)
