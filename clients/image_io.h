/*
 * 8-bit RGB images for the command line: JPEG (libjpeg) and PNG (libpng)
 * decoded for textures, PNG written for previews. Core never sees files.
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

/* Writes img as an 8-bit RGB PNG. Returns 0 or -EIO with a message. */
int cli_image_write_png(const char *path, const struct cli_image *img);

#endif
