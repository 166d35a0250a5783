# import: meshes (OBJ, VTK, glTF, PLY) cast onto the cylinder
core_src += files('import.c', 'builder.c', 'obj.c', 'vtk.c', 'gltf.c', 'cast.c',
	'ply.c', 'head.c')
