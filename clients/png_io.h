/*
 * PNG output of the command line (libpng): 8-bit sRGB images from linear
 * colour, for `omote render` and friends.
 */
#ifndef OM_PNG_IO_H
#define OM_PNG_IO_H

#include <stdint.h>

/* sRGB byte of a linear value in [0, 1] (clamped). */
uint8_t png_srgb8(float linear);

/*
 * Writes `w` x `h` RGB bytes (row-major, 3 per pixel) to `path`.
 * Returns 0 or -errno / -EIO, with a message on stderr via cli_error.
 */
int png_write_rgb(const char *path, int w, int h, const uint8_t *rgb);

#endif
