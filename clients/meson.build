# omote, the command line: one subcommand per cmd_*.c file.
omote_src = files(
	'omote.c',
	'cli.c', 'opts.c',
	'cmd_analyze.c',
	'cmd_synth.c',
	'cmd_render.c',
	'cmd_import.c',
	'cmd_export.c',
	'cmd_enroll.c',
	'cmd_stream.c',
	'cmd_view.c',
	'cmd_record.c',
	'cmd_replay.c',
	'cmd_load.c', 'load_admin.c', 'load_report.c',
	'load_wire.c',
	'cmd_landmarks.c',
)

# shared helpers added by each group (one line each):
# foundation
omote_src += files('demo_dataset.c', 'plot_svg.c', 'analyze_plots.c')
demo_dataset_dep = declare_dependency(sources: files('demo_dataset.c'),
	include_directories: include_directories('.'), dependencies: core_dep)
# warp
omote_src += files('png_io.c')
# data
omote_src += files('image_io.c')
# enrolment (issue 21): previews
omote_src += files('preview.c')
# clients (network)
clients_net_src = files('jsonl.c', 'latency.c', 'wsclient.c', 'wsclient_conn.c',
	'wsclient_raw.c', 'wsclient_uring.c', 'wsclient_batch.c')
omote_src += clients_net_src
omote_src += files('netutil.c', 'publish.c')
clients_net_lib = static_library('omote-clients-net', clients_net_src,
	dependencies: [config_dep, core_dep, proto_dep, lws_dep, jansson_dep,
		       crypto_dep, m_dep, ev_dep, uring_dep])
clients_net_dep = declare_dependency(link_with: clients_net_lib,
	include_directories: include_directories('.'),
	dependencies: [config_dep, core_dep, proto_dep, lws_dep, jansson_dep,
		       crypto_dep, ev_dep, uring_dep])

omote_exe = executable('omote', omote_src,
	dependencies: [config_dep, core_dep, proto_dep, lws_dep, png_dep,
		       jpeg_dep, jansson_dep, crypto_dep, m_dep, ev_dep, uring_dep],
	install: true)
