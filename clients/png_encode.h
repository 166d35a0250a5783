/*
 * 8-bit RGB images encoded as PNG in memory with libpng, for textures that
 * go inside another file (the glTF export); writing one to disk is then
 * one fwrite.
 */
#ifndef OM_PNG_ENCODE_H
#define OM_PNG_ENCODE_H

#include <stddef.h>
#include <stdint.h>

/*
 * Encodes width x height RGB8 pixels (row 0 at the top) as a PNG; *buf is
 * malloc'd, owned by the caller. Returns 0, -EINVAL (bad size) or -ENOMEM
 * (libpng's failures included, with a message on stderr).
 */
int cli_png_encode(int width, int height, const uint8_t *rgb, void **buf,
		   size_t *len);

#endif
