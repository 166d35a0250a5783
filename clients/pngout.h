/* 8-bit RGB PNG files with libpng, for `omote view --png`. */
#ifndef OM_PNGOUT_H
#define OM_PNGOUT_H

#include <stdint.h>

/* Writes width x height RGB8 pixels, row 0 at the top. 0 or -EIO. */
int pngout_write(const char *path, int width, int height, const uint8_t *rgb);

#endif
