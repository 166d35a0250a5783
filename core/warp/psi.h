/*
 * Psi's layout and kernels, shared by psi*.c, the warp (state.h) and
 * ops.c's table: element (vertex v, point i of n) at ((v / PSI_PANEL) * n + i)
 * * PSI_PANEL + v % PSI_PANEL. Private to core/warp/.
 */
#ifndef OM_WARP_PSI_H
#define OM_WARP_PSI_H

#include <stddef.h>
#include <stdint.h>

#include "core/landmarks.h"

#define PSI_PANEL 16		/* rows of Psi per panel */
/* How far ahead the AVX2 kernels of Psi alpha prefetch, bytes: on this
 * machine the hardware left Psi alpha at half the speed it reached with a
 * software prefetch 4-8 KB ahead (BENCHMARKS.md); a prefetch past the end
 * of Psi is only a hint, it does not fault. */
#define PSI_PREFETCH 8192
/* Where Psi's vertex k goes in om_synth.disp: through warp->exact, or k. */
#define PSI_TO(to, k) ((to) ? (size_t)(to)[k] : (size_t)(k))

/* psi.c: Psi's n floats in binary16, scaled by a power of two so that
 * the largest is near 2^15, with `convert` (a kernel's psi_convert), into a
 * new *out of n halves (2 MB pages; the caller frees it) and *scale.
 * Returns 0 or -ENOMEM. */
int om__psi_half_make(const float *psi, size_t n,
		      void (*convert)(const float *src, uint16_t *dst,
				      size_t n, float scale),
		      uint16_t **out, float *scale);

/* Psi alpha's variants (kernels.h's om__psi_fn, om__psi_half_fn and
 * om__psi_convert_fn), by file: psi.c, psi_avx2.c, psi_f16c.c. */
void om__psi_portable(const float *psi, size_t panels, int n,
		      const float *alpha, const uint32_t *to, float *disp);
void om__psi_avx2(const float *psi, size_t panels, int n,
		  const float *alpha, const uint32_t *to, float *disp);
void om__psi_half_portable(const uint16_t *psi, size_t panels, int n,
			   const float *alpha, const uint32_t *to,
			   float *disp);
void om__psi_half_f16c(const uint16_t *psi, size_t panels, int n,
		       const float *alpha, const uint32_t *to, float *disp);
void om__psi_convert_f16c(const float *src, uint16_t *dst, size_t n,
			  float scale);

#endif
