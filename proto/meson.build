# The wire library that server/ and clients/ both link: the schema, compiled
# by protoc-c at build time, the envelope helpers (size checks, pack/unpack,
# error names, the avatar-id rule) and the FRAME mode's frame codec. Of core
# it uses only log.h (om_log) and kernel.h (enum om_kernel).
proto_gen = custom_target('omote-proto',
	input: 'omote.proto',
	output: ['omote.pb-c.c', 'omote.pb-c.h'],
	command: [protoc_c, '--proto_path=@CURRENT_SOURCE_DIR@',
		  '--c_out=@OUTDIR@', '@INPUT@'])

proto_lib = static_library('omote-proto', proto_gen, 'envelope.c',
	'emotion_wire.c', 'id.c', 'fcodec.c', 'fcodec_deflate.c', 'fcodec_jpeg.c',
	dependencies: [protoc_dep, config_dep, core_dep, zlib_dep, jpeg_dep])

proto_dep = declare_dependency(
	link_with: proto_lib,
	sources: proto_gen[1],
	include_directories: include_directories('.'),
	dependencies: [protoc_dep, core_dep, zlib_dep, jpeg_dep])
