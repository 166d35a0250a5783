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
unit_tests += ['warp', 'raster', 'mesh']
# data
unit_tests += []
# export
unit_tests += []

foreach name : unit_tests
	test(name, executable('test_' + name, 'unit/test_' + name + '.c',
			dependencies: [core_dep, test_dep]),
		suite: 'unit', protocol: 'tap', timeout: 60)
endforeach

# foundation: other tests (CLI, data sets)
test('analysis', executable('test_analysis', 'unit/test_analysis.c',
		dependencies: [core_dep, test_dep, demo_dataset_dep]),
	suite: 'unit', protocol: 'tap', timeout: 60)
test('analyze-cli', find_program('bash'),
	args: [files('cli/analyze.sh'), omote_exe],
	suite: 'cli', protocol: 'tap', timeout: 120)

# warp: other tests (cross-checks, benchmarks)
benchmark('warp', executable('bench_warp', 'bench_warp.c',
		dependencies: [core_dep, test_dep]),
	env: ['OPENBLAS_NUM_THREADS=1'], timeout: 300)

# data: other tests

# server: integration tests

# clients: CLI, load and browser tests

# export: other tests

valgrind = find_program('valgrind', required: false)
if valgrind.found()
	add_test_setup('valgrind', exclude_suites: ['integration', 'browser'],
		timeout_multiplier: 10,
		exe_wrapper: [valgrind, '--leak-check=full', '--error-exitcode=3'])
endif

# hardening: every input a fuzz target crashed on, fed again in every build
test('fuzz_regress', executable('test_fuzz_regress', 'unit/test_fuzz_regress.c',
		dependencies: [core_dep, test_dep],
		c_args: ['-DREGRESS_DIR="@0@"'.format(
			meson.current_source_dir() / 'fuzz' / 'regress')]),
	suite: 'unit', protocol: 'tap', timeout: 60)

# hardening: the server's message handling replays its fuzz inputs (crashes
# found, then the seeds) in every build, on fake connections
if is_variable('server_fuzz_dep')
	test('envelope_regress', executable('test_envelope_regress',
			'fuzz/fuzz_envelope.c', 'fuzz/lws_fake.c',
			'fuzz/regress_main.c',
			dependencies: [server_fuzz_dep, test_dep]),
		args: [meson.current_source_dir() / 'fuzz' / 'regress' / 'envelope',
		       meson.current_source_dir() / 'fuzz' / 'corpus' / 'envelope'],
		suite: 'unit', protocol: 'tap', timeout: 120)
endif

# hardening: fault tests against the real server (integration/test_faults.py;
# the store tests mount a tmpfs and skip where that is not permitted)
if is_variable('server_env')
	faults_deps = [omote_pb2, server_exe]
	if is_variable('fixture_exe')
		faults_deps += fixture_exe
	endif
	test('server-faults', server_python,
		args: [files('integration/test_faults.py')],
		depends: faults_deps, env: server_env,
		suite: 'integration', protocol: 'tap',
		is_parallel: false, timeout: 300)
endif

# hardening: libFuzzer targets and their short runs (suite 'fuzz')
if get_option('fuzz')
	subdir('fuzz')
endif
