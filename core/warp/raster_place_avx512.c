/*
 * The raster's per-vertex pass with AVX-512 (kernels.h). Built with -mavx512f
 * -mavx512bw -mavx512dq -mavx512vl -mbmi2 in its own library
 * (meson.build); only ops.c's table calls it, on a CPU that has them.
 */
#include "config.h"

#include <immintrin.h>

#include "pass_x86.h"
#include "raster_place.h"

/*
 * The per-vertex pass with AVX-512: blocks of up to sixteen, the same
 * float operations as om__raster_place_scalar in the same order (no FMA
 * contraction: ISO C mode), so the frame is the same bit for bit. Wider
 * blocks halve the per-block work (offsets, tiers, bookkeeping) where
 * the 512-bit units are full width; and every load of a lane's data is
 * masked, so lanes past the block read nothing and no row or buffer end
 * needs a scalar tail.
 */

/* Bit 3j, 3j + 1 and 3j + 2 set for each bit j of m: a mask of the
 * lanes of m over interleaved triples. */
static inline uint64_t
mask3(uint32_t m)
{
	uint64_t b = _pdep_u64(m, 0x249249249249ull);

	return b | b << 1 | b << 2;
}

/* x, y, z of the triples of lanes `m` of sixteen interleaved at p
 * (48 floats); the other lanes are 0 and read nothing. */
static inline void
deint3_16(const float *p, uint32_t m, __m512 *x, __m512 *y, __m512 *z)
{
	/* channel k of lane j is element 3j + k: the first 32 elements come
	 * from a and b, the rest from c */
	static const int32_t lo[3][16] = {
		{ 0, 3, 6, 9, 12, 15, 18, 21, 24, 27, 30 },
		{ 1, 4, 7, 10, 13, 16, 19, 22, 25, 28, 31 },
		{ 2, 5, 8, 11, 14, 17, 20, 23, 26, 29 },
	};
	static const int32_t hi[3][16] = {
		{ 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 17, 20, 23, 26, 29 },
		{ 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 18, 21, 24, 27, 30 },
		{ 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 16, 19, 22, 25, 28, 31 },
	};
	uint64_t m3 = mask3(m);
	__m512 a = _mm512_maskz_loadu_ps((__mmask16)m3, p);
	__m512 b = _mm512_maskz_loadu_ps((__mmask16)(m3 >> 16), p + 16);
	__m512 c = _mm512_maskz_loadu_ps((__mmask16)(m3 >> 32), p + 32);
	__m512 *o[3] = { x, y, z };

	for (int k = 0; k < 3; k++)
		*o[k] = _mm512_permutex2var_ps(
			_mm512_permutex2var_ps(a, _mm512_loadu_si512(lo[k]), b),
			_mm512_loadu_si512(hi[k]), c);
}

/* The inverse: stores the lanes `m` of x, y, z interleaved at p. */
static inline void
int3_store16(float *p, __m512 x, __m512 y, __m512 z, uint32_t m)
{
	/* output vector q, element i: lane (16q + i) / 3, channel
	 * (16q + i) % 3; channels 0 and 1 from x and y, then 2 from z */
	static const int32_t xy[3][16] = {
		{ 0, 16, 0, 1, 17, 0, 2, 18, 0, 3, 19, 0, 4, 20, 0, 5 },
		{ 21, 0, 6, 22, 0, 7, 23, 0, 8, 24, 0, 9, 25, 0, 10, 26 },
		{ 0, 11, 27, 0, 12, 28, 0, 13, 29, 0, 14, 30, 0, 15, 31, 0 },
	};
	static const int32_t wz[3][16] = {
		{ 0, 1, 16, 3, 4, 17, 6, 7, 18, 9, 10, 19, 12, 13, 20, 15 },
		{ 0, 21, 2, 3, 22, 5, 6, 23, 8, 9, 24, 11, 12, 25, 14, 15 },
		{ 26, 1, 2, 27, 4, 5, 28, 7, 8, 29, 10, 11, 30, 13, 14, 31 },
	};
	uint64_t m3 = mask3(m);

	for (int q = 0; q < 3; q++)
		_mm512_mask_storeu_ps(
			p + 16 * q, (__mmask16)(m3 >> 16 * q),
			_mm512_permutex2var_ps(
				_mm512_permutex2var_ps(
					x, _mm512_loadu_si512(xy[q]), y),
				_mm512_loadu_si512(wz[q]), z));
}

/* A block of om__raster_place_avx512: as place_blk, sixteen lanes, masks as
 * bits. */
struct place_blk16 {
	size_t v, px0;
	int c0i, ri;
	uint32_t lanes, mmask, smask, nmask, bmask, fmask, lmask;
	__m512 dc, dr, dz, fc, fr;
	__m512i cls;
};

__attribute__((always_inline)) static inline void
place_prep16(const struct om_synth *synth, size_t v, uint32_t lanes,
	     float eps, float inv_c, float inv_r, struct place_blk16 *b)
{
	const struct om_warp *warp = synth->warp;
	const int cols = warp->scan->cols;
	__m512 dx, dy, n2;

	b->v = v;
	b->lanes = lanes;
	b->px0 = warp->region[v];
	b->c0i = warp->region_cr[v * 2];
	b->ri = warp->region_cr[v * 2 + 1];
	deint3_16(synth->disp + v * 3, lanes, &dx, &dy, &b->dz);
	n2 = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dx),
					 _mm512_mul_ps(dy, dy)),
			   _mm512_mul_ps(b->dz, b->dz));
	b->mmask = _mm512_mask_cmp_ps_mask(lanes, n2, _mm512_set1_ps(eps * eps),
					   _CMP_GT_OQ);
	if (!b->mmask)
		return;

	__m512 dc = _mm512_mul_ps(dx, _mm512_set1_ps(inv_c));
	__m512 dr = _mm512_mul_ps(dy, _mm512_set1_ps(inv_r));
	__m512 adc = _mm512_abs_ps(dc), adr = _mm512_abs_ps(dr);
	__m512 q = _mm512_set1_ps((float)SMALL_PX);
	__m512 np = _mm512_set1_ps((float)NEAR_PX);
	uint32_t small = _mm512_cmp_ps_mask(adc, q, _CMP_LE_OQ) &
			 _mm512_cmp_ps_mask(adr, q, _CMP_LE_OQ);
	uint32_t nearby = _mm512_cmp_ps_mask(adc, np, _CMP_LT_OQ) &
			  _mm512_cmp_ps_mask(adr, np, _CMP_LT_OQ);
	uint32_t inner = _mm_test_epi8_mask(
		_mm_maskz_loadu_epi8((__mmask16)lanes, warp->interior + v),
		_mm_set1_epi8(-1));
	__m512 cv = _mm512_add_ps(_mm512_set1_ps((float)b->c0i),
				  _mm512_setr_ps(0, 1, 2, 3, 4, 5, 6, 7, 8, 9,
						 10, 11, 12, 13, 14, 15));
	__m512 rv = _mm512_set1_ps((float)b->ri);
	__m512 sc = _mm512_sub_ps(cv, dc), sr = _mm512_sub_ps(rv, dr);
	__m512 flc = _mm512_roundscale_ps(sc, _MM_FROUND_FLOOR);
	__m512 flr = _mm512_roundscale_ps(sr, _MM_FROUND_FLOOR);

	b->dc = dc;
	b->dr = dr;
	b->smask = b->mmask & small;
	b->nmask = b->mmask & nearby & inner & ~small;
	b->bmask = b->nmask | (b->smask & inner);
	b->fmask = b->smask & ~inner;
	b->lmask = b->mmask & ~(b->smask | b->nmask);
	b->fc = _mm512_sub_ps(sc, flc);
	b->fr = _mm512_sub_ps(sr, flr);
	b->cls = _mm512_add_epi32(
		_mm512_mullo_epi32(_mm512_cvtps_epi32(_mm512_sub_ps(flr, rv)),
				   _mm512_set1_epi32(cols)),
		_mm512_cvtps_epi32(_mm512_sub_ps(flc, cv)));
}

__attribute__((always_inline)) static inline void
place_finish16(struct om_synth *synth, struct om_scan *out,
	       const struct place_blk16 *b, struct place_acc *acc)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	const size_t v = b->v, px0 = b->px0;
	const int c0i = b->c0i, cols = scan->cols;
	uint8_t *tmap = synth->tier + (size_t)b->ri * synth->tier_stride + c0i;
	const __m512 one = _mm512_set1_ps(1.0f);
	const float *g = scan->range + px0;
	__m512 res = _mm512_setzero_ps();	/* MOVE_LARGE lanes: 0 */
	uint32_t mmask = b->mmask;

	if (!mmask) {
		_mm_mask_storeu_epi8(tmap, (__mmask16)b->lanes,
				     _mm_set1_epi8(MOVE_NONE));
		return;
	}
	if (b->bmask) {
		__m512 r00 = one, r01 = one, r10 = one, r11 = one;
		__m512 t00[3], t01[3], t10[3], t11[3];

		for (int k = 0; k < 3; k++)
			t00[k] = t01[k] = t10[k] = t11[k] = one;
		for (uint32_t m = b->bmask; m;) {
			__m512i oo = _mm512_permutexvar_epi32(
				_mm512_set1_epi32(__builtin_ctz(m)), b->cls);
			__mmask16 in = _mm512_mask_cmpeq_epi32_mask(
				(__mmask16)b->bmask, b->cls, oo);
			ptrdiff_t o = _mm_cvtsi128_si32(_mm512_castsi512_si128(oo));
			const float *c = g + o;

			r00 = _mm512_mask_loadu_ps(r00, in, c);
			r01 = _mm512_mask_loadu_ps(r01, in, c + 1);
			r10 = _mm512_mask_loadu_ps(r10, in, c + cols);
			r11 = _mm512_mask_loadu_ps(r11, in, c + cols + 1);
			if (in & b->nmask) {
				const float *t = synth->rgb + (px0 + o) * 3;
				const float *at[4] = { t, t + 3, t + cols * 3,
						       t + cols * 3 + 3 };
				__m512 *to[4] = { t00, t01, t10, t11 };
				__m512 x[3];

				for (int n = 0; n < 4; n++) {
					deint3_16(at[n], in, &x[0], &x[1], &x[2]);
					for (int k = 0; k < 3; k++)
						to[n][k] = _mm512_mask_mov_ps(
							to[n][k], in, x[k]);
				}
			}
			m &= ~(uint32_t)in;
		}
		__m512 w0 = _mm512_mul_ps(_mm512_sub_ps(one, b->fc),
					  _mm512_sub_ps(one, b->fr));
		__m512 w1 = _mm512_mul_ps(b->fc, _mm512_sub_ps(one, b->fr));
		__m512 w2 = _mm512_mul_ps(_mm512_sub_ps(one, b->fc), b->fr);
		__m512 w3 = _mm512_mul_ps(b->fc, b->fr);
		__m512 s = _mm512_mul_ps(w0, r00);

		s = _mm512_add_ps(s, _mm512_mul_ps(w1, r01));
		s = _mm512_add_ps(s, _mm512_mul_ps(w2, r10));
		s = _mm512_add_ps(s, _mm512_mul_ps(w3, r11));
		res = _mm512_mask_mov_ps(res, (__mmask16)b->bmask,
					 _mm512_add_ps(s, b->dz));
		if (b->nmask) {
			__m512 rgb[3];

			for (int k = 0; k < 3; k++) {
				__m512 a = _mm512_mul_ps(w0, t00[k]);

				a = _mm512_add_ps(a, _mm512_mul_ps(w1, t01[k]));
				a = _mm512_add_ps(a, _mm512_mul_ps(w2, t10[k]));
				rgb[k] = _mm512_add_ps(a, _mm512_mul_ps(w3, t11[k]));
			}
			int3_store16(out->rgb + px0 * 3, rgb[0], rgb[1], rgb[2],
				     b->nmask);
		}
	}
	if (b->fmask) {
		/* next to a hole or the slit: first-order range */
		static const int32_t ev[16] = { 0, 2, 4, 6, 8, 10, 12, 14, 16,
						18, 20, 22, 24, 26, 28, 30 };
		uint64_t m2 = _pdep_u64(b->fmask, 0x55555555ull) * 3;
		const float *gr = warp->grad + v * 2;
		__m512 ga = _mm512_maskz_loadu_ps((__mmask16)m2, gr);
		__m512 gb = _mm512_maskz_loadu_ps((__mmask16)(m2 >> 16), gr + 16);
		__m512i ie = _mm512_loadu_si512(ev);
		__m512 g0 = _mm512_permutex2var_ps(ga, ie, gb);
		__m512 g1 = _mm512_permutex2var_ps(
			ga, _mm512_add_epi32(ie, _mm512_set1_epi32(1)), gb);
		__m512 f = _mm512_add_ps(
			_mm512_maskz_loadu_ps((__mmask16)b->fmask, g), b->dz);

		f = _mm512_sub_ps(f, _mm512_mul_ps(g0, b->dc));
		f = _mm512_sub_ps(f, _mm512_mul_ps(g1, b->dr));
		res = _mm512_mask_mov_ps(res, (__mmask16)b->fmask, f);
	}
	_mm512_mask_storeu_ps(out->range + px0, (__mmask16)mmask, res);

	/* the block's tiers */
	__m128i tier = _mm_maskz_set1_epi8((__mmask16)mmask, MOVE_LARGE);

	tier = _mm_mask_blend_epi8((__mmask16)b->smask, tier,
				   _mm_set1_epi8(MOVE_SMALL));
	tier = _mm_mask_blend_epi8((__mmask16)b->nmask, tier,
				   _mm_set1_epi8(MOVE_NEAR));
	_mm_mask_storeu_epi8(tmap, (__mmask16)b->lanes, tier);
	place_count(synth, acc, v, c0i, b->ri, mmask, b->smask, b->nmask,
		    b->lmask);
}

/* om__raster_place_avx2 with blocks of up to sixteen; no short-block tail, as
 * the loads are masked. */
void
om__raster_place_avx512(struct om_synth *synth, struct om_scan *out, size_t v,
			size_t end, float eps, float inv_c, float inv_r,
			struct place_acc *acc)
{
	const struct om_warp *warp = synth->warp;
	struct place_blk16 blk[2];
	int cur = 0;
	bool pending = false;

	while (v < end) {
		int k = place_block(warp, v, end, 16);

		if (!k) {
			if (pending)
				place_finish16(synth, out, &blk[cur], acc);
			pending = false;
			om__raster_place_scalar(synth, out, v++, eps, inv_c,
						inv_r, acc);
			continue;
		}
		place_prep16(synth, v, (1u << k) - 1, eps, inv_c, inv_r,
			     &blk[cur ^ 1]);
		if (pending)
			place_finish16(synth, out, &blk[cur], acc);
		cur ^= 1;
		pending = true;
		v += k;
	}
	if (pending)
		place_finish16(synth, out, &blk[cur], acc);
}
