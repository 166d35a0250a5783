/*
 * om_synth_solve's non-linear rest with AVX-512 (points_rest.h): 8 points
 * at a time, the portable source's double operations in its order (no
 * FMA), the series for every lane and the far points redone after the
 * loop as the portable source does. GCC 12 does not vectorise
 * om__rest_all's loop ("no vectype" for its loads), hence intrinsics.
 */
#include "config.h"

#include <immintrin.h>

#include "points_rest.h"

#define C(k) _mm512_set1_pd(ATAN_C(k))
#define ADD _mm512_add_pd
#define MUL _mm512_mul_pd

/* om__atan_small, lane by lane */
static inline __m512d
atan_small8(__m512d t)
{
	__m512d t2 = MUL(t, t), t4 = MUL(t2, t2), t8 = MUL(t4, t4);
	__m512d t16 = MUL(t8, t8);
	__m512d p0 = ADD(C(1), MUL(C(2), t2)), p1 = ADD(C(3), MUL(C(4), t2));
	__m512d p2 = ADD(C(5), MUL(C(6), t2)), p3 = ADD(C(7), MUL(C(8), t2));
	__m512d p4 = ADD(C(9), MUL(C(10), t2));
	__m512d p5 = ADD(C(11), MUL(C(12), t2));
	__m512d p6 = ADD(C(13), MUL(C(14), t2));
	__m512d r0 = ADD(ADD(p0, MUL(p1, t4)), MUL(ADD(p2, MUL(p3, t4)), t8));
	__m512d r1 = ADD(ADD(p4, MUL(p5, t4)), MUL(p6, t8));

	return ADD(t, MUL(MUL(t, t2), ADD(r0, MUL(r1, t16))));
}

void
om__points_rest_avx512(const double *pts, int n, const double *w, double c0,
		       double *res)
{
	struct om__rest_rows p = om__rest_rows(pts, n);
	const __m512d zero = _mm512_setzero_pd(), lim = _mm512_set1_pd(ATAN_T);
	const __m512d vc0 = _mm512_set1_pd(c0);
	const __m512d abs = _mm512_castsi512_pd(
		_mm512_set1_epi64(0x7fffffffffffffffLL));
	__mmask8 far = 0;

	for (int i = 0; i < n; i += 8) {
		__mmask8 m = (__mmask8)(n - i >= 8 ? 0xff :
					(1u << (n - i)) - 1), ok;
		__m512d dx = zero, dz = zero, x, z, a0, a2, cross, dot, t, r, u;

		for (int k = 0; k < OM_EXPR_COUNT; k++) {
			const double *vx = pts + (SOLVE_V + 2 * k) * n + i;
			__m512d wk = _mm512_set1_pd(w[k]);

			if (w[k] == 0)
				continue;
			dx = ADD(dx, MUL(wk, _mm512_maskz_loadu_pd(m, vx)));
			dz = ADD(dz, MUL(wk, _mm512_maskz_loadu_pd(m, vx + n)));
		}
		a0 = _mm512_maskz_loadu_pd(m, p.s0 + i);
		a2 = _mm512_maskz_loadu_pd(m, p.s2 + i);
		x = ADD(a0, dx);
		z = ADD(a2, dz);
		cross = _mm512_sub_pd(MUL(a2, x), MUL(a0, z));
		dot = ADD(MUL(a0, x), MUL(a2, z));
		t = _mm512_div_pd(cross, dot);
		ok = _mm512_cmp_pd_mask(dot, zero, _CMP_GT_OQ) &
		     _mm512_cmp_pd_mask(_mm512_and_pd(t, abs), lim,
					_CMP_LE_OQ);
		far |= (__mmask8)(~ok & m);
		u = _mm512_maskz_loadu_pd(m, p.u + i);
		r = MUL(MUL(vc0, MUL(u, u)),
			_mm512_sub_pd(MUL(a2, dx), MUL(a0, dz)));
		r = _mm512_sub_pd(ADD(_mm512_maskz_loadu_pd(m, p.q0 + i),
				      MUL(vc0, atan_small8(t))), r);
		_mm512_mask_storeu_pd(res + i, m, r);
		r = MUL(u, ADD(MUL(a0, dx), MUL(a2, dz)));
		r = _mm512_sub_pd(ADD(_mm512_maskz_loadu_pd(m, p.q2 + i),
				      _mm512_sqrt_pd(ADD(MUL(x, x),
							 MUL(z, z)))), r);
		_mm512_mask_storeu_pd(res + n + i, m, r);
	}
	if (far)
		om__rest_far(pts, n, w, c0, res);
}
