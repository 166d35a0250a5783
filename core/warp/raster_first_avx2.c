/*
 * The raster's first pass with AVX2 (kernels.h): the corners four at a time
 * and the quads four at a time. Built with -mavx2 in its own library
 * (meson.build); only ops.c's table calls it, on a CPU that has AVX2.
 */
#include "config.h"

#include <immintrin.h>

#include "pass_x86.h"
#include "raster_first.h"
#include "raster_tri.h"

/* corner() of the image domain for corners (a + k, r), 0 <= k < w, four
 * at a time into row's three planes, where all four are region vertices
 * side by side (else the four go one by one through corner()); the same
 * operations, so the same doubles. Returns how far it got: the caller
 * does the rest. */
int
om__raster_land_row_avx2(const struct om_synth *synth, const double inv[2],
			 int a, int r, int w, double *row)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	const int cols = scan->cols;
	const size_t cap = synth->land_cap;
	const uint8_t *t = synth->tier + (size_t)r * synth->tier_stride;
	const __m256d ic = _mm256_set1_pd(inv[0]), ir = _mm256_set1_pd(inv[1]);
	const __m256d rv = _mm256_set1_pd(r);
	int k = 0;

	for (; k + 4 <= w && a + k + 3 < cols; k += 4) {
		int col = a + k;
		size_t px = (size_t)r * cols + col;
		int32_t v = warp->region_of[px];
		__m256d cv = _mm256_add_pd(_mm256_set1_pd(col),
					   _mm256_setr_pd(0, 1, 2, 3));
		__m128 g = _mm_loadu_ps(scan->range + px);
		__m256d c = cv, rr = rv, rho = _mm256_cvtps_pd(g);

		if (v < 0 || warp->region_of[px + 3] != v + 3) {
			for (int j = 0; j < 4; j++) {
				struct vtx x;

				corner(synth, inv, col + j, r, &x);
				row[k + j] = x.c;
				row[cap + k + j] = x.r;
				row[2 * cap + k + j] = x.rho;
			}
			continue;
		}
		/* lanes whose tier is not MOVE_NONE move */
		__m256d moved = _mm256_castsi256_pd(_mm256_cvtepi8_epi64(
			_mm_xor_si128(_mm_cmpeq_epi8(load4(t + col),
						     _mm_setzero_si128()),
				      _mm_set1_epi8(-1))));

		if (_mm256_movemask_pd(moved)) {
			__m256 dx, dy, dz;

			deint3(synth->disp + (size_t)v * 3, &dx, &dy, &dz);
			c = _mm256_blendv_pd(c, _mm256_add_pd(cv, _mm256_mul_pd(
				_mm256_cvtps_pd(_mm256_castps256_ps128(dx)), ic)),
				moved);
			rr = _mm256_blendv_pd(rr, _mm256_add_pd(rv, _mm256_mul_pd(
				_mm256_cvtps_pd(_mm256_castps256_ps128(dy)), ir)),
				moved);
			rho = _mm256_blendv_pd(rho, _mm256_cvtps_pd(_mm_add_ps(
				g, _mm256_castps256_ps128(dz))), moved);
		}
		_mm256_storeu_pd(row + k, c);
		_mm256_storeu_pd(row + cap + k, rr);
		_mm256_storeu_pd(row + 2 * cap + k, rho);
	}
	return k;
}

/*
 * draw()'s set-up and pixel test for one triangle of four quads at once,
 * the same double operations in the same order (no FMA), so the frame is
 * the portable one bit for bit. A quad of the far field is about a pixel
 * across, so a triangle's bounds nearly always hold at most 2 x 2 grid
 * points (on the demo, 132 triangles of 55,000 hold more); in[j] gets the
 * lanes where candidate point j (row-major from (c0, r0)) lies inside,
 * and *big the lanes whose bounds hold more, left to draw().
 */
__attribute__((always_inline)) static inline void
tri4_test(const __m256d v[3][3], double rows, struct tri *t,
	  uint32_t in[4], uint32_t *big)
{
	const __m256d tol = _mm256_set1_pd(TRI_TOL), one = _mm256_set1_pd(1.0);
	const __m256d sign = _mm256_set1_pd(-0.0);
	const __m256d ntol = _mm256_xor_pd(tol, sign);
	__m256d area = _mm256_sub_pd(
		_mm256_mul_pd(_mm256_sub_pd(v[1][0], v[0][0]),
			      _mm256_sub_pd(v[2][1], v[0][1])),
		_mm256_mul_pd(_mm256_sub_pd(v[1][1], v[0][1]),
			      _mm256_sub_pd(v[2][0], v[0][0])));
	__m256d cmin = _mm256_min_pd(_mm256_min_pd(v[0][0], v[1][0]), v[2][0]);
	__m256d cmax = _mm256_max_pd(_mm256_max_pd(v[0][0], v[1][0]), v[2][0]);
	__m256d rmin = _mm256_min_pd(_mm256_min_pd(v[0][1], v[1][1]), v[2][1]);
	__m256d rmax = _mm256_max_pd(_mm256_max_pd(v[0][1], v[1][1]), v[2][1]);
	__m256d span = _mm256_set1_pd(MAX_TRI_SPAN);
	__m256d ok = _mm256_and_pd(
		_mm256_cmp_pd(_mm256_andnot_pd(sign, area),
			      _mm256_set1_pd(1e-12), _CMP_NLT_UQ),
		_mm256_and_pd(_mm256_cmp_pd(_mm256_sub_pd(cmax, cmin), span,
					    _CMP_NGT_UQ),
			      _mm256_cmp_pd(_mm256_sub_pd(rmax, rmin), span,
					    _CMP_NGT_UQ)));
	__m256d c0 = _mm256_ceil_pd(_mm256_sub_pd(cmin, tol));
	__m256d c1 = _mm256_floor_pd(_mm256_add_pd(cmax, tol));
	__m256d r0 = _mm256_max_pd(_mm256_ceil_pd(_mm256_sub_pd(rmin, tol)),
				   _mm256_setzero_pd());
	__m256d r1 = _mm256_min_pd(_mm256_floor_pd(_mm256_add_pd(rmax, tol)),
				   _mm256_set1_pd(rows - 1));
	__m256d c0p = _mm256_add_pd(c0, one), r0p = _mm256_add_pd(r0, one);
	__m256d any = _mm256_and_pd(ok, _mm256_and_pd(
		_mm256_cmp_pd(c0, c1, _CMP_LE_OQ),
		_mm256_cmp_pd(r0, r1, _CMP_LE_OQ)));
	__m256d two_c = _mm256_cmp_pd(c0p, c1, _CMP_LE_OQ);
	__m256d two_r = _mm256_cmp_pd(r0p, r1, _CMP_LE_OQ);
	__m256d large = _mm256_and_pd(any, _mm256_or_pd(
		_mm256_cmp_pd(c0p, c1, _CMP_LT_OQ),
		_mm256_cmp_pd(r0p, r1, _CMP_LT_OQ)));
	__m256d small = _mm256_andnot_pd(large, any);
	__m256d inv, ea[3], eb[3], ec[3];

	*big = _mm256_movemask_pd(large);
	in[0] = in[1] = in[2] = in[3] = 0;
	if (!_mm256_movemask_pd(small))
		return;
	inv = _mm256_div_pd(one, area);
	for (int k = 0; k < 3; k++) {
		const __m256d *a = v[(k + 1) % 3], *b = v[(k + 2) % 3];
		__m256d dr = _mm256_sub_pd(b[1], a[1]), dc = _mm256_sub_pd(b[0], a[0]);

		ea[k] = _mm256_mul_pd(_mm256_xor_pd(dr, sign), inv);
		eb[k] = _mm256_mul_pd(dc, inv);
		ec[k] = _mm256_mul_pd(_mm256_sub_pd(_mm256_mul_pd(dr, a[0]),
						    _mm256_mul_pd(dc, a[1])),
				      inv);
	}
	for (int j = 0; j < 4; j++) {
		__m256d c = j & 1 ? c0p : c0, r = j & 2 ? r0p : r0, m = small;

		if (j & 1)
			m = _mm256_and_pd(m, two_c);
		if (j & 2)
			m = _mm256_and_pd(m, two_r);
		if (!_mm256_movemask_pd(m))
			continue;	/* no lane has this point */
		for (int k = 0; k < 3; k++) {
			__m256d w = _mm256_add_pd(
				_mm256_add_pd(_mm256_mul_pd(ea[k], c),
					      _mm256_mul_pd(eb[k], r)),
				ec[k]);

			_mm256_storeu_pd(t->w[j][k], w);
			m = _mm256_and_pd(m, _mm256_cmp_pd(w, ntol, _CMP_NLT_UQ));
		}
		in[j] = _mm256_movemask_pd(m);
	}
	_mm256_storeu_pd(t->c0, c0);
	_mm256_storeu_pd(t->r0, r0);
}

/* om__raster_first_portable, four quads of a row at a time. */
size_t
om__raster_first_avx2(const struct om_synth *synth, struct om_scan *out,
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

		for (int qc = a; qc <= b; qc += 4) {
			const double *p = synth->land + land_index(synth, qc, qr);
			const double *p2 = synth->land + land_index(synth, qc, qr + 1);
			uint32_t lanes, big[2], in[2][4], hits[2];
			__m256d cv[4][3];
			double cs[4][3][8];
			struct tri t[2];

			if (b - qc < 3) {	/* the row's last quads: one by one */
				for (; qc <= b; qc++)
					if (fl[qc] && quad_first(synth, qc, qr)) {
						draw_land_quad(synth, out, qc, qr,
							       fl[qc], touched);
						n++;
					}
				break;
			}
			/* quad_first of the four, and a usable triangle */
			lanes = _mm_movemask_epi8(_mm_andnot_si128(
				_mm_cmpeq_epi8(load4(fl + qc), _mm_setzero_si128()),
				_mm_or_si128(
					_mm_or_si128(_mm_cmpeq_epi8(load4(ta + qc), large),
						     _mm_cmpeq_epi8(load4(ta + qc + 1),
								    large)),
					_mm_or_si128(_mm_cmpeq_epi8(load4(tb + qc), large),
						     _mm_cmpeq_epi8(load4(tb + qc + 1),
								    large))))) &
				0xf;
			if (!lanes)
				continue;
			n += __builtin_popcount(lanes);
			for (int k = 0; k < 3; k++) {	/* corners a, b, d, e */
				const double *q = p + k * cap, *q2 = p2 + k * cap;

				cv[0][k] = _mm256_loadu_pd(q);
				cv[1][k] = _mm256_loadu_pd(q + 1);
				cv[2][k] = _mm256_loadu_pd(q2);
				cv[3][k] = _mm256_loadu_pd(q2 + 1);
			}
			{
				const __m256d t1[3][3] = {
					{ cv[0][0], cv[0][1], cv[0][2] },
					{ cv[3][0], cv[3][1], cv[3][2] },
					{ cv[1][0], cv[1][1], cv[1][2] },
				};
				const __m256d t2[3][3] = {
					{ cv[0][0], cv[0][1], cv[0][2] },
					{ cv[2][0], cv[2][1], cv[2][2] },
					{ cv[3][0], cv[3][1], cv[3][2] },
				};

				tri4_test(t1, rows, &t[0], in[0], &big[0]);
				tri4_test(t2, rows, &t[1], in[1], &big[1]);
			}
			for (int u = 0; u < 2; u++)
				hits[u] = big[u] | in[u][0] | in[u][1] | in[u][2] |
					  in[u][3];
			lanes &= hits[0] | hits[1];
			if (!lanes)
				continue;
			for (int c = 0; c < 4; c++)
				for (int k = 0; k < 3; k++)
					_mm256_storeu_pd(cs[c][k], cv[c][k]);
			first_group(scan, out, fl, qc, qr, 4, lanes, cs, t, in, big,
				    touched);
		}
	}
	return n;
}
