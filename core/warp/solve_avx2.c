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
	/*
	 * The nine sums are named, not an array: with s[3][3] gcc kept them
	 * in registers but also stored all nine to the stack every column
	 * (9 stores to 9 multiply-adds, the loop's bound). Each sum's
	 * multiply-adds are in the same order as before: the same bits.
	 */
	for (int i0 = 0; i0 < n; i0 += P) {
		const double *pan = inv + (size_t)(i0 / P) * n * P;
		const double *b0 = b, *b1 = b + n, *b2 = b + 2 * (size_t)n;
		__m256d s00 = _mm256_setzero_pd(), s01 = s00, s02 = s00;
		__m256d s10 = s00, s11 = s00, s12 = s00;
		__m256d s20 = s00, s21 = s00, s22 = s00;
		double out[3][P];
		int m = n - i0 < P ? n - i0 : P;

		for (int j = 0; j < n; j++) {
			const double *c = pan + (size_t)j * P;
			__m256d a0 = _mm256_loadu_pd(c);
			__m256d a1 = _mm256_loadu_pd(c + 4);
			__m256d a2 = _mm256_loadu_pd(c + 8);
			__m256d bj = _mm256_broadcast_sd(b0 + j);

			s00 = _mm256_fmadd_pd(a0, bj, s00);
			s01 = _mm256_fmadd_pd(a1, bj, s01);
			s02 = _mm256_fmadd_pd(a2, bj, s02);
			bj = _mm256_broadcast_sd(b1 + j);
			s10 = _mm256_fmadd_pd(a0, bj, s10);
			s11 = _mm256_fmadd_pd(a1, bj, s11);
			s12 = _mm256_fmadd_pd(a2, bj, s12);
			bj = _mm256_broadcast_sd(b2 + j);
			s20 = _mm256_fmadd_pd(a0, bj, s20);
			s21 = _mm256_fmadd_pd(a1, bj, s21);
			s22 = _mm256_fmadd_pd(a2, bj, s22);
		}
		_mm256_storeu_pd(out[0], s00);
		_mm256_storeu_pd(out[0] + 4, s01);
		_mm256_storeu_pd(out[0] + 8, s02);
		_mm256_storeu_pd(out[1], s10);
		_mm256_storeu_pd(out[1] + 4, s11);
		_mm256_storeu_pd(out[1] + 8, s12);
		_mm256_storeu_pd(out[2], s20);
		_mm256_storeu_pd(out[2] + 4, s21);
		_mm256_storeu_pd(out[2] + 8, s22);
		for (int d = 0; d < 3; d++)
			memcpy(x + d * (size_t)n + i0, out[d],
			       (size_t)m * sizeof(double));
	}
}
