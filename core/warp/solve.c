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
	return (size_t)(n + P - 1) / P * om__solve_panel(n);
}

void
om__solve_pack(const double *inv, const double *lin, int n, float *out)
{
	memset(out, 0, om__solve_size(n) * sizeof(*out));
	for (int i0 = 0; i0 < n; i0 += P) {
		double *l = (double *)(out + (size_t)(i0 / P) *
					      om__solve_panel(n));
		float *pan = (float *)(l + SOLVE_LIN * P);
		int m = n - i0 < P ? n - i0 : P;

		for (int j = 0; j < n; j++)
			for (int r = 0; r < m; r++)
				pan[(size_t)j * P + r] =
					(float)inv[i0 + r + (size_t)j * n];
		for (int c = 0; c < SOLVE_LIN; c++)
			for (int r = 0; r < m; r++)
				l[c * P + r] = lin[i0 + r + (size_t)c * n];
	}
}

void
om__solve_portable(const float *blk, int n, const double *w,
		   const double *res, double *x)
{
	for (int i0 = 0; i0 < n; i0 += P) {
		const double *l = (const double *)(blk + (size_t)(i0 / P) *
						      om__solve_panel(n));
		const float *pan = (const float *)(l + SOLVE_LIN * P);
		double acc[3][P] = { { 0 } };
		int m = n - i0 < P ? n - i0 : P;

		for (int k = 0; k < OM_EXPR_COUNT; k++)
			for (int d = 0; w[k] != 0 && d < 3; d++)
				for (int r = 0; r < P; r++)
					acc[d][r] += w[k] *
						     l[(3 * k + d) * P + r];
		for (int j = 0; res && j < n; j++)
			for (int d = 0; d < 2; d++) {
				double rj = res[j + d * n];

				for (int r = 0; r < P; r++)
					acc[2 * d][r] +=
						(double)pan[(size_t)j * P + r] *
						rj;
			}
		for (int d = 0; d < 3; d++)
			memcpy(x + d * n + i0, acc[d], m * sizeof(double));
	}
}
