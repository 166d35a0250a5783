/*
 * The per-frame solve of om_synth_solve: x = sum_k w_k lin_k + inverse res
 * (synth.c says why), x and the lin_k column-major n x 3, res n x 2 (the
 * column's and the range's rest; the row part has none). One block per
 * synth, read front to back once a frame: ceil(n / SOLVE_PANEL) panels of
 * W = SOLVE_PANEL rows (the last one W = SOLVE_PANEL / 2 when it has no
 * more: less to read from memory, om__solve_rows), each the panel's rows
 * of the 3 x OM_EXPR_COUNT lin columns in double (column 3 k + d at
 * (3 k + d) * W doubles), then its n columns of the inverse rounded to
 * float (row i, column j at j * W + i % SOLVE_PANEL floats after them), in
 * the order the product reads them (one stream for the prefetcher); the
 * last panel's rows past n are zero.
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
/*
 * How far ahead of its reads the product asks for the block (bytes), and
 * how much of the block's start om_synth_solve asks for before the rest
 * runs. From memory a line takes several hundred nanoseconds to come (a
 * virtual machine's page walks on top) while the product reads a few KB
 * in that time: a shorter distance left it waiting at every 4 KB page,
 * where the hardware's prefetcher stops. The kernels' prefetches stop at
 * the block's last line (om__solve_last): past it lies another avatar's
 * memory, or none.
 */
#define SOLVE_AHEAD 8192

/* Rows W of the panel from row i0 (a multiple of SOLVE_PANEL) of n. */
static inline int
om__solve_rows(int n, int i0)
{
	return n - i0 <= SOLVE_PANEL / 2 ? SOLVE_PANEL / 2 : SOLVE_PANEL;
}

/* Floats of a panel of w rows of an n x n system (a full one's a multiple
 * of 16: the panels stay 64-byte aligned; only the last is narrow). */
static inline size_t
om__solve_panel(int n, int w)
{
	return (size_t)n * w + 2 * SOLVE_LIN * w;
}

/* The panel from row i0: its lin columns (*l) and its inverse. */
static inline const float *
om__solve_at(const float *blk, int n, int i0, const double **l)
{
	*l = (const double *)(blk + (size_t)(i0 / SOLVE_PANEL) *
				    om__solve_panel(n, SOLVE_PANEL));
	return (const float *)(*l + SOLVE_LIN * om__solve_rows(n, i0));
}

/* Floats of the whole block. */
size_t om__solve_size(int n);

/*
 * The SIMD kernels' walk over the panels: panel(blk, n, i0, rows, w, res,
 * x) for each, its rows a constant in each of the two calls, so that an
 * inlined panel's sums stay in registers.
 */
#define SOLVE_EACH_PANEL(panel, blk, n, w, res, x)			\
	for (int i0_ = 0; i0_ < (n); i0_ += SOLVE_PANEL)		\
		if (om__solve_rows((n), i0_) == SOLVE_PANEL)		\
			panel(blk, n, i0_, SOLVE_PANEL, w, res, x);	\
		else							\
			panel(blk, n, i0_, SOLVE_PANEL / 2, w, res, x)

/* The block's last cache line: where the kernels' prefetches stop. */
static inline const char *
om__solve_last(const float *blk, int n)
{
	return (const char *)(blk + om__solve_size(n)) - 64;
}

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
