/*
 * Half-precision Psi with F16C (psi.h): the conversion and Psi alpha.
 * Built with -mavx2 -mfma -mf16c in its own library (meson.build); only
 * ops.c's table calls it, on a CPU that has all three.
 */
#include "config.h"

#include <immintrin.h>

#include "psi.h"

#define N n
#define P PSI_PANEL

void
om__psi_convert_f16c(const float *src, uint16_t *dst, size_t n, float scale)
{
	__m256 s = _mm256_set1_ps(scale);

	/* n is a multiple of P = 16 */
	for (size_t i = 0; i < n; i += 8) {
		__m128i h = _mm256_cvtps_ph(_mm256_mul_ps(
						    _mm256_load_ps(src + i), s),
					    _MM_FROUND_TO_NEAREST_INT);

		_mm_store_si128((__m128i *)(dst + i), h);
	}
}

/* Point i's 16 halves of a panel's row, converted, times alpha's row i
 * into the six accumulators acc[0 .. 5] (x, y, z; two halves each). */
#define F16C_POINT(row, i, acc)						\
	do {								\
		__m256i h_ = _mm256_load_si256((const __m256i *)(row));	\
		__m256 lo_ = _mm256_cvtph_ps(_mm256_castsi256_si128(h_)); \
		__m256 hi_ = _mm256_cvtph_ps(				\
			_mm256_extracti128_si256(h_, 1));		\
									\
		for (int d_ = 0; d_ < 3; d_++) {			\
			__m256 a_ = _mm256_broadcast_ss(alpha + (i) * 3 + d_); \
									\
			acc[2 * d_] = _mm256_fmadd_ps(lo_, a_, acc[2 * d_]); \
			acc[2 * d_ + 1] = _mm256_fmadd_ps(hi_, a_,	\
							  acc[2 * d_ + 1]); \
		}							\
	} while (0)

/* As om__psi_avx2 (psi_avx2.c), converting 16 halves per point with F16C:
 * 32 bytes read per point and panel instead of 64. The even and odd
 * points go to two sets of accumulators, added at the end: with one set
 * each of the six chains is 59 FMAs long, and a panel waited on their
 * latency (236 cycles) where its loads and FMAs take about half that (Psi
 * is 7.1 MB, in the cache). The float kernel keeps one set: it waits
 * on memory (53 MB), and its sums are the ones warp_scipy_check compares
 * with scipy at float's precision. */
void
om__psi_half_f16c(const uint16_t *psi, size_t panels, int n,
		  const float *alpha, const uint32_t *to, float *disp)
{
	for (size_t p = 0; p < panels; p++) {
		const uint16_t *blk = psi + p * N * P;
		__m256 acc[12];	/* even points' six, odd points' six */
		float t[3][P] __attribute__((aligned(32)));
		int i = 0;

		for (int k = 0; k < 12; k++)
			acc[k] = _mm256_setzero_ps();
		for (; i + 1 < N; i += 2) {
			/* a 64-byte line is two points' rows */
			_mm_prefetch((const char *)(blk + i * P) + PSI_PREFETCH,
				     _MM_HINT_T0);
			F16C_POINT(blk + i * P, i, acc);
			F16C_POINT(blk + (i + 1) * P, i + 1, (acc + 6));
		}
		if (i < N)
			F16C_POINT(blk + i * P, i, acc);
		for (int k = 0; k < 6; k++)
			_mm256_store_ps(t[k / 2] + (k % 2) * 8,
					_mm256_add_ps(acc[k], acc[k + 6]));
		for (int j = 0; j < P; j++) {
			float *o = disp + PSI_TO(to, p * P + j) * 3;

			for (int d = 0; d < 3; d++)
				o[d] = t[d][j];
		}
	}
}
