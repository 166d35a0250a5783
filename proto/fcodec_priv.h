/*
 * What fcodec.c (the rectangle, range, the viewer's side) and fcodec_jpeg.c
 * (colour) share and nothing outside proto/ sees. fcodec_deflate.c, below
 * both, needs only fcodec_deflate.h.
 */
#ifndef OM_FCODEC_PRIV_H
#define OM_FCODEC_PRIV_H

#include <stdbool.h>
#include <stdint.h>

#include "core/log.h"

#include "fcodec_image.h"

static inline bool
om__fcodec_rect_inside(const struct om_fcodec_image *img,
		       const struct om_fcodec_rect *r)
{
	return (uint64_t)r->x + r->w <= img->cols &&
	       (uint64_t)r->y + r->h <= img->rows;
}

/*
 * Decodes Frame.rgb into rgb (w x h x 3). Only what our encoder makes is
 * accepted: a baseline (not progressive) three-component YCbCr JPEG of the
 * rectangle's size, without libjpeg warnings (corrupt or truncated data).
 */
int om__fcodec_rgb_unpack(const struct om_fcodec_frame *f, uint8_t *rgb,
			  struct om_log *log);

#endif
