/*
 * FRAME_PACKED (see fcodec.h and proto/omote.proto): range as zigzagged
 * residuals of a left-neighbour prediction of (picture - base), a byte each
 * (three when large), deflated with zlib; colour as a baseline JPEG from
 * libjpeg-turbo. And the viewer's side, which checks every length, since
 * the bytes come from the network.
 */
#include "config.h"

#include <errno.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jpeglib.h>
#include <zlib.h>

#include "core/fcodec.h"

static bool
rect_inside(const struct om_fcodec_image *img, const struct om_fcodec_rect *r)
{
	return (uint64_t)r->x + r->w <= img->cols &&
	       (uint64_t)r->y + r->h <= img->rows;
}

void
om_fcodec_rect(const struct om_fcodec_image *cur,
	       const struct om_fcodec_image *base, struct om_fcodec_rect *out)
{
	size_t cols = cur->cols, rows = cur->rows;
	size_t c0 = cols, r0 = rows, c1 = 0, r1 = 0;
	static const uint8_t zero[3];

	for (size_t r = 0; r < rows; r++) {
		const uint16_t *v = &cur->range[r * cols];
		const uint8_t *c = &cur->rgb[3 * r * cols];
		size_t first = cols, last = 0;

		for (size_t x = 0; x < cols; x++) {
			size_t i = r * cols + x;
			bool same = base ?
				v[x] == base->range[i] &&
				!memcmp(&c[3 * x], &base->rgb[3 * i], 3) :
				!v[x] && !memcmp(&c[3 * x], zero, 3);

			if (same)
				continue;
			first = x < first ? x : first;
			last = x + 1;
		}
		if (first == cols)
			continue;
		c0 = first < c0 ? first : c0;
		c1 = last > c1 ? last : c1;
		r0 = r < r0 ? r : r0;
		r1 = r + 1;
	}
	if (c1 <= c0)
		c0 = c1 = r0 = r1 = 0;
	out->x = (uint32_t)c0;
	out->y = (uint32_t)r0;
	out->w = (uint32_t)(c1 - c0);
	out->h = (uint32_t)(r1 - r0);
}

/* --- range: prediction, planes, zlib ------------------------------------ */

static uint16_t
zigzag(uint16_t e)
{
	int16_t s = (int16_t)e;

	return (uint16_t)(s >= 0 ? 2 * s : -2 * s - 1);
}

static uint16_t
unzigzag(uint16_t z)
{
	return (uint16_t)(z & 1 ? -(int)((z + 1u) >> 1) : (int)(z >> 1));
}

/*
 * The residual of pixel i of the rectangle's row-major order, z[i]: the
 * zigzag of d - prediction, d = cur - base (mod 2^16), predicted from the
 * left neighbour (the first column from the one above, pixel 0 from 0).
 */
struct residuals {
	const struct om_fcodec_image *cur, *base;
	const struct om_fcodec_rect *r;
	size_t y, x;		/* the next pixel */
	uint16_t prev, above;
};

static uint16_t
residual_next(struct residuals *s)
{
	size_t i = (s->r->y + s->y) * s->cur->cols + s->r->x + s->x;
	uint16_t d = (uint16_t)(s->cur->range[i] -
				(s->base ? s->base->range[i] : 0));
	uint16_t e;

	if (!s->x)
		s->prev = s->above;
	e = zigzag((uint16_t)(d - s->prev));
	if (!s->x)
		s->above = d;
	s->prev = d;
	if (++s->x == s->r->w) {
		s->x = 0;
		s->y++;
	}
	return e;
}

/* Deflates `len` bytes, growing *out (capacity *cap) as needed. */
static int
deflate_chunk(z_stream *zs, const uint8_t *in, size_t len, bool last,
	      uint8_t **out, size_t *cap)
{
	int zr;

	zs->next_in = (Bytef *)in;
	zs->avail_in = (uInt)len;
	do {
		if (!zs->avail_out) {
			uint8_t *p = realloc(*out, 2 * *cap);

			if (!p)
				return -ENOMEM;
			*out = p;
			zs->next_out = p + *cap;
			zs->avail_out = (uInt)*cap;
			*cap *= 2;
		}
		zr = deflate(zs, last ? Z_FINISH : Z_NO_FLUSH);
		if (zr == Z_STREAM_ERROR)
			return -EIO;
	} while (zs->avail_in || !zs->avail_out || (last && zr != Z_STREAM_END));
	return 0;
}

int
om_fcodec_range_pack(const struct om_fcodec_image *cur,
		     const struct om_fcodec_image *base,
		     const struct om_fcodec_rect *r, int level,
		     uint8_t **out, size_t *len, struct om_log *log)
{
	size_t n = (size_t)r->w * r->h, cap = n / 4 + 64;
	uint8_t chunk[16384], *z;
	z_stream zs = { 0 };
	int ret = -ENOMEM;

	if (!rect_inside(cur, r) || level < 0 || level > 9) {
		om_log_error(log, "range pack: rectangle %ux%u+%u+%u or level "
			     "%d outside the %ux%u picture", r->w, r->h, r->x,
			     r->y, level, cur->cols, cur->rows);
		return -EINVAL;
	}
	if (!(z = malloc(cap)))
		return -ENOMEM;
	if (!n) {
		*out = z;
		*len = 0;
		return 0;
	}
	/* A delta's residuals are mostly 0 and +-1: Z_RLE codes them in 20 %
	 * fewer bytes than level 1's default matching (demo avatar), but a
	 * key frame's, with their repeated patterns, in 20 % more. */
	if (deflateInit2(&zs, level, Z_DEFLATED, 15, 8,
			 base ? Z_RLE : Z_DEFAULT_STRATEGY) != Z_OK) {
		free(z);
		return -ENOMEM;
	}
	zs.next_out = z;
	zs.avail_out = (uInt)cap;
	/* one byte per residual below 255, else 255 and two bytes (LE) */
	{
		struct residuals s = { cur, base, r, 0, 0, 0, 0 };

		for (size_t i = 0; i < n;) {
			size_t k = 0;

			for (; k + 3 <= sizeof(chunk) && i < n; i++) {
				uint16_t e = residual_next(&s);

				if (e < 255) {
					chunk[k++] = (uint8_t)e;
					continue;
				}
				chunk[k++] = 255;
				chunk[k++] = (uint8_t)e;
				chunk[k++] = (uint8_t)(e >> 8);
			}
			if ((ret = deflate_chunk(&zs, chunk, k, i == n, &z,
						 &cap)) < 0)
				goto err;
		}
	}
	*len = zs.total_out;
	*out = z;
	deflateEnd(&zs);
	return 0;
err:
	deflateEnd(&zs);
	free(z);
	return ret;
}

/* Inflates Frame.range into d (n differences against the base). */
static int
range_unpack(const struct om_fcodec_frame *f, uint16_t *d,
	     struct om_log *log)
{
	size_t n = (size_t)f->rect.w * f->rect.h, k = 0, i = 0;
	/* at most 3 bytes a pixel; one more shows a stream that is longer */
	uLongf got = (uLongf)(3 * n + 1);
	uLong used = (uLong)f->range_len;
	uint8_t *b = malloc(3 * n + 1);
	uint16_t above = 0, prev = 0;
	const char *why = NULL;
	int zr;

	if (!b)
		return -ENOMEM;
	zr = uncompress2(b, &got, f->range, &used);
	if (zr == Z_MEM_ERROR) {
		free(b);
		return -ENOMEM;
	}
	if (zr == Z_DATA_ERROR)
		why = "corrupt or truncated zlib data";
	else if (zr == Z_BUF_ERROR && got == 3 * n + 1)
		why = "inflates to more than 3 bytes a pixel";
	else if (zr != Z_OK)
		why = "incomplete zlib stream";
	else if (used != f->range_len)
		why = "bytes after the zlib stream";
	for (; !why && i < n; i++) {
		uint16_t e;

		if (k < got && b[k] < 255) {
			e = b[k++];
		} else if (k + 3 <= got) {
			e = (uint16_t)(b[k + 1] | b[k + 2] << 8);
			k += 3;
		} else {
			why = "inflates to too few residuals";
			break;
		}
		if (i % f->rect.w == 0)
			prev = above;
		d[i] = (uint16_t)(prev + unzigzag(e));
		if (i % f->rect.w == 0)
			above = d[i];
		prev = d[i];
	}
	if (!why && k != got)
		why = "inflates to more residuals than the rectangle holds";
	free(b);
	if (why) {
		om_log_error(log, "Frame.range: %s (%zu bytes for %ux%u)", why,
			     f->range_len, f->rect.w, f->rect.h);
		return -EINVAL;
	}
	return 0;
}

/* --- colour: JPEG ----------------------------------------------------- */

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

	if (!rect_inside(cur, r) || quality < 1 || quality > 100) {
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

/*
 * Decodes Frame.rgb into rgb (w x h x 3). Only what our encoder makes is
 * accepted: a baseline (not progressive) three-component YCbCr JPEG of the
 * rectangle's size, without libjpeg warnings (corrupt or truncated data).
 */
static int
rgb_unpack(const struct om_fcodec_frame *f, uint8_t *rgb, struct om_log *log)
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

/* --- the viewer's side -------------------------------------------------- */

static int
check_frame(const struct om_fcodec_image *img, const struct om_fcodec_frame *f,
	    struct om_log *log)
{
	const struct om_fcodec_rect *r = &f->rect;
	uint64_t n = (uint64_t)r->w * r->h;

	if (f->codec != OM_FCODEC_RAW && f->codec != OM_FCODEC_PACKED) {
		om_log_error(log, "Frame.codec %d: expected FRAME_RAW (0) or "
			     "FRAME_PACKED (1)", (int)f->codec);
		return -EINVAL;
	}
	if (!rect_inside(img, r)) {
		om_log_error(log, "Frame rectangle %ux%u at (%u, %u) is outside "
			     "the %ux%u grid", r->w, r->h, r->x, r->y,
			     img->cols, img->rows);
		return -EINVAL;
	}
	if (f->codec == OM_FCODEC_RAW &&
	    (f->range_len != 2 * n || f->rgb_len != 3 * n)) {
		om_log_error(log, "Frame.range %zu bytes, Frame.rgb %zu bytes: "
			     "FRAME_RAW %ux%u needs %llu and %llu",
			     f->range_len, f->rgb_len, r->w, r->h,
			     (unsigned long long)(2 * n),
			     (unsigned long long)(3 * n));
		return -EINVAL;
	}
	if (f->codec == OM_FCODEC_PACKED && !n &&
	    (f->range_len || f->rgb_len)) {
		om_log_error(log, "Frame.range %zu bytes, Frame.rgb %zu bytes: "
			     "an empty FRAME_PACKED rectangle carries none",
			     f->range_len, f->rgb_len);
		return -EINVAL;
	}
	if (f->codec == OM_FCODEC_PACKED && n &&
	    (!f->range_len || !f->rgb_len)) {
		om_log_error(log, "Frame.%s is empty: FRAME_PACKED %ux%u needs "
			     "a zlib stream and a JPEG", !f->range_len ?
			     "range" : "rgb", r->w, r->h);
		return -EINVAL;
	}
	return 0;
}

int
om_fcodec_apply(struct om_fcodec_image *img, const struct om_fcodec_frame *f,
		struct om_log *log)
{
	const struct om_fcodec_rect *r = &f->rect;
	size_t n = (size_t)r->w * r->h, cols = img->cols;
	uint16_t *range = NULL;
	uint8_t *rgb = NULL;
	int ret;

	if ((ret = check_frame(img, f, log)) < 0)
		return ret;
	range = malloc(2 * n + 1);
	rgb = malloc(3 * n + 1);
	ret = -ENOMEM;
	if (!range || !rgb)
		goto err;
	if (f->codec == OM_FCODEC_RAW) {
		for (size_t i = 0; i < n; i++)
			range[i] = (uint16_t)(f->range[2 * i] |
					      f->range[2 * i + 1] << 8);
		memcpy(rgb, f->rgb, 3 * n);
	} else if (n) {
		if ((ret = range_unpack(f, range, log)) < 0 ||
		    (ret = rgb_unpack(f, rgb, log)) < 0)
			goto err;
		/* differences against the base: zero for a key frame */
		for (size_t y = 0; y < r->h && !f->key; y++)
			for (size_t x = 0; x < r->w; x++)
				range[y * r->w + x] += img->range[(r->y + y) *
					cols + r->x + x];
	}
	if (f->key) {
		memset(img->range, 0, (size_t)img->cols * img->rows * 2);
		memset(img->rgb, 0, (size_t)img->cols * img->rows * 3);
	}
	for (size_t y = 0; y < r->h; y++) {
		size_t dst = (r->y + y) * cols + r->x;

		memcpy(&img->range[dst], &range[y * r->w], 2 * (size_t)r->w);
		memcpy(&img->rgb[3 * dst], &rgb[3 * y * r->w], 3 * (size_t)r->w);
	}
	ret = 0;
err:
	free(range);
	free(rgb);
	return ret;
}
