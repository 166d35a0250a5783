# The wire schema, compiled by protoc-c at build time, plus the envelope
# helpers (size checks, pack/unpack) that server/ and clients/ share.
proto_gen = custom_target('omote-proto',
	input: 'omote.proto',
	output: ['omote.pb-c.c', 'omote.pb-c.h'],
	command: [protoc_c, '--proto_path=@CURRENT_SOURCE_DIR@',
		  '--c_out=@OUTDIR@', '@INPUT@'])

proto_lib = static_library('omote-proto', proto_gen, 'envelope.c',
	dependencies: [protoc_dep, config_dep])

proto_dep = declare_dependency(
	link_with: proto_lib,
	sources: proto_gen[1],
	include_directories: include_directories('.'),
	dependencies: [protoc_dep])
