/*
 * The raster's first pass with AVX-512 (kernels.h): eight quads at a time.
 * Built with -mavx512f -mavx512bw -mavx512dq -mavx512vl -mbmi2 in its own
 * library (meson.build); only ops.c's table calls it.
 */
#include "config.h"

#include <immintrin.h>

#include "pass_x86.h"
#include "raster_first.h"
#include "raster_tri.h"

/* tri4_test for eight quads, lanes `lanes`: the same double operations in
 * the same order, so the same weights; the masks as bits. */
__attribute__((always_inline)) static inline void
tri8_test(const __m512d v[3][3], double rows, uint32_t lanes, struct tri *t,
	  uint32_t in[4], uint32_t *big)
{
	const __m512d tol = _mm512_set1_pd(TRI_TOL), one = _mm512_set1_pd(1.0);
	const __m512d ntol = _mm512_set1_pd(-TRI_TOL);
	__m512d area = _mm512_sub_pd(
		_mm512_mul_pd(_mm512_sub_pd(v[1][0], v[0][0]),
			      _mm512_sub_pd(v[2][1], v[0][1])),
		_mm512_mul_pd(_mm512_sub_pd(v[1][1], v[0][1]),
			      _mm512_sub_pd(v[2][0], v[0][0])));
	__m512d cmin = _mm512_min_pd(_mm512_min_pd(v[0][0], v[1][0]), v[2][0]);
	__m512d cmax = _mm512_max_pd(_mm512_max_pd(v[0][0], v[1][0]), v[2][0]);
	__m512d rmin = _mm512_min_pd(_mm512_min_pd(v[0][1], v[1][1]), v[2][1]);
	__m512d rmax = _mm512_max_pd(_mm512_max_pd(v[0][1], v[1][1]), v[2][1]);
	__m512d span = _mm512_set1_pd(MAX_TRI_SPAN);
	uint32_t ok = lanes &
		      _mm512_cmp_pd_mask(_mm512_abs_pd(area),
					 _mm512_set1_pd(1e-12), _CMP_NLT_UQ) &
		      _mm512_cmp_pd_mask(_mm512_sub_pd(cmax, cmin), span,
					 _CMP_NGT_UQ) &
		      _mm512_cmp_pd_mask(_mm512_sub_pd(rmax, rmin), span,
					 _CMP_NGT_UQ);
	__m512d c0 = _mm512_roundscale_pd(_mm512_sub_pd(cmin, tol),
					  _MM_FROUND_CEIL);
	__m512d c1 = _mm512_roundscale_pd(_mm512_add_pd(cmax, tol),
					  _MM_FROUND_FLOOR);
	__m512d r0 = _mm512_max_pd(
		_mm512_roundscale_pd(_mm512_sub_pd(rmin, tol), _MM_FROUND_CEIL),
		_mm512_setzero_pd());
	__m512d r1 = _mm512_min_pd(
		_mm512_roundscale_pd(_mm512_add_pd(rmax, tol), _MM_FROUND_FLOOR),
		_mm512_set1_pd(rows - 1));
	__m512d c0p = _mm512_add_pd(c0, one), r0p = _mm512_add_pd(r0, one);
	uint32_t any = ok & _mm512_cmp_pd_mask(c0, c1, _CMP_LE_OQ) &
		       _mm512_cmp_pd_mask(r0, r1, _CMP_LE_OQ);
	uint32_t two_c = _mm512_cmp_pd_mask(c0p, c1, _CMP_LE_OQ);
	uint32_t two_r = _mm512_cmp_pd_mask(r0p, r1, _CMP_LE_OQ);
	uint32_t large = any & (_mm512_cmp_pd_mask(c0p, c1, _CMP_LT_OQ) |
				_mm512_cmp_pd_mask(r0p, r1, _CMP_LT_OQ));
	uint32_t small = any & ~large;
	__m512d inv, ea[3], eb[3], ec[3];

	*big = large;
	in[0] = in[1] = in[2] = in[3] = 0;
	if (!small)
		return;
	inv = _mm512_div_pd(one, area);
	for (int k = 0; k < 3; k++) {
		const __m512d *a = v[(k + 1) % 3], *b = v[(k + 2) % 3];
		__m512d dr = _mm512_sub_pd(b[1], a[1]), dc = _mm512_sub_pd(b[0], a[0]);

		ea[k] = _mm512_mul_pd(_mm512_xor_pd(dr, _mm512_set1_pd(-0.0)),
				      inv);
		eb[k] = _mm512_mul_pd(dc, inv);
		ec[k] = _mm512_mul_pd(_mm512_sub_pd(_mm512_mul_pd(dr, a[0]),
						    _mm512_mul_pd(dc, a[1])),
				      inv);
	}
	for (int j = 0; j < 4; j++) {
		__m512d c = j & 1 ? c0p : c0, r = j & 2 ? r0p : r0;
		uint32_t m = small & (j & 1 ? two_c : 0xff) & (j & 2 ? two_r : 0xff);

		if (!m)
			continue;	/* no lane has this point */
		for (int k = 0; k < 3; k++) {
			__m512d w = _mm512_add_pd(
				_mm512_add_pd(_mm512_mul_pd(ea[k], c),
					      _mm512_mul_pd(eb[k], r)),
				ec[k]);

			_mm512_storeu_pd(t->w[j][k], w);
			m &= _mm512_cmp_pd_mask(w, ntol, _CMP_NLT_UQ);
		}
		in[j] = m;
	}
	_mm512_storeu_pd(t->c0, c0);
	_mm512_storeu_pd(t->r0, r0);
}

/* om__raster_first_portable, eight quads of a row at a time; a row's last ones
 * are a group with its lanes past the span off (the loads are masked). */
size_t
om__raster_first_avx512(const struct om_synth *synth, struct om_scan *out,
			struct box *touched)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan view = colour_view(synth), *scan = &view;
	size_t cols = (size_t)scan->cols, cap = synth->land_cap, n = 0;
	const __m128i large = _mm_set1_epi8(MOVE_LARGE);
	double rows = scan->rows;

	for (int qr = synth->span_r0; qr <= synth->span_r1; qr++) {
		const uint8_t *ta = synth->tier + qr * synth->tier_stride;
		const uint8_t *tb = ta + synth->tier_stride;
		const uint8_t *fl = warp->quad + qr * cols;
		int a = synth->span[2 * qr], b = synth->span[2 * qr + 1];

		for (int qc = a; qc <= b; qc += 8) {
			const double *p = synth->land + land_index(synth, qc, qr);
			const double *p2 = synth->land + land_index(synth, qc, qr + 1);
			__mmask8 span = b - qc >= 7 ? 0xff : (1u << (b - qc + 1)) - 1;
			uint32_t lanes, big[2], in[2][4], hits[2];
			__m512d cv[4][3];
			double cs[4][3][8];
			struct tri t[2];

			/* quad_first of the eight, and a usable triangle; the
			 * tier rows hold a copy of column 0 past the last and
			 * eight spare bytes, the quad flags do not */
			lanes = span & _mm_movemask_epi8(_mm_andnot_si128(
				_mm_cmpeq_epi8(_mm_maskz_loadu_epi8(span, fl + qc),
					       _mm_setzero_si128()),
				_mm_or_si128(
					_mm_or_si128(_mm_cmpeq_epi8(_mm_loadl_epi64(
							(const __m128i *)(ta + qc)), large),
						     _mm_cmpeq_epi8(_mm_loadl_epi64(
							(const __m128i *)(ta + qc + 1)), large)),
					_mm_or_si128(_mm_cmpeq_epi8(_mm_loadl_epi64(
							(const __m128i *)(tb + qc)), large),
						     _mm_cmpeq_epi8(_mm_loadl_epi64(
							(const __m128i *)(tb + qc + 1)), large)))));
			if (!lanes)
				continue;
			n += __builtin_popcount(lanes);
			for (int k = 0; k < 3; k++) {	/* corners a, b, d, e */
				const double *q = p + k * cap, *q2 = p2 + k * cap;

				cv[0][k] = _mm512_maskz_loadu_pd(span, q);
				cv[1][k] = _mm512_maskz_loadu_pd(span, q + 1);
				cv[2][k] = _mm512_maskz_loadu_pd(span, q2);
				cv[3][k] = _mm512_maskz_loadu_pd(span, q2 + 1);
			}
			{
				const __m512d t1[3][3] = {
					{ cv[0][0], cv[0][1], cv[0][2] },
					{ cv[3][0], cv[3][1], cv[3][2] },
					{ cv[1][0], cv[1][1], cv[1][2] },
				};
				const __m512d t2[3][3] = {
					{ cv[0][0], cv[0][1], cv[0][2] },
					{ cv[2][0], cv[2][1], cv[2][2] },
					{ cv[3][0], cv[3][1], cv[3][2] },
				};

				tri8_test(t1, rows, lanes, &t[0], in[0], &big[0]);
				tri8_test(t2, rows, lanes, &t[1], in[1], &big[1]);
			}
			for (int u = 0; u < 2; u++)
				hits[u] = big[u] | in[u][0] | in[u][1] | in[u][2] |
					  in[u][3];
			lanes &= hits[0] | hits[1];
			if (!lanes)
				continue;
			for (int c = 0; c < 4; c++)
				for (int k = 0; k < 3; k++)
					_mm512_storeu_pd(cs[c][k], cv[c][k]);
			first_group(scan, out, fl, qc, qr, 8, lanes, cs, t, in, big,
				    touched);
		}
	}
	return n;
}
