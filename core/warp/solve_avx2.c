/*
 * om_synth_solve's product with AVX2 and FMA (solve.h): a panel of 16 rows
 * is 4 vectors of 4 doubles widened from the float inverse (a narrow last
 * panel's 8 rows 2), its column's and range's sums 8 registers (8 chains
 * in flight for the FMA units' latency); each column of the panel is
 * loaded once, in one pass (a pass per half panel read each cache line
 * twice and was slower from memory).
 */
#include "config.h"

#include <immintrin.h>

#include "solve.h"

#define P SOLVE_PANEL

static inline __m256d
widen(const float *c)
{
	return _mm256_cvtps_pd(_mm_loadu_ps(c));
}

/* The panel of wr rows (a constant where it is inlined: its sums stay in
 * registers) from row i0 of x. */
__attribute__((always_inline)) static inline void
panel(const float *blk, int n, int i0, int wr, const double *w,
      const double *res, double *x)
{
	const char *last = om__solve_last(blk, n);
	const double *l;
	const float *pan = om__solve_at(blk, n, i0, &l);
	__m256d s[3][4];
	double out[3][P];
	int m = n - i0 < P ? n - i0 : P, nq = wr / 4;

	for (int d = 0; d < 3; d++)
		for (int q = 0; q < nq; q++)
			s[d][q] = _mm256_setzero_pd();
	for (int k = 0; k < OM_EXPR_COUNT; k++) {
		__m256d wk = _mm256_set1_pd(w[k]);

		for (int d = 0; w[k] != 0 && d < 3; d++)
			for (int q = 0; q < nq; q++)
				s[d][q] = _mm256_fmadd_pd(wk,
					_mm256_loadu_pd(l + (3 * k + d) * wr +
							4 * q),
					s[d][q]);
	}
	for (int j = 0; res && j < n; j++) {
		const float *c = pan + (size_t)j * wr;
		const char *ahead = (const char *)c + SOLVE_AHEAD;
		__m256d a[4], b;

		/* from memory the hardware's prefetch alone left the loop
		 * waiting (measured: 1.6 x slower; solve.h); a narrow panel's
		 * column is half a line */
		if (wr == P || j % 2 == 0)
			_mm_prefetch(ahead > last ? last : ahead,
				     _MM_HINT_T0);
		for (int q = 0; q < nq; q++)
			a[q] = widen(c + 4 * q);
		b = _mm256_set1_pd(res[j]);
		for (int q = 0; q < nq; q++)
			s[0][q] = _mm256_fmadd_pd(a[q], b, s[0][q]);
		b = _mm256_set1_pd(res[n + j]);
		for (int q = 0; q < nq; q++)
			s[2][q] = _mm256_fmadd_pd(a[q], b, s[2][q]);
	}
	for (int d = 0; d < 3; d++)
		for (int q = 0; q < nq; q++)
			_mm256_storeu_pd(out[d] + 4 * q, s[d][q]);
	for (int d = 0; d < 3; d++)
		for (int r = 0; r < m; r++)
			x[d * (size_t)n + i0 + r] = out[d][r];
}

void
om__solve_avx2(const float *blk, int n, const double *w, const double *res,
	       double *x)
{
	SOLVE_EACH_PANEL(panel, blk, n, w, res, x);
}
