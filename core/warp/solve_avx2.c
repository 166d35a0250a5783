/*
 * om_synth_solve's product with AVX2 and FMA (solve.h): a panel of 12 rows
 * is 3 vectors of 4 doubles, its sums 9 registers; each column of the
 * panel is loaded once and multiplied by the three right-hand sides'
 * broadcast entries. 100 points: 30,000 multiply-adds, 86 KB of inverse.
 */
#include "config.h"

#include <immintrin.h>
#include <string.h>

#include "solve.h"

#define P SOLVE_PANEL

void
om__solve_avx2(const double *inv, int n, const double *b, double *x)
{
	for (int i0 = 0; i0 < n; i0 += P) {
		const double *pan = inv + (size_t)(i0 / P) * n * P;
		__m256d s[3][3];
		double out[3][P];
		int m = n - i0 < P ? n - i0 : P;

		for (int d = 0; d < 3; d++)
			for (int k = 0; k < 3; k++)
				s[d][k] = _mm256_setzero_pd();
		for (int j = 0; j < n; j++) {
			const double *c = pan + (size_t)j * P;
			__m256d a0 = _mm256_loadu_pd(c);
			__m256d a1 = _mm256_loadu_pd(c + 4);
			__m256d a2 = _mm256_loadu_pd(c + 8);

			for (int d = 0; d < 3; d++) {
				__m256d bj = _mm256_broadcast_sd(b + j + d * n);

				s[d][0] = _mm256_fmadd_pd(a0, bj, s[d][0]);
				s[d][1] = _mm256_fmadd_pd(a1, bj, s[d][1]);
				s[d][2] = _mm256_fmadd_pd(a2, bj, s[d][2]);
			}
		}
		for (int d = 0; d < 3; d++) {
			for (int k = 0; k < 3; k++)
				_mm256_storeu_pd(out[d] + 4 * k, s[d][k]);
			memcpy(x + d * n + i0, out[d], m * sizeof(double));
		}
	}
}
