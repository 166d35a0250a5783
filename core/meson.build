# libomote-core: the method as a pure library, one folder per stage (each
# folder's README says what lives there and what it may use). Other folders
# see only include/core/; the folders of core include each other's private
# headers by path from here ("base/tsv.h"), so a dependency shows where it is.
core_src = []
lzma_dep = dependency('liblzma')
core_deps = [config_dep, m_dep, openexr_dep, lapacke_dep, blas_dep,
	jansson_dep, lzma_dep]
core_inc = include_directories('include')
core_priv_inc = include_directories('.')

# The hot loops (Psi alpha, the lattice's means, the rasteriser) gain from
# -O3's inlining and unrolling: the far field's triangles took 0.88 x the
# time of -O2 in alternated runs, the frames are the same bytes. Only where
# the build optimises anyway (debugoptimized: -O2; release is -O3 already),
# so that debug builds stay debuggable.
core_opt = get_option('optimization') == '2' ? ['optimization=3'] : []

subdir('base')
subdir('scan')
subdir('method')
subdir('warp')
subdir('import')
subdir('export')

# The demo avatar and the models (OM_MODEL_DEFAULT_FILE the default), found
# by cli_data_path().
install_data('data/demo/scan.exr', 'data/demo/landmarks.tsv',
	install_dir: get_option('datadir') / 'omote' / 'demo')
install_data('data/ict/scan.exr', 'data/ict/landmarks.tsv',
	install_dir: get_option('datadir') / 'omote' / 'ict')
install_data('data/default-model.tsv', 'data/dense-model.tsv',
	install_dir: get_option('datadir') / 'omote')
# The ICT Face Model that `omote landmarks` and `omote enroll --mesh` fit to
# a scan (MIT; its licence and credits go with it).
install_subdir('data/third_party/ict-facekit',
	install_dir: get_option('datadir') / 'omote' / 'third_party')

core_lib = static_library('omote-core', core_src,
	include_directories: [core_inc, core_priv_inc],
	dependencies: core_deps,
	link_whole: warp_simd_libs,
	override_options: core_opt,
	install: false)

core_dep = declare_dependency(
	link_with: core_lib,
	include_directories: core_inc,
	dependencies: [m_dep, openexr_dep, lapacke_dep, blas_dep, lzma_dep])
