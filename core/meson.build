# libomote-core: the method (scan, head frame, analysis, RBF warp) as a pure
# library. Sources are listed by module; each module owns one om_<module>_*.
core_src = files(
	'log.c',
	'scan.c',
	'layout.c',
	'expr.c',
	'frame.c',
)

core_lib = static_library('omote-core', core_src,
	include_directories: include_directories('include'),
	dependencies: [config_dep, m_dep, openexr_dep, lapacke_dep, blas_dep],
	install: false)

core_dep = declare_dependency(
	link_with: core_lib,
	include_directories: include_directories('include'),
	dependencies: [m_dep])
