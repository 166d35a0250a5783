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
# Fuzz targets of core's decoders; for coverage of core itself configure
#   CC=clang meson setup build-fuzz -Dfuzz=true -Db_sanitize=address,undefined \
#     -Db_lundef=false -Dc_args=-fsanitize=fuzzer-no-link
# and run e.g. build-fuzz/tests/fuzz_exr -max_total_time=60 CORPUS_DIR
if get_option('fuzz')
	foreach name : ['exr', 'landmarks', 'model']
		executable('fuzz_' + name, 'fuzz/fuzz_' + name + '.c',
			dependencies: [core_dep, config_dep],
			c_args: ['-fsanitize=fuzzer'],
			link_args: ['-fsanitize=fuzzer'])
	endforeach
endif

# warp: other tests (cross-checks, benchmarks)
warp_fixture_exe = executable('warp_fixture', 'warp_fixture.c',
	dependencies: [core_dep, test_dep])
test('warp-scipy', find_program('/usr/bin/python3'),
	args: [files('warp_scipy_check.py'), omote_exe, warp_fixture_exe],
	env: ['OPENBLAS_NUM_THREADS=1'], suite: 'warp', protocol: 'tap',
	timeout: 60)
test('warp-cli', find_program('bash'),
	args: [files('warp_cli_check.sh'), omote_exe, warp_fixture_exe],
	suite: 'warp', protocol: 'tap', timeout: 60)
benchmark('warp', executable('bench_warp', 'bench_warp.c',
		dependencies: [core_dep, test_dep]),
	env: ['OPENBLAS_NUM_THREADS=1'], timeout: 300)

# data: other tests

# server: integration tests

# clients: CLI, load and browser tests

# export: other tests
test('gltf', executable('test_gltf', 'unit/test_gltf.c',
		dependencies: [core_dep, test_dep, jansson_dep]),
	suite: 'unit', protocol: 'tap', timeout: 60)
foreach mode : [['cli', 'cli', 120], ['validate', 'cli', 300],
		['browser', 'browser', 300]]
	test('export-' + mode[0], find_program('bash'),
		args: [files('gltf/export.sh'), mode[0], omote_exe,
		       warp_fixture_exe],
		suite: mode[1], protocol: 'tap', timeout: mode[2])
endforeach

valgrind = find_program('valgrind', required: false)
if valgrind.found()
	add_test_setup('valgrind', exclude_suites: ['integration', 'browser'],
		timeout_multiplier: 10,
		exe_wrapper: [valgrind, '--leak-check=full', '--error-exitcode=3'])
endif
