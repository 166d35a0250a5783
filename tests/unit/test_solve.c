/*
 * om_synth_solve (core/warp/synth.c, solve*.c): the alpha of a COEFFS
 * frame, the linear part's exact alphas plus the non-linear rest through
 * the float inverse, equals om_synth_run's dgetrs within rounding, in
 * both domains and with every kernel this CPU runs: the displacement a
 * viewer computes from it (Psi alpha, om_warp_psi_rows) at every region
 * vertex differs from the reference's by far less than the stream's
 * 0.01 mm; and the kernels agree. On the synthetic head's 59 points and
 * the demo's 100 (the default model: a narrow last panel, solve.h).
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/exr.h"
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

/* om_synth_solve against om_synth_run on the warp of sc, l and m, at
 * every region vertex, or with `pixels` (pixel_count of them) those of a
 * subset warp of them. */
static void
check_domain(const struct om_scan *sc, const struct om_landmarks *l,
	     const struct om_model *m, enum om_domain domain,
	     const uint32_t *pixels, size_t pixel_count)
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
	params.pixels = pixels;
	params.pixel_count = pixel_count;
	CHECK_INT_EQ(om_warp_create(sc, l, m, &params, &warp, NULL), 0);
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
	check_domain(scan, &lm, &model, OM_DOMAIN_IMAGE, NULL, 0);
}

static void
solve_equals_run_cartesian(void)
{
	check_domain(scan, &lm, &model, OM_DOMAIN_CARTESIAN, NULL, 0);
}

/* The demo avatar with the default model's 100 points: a last panel of 4
 * rows, stored narrow (solve.h), where the fixture's 59 fill a full one;
 * at every 16th pixel (a subset warp: its Psi rows), not the whole
 * region's 90 MB of them. */
static void
solve_equals_run_dense(void)
{
	static struct om_model dense;
	struct om_landmarks demo_lm;
	struct om_scan *demo = NULL;
	uint32_t *pixels = NULL;
	size_t count = 0;

	CHECK_INT_EQ(om_exr_read_file(OMOTE_SRC_DATADIR "/demo/scan.exr",
				      &demo, NULL), 0);
	CHECK_INT_EQ(om_landmarks_read_file(OMOTE_SRC_DATADIR
					    "/demo/landmarks.tsv",
					    OM_NEED_ENROLLED, &demo_lm, NULL),
		     0);
	CHECK_INT_EQ(om_model_read_file(OMOTE_SRC_DATADIR "/"
					OM_MODEL_DEFAULT_FILE, &dense, NULL),
		     0);
	/* the narrow last panel's case */
	CHECK(om_model_points(&dense) % 16 > 0 &&
	      om_model_points(&dense) % 16 <= 8);
	if (demo)
		pixels = malloc((size_t)demo->cols * demo->rows / 16 *
				sizeof(*pixels));
	CHECK(pixels != NULL);
	if (demo && pixels)
		for (size_t p = 0; p + 16 <= (size_t)demo->cols * demo->rows;
		     p += 16)
			pixels[count++] = (uint32_t)p;
	if (demo && pixels)
		check_domain(demo, &demo_lm, &dense, OM_DOMAIN_IMAGE, pixels,
			     count);
	free(pixels);
	om_scan_destroy(demo);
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
	RUN(solve_equals_run_dense);
	RUN(bad_weights_refused);
	om_scan_destroy(scan);
	return test_done();
}
