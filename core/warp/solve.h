/*
 * The per-frame solve of om_synth_solve: x = sum_k w_k lin_k + inverse res
 * (synth.c says why), x and the lin_k column-major n x 3, res n x 2 (the
 * column's and the range's rest; the row part has none). One block per
 * synth, read front to back once a frame: ceil(n / SOLVE_PANEL) panels of
 * SOLVE_PANEL rows, each the panel's rows of the 3 x OM_EXPR_COUNT lin
 * columns in double (column 3 k + d at (3 k + d) * SOLVE_PANEL doubles),
 * then its n columns of the inverse rounded to float (row i, column j at
 * j * SOLVE_PANEL + i % SOLVE_PANEL floats after them), in the order the
 * product reads them (one stream for the prefetcher); the last panel's
 * rows past n are zero.
 * A panel's sums stay in registers; they are double, so the float
 * inverse's rounding scales with |res|. Shared by solve*.c, synth.c and
 * ops.c's table. Private to core/warp/.
 */
#ifndef OM_WARP_SOLVE_H
#define OM_WARP_SOLVE_H

#include <stddef.h>

#include "core/expr.h"

#define SOLVE_PANEL 16		/* rows per panel: 2 x 8 AVX-512 doubles */
#define SOLVE_LIN (3 * OM_EXPR_COUNT)	/* lin columns */

/* Floats of one panel of an n x n system (a multiple of 16: panels stay
 * 64-byte aligned), and of the whole block. */
static inline size_t
om__solve_panel(int n)
{
	return (size_t)n * SOLVE_PANEL + 2 * SOLVE_LIN * SOLVE_PANEL;
}

size_t om__solve_size(int n);

/* The column-major n x n `inv` and n x SOLVE_LIN `lin` into the block at
 * `out` (om__solve_size floats, every one written). */
void om__solve_pack(const double *inv, const double *lin, int n, float *out);

/* x = sum over the k with w[k] != 0 of w[k] lin_k, plus, unless res is
 * NULL, the inverse times res in columns 0 and 2; by file: solve.c,
 * solve_avx2.c, solve_avx512.c (FMA: they differ in rounding only). */
void om__solve_portable(const float *blk, int n, const double *w,
			const double *res, double *x);
void om__solve_avx2(const float *blk, int n, const double *w,
		    const double *res, double *x);
void om__solve_avx512(const float *blk, int n, const double *w,
		      const double *res, double *x);

#endif
