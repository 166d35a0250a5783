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

# name: dependencies. Seeds live in corpus/<name>.
fuzz_targets = {
	'exr': [core_dep],
	'landmarks': [core_dep],
	'model': [core_dep],
}

foreach name, deps : fuzz_targets
	exe = executable('fuzz_' + name, 'fuzz_' + name + '.c',
		dependencies: deps + [config_dep],
		c_args: fuzz_args, link_args: fuzz_args)
	test('fuzz_' + name, fuzz_run,
		args: [exe, meson.current_source_dir() / 'corpus' / name,
		       fuzz_seconds],
		suite: 'fuzz', is_parallel: false, timeout: 120)
endforeach

make_seeds = executable('make_seeds', 'make_seeds.c',
	dependencies: [core_dep, config_dep])
