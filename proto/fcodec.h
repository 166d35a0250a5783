/*
 * The FRAME mode's image codecs (omote.proto, FrameCodec): a viewer's
 * picture is a cylinder grid of uint16 range steps and sRGB colour, updated
 * by rectangles. FRAME_RAW carries them as they are; FRAME_PACKED carries
 * range losslessly (prediction + zlib) and colour as a baseline JPEG.
 */
#ifndef OM_FCODEC_H
#define OM_FCODEC_H

#include <stddef.h>
#include <stdint.h>

#include "core/log.h"
#include "core/kernel.h"

#include "fcodec_deflate.h"
#include "fcodec_image.h"
#include "fcodec_jpeg.h"

/* Default zlib level of the server's encoder (key frames' range). */
#define OM_FCODEC_ZLIB_LEVEL 1

/*
 * The smallest rectangle holding every pixel where `cur` differs from
 * `base` (range or colour); with base NULL, from an empty picture (range 0,
 * colour 0). Both the same size. Empty: all zero.
 */
void om_fcodec_rect(const struct om_fcodec_image *cur,
		    const struct om_fcodec_image *base,
		    struct om_fcodec_rect *out);

/*
 * FRAME_PACKED range of rectangle `r` of `cur` against `base` (NULL: a key
 * frame, against zero), the layout in omote.proto: a key's residuals
 * deflated by zlib at `level` 0..9, a delta's by om_fcodec_rle_deflate.
 * On success stores a malloc'd buffer in *out (caller frees) and its length
 * in *len; an empty rectangle gives an empty (but non-NULL) buffer.
 * Returns 0, -EINVAL (rectangle outside) or -ENOMEM.
 */
int om_fcodec_range_pack(const struct om_fcodec_image *cur,
			 const struct om_fcodec_image *base,
			 const struct om_fcodec_rect *r, int level,
			 uint8_t **out, size_t *len, struct om_log *log);

/*
 * om_fcodec_range_pack with the residuals' implementation chosen
 * (OM_KERNEL_AUTO: AVX2 when the CPU has it): the same bytes either way.
 * -ENOTSUP when AVX2 is asked for and missing.
 */
int om_fcodec_range_pack_kernel(const struct om_fcodec_image *cur,
				const struct om_fcodec_image *base,
				const struct om_fcodec_rect *r, int level,
				enum om_kernel kernel, uint8_t **out,
				size_t *len, struct om_log *log);

/*
 * Applies frame `f` to the viewer's picture `img` (a key frame first
 * clears it), validating every size and field: these bytes come from the
 * network. Refusals are -EINVAL (a field names the problem in the log) and
 * leave `img` untouched; -ENOMEM. Decoding a delta needs the picture the
 * server encoded it against, i.e. the viewer's previous Frame applied.
 */
int om_fcodec_apply(struct om_fcodec_image *img,
		    const struct om_fcodec_frame *f, struct om_log *log);

#endif
