/*
 * om_synth_solve (core/warp/synth.c, solve*.c): the alpha of a COEFFS
 * frame, the linear part's exact alphas plus the non-linear rest through
 * the float inverse, equals om_synth_run's dgetrs within rounding, in
 * both domains and with every kernel this CPU runs: the displacement a
 * viewer computes from it (Psi alpha, om_warp_psi_rows) at every region
 * vertex differs from the reference's by far less than the stream's
 * 0.01 mm; and the kernels agree.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/warp.h"
#include "psi_diff.h"
#include "test.h"
#include "unit/head_fixture.h"

#define COLS 160
#define ROWS 128
#define KERNELS 3

static struct om_scan *scan;
static struct om_landmarks lm;
static struct om_model model;

static const enum om_kernel kernels[KERNELS] = {
	OM_KERNEL_PORTABLE, OM_KERNEL_AVX2, OM_KERNEL_AVX512
};

/* Blends from the weight box's corners to a few single expressions. */
static void
blend(int t, double w[OM_EXPR_COUNT])
{
	for (int k = 0; k < OM_EXPR_COUNT; k++) {
		if (t == 0)
			w[k] = OM_WEIGHT_MAX;
		else if (t == 1)
			w[k] = k % 2 ? OM_WEIGHT_MIN : OM_WEIGHT_MAX;
		else if (t == 2)
			w[k] = k == 3 ? 1.0 : 0.0;
		else
			w[k] = 0.2 * ((t * 7 + k * 3) % 8) - 0.3;
	}
}

static void
check_domain(enum om_domain domain)
{
	struct om_warp_params params;
	struct om_warp *warp = NULL;
	struct om_synth *ref, *s;
	double a_ref[OM_POINT_MAX * 3], a_port[OM_POINT_MAX * 3];
	double w[OM_EXPR_COUNT], worst = 0, alpha_worst = 0, kern_worst = 0;
	size_t nv;
	float *psi;
	int n;

	om_warp_params_default(&params);
	params.domain = domain;
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &params, &warp, NULL),
		     0);
	if (!warp)
		return;
	n = om_warp_point_count(warp);
	nv = om_warp_region_size(warp);
	psi = malloc(nv * n * sizeof(*psi));
	CHECK(psi != NULL);
	CHECK_INT_EQ(om_warp_psi_rows(warp, psi), 0);
	CHECK_INT_EQ(om_synth_create(warp, &ref), 0);
	CHECK_INT_EQ(om_synth_create(warp, &s), 0);
	for (int t = 0; t < 5; t++) {
		blend(t, w);
		CHECK_INT_EQ(om_synth_run(ref, w, NULL), 0);
		memcpy(a_ref, om_synth_alpha(ref), n * 3 * sizeof(double));
		for (int kn = 0; kn < KERNELS; kn++) {
			const double *a;

			if (om_synth_set_kernel(s, kernels[kn]) == -ENOTSUP)
				continue;
			CHECK_INT_EQ(om_synth_solve(s, w, NULL), 0);
			a = om_synth_alpha(s);
			for (int i = 0; i < n * 3; i++) {
				alpha_worst = fmax(alpha_worst,
						   fabs(a[i] - a_ref[i]));
				if (kn > 0)
					kern_worst = fmax(kern_worst,
							  fabs(a[i] -
							       a_port[i]));
			}
			worst = fmax(worst, psi_diff(psi, nv, n, a, a_ref));
			if (kn == 0)
				memcpy(a_port, a, n * 3 * sizeof(double));
		}
	}
	printf("# %s: %d points, %zu vertices: om_synth_solve against "
	       "om_synth_run: alpha %.3g, Psi alpha %.3g mm; kernels against "
	       "the portable's: alpha %.3g\n", om_domain_name(domain), n, nv,
	       alpha_worst, worst, kern_worst);
	CHECK(worst <= 1e-5);
	CHECK(kern_worst <= 1e-6);
	free(psi);
	om_synth_destroy(ref);
	om_synth_destroy(s);
	om_warp_destroy(warp);
}

static void
solve_equals_run_image(void)
{
	check_domain(OM_DOMAIN_IMAGE);
}

static void
solve_equals_run_cartesian(void)
{
	check_domain(OM_DOMAIN_CARTESIAN);
}

/* Weights out of the box are refused before anything is made. */
static void
bad_weights_refused(void)
{
	struct om_warp_params params;
	struct om_warp *warp = NULL;
	struct om_synth *s;
	double w[OM_EXPR_COUNT] = { 0 };

	om_warp_params_default(&params);
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &params, &warp, NULL),
		     0);
	if (!warp)
		return;
	CHECK_INT_EQ(om_synth_create(warp, &s), 0);
	w[2] = NAN;
	CHECK_INT_EQ(om_synth_solve(s, w, NULL), -EINVAL);
	w[2] = OM_WEIGHT_MAX * 2;
	CHECK_INT_EQ(om_synth_solve(s, w, NULL), -EINVAL);
	om_synth_destroy(s);
	om_warp_destroy(warp);
}

int
main(void)
{
	scan = head_fixture(COLS, ROWS, &lm, &model);
	if (!scan)
		return 1;
	RUN(solve_equals_run_image);
	RUN(solve_equals_run_cartesian);
	RUN(bad_weights_refused);
	om_scan_destroy(scan);
	return test_done();
}
