/*
 * FRAME_PACKED (see fcodec.h and proto/omote.proto): range as zigzagged
 * residuals of a left-neighbour prediction of (picture - base), a byte each
 * (three when large), deflated (fcodec_deflate.c); colour as a baseline
 * JPEG from libjpeg-turbo (fcodec_jpeg.c). And the viewer's side, which
 * checks every length, since the bytes come from the network.
 */
#include "config.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <immintrin.h>
#include <zlib.h>

#include "fcodec.h"
#include "fcodec_priv.h"

static inline bool
differs(const struct om_fcodec_image *cur, const struct om_fcodec_image *base,
	size_t i)
{
	const uint8_t *c = &cur->rgb[3 * i];

	if (!base)
		return cur->range[i] || c[0] || c[1] || c[2];
	return cur->range[i] != base->range[i] || c[0] != base->rgb[3 * i] ||
	       c[1] != base->rgb[3 * i + 1] || c[2] != base->rgb[3 * i + 2];
}

void
om_fcodec_rect(const struct om_fcodec_image *cur,
	       const struct om_fcodec_image *base, struct om_fcodec_rect *out)
{
	size_t cols = cur->cols, rows = cur->rows;
	size_t c0 = cols, r0 = rows, c1 = 0, r1 = 0;

	/* per row, only the unchanged margins are scanned: from each end */
	for (size_t r = 0; r < rows; r++) {
		size_t row = r * cols, lo = 0, hi = cols;

		while (lo < cols && !differs(cur, base, row + lo))
			lo++;
		if (lo == cols)
			continue;
		while (hi > lo + 1 && !differs(cur, base, row + hi - 1))
			hi--;
		c0 = lo < c0 ? lo : c0;
		c1 = hi > c1 ? hi : c1;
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

/* d of pixel x of a row: cur - base (mod 2^16). */
static inline uint16_t
diff_at(const uint16_t *v, const uint16_t *b, size_t x)
{
	return (uint16_t)(v[x] - (b ? b[x] : 0));
}

/*
 * Codes the residuals of pixels [x0, x1) of a row into out (at most 3
 * bytes a pixel): the zigzag of d - prediction, predicted from the left
 * neighbour, pixel x0 from `prev`. Returns the bytes written.
 */
static size_t
residual_span(const uint16_t *v, const uint16_t *b, size_t x0, size_t x1,
	      uint16_t prev, uint8_t *out)
{
	size_t k = 0;

	for (size_t x = x0; x < x1; x++) {
		uint16_t d = diff_at(v, b, x);
		uint16_t e = zigzag((uint16_t)(d - prev));

		prev = d;
		if (e < 255) {
			out[k++] = (uint8_t)e;
			continue;
		}
		out[k++] = 255;
		out[k++] = (uint8_t)e;
		out[k++] = (uint8_t)(e >> 8);
	}
	return k;
}

/*
 * residual_span of pixels [1, w), 16 a step: a step whose residuals all
 * fit a byte is stored at once, any other goes through residual_span.
 * zigzag(e) is (e << 1) ^ (e >> 15), the shift arithmetic.
 */
__attribute__((target("avx2"))) static size_t
residual_avx2(const uint16_t *v, const uint16_t *b, size_t w, uint8_t *out)
{
	const __m256i most = _mm256_set1_epi16(254);
	size_t x = 1, k = 0;

	for (; x + 16 <= w; x += 16) {
		__m256i c = _mm256_loadu_si256((const __m256i *)(v + x));
		__m256i p = _mm256_loadu_si256((const __m256i *)(v + x - 1));
		__m256i e, z;

		if (b) {
			c = _mm256_sub_epi16(c, _mm256_loadu_si256(
				(const __m256i *)(b + x)));
			p = _mm256_sub_epi16(p, _mm256_loadu_si256(
				(const __m256i *)(b + x - 1)));
		}
		e = _mm256_sub_epi16(c, p);
		z = _mm256_xor_si256(_mm256_slli_epi16(e, 1),
				     _mm256_srai_epi16(e, 15));
		if (_mm256_movemask_epi8(_mm256_cmpeq_epi16(
			    _mm256_max_epu16(z, most), most)) != -1) {
			k += residual_span(v, b, x, x + 16,
					   diff_at(v, b, x - 1), out + k);
			continue;
		}
		/* packus works per 128-bit lane: 0xd8 puts the quads back */
		_mm_storeu_si128((__m128i *)(out + k), _mm256_castsi256_si128(
			_mm256_permute4x64_epi64(_mm256_packus_epi16(z, z),
						 0xd8)));
		k += 16;
	}
	return k + residual_span(v, b, x, w, diff_at(v, b, x - 1), out + k);
}

/*
 * Codes one row of w > 0 residuals into out: the first pixel is predicted
 * from *above (the previous row's first d, 0 for the first row), which is
 * updated. Returns the bytes written.
 */
static size_t
residual_row(const uint16_t *v, const uint16_t *b, size_t w,
	     uint16_t *above, bool simd, uint8_t *out)
{
	size_t k = residual_span(v, b, 0, simd ? 1 : w, *above, out);

	if (simd)
		k += residual_avx2(v, b, w, out + k);
	*above = diff_at(v, b, 0);
	return k;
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

/* A delta's range (a nonempty rectangle): its residuals whole, then
 * om_fcodec_rle_deflate. */
static int
range_delta(const struct om_fcodec_image *cur,
	    const struct om_fcodec_image *base,
	    const struct om_fcodec_rect *r, bool simd, uint8_t **out,
	    size_t *len)
{
	uint8_t *res = malloc(3 * (size_t)r->w * r->h);
	uint16_t above = 0;
	size_t k = 0;
	int rc;

	if (!res)
		return -ENOMEM;
	for (size_t y = 0; y < r->h; y++) {
		size_t row = (r->y + y) * cur->cols + r->x;

		k += residual_row(&cur->range[row], &base->range[row], r->w,
				  &above, simd, res + k);
	}
	rc = om_fcodec_rle_deflate(res, k, simd ? OM_KERNEL_AVX2 :
				   OM_KERNEL_PORTABLE, out, len);
	free(res);
	return rc;
}

int
om_fcodec_range_pack(const struct om_fcodec_image *cur,
		     const struct om_fcodec_image *base,
		     const struct om_fcodec_rect *r, int level,
		     uint8_t **out, size_t *len, struct om_log *log)
{
	return om_fcodec_range_pack_kernel(cur, base, r, level,
					   OM_KERNEL_AUTO, out, len, log);
}

int
om_fcodec_range_pack_kernel(const struct om_fcodec_image *cur,
			    const struct om_fcodec_image *base,
			    const struct om_fcodec_rect *r, int level,
			    enum om_kernel kernel, uint8_t **out, size_t *len,
			    struct om_log *log)
{
	size_t n = (size_t)r->w * r->h, cap = n / 4 + 64;
	size_t chunk_cap = 3 * (size_t)r->w > 65536 ? 3 * (size_t)r->w : 65536;
	uint8_t *chunk = NULL, *z;
	uint16_t above = 0;
	z_stream zs = { 0 };
	bool simd = kernel == OM_KERNEL_AVX2 ||
		(kernel == OM_KERNEL_AUTO && __builtin_cpu_supports("avx2"));
	int ret = -ENOMEM;

	if (!om__fcodec_rect_inside(cur, r) || level < 0 || level > 9) {
		om_log_error(log, "range pack: rectangle %ux%u+%u+%u or level "
			     "%d outside the %ux%u picture", r->w, r->h, r->x,
			     r->y, level, cur->cols, cur->rows);
		return -EINVAL;
	}
	if (kernel == OM_KERNEL_AVX2 && !__builtin_cpu_supports("avx2"))
		return -ENOTSUP;
	if (base && n)
		return range_delta(cur, base, r, simd, out, len);
	if (!(z = malloc(cap)))
		return -ENOMEM;
	if (!n) {
		*out = z;
		*len = 0;
		return 0;
	}
	if (!(chunk = malloc(chunk_cap))) {
		free(z);
		return -ENOMEM;
	}
	/* A key frame's residuals have repeated patterns: level 1's default
	 * matching codes them in 20 % fewer bytes than Z_RLE (demo avatar). */
	if (deflateInit2(&zs, level, Z_DEFLATED, 15, 8,
			 Z_DEFAULT_STRATEGY) != Z_OK) {
		free(chunk);
		free(z);
		return -ENOMEM;
	}
	zs.next_out = z;
	zs.avail_out = (uInt)cap;
	/* rows are coded into a chunk, deflated when the next might not fit */
	for (size_t y = 0, k = 0; y < r->h; y++) {
		size_t row = (r->y + y) * cur->cols + r->x;

		k += residual_row(&cur->range[row], NULL, r->w, &above, simd,
				  chunk + k);
		if (y + 1 < r->h && k + 3 * (size_t)r->w <= chunk_cap)
			continue;
		if ((ret = deflate_chunk(&zs, chunk, k, y + 1 == r->h, &z,
					 &cap)) < 0)
			goto err;
		k = 0;
	}
	free(chunk);
	*len = zs.total_out;
	*out = z;
	deflateEnd(&zs);
	return 0;
err:
	deflateEnd(&zs);
	free(chunk);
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
	if (!om__fcodec_rect_inside(img, r)) {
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
		    (ret = om__fcodec_rgb_unpack(f, rgb, log)) < 0)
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
