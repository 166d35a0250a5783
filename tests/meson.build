# Tests: unit (one executable per core module, core_dep only), integration
# (the real omote-server on loopback), browser, fuzz; benchmarks.
# Each group of work edits only its own lines.
test_inc = include_directories('.')
test_dep = declare_dependency(include_directories: test_inc,
	dependencies: [config_dep])

unit_tests = ['base', 'scan', 'frame']
# foundation
unit_tests += ['exr', 'landmarks', 'model']
# core/warp: the warp, its kernels (each variant against the portable
# reference, and the choice between them) and the raster; test_warp, with
# threads, is below
unit_tests += ['raster', 'raster_coarse', 'mesh', 'psi_half', 'subset',
	'kernel', 'folds', 'eyeball', 'solve']
# data
unit_tests += ['import', 'demo']
# enrolment (issue 21)
unit_tests += ['holes', 'ply', 'autolandmarks']
# export
unit_tests += []

# Seconds each (x 10 under valgrind's setup). folds and raster_coarse warp
# the demo's whole grid once per kernel and domain: under valgrind, beside
# CI's other lane (tests/run.sh), folds passed 600 s
unit_slow = {'folds': 240, 'raster_coarse': 120}
foreach name : unit_tests
	test(name, executable('test_' + name, 'unit/test_' + name + '.c',
			dependencies: [core_dep, test_dep]),
		suite: 'unit', protocol: 'tap',
		timeout: unit_slow.get(name, 60))
endforeach

# proto: the frame codec
test('fcodec', executable('test_fcodec', 'unit/test_fcodec.c',
		dependencies: [proto_dep, test_dep]),
	suite: 'unit', protocol: 'tap', timeout: 60)
# proto: the Emotion reader written by hand reads what protobuf-c reads
test('emotion-wire', executable('test_emotion_wire',
		'unit/test_emotion_wire.c', dependencies: [proto_dep, test_dep]),
	suite: 'unit', protocol: 'tap', timeout: 60)
# server: the Coeffs message written by hand is protobuf-c's bytes
test('coeffs-wire', executable('test_coeffs_wire', 'unit/test_coeffs_wire.c',
		dependencies: [server_dep, test_dep]),
	suite: 'unit', protocol: 'tap', timeout: 60)

# The frames are the same bytes after a refactoring (hashes of the demo's
# frames in every warp configuration, every kernel against the portable one).
test('frames_golden', executable('test_frames_golden',
		'unit/test_frames_golden.c',
		dependencies: [core_dep, test_dep, crypto_dep]),
	suite: 'unit', protocol: 'tap', timeout: 120)

# foundation: other tests (CLI, data sets)
test('analysis', executable('test_analysis', 'unit/test_analysis.c',
		dependencies: [core_dep, test_dep, demo_dataset_dep]),
	suite: 'unit', protocol: 'tap', timeout: 60)
test('analyze-cli', find_program('bash'),
	args: [files('cli/analyze.sh'), omote_exe],
	suite: 'cli', protocol: 'tap', timeout: 120)

# warp: other tests (cross-checks, benchmarks)
test('warp', executable('test_warp', 'unit/test_warp.c',
		dependencies: [core_dep, test_dep, thread_dep]),
	suite: 'unit', protocol: 'tap', timeout: 60)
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
test('model-determinism', find_program('sh'),
	args: [files('data/model-determinism.sh'), omote_exe,
	       meson.project_source_root()],
	suite: 'data', protocol: 'tap', timeout: 300)
# enrolment (issue 21): omote landmarks on the demo and 10 held-out ICT
# people (numpy; some 40 s)
test('autolandmarks-accuracy', find_program('/usr/bin/python3'),
	args: [files('enrol/accuracy.py'), omote_exe,
	       meson.project_source_root(),
	       meson.current_build_dir() / 'autolandmarks'],
	suite: 'cli', protocol: 'tap', timeout: 300)
test('enrol-refusals', find_program('/usr/bin/python3'),
	args: [files('enrol/refusals.py'), omote_exe,
	       meson.current_build_dir() / 'enrol-refusals'],
	suite: 'cli', protocol: 'tap', timeout: 120)
test('cli-import', find_program('sh'),
	args: [files('data/cli-import.sh'), omote_exe],
	# 'cli', not 'unit': a shell script, which valgrind's unit setup would
	# check instead of the program under test
	suite: 'cli', protocol: 'tap', timeout: 60)
benchmark('import-cast', executable('bench_import', 'bench/bench_import.c',
		dependencies: [core_dep, test_dep]))

# server: integration tests (Python: an independent client of omote.proto)
test('envelope', executable('test_envelope', 'unit/test_envelope.c',
		dependencies: [proto_dep, test_dep]),
	suite: 'unit', protocol: 'tap', timeout: 60)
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
	server_deps = [omote_pb2, server_exe]
	# The fixture helper needs the warp's synthetic head (tests/unit).
	if import('fs').exists('unit/head_fixture.h')
		fixture_exe = executable('omote_fixture',
			'integration/omote_fixture.c',
			dependencies: [core_dep, test_dep])
		server_env.set('OMOTE_FIXTURE', fixture_exe.full_path())
		server_deps += fixture_exe
	endif
	# [name, timeout]: scale is connection scalability (a thousand viewers,
	# fd limit, deflate); queue, that a job takes the weights as it starts,
	# not as it was queued; basis, the fan-out's direct writes (ordering,
	# closes, full sockets); propose, the enrolment page's admin message
	# (issue 21); ws-frames, a publisher's raw WebSocket frames (split,
	# coalesced, fragmented, control frames, protocol errors, hangups)
	foreach t : [['protocol', 180], ['stream', 180], ['store', 180],
		     ['cycles', 180], ['demo', 180], ['scale', 180],
		     ['queue', 120], ['basis', 180], ['propose', 300],
		     ['ws-frames', 180]]
		test('server-' + t[0], server_python,
			args: [files('integration/test_' +
				     t[0].replace('-', '_') + '.py')],
			depends: server_deps, env: server_env,
			suite: 'integration', protocol: 'tap',
			is_parallel: false, timeout: t[1])
	endforeach
	# basis again on the fan-out's other paths (server/fanout.h): plain,
	# one lws_write() per viewer instead of the io_uring batches; thread,
	# one fan-out thread (off by default) and every batch handed to it (by
	# default only those of 256 sends or more would be); flush, every
	# emotion's frame made and sent inside its receive (OMOTE_FLUSH_AT 1)
	foreach v : [['basis-plain', 'basis', [['OMOTE_IO_URING', '0']]],
		     ['basis-thread', 'basis', [['OMOTE_FANOUT_THREADS', '1'],
				 ['OMOTE_FANOUT_HANDOFF_MIN', '1']]],
		     ['basis-flush', 'basis', [['OMOTE_FLUSH_AT', '1']]]]
		path_env = server_env
		foreach kv : v[2]
			path_env.set(kv[0], kv[1])
		endforeach
		test('server-' + v[0], server_python,
			args: [files('integration/test_' + v[1] + '.py')],
			depends: server_deps, env: path_env,
			suite: 'integration', protocol: 'tap',
			is_parallel: false, timeout: 180)
	endforeach
	# coeffs: a COEFFS viewer's positions equal MESH's and omote synth's
	coeffs_env = environment()
	coeffs_env.set('PYTHONPATH', meson.current_build_dir() + ':' +
		meson.current_source_dir() / 'integration')
	coeffs_env.set('OMOTE_SERVER', server_exe.full_path())
	coeffs_env.set('OMOTE_SOURCE_ROOT', meson.project_source_root())
	coeffs_env.set('OMOTE_CLI', omote_exe.full_path())
	if import('fs').exists('unit/head_fixture.h')
		coeffs_env.set('OMOTE_FIXTURE', fixture_exe.full_path())
	endif
	test('server-coeffs', server_python,
		args: [files('integration/test_coeffs.py')],
		depends: server_deps + [omote_exe], env: coeffs_env,
		suite: 'integration', protocol: 'tap',
		is_parallel: false, timeout: 180)
	# COEFFS figures on the demo avatar: set-up and frame bytes, error
	benchmark('server-coeffs', server_python,
		args: [files('integration/bench_coeffs.py')],
		depends: server_deps, env: coeffs_env, timeout: 300)
	benchmark('server-stream', server_python,
		args: [files('integration/bench_stream.py')],
		depends: server_deps, env: server_env, timeout: 300)
endif

# clients: CLI, load and browser tests
foreach name : ['jsonl', 'latency']
	test(name, executable('test_' + name, 'unit/test_' + name + '.c',
			dependencies: [clients_net_dep, test_dep]),
		suite: 'unit', protocol: 'tap', timeout: 60)
endforeach
clients_bash = find_program('bash')
test('clients-cli', clients_bash,
	args: [files('integration/clients.sh'), omote_exe, server_exe,
	       meson.project_source_root()],
	depends: [omote_exe, server_exe],
	suite: 'integration', protocol: 'tap', is_parallel: false, timeout: 900)
# enrolment (issue 21): omote enroll --mesh (OBJ, glb, PLY heads with holes)
# to streamed frames, scans of 256 x 225 and 1024 x 1024 with the defaults
test('enrol-mesh', clients_bash,
	args: [files('integration/enrol_mesh.sh'), omote_exe, server_exe,
	       meson.project_source_root()],
	depends: [omote_exe, server_exe],
	# some 65 s; three minutes under ASan
	suite: 'integration', protocol: 'tap', is_parallel: false, timeout: 600)
test('web-client', clients_bash,
	args: [files('browser/run.sh'), server_exe, meson.project_source_root(),
	       meson.current_build_dir() / 'browser-out', omote_exe],
	depends: [server_exe, omote_exe],
	suite: 'browser', protocol: 'tap', is_parallel: false, timeout: 900)
# Other tests of tests/browser with run.sh's arguments:
# web-coeffs: COEFFS in the browser, GPU and CPU pages draw the MESH
# page's face; web-enrol: the enrolment page (issue 21), drop the demo's
# glb, drag a point, enrol, the new avatar streams; web-seam: no stripe or
# crease down the back of the head (the texture's seam) in the mesh modes;
# web-smoothing: the camera switch's smoothing of the weights; web-crease:
# the upper-lid crease of ict's anger in MESH, BASIS and COEFFS where FRAME
# draws it (MeshInit.crease), none in neutral; web-teeth: the upper teeth in
# ict's anger's mouth gap and the lower ones of fear and surprise
# (MeshInit.chin) in MESH, BASIS and COEFFS where FRAME draws them
# (lib/lipgap.js's TEETH, teeth.c's constants), none in neutral
foreach t : [['web-coeffs', 'coeffs.test.mjs'], ['web-enrol', 'enrol.test.mjs'],
	     ['web-seam', 'seam.test.mjs'], ['web-smoothing', 'smoothing.test.mjs'],
	     ['web-crease', 'crease.test.mjs'], ['web-teeth', 'teeth.test.mjs']]
	test(t[0], clients_bash,
		args: [files('browser/run.sh'), server_exe,
		       meson.project_source_root(),
		       meson.current_build_dir() / 'browser-out', omote_exe],
		env: {'OMOTE_BROWSER_TEST': t[1]},
		depends: [server_exe, omote_exe],
		suite: 'browser', protocol: 'tap', is_parallel: false,
		timeout: 600)
endforeach
# classifier: every expression the default model must keep recognisable
# (classifier/expected.tsv), judged by open-source classifiers in chromium
test('expressions', clients_bash,
	args: [files('classifier/run.sh'), '--omote', omote_exe,
	       '--expect', files('classifier/expected.tsv'),
	       '--out', meson.current_build_dir() / 'classifier-out'],
	depends: [omote_exe],
	suite: 'browser', protocol: 'tap', is_parallel: false, timeout: 1200)

# export: other tests
test('gltf', executable('test_gltf', 'unit/test_gltf.c',
		dependencies: [core_dep, test_dep, jansson_dep]),
	suite: 'unit', protocol: 'tap', timeout: 60)
test('gltf-teeth', executable('test_gltf_teeth', 'unit/test_gltf_teeth.c',
		dependencies: [core_dep, test_dep, jansson_dep]),
	suite: 'unit', protocol: 'tap', timeout: 60)
foreach mode : [['cli', 'cli', 120], ['validate', 'cli', 300],
		['browser', 'browser', 300]]
	test('export-' + mode[0], find_program('bash'),
		args: [files('gltf/export.sh'), mode[0], omote_exe,
		       warp_fixture_exe],
		suite: mode[1], protocol: 'tap', timeout: mode[2])
endforeach

# layout: no include or call cycle among a folder's files
# (tests/layout/include_cycles.py takes the folders to check)
test('include-cycles', find_program('/usr/bin/python3'),
	args: [files('layout/include_cycles.py'),
	       meson.project_source_root() / 'server',
	       meson.project_source_root() / 'core',
	       meson.project_source_root() / 'clients',
	       meson.project_source_root() / 'proto'],
	suite: 'layout', protocol: 'tap', timeout: 30)

# server: the store read by parallel workers
test('store_par', executable('test_store_par', 'unit/test_store_par.c',
		dependencies: [server_dep, test_dep]),
	suite: ['unit', 'threads'], protocol: 'tap', timeout: 60)

# deploy: the server's configuration file; later the HAProxy integration test
test('config', executable('test_config', 'unit/test_config.c',
		dependencies: [server_dep, test_dep]),
	suite: 'unit', protocol: 'tap', timeout: 30)
haproxy = find_program('haproxy', dirs: ['/usr/sbin'], required: false)
if server_python.found() and server_protoc.found() and haproxy.found()
	# server_env: PYTHONPATH for omote_test.py and omote_pb2, the server and
	# its fixture helper; the tests find haproxy in /usr/sbin.
	test('deploy-haproxy', server_python,
		args: [files('integration/test_haproxy.py')],
		depends: server_deps, env: server_env,
		suite: 'integration', protocol: 'tap', is_parallel: false,
		timeout: 240)
	test('deploy-manifests', server_python,
		args: [files('integration/test_manifests.py')],
		depends: server_deps, env: server_env,
		suite: 'integration', protocol: 'tap', timeout: 120)
	benchmark('deploy-footprint', server_python,
		args: [files('integration/bench_footprint.py')],
		depends: server_deps, env: server_env, timeout: 120)
endif

valgrind = find_program('valgrind', required: false)
if valgrind.found()
	add_test_setup('valgrind', exclude_suites: ['integration', 'browser', 'threads'],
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
		suite: ['unit', 'threads'], protocol: 'tap', timeout: 120)
	# and the request heads front.c judges (fuzz_front's seeds)
	test('front_regress', executable('test_front_regress',
			'fuzz/fuzz_front.c', 'fuzz/regress_main.c',
			dependencies: [server_fuzz_dep, test_dep]),
		args: [meson.current_source_dir() / 'fuzz' / 'regress' / 'front',
		       meson.current_source_dir() / 'fuzz' / 'corpus' / 'front'],
		suite: 'unit', protocol: 'tap', timeout: 60)
endif

# hardening: fault tests against the real server (integration/test_faults.py;
# the store tests mount a tmpfs and skip where that is not permitted)
if is_variable('server_env')
	faults_deps = [omote_pb2, server_exe]
	if is_variable('fixture_exe')
		faults_deps += fixture_exe
	endif
	# faults; hardening (issue 23): bombs, NULs, store modes, implausible
	# input, retried enrolments, then the server's own edges (connections,
	# HTTP, protocol); the same answers and bounds with --tls-cert
	# (front_tls.c's relay); omote enroll's retry after a lost reply
	# (coeffs_env: server_env and OMOTE_CLI)
	foreach t, py : {'faults': 'test_faults.py',
			 'hardening': 'test_hardening.py',
			 'hardening-tls': 'test_hardening_tls.py',
			 'enroll-retry': 'test_enroll_retry.py'}
		test('server-' + t, server_python,
			args: [files('integration' / py)],
			depends: faults_deps + [omote_exe], env: coeffs_env,
			suite: 'integration', protocol: 'tap',
			is_parallel: false, timeout: 300)
	endforeach
endif

# hardening: libFuzzer targets and their short runs (suite 'fuzz')
if get_option('fuzz')
	subdir('fuzz')
endif

# perf: synthesis of the demo avatar (JSON), side by side with scipy/numpy
bench_synth_exe = executable('bench_synth', 'bench/bench_synth.c',
	dependencies: [core_dep, config_dep])
benchmark('synth-demo', bench_synth_exe,
	env: ['OPENBLAS_NUM_THREADS=1'], timeout: 300)
benchmark('side-by-side', find_program('/usr/bin/python3'),
	args: [files('bench/side_by_side.py'), bench_synth_exe],
	env: ['OPENBLAS_NUM_THREADS=1'], timeout: 600)
# knee: a COEFFS frame's solve (targets + inverse b) per avatar, by kernel
bench_solve_exe = executable('bench_solve', 'bench/bench_solve.c',
	dependencies: [core_dep, test_dep])
benchmark('solve-coeffs', bench_solve_exe,
	env: ['OPENBLAS_NUM_THREADS=1'], timeout: 300)

# fcodec: FRAME bytes per frame, RAW against FRAME_PACKED, and encode time,
# with the server's own engine and encoders on the demo avatar
bench_fcodec_exe = executable('bench_fcodec', 'bench/bench_fcodec.c',
	dependencies: [server_dep, test_dep, zlib_dep])
benchmark('fcodec', bench_fcodec_exe, env: ['OPENBLAS_NUM_THREADS=1'],
	timeout: 300)
# fcodec: FRAME_PACKED end to end, colour checked with libjpeg itself
jpeg_decode_exe = executable('jpeg_decode', 'integration/jpeg_decode.c',
	dependencies: [config_dep, jpeg_dep])
if server_python.found() and server_protoc.found()
	test('server-fcodec', server_python,
		args: [files('integration/test_fcodec.py'),
		       jpeg_decode_exe.full_path()],
		depends: server_deps + [jpeg_decode_exe], env: server_env,
		suite: 'integration', protocol: 'tap', is_parallel: false,
		timeout: 180)
endif
# frame: the wire's quantisation, AVX2 against portable (server/engine.c)
test('quantise', executable('test_quantise', 'unit/test_quantise.c',
		dependencies: [server_dep, test_dep]),
	suite: 'unit', protocol: 'tap', timeout: 60)

# fidelity: held-out ICT people, the warp's motion against the true FACS
# displacement (tests/fidelity/README.md)
fidelity_exe = executable('fidelity', 'fidelity/fidelity.c',
	dependencies: [core_dep, test_dep])
fidelity_env = ['OPENBLAS_NUM_THREADS=1']
test('fidelity', find_program('sh'),
	args: [files('fidelity/run.sh'), omote_exe, fidelity_exe,
	       meson.current_build_dir() / 'fidelity-out', '3', '256', '225',
	       '--model', meson.project_source_root() / 'core/data/default-model.tsv',
	       '--max-shape', '0.50', '--max-ceiling-ratio', '1.15',
	       '--scale-range', '0.9,1.1',
	       # the denser 100-point model (issue 20 item 4) on the same people
	       '--then',
	       '--model', meson.project_source_root() / 'core/data/dense-model.tsv',
	       '--max-shape', '0.30', '--max-mean', '0.25',
	       '--max-ceiling-ratio', '1.15', '--scale-range', '0.9,1.1'],
	env: fidelity_env, suite: 'data', protocol: 'tap', timeout: 120)
# eyes: the lids move over a still eyeball on the open-eyed avatar, the
# brow's rise reaches the demo's lid skin, and the demo's closed eyes open
# on a synthesised eyeball in surprise and fear, not at neutral
# (tests/fidelity/eyes.py)
test('eyes', find_program('/usr/bin/python3'),
	args: [files('fidelity/eyes.py'), '--check', '--omote', omote_exe,
	       '--out', meson.current_build_dir() / 'eyes-out'],
	depends: [omote_exe], suite: 'data', protocol: 'tap', timeout: 180)
benchmark('fidelity', find_program('sh'),
	args: [files('fidelity/run.sh'), omote_exe, fidelity_exe,
	       meson.current_build_dir() / 'fidelity-bench', '8', '512', '450',
	       # issue 20's "done when": the thesis's 59 within 1.15 x their
	       # ceiling, the dense set at most 0.25 on the mean and 0.35 for
	       # any expression; every fitted scale 0.9-1.1
	       '--model', meson.project_source_root() / 'core/data/default-model.tsv',
	       '--json', meson.current_build_dir() / 'fidelity-bench' / 'fidelity.json',
	       '--max-ceiling-ratio', '1.15', '--scale-range', '0.9,1.1',
	       '--then',
	       '--model', meson.project_source_root() / 'core/data/dense-model.tsv',
	       '--json', meson.current_build_dir() / 'fidelity-bench' / 'fidelity-dense.json',
	       '--max-shape', '0.35', '--max-mean', '0.25',
	       '--scale-range', '0.9,1.1'],
	env: fidelity_env, timeout: 300)
