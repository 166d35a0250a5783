/*
 * om_synth_solve's block (solve.h) and its portable product.
 */
#include "config.h"

#include <string.h>

#include "solve.h"

#define P SOLVE_PANEL

size_t
om__solve_size(int n)
{
	size_t size = 0;

	for (int i0 = 0; i0 < n; i0 += P)
		size += om__solve_panel(n, om__solve_rows(n, i0));
	return size;
}

void
om__solve_pack(const double *inv, const double *lin, int n, float *out)
{
	memset(out, 0, om__solve_size(n) * sizeof(*out));
	for (int i0 = 0; i0 < n; i0 += P) {
		double *l = (double *)(out + (size_t)(i0 / P) *
					      om__solve_panel(n, P));
		int w = om__solve_rows(n, i0);
		float *pan = (float *)(l + SOLVE_LIN * w);
		int m = n - i0 < P ? n - i0 : P;

		for (int j = 0; j < n; j++)
			for (int r = 0; r < m; r++)
				pan[(size_t)j * w + r] =
					(float)inv[i0 + r + (size_t)j * n];
		for (int c = 0; c < SOLVE_LIN; c++)
			for (int r = 0; r < m; r++)
				l[c * w + r] = lin[i0 + r + (size_t)c * n];
	}
}

void
om__solve_portable(const float *blk, int n, const double *w,
		   const double *res, double *x)
{
	for (int i0 = 0; i0 < n; i0 += P) {
		const double *l;
		const float *pan = om__solve_at(blk, n, i0, &l);
		double acc[3][P] = { { 0 } };
		int m = n - i0 < P ? n - i0 : P, wr = om__solve_rows(n, i0);

		for (int k = 0; k < OM_EXPR_COUNT; k++)
			for (int d = 0; w[k] != 0 && d < 3; d++)
				for (int r = 0; r < wr; r++)
					acc[d][r] += w[k] *
						     l[(3 * k + d) * wr + r];
		for (int j = 0; res && j < n; j++)
			for (int d = 0; d < 2; d++) {
				double rj = res[j + d * n];

				for (int r = 0; r < wr; r++)
					acc[2 * d][r] +=
						(double)pan[(size_t)j * wr + r] *
						rj;
			}
		for (int d = 0; d < 3; d++)
			memcpy(x + d * n + i0, acc[d], m * sizeof(double));
	}
}
