/*
 * What two alphas' difference moves a COEFFS viewer's vertices: the
 * largest |Psi (a - b)| over a warp's region (Psi from om_warp_psi_rows,
 * alphas column-major n x 3), for test_solve and bench_solve.
 * Header-only (a static function), like tests/test.h.
 */
#ifndef OM_TEST_PSI_DIFF_H
#define OM_TEST_PSI_DIFF_H

#include <math.h>
#include <stddef.h>

static inline double
psi_diff(const float *psi, size_t nv, int n, const double *a,
	 const double *b)
{
	double worst = 0;

	for (size_t v = 0; v < nv; v++)
		for (int d = 0; d < 3; d++) {
			double s = 0;

			for (int i = 0; i < n; i++)
				s += psi[v * n + i] *
				     (a[i + d * n] - b[i + d * n]);
			worst = fmax(worst, fabs(s));
		}
	return worst;
}

#endif
