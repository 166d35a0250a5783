# libomote-core: the method (scan, head frame, analysis, RBF warp) as a pure
# library. Each module owns one om_<module>_* prefix. Sources are grouped by
# the work they belong to; each group edits only its own lines.
core_src = files(
	'log.c',
	'scan.c',
	'layout.c',
	'expr.c',
	'frame.c',
)
core_deps = [config_dep, m_dep, openexr_dep, lapacke_dep, blas_dep]

# foundation: EXR, landmark and model files, analysis
core_src += files('exr.c', 'file.c', 'tsv.c', 'landmarks.c', 'model.c',
	'analysis.c')

# warp: RBF, synthesis, rasterisation, grid mesh
core_src += files('warp.c', 'raster.c', 'mesh.c')

# data: mesh importers
core_src += files('import.c', 'import_obj.c', 'import_vtk.c', 'import_gltf.c',
	'import_cast.c')
core_deps += [jansson_dep]
# data: the demo avatar and default model, found by cli_data_path()
install_data('data/demo/scan.exr', 'data/demo/landmarks.tsv',
	install_dir: get_option('datadir') / 'omote' / 'demo')
install_data('data/default-model.tsv',
	install_dir: get_option('datadir') / 'omote')

# export: expression basis, glTF
core_src += files('basis.c', 'gltf.c')
core_deps += [jansson_dep]

# perf: Psi in half precision
core_src += files('psi_half.c')

# fcodec: FRAME_PACKED (zlib range, JPEG colour)
core_src += files('fcodec.c')
core_deps += [zlib_dep, jpeg_dep]

# The hot loops (Psi alpha, the lattice's means, the rasteriser) gain from
# -O3's inlining and unrolling: the far field's triangles took 0.88 x the
# time of -O2 in alternated runs, the frames are the same bytes. Only where
# the build optimises anyway (debugoptimized: -O2; release is -O3 already),
# so that debug builds stay debuggable.
core_opt = get_option('optimization') == '2' ? ['optimization=3'] : []
core_lib = static_library('omote-core', core_src,
	include_directories: include_directories('include'),
	dependencies: core_deps,
	override_options: core_opt,
	install: false)

core_dep = declare_dependency(
	link_with: core_lib,
	include_directories: include_directories('include'),
	dependencies: [m_dep, openexr_dep, lapacke_dep, blas_dep, zlib_dep,
		jpeg_dep])
