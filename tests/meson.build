# Tests: unit (one executable per core module, core_dep only), integration
# (the real omote-server on loopback), browser, fuzz; benchmarks.
# Each group of work edits only its own lines.
test_inc = include_directories('.')
test_dep = declare_dependency(include_directories: test_inc,
	dependencies: [config_dep])

unit_tests = ['scan', 'frame']
# foundation
unit_tests += ['exr', 'landmarks', 'model']
# warp
unit_tests += []
# data
unit_tests += ['import', 'demo']
# export
unit_tests += []

foreach name : unit_tests
	test(name, executable('test_' + name, 'unit/test_' + name + '.c',
			dependencies: [core_dep, test_dep]),
		suite: 'unit', protocol: 'tap', timeout: 60)
endforeach

# foundation: other tests (CLI, data sets)

# warp: other tests (cross-checks, benchmarks)

# data: other tests
benchmark('import-cast', executable('bench_import', 'bench/bench_import.c',
		dependencies: [core_dep, test_dep]))

# server: integration tests (Python: an independent client of omote.proto)
server_python = find_program('/usr/bin/python3', required: false)
server_protoc = find_program('protoc', required: false)
if server_python.found() and server_protoc.found()
	omote_pb2 = custom_target('omote_pb2',
		input: meson.project_source_root() / 'proto' / 'omote.proto',
		output: 'omote_pb2.py',
		command: [server_protoc,
			  '--proto_path=' + meson.project_source_root() / 'proto',
			  '--python_out=@OUTDIR@', '@INPUT@'])
	server_env = environment()
	server_env.set('PYTHONPATH', meson.current_build_dir() + ':' +
		meson.current_source_dir() / 'integration')
	server_env.set('OMOTE_SERVER', server_exe.full_path())
	server_env.set('OMOTE_SOURCE_ROOT', meson.project_source_root())
	foreach t : ['protocol']
		test('server-' + t, server_python,
			args: [files('integration/test_' + t + '.py')],
			depends: [omote_pb2, server_exe], env: server_env,
			suite: 'integration', protocol: 'tap',
			is_parallel: false, timeout: 180)
	endforeach
endif

# clients: CLI, load and browser tests
foreach name : ['jsonl', 'latency', 'wire']
	test(name, executable('test_' + name, 'unit/test_' + name + '.c',
			dependencies: [clients_net_dep, test_dep]),
		suite: 'unit', protocol: 'tap', timeout: 60)
endforeach
clients_bash = find_program('bash')
test('clients-cli', clients_bash,
	args: [files('integration/clients.sh'), omote_exe, server_exe,
	       meson.project_source_root()],
	depends: [omote_exe, server_exe],
	suite: 'integration', protocol: 'tap', is_parallel: false, timeout: 400)
test('web-client', clients_bash,
	args: [files('browser/run.sh'), server_exe, meson.project_source_root(),
	       meson.current_build_dir() / 'browser-out'],
	depends: [server_exe],
	suite: 'browser', protocol: 'tap', is_parallel: false, timeout: 300)

# export: other tests

valgrind = find_program('valgrind', required: false)
if valgrind.found()
	add_test_setup('valgrind', exclude_suites: ['integration', 'browser'],
		timeout_multiplier: 10,
		exe_wrapper: [valgrind, '--leak-check=full', '--error-exitcode=3'])
endif
