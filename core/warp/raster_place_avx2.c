/*
 * The raster's per-vertex pass with AVX2 (kernels.h): blocks of eight. Built
 * with -mavx2 in its own library (meson.build); only ops.c's table calls
 * it, on a CPU that has AVX2.
 */
#include "config.h"

#include <immintrin.h>
#include <string.h>

#include "pass_x86.h"
#include "raster_place.h"

/* The inverse: stores the lanes of `mask` of x, y, z interleaved at p. */
static inline void
int3_store(float *p, __m256 x, __m256 y, __m256 z, __m256i mask)
{
	/* output vector k, element j holds lane (8k + j) / 3, channel
	 * (8k + j) % 3 */
	static const int32_t lane[3][8] = {
		{ 0, 0, 0, 1, 1, 1, 2, 2 },
		{ 2, 3, 3, 3, 4, 4, 4, 5 },
		{ 5, 5, 6, 6, 6, 7, 7, 7 },
	};

	for (int k = 0; k < 3; k++) {
		__m256i idx = _mm256_loadu_si256((const __m256i *)lane[k]);
		__m256 px = _mm256_permutevar8x32_ps(x, idx);
		__m256 py = _mm256_permutevar8x32_ps(y, idx);
		__m256 pz = _mm256_permutevar8x32_ps(z, idx);
		/* channel of element j: (8k + j) % 3 */
		__m256 o = k == 0 ? _mm256_blend_ps(_mm256_blend_ps(px, py, 0x92),
						     pz, 0x24) :
			   k == 1 ? _mm256_blend_ps(_mm256_blend_ps(px, py, 0x24),
						     pz, 0x49) :
				    _mm256_blend_ps(_mm256_blend_ps(px, py, 0x49),
						     pz, 0x92);

		_mm256_maskstore_ps(p + 8 * k,
				    _mm256_permutevar8x32_epi32(mask, idx), o);
	}
}

/*
 * A block: the image-domain vertices v .. v + k - 1 (k <= 8, lanes = the low k
 * bits) on consecutive pixels of one row, at columns 2 .. cols - 3. place_prep
 * and place_finish do the same float operations as om__raster_place_scalar in
 * the same order (no FMA contraction), so the frame is identical. Gathers are
 * slow here (~4 ns each, even from L1), so there are none: a resampled vertex's
 * bilinear cell starts at an offset of -2 .. 1 pixels in column and row from
 * its own pixel, the field is smooth, so a block holds one or a few offsets,
 * and each is a set of unaligned row loads shared by the lanes that use it. The
 * lanes past k read pixels and vertices that are not theirs, within the buffers
 * (om__raster_place_avx2 sees to that), and are masked off. What place_prep
 * finds of a block for place_finish: its tiers as lane masks and, for the
 * resampled lanes, the bilinear cells.
 */
struct place_blk {
	size_t v, px0;
	int c0i, ri, mmask, smask, nmask, bmask, lmask;
	__m256 dc, dr, dz, moved, t_small, t_near, bil, first, fc, fr;
	__m256i cls;	/* cell offsets, row * cols + column */
};

/* The first half of a block: everything that only reads. om__raster_place_avx2
 * runs it for the next block before it finishes this one, so that the
 * next block's chain of latencies (disp, scale, floor, offset) overlaps
 * this one's loads and stores. */
__attribute__((always_inline)) static inline void
place_prep(const struct om_synth *synth, size_t v, int lanes, float eps,
	   float inv_c, float inv_r, struct place_blk *b)
{
	static const int32_t lane_bits[8] = { 1, 2, 4, 8, 16, 32, 64, 128 };
	const struct om_warp *warp = synth->warp;
	const int cols = warp->scan->cols;
	const __m256i bits = _mm256_loadu_si256((const __m256i *)lane_bits);
	__m256 dx, dy, n2;

	b->v = v;
	b->px0 = warp->region[v];
	b->c0i = warp->region_cr[v * 2];
	b->ri = warp->region_cr[v * 2 + 1];
	deint3(synth->disp + v * 3, &dx, &dy, &b->dz);
	n2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx),
					 _mm256_mul_ps(dy, dy)),
			   _mm256_mul_ps(b->dz, b->dz));
	b->moved = _mm256_and_ps(
		_mm256_cmp_ps(n2, _mm256_set1_ps(eps * eps), _CMP_GT_OQ),
		_mm256_castsi256_ps(_mm256_cmpeq_epi32(
			_mm256_and_si256(_mm256_set1_epi32(lanes), bits), bits)));
	b->mmask = _mm256_movemask_ps(b->moved);
	if (!b->mmask)
		return;

	const __m256 sign = _mm256_set1_ps(-0.0f);
	__m256 dc = _mm256_mul_ps(dx, _mm256_set1_ps(inv_c));
	__m256 dr = _mm256_mul_ps(dy, _mm256_set1_ps(inv_r));
	__m256 adc = _mm256_andnot_ps(sign, dc), adr = _mm256_andnot_ps(sign, dr);
	__m256 q = _mm256_set1_ps((float)SMALL_PX);
	__m256 small = _mm256_and_ps(_mm256_cmp_ps(adc, q, _CMP_LE_OQ),
				     _mm256_cmp_ps(adr, q, _CMP_LE_OQ));
	__m256 np = _mm256_set1_ps((float)NEAR_PX);
	__m256 nearby = _mm256_and_ps(_mm256_cmp_ps(adc, np, _CMP_LT_OQ),
				      _mm256_cmp_ps(adr, np, _CMP_LT_OQ));
	__m128i in8 = _mm_loadl_epi64((const __m128i *)(warp->interior + v));
	__m256 inner = _mm256_castsi256_ps(_mm256_cmpgt_epi32(
		_mm256_cvtepu8_epi32(in8), _mm256_setzero_si256()));
	__m256 cv = _mm256_add_ps(_mm256_set1_ps((float)b->c0i),
				  _mm256_setr_ps(0, 1, 2, 3, 4, 5, 6, 7));
	__m256 rv = _mm256_set1_ps((float)b->ri);
	__m256 sc = _mm256_sub_ps(cv, dc), sr = _mm256_sub_ps(rv, dr);
	__m256 flc = _mm256_floor_ps(sc), flr = _mm256_floor_ps(sr);

	b->dc = dc;
	b->dr = dr;
	b->t_small = _mm256_and_ps(b->moved, small);
	b->t_near = _mm256_andnot_ps(small, _mm256_and_ps(
		b->moved, _mm256_and_ps(nearby, inner)));
	b->bil = _mm256_or_ps(b->t_near, _mm256_and_ps(b->t_small, inner));
	b->first = _mm256_andnot_ps(inner, b->t_small);
	b->smask = _mm256_movemask_ps(b->t_small);
	b->nmask = _mm256_movemask_ps(b->t_near);
	b->bmask = _mm256_movemask_ps(b->bil);
	b->lmask = b->mmask & ~(b->smask | b->nmask);
	b->fc = _mm256_sub_ps(sc, flc);
	b->fr = _mm256_sub_ps(sr, flr);
	/* the cell's offset from the lane's own pixel, row * cols + column
	 * (each in -2 .. 1): the lanes that share it share the loads */
	b->cls = _mm256_add_epi32(
		_mm256_mullo_epi32(_mm256_cvtps_epi32(_mm256_sub_ps(flr, rv)),
				   _mm256_set1_epi32(cols)),
		_mm256_cvtps_epi32(_mm256_sub_ps(flc, cv)));
}

/* The second half: the resampled range and colour, the first-order range,
 * the stores and the bookkeeping of place_note. */
__attribute__((always_inline)) static inline void
place_finish(struct om_synth *synth, struct om_scan *out,
	     const struct place_blk *b, struct place_acc *acc)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	const size_t v = b->v, px0 = b->px0;
	const int c0i = b->c0i, cols = scan->cols;
	uint8_t *tmap = synth->tier + (size_t)b->ri * synth->tier_stride + c0i;
	const __m256 one = _mm256_set1_ps(1.0f);
	const float *g = scan->range + px0;
	__m256 res = _mm256_setzero_ps();	/* MOVE_LARGE lanes: 0 */

	if (!b->mmask) {
		memset(tmap, MOVE_NONE, 8);
		return;
	}
	if (b->bmask) {
		__m256 r00 = one, r01 = one, r10 = one, r11 = one;
		__m256 t00[3], t01[3], t10[3], t11[3];

		for (int k = 0; k < 3; k++)
			t00[k] = t01[k] = t10[k] = t11[k] = one;
		for (int m = b->bmask; m;) {
			/* a lane's offset by a permute, not through memory,
			 * which would wait on the store */
			__m256i oo = _mm256_permutevar8x32_epi32(
				b->cls, _mm256_set1_epi32(__builtin_ctz(m)));
			__m256 in = _mm256_and_ps(b->bil, _mm256_castsi256_ps(
				_mm256_cmpeq_epi32(b->cls, oo)));
			ptrdiff_t o = _mm_cvtsi128_si32(_mm256_castsi256_si128(oo));
			const float *c = g + o;

			r00 = _mm256_blendv_ps(r00, _mm256_loadu_ps(c), in);
			r01 = _mm256_blendv_ps(r01, _mm256_loadu_ps(c + 1), in);
			r10 = _mm256_blendv_ps(r10, _mm256_loadu_ps(c + cols), in);
			r11 = _mm256_blendv_ps(r11, _mm256_loadu_ps(c + cols + 1),
					       in);
			if (_mm256_movemask_ps(_mm256_and_ps(in, b->t_near))) {
				const float *t = synth->rgb + (px0 + o) * 3;
				__m256 x[3];

				deint3(t, &x[0], &x[1], &x[2]);
				for (int k = 0; k < 3; k++)
					t00[k] = _mm256_blendv_ps(t00[k], x[k], in);
				deint3(t + 3, &x[0], &x[1], &x[2]);
				for (int k = 0; k < 3; k++)
					t01[k] = _mm256_blendv_ps(t01[k], x[k], in);
				deint3(t + cols * 3, &x[0], &x[1], &x[2]);
				for (int k = 0; k < 3; k++)
					t10[k] = _mm256_blendv_ps(t10[k], x[k], in);
				deint3(t + cols * 3 + 3, &x[0], &x[1], &x[2]);
				for (int k = 0; k < 3; k++)
					t11[k] = _mm256_blendv_ps(t11[k], x[k], in);
			}
			m &= ~_mm256_movemask_ps(in);
		}
		__m256 w0 = _mm256_mul_ps(_mm256_sub_ps(one, b->fc),
					  _mm256_sub_ps(one, b->fr));
		__m256 w1 = _mm256_mul_ps(b->fc, _mm256_sub_ps(one, b->fr));
		__m256 w2 = _mm256_mul_ps(_mm256_sub_ps(one, b->fc), b->fr);
		__m256 w3 = _mm256_mul_ps(b->fc, b->fr);
		__m256 s = _mm256_mul_ps(w0, r00);

		s = _mm256_add_ps(s, _mm256_mul_ps(w1, r01));
		s = _mm256_add_ps(s, _mm256_mul_ps(w2, r10));
		s = _mm256_add_ps(s, _mm256_mul_ps(w3, r11));
		res = _mm256_blendv_ps(res, _mm256_add_ps(s, b->dz), b->bil);
		if (b->nmask) {
			__m256 rgb[3];

			for (int k = 0; k < 3; k++) {
				__m256 a = _mm256_mul_ps(w0, t00[k]);

				a = _mm256_add_ps(a, _mm256_mul_ps(w1, t01[k]));
				a = _mm256_add_ps(a, _mm256_mul_ps(w2, t10[k]));
				rgb[k] = _mm256_add_ps(a, _mm256_mul_ps(w3, t11[k]));
			}
			int3_store(out->rgb + px0 * 3, rgb[0], rgb[1], rgb[2],
				   _mm256_castps_si256(b->t_near));
		}
	}
	if (_mm256_movemask_ps(b->first)) {
		/* next to a hole or the slit: first-order range */
		const float *gr = warp->grad + v * 2;
		__m256 ga = _mm256_loadu_ps(gr), gb = _mm256_loadu_ps(gr + 8);
		__m256 ev = _mm256_shuffle_ps(ga, gb, _MM_SHUFFLE(2, 0, 2, 0));
		__m256 od = _mm256_shuffle_ps(ga, gb, _MM_SHUFFLE(3, 1, 3, 1));
		/* shuffle works per 128-bit half: 0 2 8 10 | 4 6 12 14 */
		__m256 g0 = _mm256_castpd_ps(_mm256_permute4x64_pd(
			_mm256_castps_pd(ev), _MM_SHUFFLE(3, 1, 2, 0)));
		__m256 g1 = _mm256_castpd_ps(_mm256_permute4x64_pd(
			_mm256_castps_pd(od), _MM_SHUFFLE(3, 1, 2, 0)));
		__m256 f = _mm256_add_ps(_mm256_loadu_ps(g), b->dz);

		f = _mm256_sub_ps(f, _mm256_mul_ps(g0, b->dc));
		f = _mm256_sub_ps(f, _mm256_mul_ps(g1, b->dr));
		res = _mm256_blendv_ps(res, f, b->first);
	}
	_mm256_maskstore_ps(out->range + px0, _mm256_castps_si256(b->moved), res);

	/* the block's tiers */
	__m256i tier = _mm256_and_si256(_mm256_castps_si256(b->moved),
					_mm256_set1_epi32(MOVE_LARGE));
	__m128i t16;

	tier = _mm256_blendv_epi8(tier, _mm256_set1_epi32(MOVE_SMALL),
				  _mm256_castps_si256(b->t_small));
	tier = _mm256_blendv_epi8(tier, _mm256_set1_epi32(MOVE_NEAR),
				  _mm256_castps_si256(b->t_near));
	t16 = _mm_packs_epi32(_mm256_castsi256_si128(tier),
			      _mm256_extracti128_si256(tier, 1));
	_mm_storel_epi64((__m128i *)tmap, _mm_packus_epi16(t16, t16));
	place_count(synth, acc, v, c0i, b->ri, b->mmask, b->smask, b->nmask,
		    b->lmask);
}

/* Vertices v .. end - 1 of the image domain, in blocks of up to eight along a
 * row, each prepared one block ahead; om__raster_place_scalar takes the two
 * columns at each end of a row (their cells wrap around the cylinder), the
 * first and last rows, and a short block whose lanes past its end would read
 * past the scan's, after the pending block (large[] ascends). */
void
om__raster_place_avx2(struct om_synth *synth, struct om_scan *out, size_t v,
		      size_t end, float eps, float inv_c, float inv_r,
		      struct place_acc *acc)
{
	const struct om_warp *warp = synth->warp;
	const int cols = warp->scan->cols, rows = warp->scan->rows;
	const size_t npx = (size_t)cols * rows;
	struct place_blk blk[2];
	int cur = 0;
	bool pending = false;

	while (v < end) {
		int k = place_block(warp, v, end, 8);

		if (!k) {
			if (pending)
				place_finish(synth, out, &blk[cur], acc);
			pending = false;
			om__raster_place_scalar(synth, out, v++, eps, inv_c,
						inv_r, acc);
			continue;
		}
		/* a short block's lanes read up to two rows and 9 pixels on */
		if (k < 8 && warp->region[v] + 2 * (size_t)cols + 10 > npx) {
			if (pending)
				place_finish(synth, out, &blk[cur], acc);
			pending = false;
			for (int l = 0; l < k; l++)
				om__raster_place_scalar(synth, out, v + l, eps,
							inv_c, inv_r, acc);
		} else {
			place_prep(synth, v, (1 << k) - 1, eps, inv_c, inv_r,
				   &blk[cur ^ 1]);
			if (pending)
				place_finish(synth, out, &blk[cur], acc);
			cur ^= 1;
			pending = true;
		}
		v += k;
	}
	if (pending)
		place_finish(synth, out, &blk[cur], acc);
}
