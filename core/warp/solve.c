/*
 * The panelled inverse of om_synth_solve and its portable product
 * (solve.h).
 */
#include "config.h"

#include <string.h>

#include "solve.h"

#define P SOLVE_PANEL

size_t
om__solve_size(int n)
{
	return (size_t)(n + P - 1) / P * P * (size_t)n;
}

void
om__solve_panels(const double *inv, int n, double *out)
{
	memset(out, 0, om__solve_size(n) * sizeof(*out));
	for (int j = 0; j < n; j++)
		for (int i = 0; i < n; i++)
			out[((size_t)(i / P) * n + j) * P + i % P] =
				inv[i + (size_t)j * n];
}

void
om__solve_portable(const double *inv, int n, const double *b, double *x)
{
	for (int i0 = 0; i0 < n; i0 += P) {
		const double *pan = inv + (size_t)(i0 / P) * n * P;
		double acc[3][P] = { { 0 } };
		int m = n - i0 < P ? n - i0 : P;

		for (int j = 0; j < n; j++)
			for (int d = 0; d < 3; d++) {
				double bj = b[j + d * n];

				for (int r = 0; r < P; r++)
					acc[d][r] += pan[(size_t)j * P + r] *
						     bj;
			}
		for (int d = 0; d < 3; d++)
			memcpy(x + d * n + i0, acc[d], m * sizeof(double));
	}
}
