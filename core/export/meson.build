# export: the expression basis and glTF 2.0 files
core_src += files('basis.c', 'gltf.c', 'gltf_mouth.c', 'view_mesh.c')
