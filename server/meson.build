# omote-server: lws event loop, sessions and rooms, worker pool, store.
# Everything but main.c is the static library libomote-server, which
# main.c and the tests link through server_dep (see README.md).
server_src = files(
	'admin.c',
	'auth.c',
	'codec.c',
	'coeffs_wire.c',
	'conffile.c',
	'engine.c',
	'fanout.c',
	'front.c',
	'front_head.c',
	'front_tls.c',
	'http.c',
	'log.c',
	'metrics.c',
	'propose.c',
	'pubsub.c',
	'room.c',
	'room_msg.c',
	'room_view.c',
	'session.c',
	'share.c',
	'store.c',
	'worker.c',
	'ws.c',
	'ws_write.c',
)
server_inc = include_directories('.')
server_lib_deps = [config_dep, core_dep, proto_dep, uring_dep, crypto_dep,
		   ssl_dep, thread_dep, m_dep, ev_dep]
server_lib = static_library('omote-server', server_src,
	include_directories: server_inc,
	dependencies: server_lib_deps + [lws_dep])

server_dep = declare_dependency(link_with: server_lib,
	include_directories: server_inc,
	dependencies: server_lib_deps + [lws_dep])

server_exe = executable('omote-server', 'main.c',
	dependencies: [server_dep, ev_dep],
	install: true)

# hardening: the same library against libwebsockets' headers only, for
# tests/fuzz/fuzz_envelope, which supplies fake connections
# (tests/fuzz/lws_fake.c)
server_fuzz_dep = declare_dependency(link_with: server_lib,
	include_directories: server_inc,
	dependencies: server_lib_deps + [
		lws_dep.partial_dependency(compile_args: true,
					   includes: true)])
