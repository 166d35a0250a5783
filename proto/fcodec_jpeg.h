/*
 * FRAME_PACKED colour (fcodec_jpeg.c): a rectangle of the picture as a
 * baseline JPEG; the viewer's side decodes it through fcodec_priv.h.
 */
#ifndef OM_FCODEC_JPEG_H
#define OM_FCODEC_JPEG_H

#include <stddef.h>
#include <stdint.h>

#include "core/log.h"

#include "fcodec_image.h"

/* Default JPEG quality of the server's encoder. */
#define OM_FCODEC_JPEG_QUALITY 90

/*
 * FRAME_PACKED colour of rectangle `r`: a baseline JPEG (YCbCr 4:2:0) at
 * `quality` 1..100. Out and errors as om_fcodec_range_pack; -EIO if
 * libjpeg fails (logged).
 */
int om_fcodec_rgb_pack(const struct om_fcodec_image *cur,
		       const struct om_fcodec_rect *r, int quality,
		       uint8_t **out, size_t *len, struct om_log *log);

#endif
