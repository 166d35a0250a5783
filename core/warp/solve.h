/*
 * The per-frame solve's product, alpha = inverse b (om_synth_solve): the
 * system's n x n inverse in panels of SOLVE_PANEL rows, each panel's
 * columns one after the other (element (row i, column j) at
 * ((i / SOLVE_PANEL) * n + j) * SOLVE_PANEL + i % SOLVE_PANEL, the last
 * panel's rows past n zero), so that a panel's product streams through
 * memory once and keeps its 3 x SOLVE_PANEL sums in registers. Shared by
 * solve*.c, synth.c and ops.c's table. Private to core/warp/.
 */
#ifndef OM_WARP_SOLVE_H
#define OM_WARP_SOLVE_H

#include <stddef.h>

#define SOLVE_PANEL 12		/* rows per panel: 3 x 3 AVX2 sums */

/* Doubles of the panelled inverse of an n x n system. */
size_t om__solve_size(int n);

/* The column-major n x n `inv` into panels at `out` (om__solve_size). */
void om__solve_panels(const double *inv, int n, double *out);

/* x (column-major n x 3) = the panelled inverse times b (column-major
 * n x 3), by file: solve.c, solve_avx2.c (FMA: the two differ in rounding
 * only). */
void om__solve_portable(const double *inv, int n, const double *b,
			double *x);
void om__solve_avx2(const double *inv, int n, const double *b, double *x);

#endif
