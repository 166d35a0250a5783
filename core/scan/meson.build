# scan: the cylindrical scan, its OpenEXR file, the 59-point layout and
# landmark files
core_src += files('scan.c', 'exr.c', 'layout.c', 'landmarks.c',
	'holes.c', 'autolandmarks.c', 'face_fit.c', 'ict_model.c')
