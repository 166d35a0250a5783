/*
 * om_synth_solve's product with AVX-512 (solve.h): a panel of 16 rows is 2
 * vectors of 8 doubles widened from the float inverse (a narrow last
 * panel's 8 rows one); two columns at a time into two sets of the
 * column's and the range's sums (8 registers: enough chains in flight for
 * the FMA units' latency), added at the panel's end.
 */
#include "config.h"

#include <immintrin.h>

#include "solve.h"

#define P SOLVE_PANEL

static inline __m512d
widen(const float *c)
{
	return _mm512_cvtps_pd(_mm256_loadu_ps(c));
}

/* s[0..1] += the panel's column c (of wr rows) times res_0's entry j,
 * s[2..3] res_1's; s[0] and s[2] only in a narrow panel */
__attribute__((always_inline)) static inline void
column(const float *c, int wr, double r0, double r2, __m512d s[4])
{
	__m512d a0 = widen(c), a1 = wr == P ? widen(c + 8) : a0;
	__m512d b = _mm512_set1_pd(r0);

	s[0] = _mm512_fmadd_pd(a0, b, s[0]);
	if (wr == P)
		s[1] = _mm512_fmadd_pd(a1, b, s[1]);
	b = _mm512_set1_pd(r2);
	s[2] = _mm512_fmadd_pd(a0, b, s[2]);
	if (wr == P)
		s[3] = _mm512_fmadd_pd(a1, b, s[3]);
}

/* The panel of wr rows (a constant where it is inlined) from row i0. */
__attribute__((always_inline)) static inline void
panel(const float *blk, int n, int i0, int wr, const double *w,
      const double *res, double *x)
{
	const char *last = om__solve_last(blk, n) - 64;
	const double *l;
	const float *pan = om__solve_at(blk, n, i0, &l);
	__m512d s[4], t[4], y[2], sum[6];
	int m = n - i0 < P ? n - i0 : P, j = 0;
	__mmask8 k0 = (__mmask8)(m >= 8 ? 0xff : (1u << m) - 1);
	__mmask8 k1 = (__mmask8)(m >= 16 ? 0xff :
				 m > 8 ? (1u << (m - 8)) - 1 : 0);

	for (int q = 0; q < 4; q++)
		s[q] = t[q] = _mm512_setzero_pd();
	y[0] = y[1] = s[0];
	for (int k = 0; k < OM_EXPR_COUNT; k++) {
		const double *lk = l + 3 * k * wr;
		__m512d wk = _mm512_set1_pd(w[k]);

		if (w[k] == 0)
			continue;
		s[0] = _mm512_fmadd_pd(wk, _mm512_load_pd(lk), s[0]);
		y[0] = _mm512_fmadd_pd(wk, _mm512_load_pd(lk + wr), y[0]);
		s[2] = _mm512_fmadd_pd(wk, _mm512_load_pd(lk + 2 * wr), s[2]);
		if (wr < P)
			continue;
		s[1] = _mm512_fmadd_pd(wk, _mm512_load_pd(lk + 8), s[1]);
		y[1] = _mm512_fmadd_pd(wk, _mm512_load_pd(lk + P + 8), y[1]);
		s[3] = _mm512_fmadd_pd(wk, _mm512_load_pd(lk + 2 * P + 8),
				       s[3]);
	}
	for (; res && j + 1 < n; j += 2) {
		const char *ahead = (const char *)(pan + (size_t)j * wr) +
				    SOLVE_AHEAD;

		/* see solve_avx2.c: the two columns' lines */
		if (ahead > last)
			ahead = last;
		_mm_prefetch(ahead, _MM_HINT_T0);
		if (wr == P)
			_mm_prefetch(ahead + 64, _MM_HINT_T0);
		column(pan + (size_t)j * wr, wr, res[j], res[n + j], s);
		column(pan + (size_t)(j + 1) * wr, wr, res[j + 1],
		       res[n + j + 1], t);
	}
	if (res && j < n)
		column(pan + (size_t)j * wr, wr, res[j], res[n + j], s);
	sum[0] = _mm512_add_pd(s[0], t[0]);
	sum[1] = _mm512_add_pd(s[1], t[1]);
	sum[2] = y[0];
	sum[3] = y[1];
	sum[4] = _mm512_add_pd(s[2], t[2]);
	sum[5] = _mm512_add_pd(s[3], t[3]);
	for (int d = 0; d < 3; d++) {
		double *xd = x + d * (size_t)n + i0;

		_mm512_mask_storeu_pd(xd, k0, sum[2 * d]);
		if (wr == P)
			_mm512_mask_storeu_pd(xd + 8, k1, sum[2 * d + 1]);
	}
}

void
om__solve_avx512(const float *blk, int n, const double *w, const double *res,
		 double *x)
{
	SOLVE_EACH_PANEL(panel, blk, n, w, res, x);
}
