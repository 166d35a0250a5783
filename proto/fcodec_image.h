/*
 * The frame codec's types (fcodec.h), a header of their own so that
 * fcodec_jpeg.c, which codes the colour of a rectangle, needs nothing of
 * fcodec.c's range coder and viewer's decoder.
 */
#ifndef OM_FCODEC_IMAGE_H
#define OM_FCODEC_IMAGE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* The values of omote.proto's FrameCodec. */
enum om_fcodec {
	OM_FCODEC_RAW = 0,
	OM_FCODEC_PACKED = 1,
};

/* A picture: cols x rows, row-major; range 0 = no data; rgb 3 per pixel. */
struct om_fcodec_image {
	uint32_t cols, rows;
	uint16_t *range;
	uint8_t *rgb;
};

/* Columns [x, x + w), rows [y, y + h). */
struct om_fcodec_rect {
	uint32_t x, y, w, h;
};

/* One received Frame's picture data (borrowed bytes). */
struct om_fcodec_frame {
	enum om_fcodec codec;
	bool key;
	struct om_fcodec_rect rect;
	const uint8_t *range, *rgb;
	size_t range_len, rgb_len;
};

#endif
