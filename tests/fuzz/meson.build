# libFuzzer targets, one per decoder of outside input (-Dfuzz=true, clang).
# Every object of this build carries libFuzzer's coverage hooks (top
# meson.build); only these executables link libFuzzer's main. The short runs
# are meson tests in the 'fuzz' suite; long runs are by hand (README).
if cc.get_id() != 'clang'
	error('-Dfuzz=true needs clang: CC=clang meson setup ... -Dfuzz=true')
endif

fuzz_args = ['-fsanitize=fuzzer']
fuzz_seconds = '8'
fuzz_run = find_program('run_short.sh')

# name: [source, dependencies, extra c_args]. Seeds live in corpus/<name>.
# Targets of code that other groups are still landing are added when their
# code is there, so that this file builds at every merge.
fuzz_targets = {
	'exr': ['fuzz_exr.c', [core_dep], []],
	'landmarks': ['fuzz_landmarks.c', [core_dep], []],
	'model': ['fuzz_model.c', [core_dep], []],
}
if import('fs').exists(meson.project_source_root() / 'core' / 'include' /
		       'core' / 'import.h')
	foreach fmt : ['glb', 'obj', 'vtk', 'ply']
		fuzz_targets += { 'import_' + fmt: ['fuzz_import.c', [core_dep],
			['-DFUZZ_FORMAT=OM_IMPORT_' + fmt.to_upper()]] }
	endforeach
endif
fuzz_targets += { 'proto': ['fuzz_proto.c', [proto_dep], []] }
# fcodec: the viewers' FRAME decoder
fuzz_targets += { 'fcodec': ['fuzz_fcodec.c', [proto_dep], []] }
# deflate: the server's own RLE deflate encoder, against zlib's inflate
fuzz_targets += { 'deflate': ['fuzz_deflate.c', [proto_dep, zlib_dep], []] }
if is_variable('clients_net_dep')
	fuzz_targets += { 'jsonl': ['fuzz_jsonl.c', [clients_net_dep], []] }
endif
# The server's message handling on fake connections (lws_fake.c), from
# the server's protocol code without main.c (server/meson.build).
if is_variable('server_fuzz_dep')
	fuzz_targets += { 'envelope': [['fuzz_envelope.c', 'lws_fake.c'],
		[server_fuzz_dep, test_dep], []] }
	# front: every request head server/front.c judges (plain and TLS)
	fuzz_targets += { 'front': ['fuzz_front.c', [server_fuzz_dep], []] }
endif

foreach name, t : fuzz_targets
	exe = executable('fuzz_' + name, t[0],
		dependencies: t[1] + [config_dep],
		c_args: fuzz_args + t[2], link_args: fuzz_args)
	test('fuzz_' + name, fuzz_run,
		args: [exe, meson.current_source_dir() / 'corpus' / name,
		       fuzz_seconds],
		suite: 'fuzz', is_parallel: false, timeout: 120)
endforeach

# Seed writers (run by hand; see their opening comments).
executable('make_seeds', 'make_seeds.c',
	dependencies: [core_dep, config_dep, test_dep])
executable('make_fcodec_seeds', 'make_fcodec_seeds.c',
	dependencies: [proto_dep, config_dep, m_dep])
if is_variable('server_fuzz_dep')
	executable('make_envelope_seeds', 'make_envelope_seeds.c',
		dependencies: [core_dep, proto_dep, test_dep, config_dep])
endif
