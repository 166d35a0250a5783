/*
 * Psi in half precision (core/psi_half.c) against the float Psi on the
 * synthetic head: same region, half the bytes, displacements within a
 * small bound for both kernels.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>

#include "core/warp.h"
#include "test.h"
#include "unit/head_test.h"

static struct om_scan *scan;
static struct om_landmarks lm;
static struct om_model model;

static void
test_half_matches_float(void)
{
	struct om_warp_params params;
	struct om_warp *wf = NULL, *wh = NULL;
	struct om_synth *sf = NULL, *sh = NULL;
	double w[OM_EXPR_COUNT] = { 0.5, 0.25, 0.75, 1.0, 0.3, 1.25 };
	double err = 0, big = 0, perr = 0;
	int ret;

	om_warp_params_default(&params);
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &params, &wf, NULL), 0);
	params.half = true;
	ret = om_warp_create(scan, &lm, &model, &params, &wh, NULL);
	if (ret == -ENOTSUP) {
		printf("# skipped: no F16C\n");
		om_warp_destroy(wf);
		return;
	}
	CHECK_INT_EQ(ret, 0);
	if (!wf || !wh)
		goto out;
	CHECK_INT_EQ(om_warp_region_size(wh), om_warp_region_size(wf));
	CHECK_INT_EQ(om_warp_psi_bytes(wh) * 2, om_warp_psi_bytes(wf));
	CHECK_INT_EQ(om_synth_create(wf, &sf), 0);
	CHECK_INT_EQ(om_synth_create(wh, &sh), 0);
	CHECK_INT_EQ(om_synth_run(sf, w, NULL), 0);
	/* AUTO, AVX2 + F16C asked for, portable */
	for (int k = 0; k < 3; k++) {
		CHECK_INT_EQ(om_synth_set_kernel(sh, k == 0 ? OM_KERNEL_AUTO :
						 k == 1 ? OM_KERNEL_AVX2 :
						 OM_KERNEL_PORTABLE), 0);
		CHECK_INT_EQ(om_synth_run(sh, w, NULL), 0);
		const float *a = om_synth_displacement(sf);
		const float *b = om_synth_displacement(sh);
		double e = 0;

		for (size_t i = 0; i < om_warp_region_size(wf) * 3; i++) {
			e = fmax(e, fabs(a[i] - b[i]));
			big = fmax(big, fabs(a[i]));
		}
		if (k)
			CHECK_NEAR(e, perr, 1e-4);	/* kernels agree */
		perr = e;
		err = fmax(err, e);
	}
	printf("# max |half - float| = %.3g mm, largest move %.3g mm\n", err,
	       big);
	CHECK(big > 1.0);
	CHECK(err < 0.01);
out:
	om_synth_destroy(sf);
	om_synth_destroy(sh);
	om_warp_destroy(wf);
	om_warp_destroy(wh);
}

static void
tests(void)
{
	RUN(test_half_matches_float);
}

int
main(void)
{
	return head_fixture_main(256, 225, &scan, &lm, &model, tests);
}
