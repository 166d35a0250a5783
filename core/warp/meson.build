# warp: the RBF warp (eq. 3-6) by section (warp, create, points, slit,
# rbf, lattice, grid, synth), Psi's kernels, the rasteriser by pass, the
# grid/view mesh and the folds' shading of a frame (its strain: folds_strain.c). The portable kernels
# build with core's flags only.
core_src += files(
	'warp.c', 'create.c', 'points.c', 'slit.c', 'eyes.c', 'eyeball.c', 'rbf.c', 'lattice.c', 'grid.c',
	'synth.c', 'ops.c', 'psi.c', 'mesh.c',
	'raster.c', 'raster_place.c', 'raster_first.c', 'raster_tri.c',
	'raster_ring.c', 'raster_holes.c', 'teeth.c', 'folds.c', 'folds_brow.c', 'folds_strain.c',
	'preview.c', 'solve.c')

# SIMD: one static library per instruction set, with its own flags, beside
# the portable reference; ops.c's table picks them at run time
# (__builtin_cpu_supports), so the binary never assumes the build machine's
# CPU (no -march=native). No FMA contraction anywhere: the raster's
# variants match the reference bit for bit by doing the same float
# operations in the same order (the Psi kernels use FMA by intrinsics).
warp_simd = {
	'avx2': {
		'src': ['psi_avx2.c', 'raster_place_avx2.c', 'raster_first_avx2.c',
			'raster_ring_avx2.c', 'solve_avx2.c'],
		'args': ['-mavx2', '-mfma'],
	},
	'f16c': {
		'src': ['psi_f16c.c'],
		'args': ['-mavx2', '-mfma', '-mf16c'],
	},
	'avx512': {
		'src': ['raster_place_avx512.c', 'raster_first_avx512.c',
			'solve_avx512.c', 'points_rest_avx512.c'],
		'args': ['-mavx2', '-mfma', '-mavx512f', '-mavx512bw',
			'-mavx512dq', '-mavx512vl', '-mbmi2'],
	},
	# The folds' strain, vectorised by the compiler from the portable
	# source (folds_strain.h). It vectorises only when sqrt need not set
	# errno and floating point need not trap (its choices are if-converted):
	# neither changes a value, and test_folds compares the bytes with the
	# portable build's.
	'folds-avx2': {
		'src': ['folds_strain_avx2.c'],
		'args': ['-mavx2', '-fno-math-errno', '-fno-trapping-math'],
	},
	'folds-avx512': {
		'src': ['folds_strain_avx512.c'],
		'args': ['-mavx2', '-mavx512f', '-mavx512bw', '-mavx512dq',
			'-mavx512vl', '-mprefer-vector-width=512',
			'-fno-math-errno', '-fno-trapping-math'],
	},
}
warp_simd_libs = []
if host_machine.cpu_family() == 'x86_64'
	foreach isa, v : warp_simd
		warp_simd_libs += static_library('omote-warp-' + isa, v['src'],
			c_args: v['args'] + ['-ffp-contract=off'],
			include_directories: [core_inc, core_priv_inc],
			dependencies: [config_dep, m_dep],
			override_options: core_opt,
			install: false)
	endforeach
endif
