/*
 * FRAME_PACKED's colour: the rectangle as a baseline JPEG from
 * libjpeg-turbo, and the viewer's strict decode of it.
 */
#include "config.h"

#include <errno.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jpeglib.h>

#include "fcodec_jpeg.h"
#include "fcodec_priv.h"

/* libjpeg reports by calling error_exit, which must not return. */
struct jerr {
	struct jpeg_error_mgr mgr;
	jmp_buf jump;
	char msg[JMSG_LENGTH_MAX];
	unsigned char *buf;	/* compression: jpeg_mem_dest's, survives a jump */
	unsigned long n;
};

static void
jerr_exit(j_common_ptr ci)
{
	struct jerr *e = (struct jerr *)ci->err;

	(*ci->err->format_message)(ci, e->msg);
	longjmp(e->jump, 1);
}

/* Warnings (corrupt data) are kept, never printed: core does not print. */
static void
jerr_output(j_common_ptr ci)
{
	struct jerr *e = (struct jerr *)ci->err;

	(*ci->err->format_message)(ci, e->msg);
}

static void
jerr_init(struct jerr *e)
{
	jpeg_std_error(&e->mgr);
	e->mgr.error_exit = jerr_exit;
	e->mgr.output_message = jerr_output;
	e->msg[0] = '\0';
}

int
om_fcodec_rgb_pack(const struct om_fcodec_image *cur,
		   const struct om_fcodec_rect *r, int quality,
		   uint8_t **out, size_t *len, struct om_log *log)
{
	struct jpeg_compress_struct ci;
	struct jerr e = { .buf = NULL };

	if (!om__fcodec_rect_inside(cur, r) || quality < 1 || quality > 100) {
		om_log_error(log, "colour pack: rectangle %ux%u+%u+%u or "
			     "quality %d outside the %ux%u picture", r->w, r->h,
			     r->x, r->y, quality, cur->cols, cur->rows);
		return -EINVAL;
	}
	if (!r->w || !r->h) {
		if (!(*out = malloc(1)))
			return -ENOMEM;
		*len = 0;
		return 0;
	}
	jerr_init(&e);
	ci.err = &e.mgr;
	if (setjmp(e.jump)) {
		om_log_error(log, "colour pack: libjpeg: %s", e.msg);
		jpeg_destroy_compress(&ci);
		free(e.buf);
		return -EIO;
	}
	jpeg_create_compress(&ci);
	jpeg_mem_dest(&ci, &e.buf, &e.n);
	ci.image_width = r->w;
	ci.image_height = r->h;
	ci.input_components = 3;
	ci.in_color_space = JCS_RGB;
	jpeg_set_defaults(&ci);		/* baseline, YCbCr 4:2:0, Huffman */
	jpeg_set_quality(&ci, quality, TRUE);
	ci.dct_method = JDCT_ISLOW;
	jpeg_start_compress(&ci, TRUE);
	while (ci.next_scanline < ci.image_height) {
		JSAMPROW row = (JSAMPROW)&cur->rgb[3 * ((size_t)(r->y +
			ci.next_scanline) * cur->cols + r->x)];

		jpeg_write_scanlines(&ci, &row, 1);
	}
	jpeg_finish_compress(&ci);
	jpeg_destroy_compress(&ci);
	*out = e.buf;
	*len = e.n;
	return 0;
}

int
om__fcodec_rgb_unpack(const struct om_fcodec_frame *f, uint8_t *rgb,
		      struct om_log *log)
{
	struct jpeg_decompress_struct ci;
	struct jerr e;
	const char *why = NULL;

	jerr_init(&e);
	ci.err = &e.mgr;
	if (setjmp(e.jump)) {
		om_log_error(log, "Frame.rgb: not a usable JPEG (%zu bytes): "
			     "%s", f->rgb_len, e.msg);
		jpeg_destroy_decompress(&ci);
		return -EINVAL;
	}
	jpeg_create_decompress(&ci);
	jpeg_mem_src(&ci, f->rgb, (unsigned long)f->rgb_len);
	if (jpeg_read_header(&ci, TRUE) != JPEG_HEADER_OK)
		why = "no image";
	else if (ci.image_width != f->rect.w || ci.image_height != f->rect.h)
		why = "size differs from the rectangle";
	else if (ci.num_components != 3 || ci.jpeg_color_space != JCS_YCbCr)
		why = "not three-component YCbCr";
	else if (ci.progressive_mode)
		why = "progressive, expected baseline";
	if (why) {
		om_log_error(log, "Frame.rgb: JPEG %ux%u, %d components: %s "
			     "(rectangle %ux%u)", ci.image_width,
			     ci.image_height, ci.num_components, why,
			     f->rect.w, f->rect.h);
		jpeg_destroy_decompress(&ci);
		return -EINVAL;
	}
	ci.out_color_space = JCS_RGB;
	ci.dct_method = JDCT_ISLOW;
	jpeg_start_decompress(&ci);
	while (ci.output_scanline < ci.output_height) {
		JSAMPROW row = &rgb[3 * (size_t)ci.output_scanline * f->rect.w];

		jpeg_read_scanlines(&ci, &row, 1);
	}
	jpeg_finish_decompress(&ci);
	if (ci.err->num_warnings) {
		om_log_error(log, "Frame.rgb: corrupt JPEG data (%zu bytes): "
			     "%s", f->rgb_len, e.msg);
		jpeg_destroy_decompress(&ci);
		return -EINVAL;
	}
	jpeg_destroy_decompress(&ci);
	return 0;
}
