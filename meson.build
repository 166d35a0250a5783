project('omote', 'c',
	version: '0.1.0',
	license: 'MIT',
	meson_version: '>=1.0.0',
	default_options: [
		'c_std=c17',
		'warning_level=2',
		'buildtype=debugoptimized',
	])

# liburing.h does not compile under plain -std=c17; set it once, here.
add_project_arguments('-D_GNU_SOURCE', language: 'c')

cc = meson.get_compiler('c')
add_project_arguments(cc.get_supported_arguments([
	'-Wshadow', '-Wstrict-prototypes', '-Wmissing-prototypes',
	'-Wno-unused-parameter', '-Wformat=2', '-Wvla',
]), language: 'c')

m_dep = cc.find_library('m')
thread_dep = dependency('threads')
openexr_dep = dependency('OpenEXR', version: '>=3.1')
lapacke_dep = dependency('lapacke')
blas_dep = dependency('openblas', required: false)
if not blas_dep.found()
	blas_dep = dependency('blas')
endif
uring_dep = dependency('liburing')
lws_dep = dependency('libwebsockets', version: '>=4.1')
ev_dep = cc.find_library('ev')	# lws's libev loop (omote load: epoll)
protoc_dep = dependency('libprotobuf-c')
png_dep = dependency('libpng')
jpeg_dep = dependency('libjpeg')
jansson_dep = dependency('jansson')
crypto_dep = dependency('libcrypto')
ssl_dep = dependency('libssl')	# server/front_tls.c
# fcodec: FRAME_PACKED range
zlib_dep = dependency('zlib')
protoc_c = find_program('protoc-c')

conf = configuration_data()
conf.set_quoted('OMOTE_VERSION', meson.project_version())
conf.set_quoted('OMOTE_DATADIR',
	get_option('prefix') / get_option('datadir') / 'omote')
conf.set_quoted('OMOTE_SRC_DATADIR', meson.current_source_dir() / 'core' / 'data')
configure_file(output: 'config.h', configuration: conf)
config_dep = declare_dependency(include_directories: include_directories('.'))

# hardening: with -Dfuzz=true every object carries libFuzzer's coverage
# hooks, so the fuzz targets (tests/fuzz) see the code they drive.
if get_option('fuzz')
	add_project_arguments('-fsanitize=fuzzer-no-link', language: 'c')
endif

subdir('core')
subdir('proto')
subdir('server')
subdir('clients')
subdir('tests')

summary({
	'OpenEXR': openexr_dep.version(),
	'libwebsockets': lws_dep.version(),
	'protobuf-c': protoc_dep.version(),
	'liburing': uring_dep.version(),
	'BLAS': blas_dep.name(),
	'fuzz targets': get_option('fuzz'),
})
