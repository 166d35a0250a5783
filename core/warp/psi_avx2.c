/*
 * Psi alpha with AVX2 and FMA (psi.h), Psi in float. Built with -mavx2
 * -mfma in its own library (meson.build); only ops.c's table calls it, on
 * a CPU that has both.
 */
#include "config.h"

#include <immintrin.h>

#include "psi.h"

#define N n
#define P PSI_PANEL

/* om__psi_portable with AVX2 + FMA: six accumulators of 8 lanes per
 * panel, Psi read once, in order, 64-byte aligned. Memory-bound by
 * design. */
void
om__psi_avx2(const float *psi, size_t panels, int n,
	     const float *alpha, const uint32_t *to, float *disp)
{
	for (size_t p = 0; p < panels; p++) {
		const float *blk = psi + p * N * P;
		__m256 x0 = _mm256_setzero_ps(), x1 = _mm256_setzero_ps();
		__m256 y0 = _mm256_setzero_ps(), y1 = _mm256_setzero_ps();
		__m256 z0 = _mm256_setzero_ps(), z1 = _mm256_setzero_ps();
		float t[3][P] __attribute__((aligned(32)));

		for (int i = 0; i < N; i++) {
			__m256 lo, hi;

			/* a point's row is one 64-byte line */
			_mm_prefetch((const char *)(blk + i * P) + PSI_PREFETCH,
				     _MM_HINT_T0);
			lo = _mm256_load_ps(blk + i * P);
			hi = _mm256_load_ps(blk + i * P + 8);
			__m256 ax = _mm256_broadcast_ss(alpha + i * 3);
			__m256 ay = _mm256_broadcast_ss(alpha + i * 3 + 1);
			__m256 az = _mm256_broadcast_ss(alpha + i * 3 + 2);

			x0 = _mm256_fmadd_ps(lo, ax, x0);
			x1 = _mm256_fmadd_ps(hi, ax, x1);
			y0 = _mm256_fmadd_ps(lo, ay, y0);
			y1 = _mm256_fmadd_ps(hi, ay, y1);
			z0 = _mm256_fmadd_ps(lo, az, z0);
			z1 = _mm256_fmadd_ps(hi, az, z1);
		}
		_mm256_store_ps(t[0], x0);
		_mm256_store_ps(t[0] + 8, x1);
		_mm256_store_ps(t[1], y0);
		_mm256_store_ps(t[1] + 8, y1);
		_mm256_store_ps(t[2], z0);
		_mm256_store_ps(t[2] + 8, z1);
		for (int j = 0; j < P; j++) {
			float *o = disp + PSI_TO(to, p * P + j) * 3;

			o[0] = t[0][j];
			o[1] = t[1][j];
			o[2] = t[2][j];
		}
	}
}
