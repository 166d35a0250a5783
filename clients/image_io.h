/*
 * 8-bit RGB images for the command line: JPEG (libjpeg) and PNG (libpng)
 * decoded for textures (PNG output: png_io.h). Core never sees files.
 */
#ifndef OM_IMAGE_IO_H
#define OM_IMAGE_IO_H

#include <stdint.h>

struct cli_image {
	int width, height;
	uint8_t *rgb;		/* height x width x 3, row 0 at the top */
};

/* Reads a JPEG or PNG (by content) into *img (rgb malloc'd, caller frees).
 * Returns 0 or -errno / -EINVAL with a message on stderr. */
int cli_image_read(const char *path, struct cli_image *img);

struct om_import_params;
struct om_import_texture;

/* An import's --texture: reads path into *img (as above) and points
 * params->texture at *tex, which describes img. 0 or -errno. */
int cli_texture_read(const char *path, struct cli_image *img,
		     struct om_import_texture *tex,
		     struct om_import_params *params);

#endif
