/*
 * om_synth_solve's product with AVX2 and FMA (solve.h): a panel of 16 rows
 * is 4 vectors of 4 doubles widened from the float inverse, its column's
 * and range's sums 8 registers (8 chains in flight for the FMA units'
 * latency); each column of the panel is loaded once, in one pass (a pass
 * per half panel read each cache line twice and was slower from memory).
 */
#include "config.h"

#include <immintrin.h>

#include "solve.h"

#define P SOLVE_PANEL
#define AHEAD 32		/* columns ahead to prefetch: 2 KB */

static inline __m256d
widen(const float *c)
{
	return _mm256_cvtps_pd(_mm_loadu_ps(c));
}

void
om__solve_avx2(const float *blk, int n, const double *w, const double *res,
	       double *x)
{
	for (int i0 = 0; i0 < n; i0 += P) {
		const double *l = (const double *)(blk + (size_t)(i0 / P) *
						      om__solve_panel(n));
		const float *pan = (const float *)(l + SOLVE_LIN * P);
		__m256d s[3][4];
		double out[3][P];
		int m = n - i0 < P ? n - i0 : P;

		for (int d = 0; d < 3; d++)
			for (int q = 0; q < 4; q++)
				s[d][q] = _mm256_setzero_pd();
		for (int k = 0; k < OM_EXPR_COUNT; k++) {
			__m256d wk = _mm256_set1_pd(w[k]);

			for (int d = 0; w[k] != 0 && d < 3; d++)
				for (int q = 0; q < 4; q++)
					s[d][q] = _mm256_fmadd_pd(wk,
						_mm256_loadu_pd(l + (3 * k + d) *
								P + 4 * q),
						s[d][q]);
		}
		for (int j = 0; res && j < n; j++) {
			const float *c = pan + (size_t)j * P;
			__m256d a0, a1, a2, a3, b;

			/* from memory the hardware's prefetch alone left the
			 * loop waiting (measured: 1.6 x slower) */
			_mm_prefetch((const char *)(c + AHEAD * P), _MM_HINT_T0);
			a0 = widen(c);
			a1 = widen(c + 4);
			a2 = widen(c + 8);
			a3 = widen(c + 12);
			b = _mm256_set1_pd(res[j]);

			s[0][0] = _mm256_fmadd_pd(a0, b, s[0][0]);
			s[0][1] = _mm256_fmadd_pd(a1, b, s[0][1]);
			s[0][2] = _mm256_fmadd_pd(a2, b, s[0][2]);
			s[0][3] = _mm256_fmadd_pd(a3, b, s[0][3]);
			b = _mm256_set1_pd(res[n + j]);
			s[2][0] = _mm256_fmadd_pd(a0, b, s[2][0]);
			s[2][1] = _mm256_fmadd_pd(a1, b, s[2][1]);
			s[2][2] = _mm256_fmadd_pd(a2, b, s[2][2]);
			s[2][3] = _mm256_fmadd_pd(a3, b, s[2][3]);
		}
		for (int d = 0; d < 3; d++)
			for (int q = 0; q < 4; q++)
				_mm256_storeu_pd(out[d] + 4 * q, s[d][q]);
		for (int d = 0; d < 3; d++)
			for (int r = 0; r < m; r++)
				x[d * (size_t)n + i0 + r] = out[d][r];
	}
}
