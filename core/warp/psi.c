/*
 * Psi alpha, the portable reference kernels (psi.h): Psi in float, and in
 * half precision (om_warp_params.half): the same panels, each element
 * scaled by a power of two so the largest is near 2^15 and stored as IEEE
 * binary16. Half the bytes per frame and half the memory per avatar; the
 * relative error per element is 2^-11 (see deploy/docs/BENCHMARKS.md for
 * what that does to the displacement).
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <sys/mman.h>

#include "psi.h"

#define N n
#define P PSI_PANEL

/* disp (16 x 3 per panel, interleaved) = Psi alpha, plain C. */
void
om__psi_portable(const float *psi, size_t panels, int n,
		 const float *alpha, const uint32_t *to, float *disp)
{
	for (size_t p = 0; p < panels; p++) {
		const float *blk = psi + p * N * P;
		float acc[3][P] = { { 0 } };

		for (int i = 0; i < N; i++) {
			const float *col = blk + i * P;
			float a0 = alpha[i * 3], a1 = alpha[i * 3 + 1];
			float a2 = alpha[i * 3 + 2];

			for (int j = 0; j < P; j++) {
				acc[0][j] += col[j] * a0;
				acc[1][j] += col[j] * a1;
				acc[2][j] += col[j] * a2;
			}
		}
		for (int j = 0; j < P; j++) {
			float *o = disp + PSI_TO(to, p * P + j) * 3;

			for (int d = 0; d < 3; d++)
				o[d] = acc[d][j];
		}
	}
}

/* binary16 -> float, for the portable kernel (subnormals included). */
static inline float
half_to_float(uint16_t h)
{
	int e = (h >> 10) & 0x1f, m = h & 0x3ff;
	float v = e == 0 ? ldexpf((float)m, -24) :
		  ldexpf((float)(m | 0x400), e - 25);

	return h & 0x8000 ? -v : v;
}

int
om__psi_half_make(const float *psi, size_t n,
		  void (*convert)(const float *src, uint16_t *dst, size_t n,
				  float scale),
		  uint16_t **out, float *scale)
{
	size_t align = (size_t)2 << 20, bytes;
	uint16_t *h;
	float big = 0, s;

	for (size_t i = 0; i < n; i++)
		big = fabsf(psi[i]) > big ? fabsf(psi[i]) : big;
	/* a power of two: exact to apply, and the largest element < 65504 */
	s = big > 0 ? ldexpf(1.0f, 15 - ilogbf(big) - 1) : 1.0f;
	/* 2 MB pages, as rbf.c's psi_alloc: fewer TLB misses per frame */
	bytes = (n * sizeof(uint16_t) + align - 1) / align * align;
	h = aligned_alloc(align, bytes);
	if (!h)
		return -ENOMEM;
	madvise(h, bytes, MADV_HUGEPAGE);
	convert(psi, h, n, s);
	*out = h;
	*scale = s;
	return 0;
}

void
om__psi_half_portable(const uint16_t *psi, size_t panels, int n,
		      const float *alpha, const uint32_t *to, float *disp)
{
	for (size_t p = 0; p < panels; p++) {
		const uint16_t *blk = psi + p * N * P;
		float acc[3][P] = { { 0 } };

		for (int i = 0; i < N; i++)
			for (int j = 0; j < P; j++) {
				float x = half_to_float(blk[i * P + j]);

				for (int d = 0; d < 3; d++)
					acc[d][j] += x * alpha[i * 3 + d];
			}
		for (int j = 0; j < P; j++) {
			float *o = disp + PSI_TO(to, p * P + j) * 3;

			for (int d = 0; d < 3; d++)
				o[d] = acc[d][j];
		}
	}
}
