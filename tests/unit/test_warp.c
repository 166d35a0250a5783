/*
 * core/warp: the RBF warp of thesis 4.2 on a synthetic head. f(p_i) = q_i,
 * the precomputed Psi path against eq. 4 evaluated directly, the slit's
 * independence of the lips, linearity of the cartesian domain, SIMD against
 * plain C, and refusals of bad weights and points without data.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>

#include "core/warp.h"
#include "log_capture.h"
#include "test.h"
#include "unit/head_test.h"

#define COLS 160
#define ROWS 128

static struct om_scan *scan;
static struct om_landmarks lm;
static struct om_model model;
static double fade;		/* params.slit_fade of make_warp */

static struct om_warp *
make_warp(enum om_domain domain, bool slit, double threshold)
{
	struct om_warp_params params;
	struct om_warp *warp = NULL;
	LOG_CAPTURE(log);

	om_warp_params_default(&params);
	params.domain = domain;
	params.slit = slit;
	params.threshold_mm = threshold;
	params.slit_fade = fade;
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &params, &warp, &log), 0);
	if (log_cap.count)
		printf("# %s\n", log_cap.last);
	return warp;
}

static const double w_mix[OM_EXPR_COUNT] = { 0.5, 0.25, 0.75, 1.0, 0.3, 1.5 };

static void
check_interpolates(enum om_domain domain, bool slit)
{
	struct om_warp *warp = make_warp(domain, slit, 0.02);
	struct om_synth *synth;
	double src[OM_POINT_MAX][3], dst[OM_POINT_MAX][3];
	double img[OM_POINT_MAX][2], worst = 0;

	if (!warp)
		return;
	CHECK_INT_EQ(om_synth_create(warp, &synth), 0);
	CHECK_INT_EQ(om_synth_run(synth, w_mix, NULL), 0);
	CHECK_INT_EQ(om_warp_points(warp, w_mix, src, dst, NULL), 0);
	om_warp_source_pixels(warp, img);
	for (int i = 0; i < OM_LANDMARK_COUNT; i++) {
		double f[3];

		om_warp_eval(warp, om_synth_alpha(synth), img[i], src[i], f);
		for (int d = 0; d < 3; d++)
			worst = fmax(worst, fabs(src[i][d] + f[d] - dst[i][d]));
	}
	printf("# %s slit=%d: max |f(p_i) - q_i| = %.3g mm, region %zu\n",
	       om_domain_name(domain), slit, worst, om_warp_region_size(warp));
	CHECK(worst <= 1e-6);
	om_synth_destroy(synth);
	om_warp_destroy(warp);
}

static void
interpolates_points_with_slit(void)
{
	check_interpolates(OM_DOMAIN_IMAGE, true);
	check_interpolates(OM_DOMAIN_CARTESIAN, true);
}

static void
interpolates_points_without_slit(void)
{
	check_interpolates(OM_DOMAIN_IMAGE, false);
	check_interpolates(OM_DOMAIN_CARTESIAN, false);
}

/* Psi alpha at each region vertex vs eq. 4 at every pixel (threshold 0:
 * the region is every pixel with data). */
static void
check_precomputed_is_direct(enum om_domain domain)
{
	struct om_warp *warp = make_warp(domain, true, 0);
	struct om_synth *synth;
	size_t npx = (size_t)COLS * ROWS, ndata = 0;
	float *direct = malloc(npx * 3 * sizeof(float));
	const float *disp;
	double worst = 0, biggest = 0;

	if (!warp || !direct)
		return;
	for (size_t px = 0; px < npx; px++)
		ndata += om_range_valid(scan->range[px]);
	CHECK_INT_EQ(om_warp_region_size(warp), ndata);
	CHECK_INT_EQ(om_synth_create(warp, &synth), 0);
	CHECK_INT_EQ(om_synth_run(synth, w_mix, NULL), 0);
	disp = om_synth_displacement(synth);
	CHECK_INT_EQ(om_synth_direct(synth, w_mix, direct, NULL), 0);
	for (size_t v = 0; v < om_warp_region_size(warp); v++) {
		size_t px = om_warp_region(warp)[v];

		for (int d = 0; d < 3; d++) {
			worst = fmax(worst, fabs(disp[v * 3 + d] -
						 direct[px * 3 + d]));
			biggest = fmax(biggest, fabs(direct[px * 3 + d]));
		}
	}
	printf("# %s: max |Psi alpha - eq. 4| = %.3g mm (largest move %.3g)\n",
	       om_domain_name(domain), worst, biggest);
	CHECK(worst <= 1e-5);
	CHECK(biggest > 1.0);
	om_synth_destroy(synth);
	om_warp_destroy(warp);
	free(direct);
}

static void
precomputed_equals_direct(void)
{
	check_precomputed_is_direct(OM_DOMAIN_IMAGE);
	check_precomputed_is_direct(OM_DOMAIN_CARTESIAN);
}

/* Outside the region, the true displacement stays under the threshold for
 * weights anywhere in the allowed box (the bound holds). */
static void
check_region_bound(enum om_domain domain)
{
	struct om_warp *warp = make_warp(domain, true, 0.02);
	struct om_synth *synth;
	size_t npx = (size_t)COLS * ROWS;
	float *direct = malloc(npx * 3 * sizeof(float));
	double worst = 0;

	if (!warp || !direct)
		return;
	CHECK_INT_EQ(om_synth_create(warp, &synth), 0);
	srand(7);
	for (int trial = 0; trial < 2; trial++) {
		double w[OM_EXPR_COUNT];

		for (int k = 0; k < OM_EXPR_COUNT; k++)
			w[k] = trial == 0 ? OM_WEIGHT_MAX :
			       OM_WEIGHT_MIN + (OM_WEIGHT_MAX - OM_WEIGHT_MIN) *
						       (rand() / (double)RAND_MAX);
		CHECK_INT_EQ(om_synth_direct(synth, w, direct, NULL), 0);
		for (size_t px = 0; px < npx; px++) {
			const float *d = direct + px * 3;

			if (om_warp_region_index(warp, px) >= 0)
				continue;
			worst = fmax(worst, sqrt(d[0] * d[0] + d[1] * d[1] +
						 d[2] * d[2]));
		}
	}
	printf("# %s: region %zu of %zu pixels, Psi %zu bytes; largest move "
	       "outside %.3g mm\n", om_domain_name(domain),
	       om_warp_region_size(warp), npx, om_warp_psi_bytes(warp), worst);
	CHECK(worst <= 0.02);
	om_synth_destroy(synth);
	om_warp_destroy(warp);
	free(direct);
}

static void
region_bound_holds(void)
{
	check_region_bound(OM_DOMAIN_IMAGE);
	check_region_bound(OM_DOMAIN_CARTESIAN);
}

/* Only the upper lip's inner edge moves up. */
static void
upper_lip_only(int k, int id, double v[3])
{
	v[0] = v[1] = v[2] = 0;
	if (k == OM_EXPR_SURPRISE &&
	    (id == OM_LM_SLIT_UPPER_20 || id == OM_LM_SLIT_UPPER_40 ||
	     id == OM_LM_SLIT_UPPER_60 || id == OM_LM_SLIT_UPPER_80))
		v[1] = 4.0;
}

/* Largest vertical move (mm) of the lower lip (the pixels one to three rows
 * below the slit between points 45 and 51) and the smallest of the upper
 * lip's (the row of 45 ... 51). */
static double
lower_lip_move(bool slit, double *upper)
{
	struct om_model saved = model;
	struct om_warp *warp;
	struct om_synth *synth;
	const double w[OM_EXPR_COUNT] = { 0, 0, 0, 0, 0, 1 };
	double img[OM_POINT_MAX][2], worst = 0;
	const float *disp;

	head_model_with(scan, &model, upper_lip_only);
	warp = make_warp(OM_DOMAIN_IMAGE, slit, 0.0);
	model = saved;
	if (!warp)
		return NAN;
	CHECK_INT_EQ(om_synth_create(warp, &synth), 0);
	CHECK_INT_EQ(om_synth_run(synth, w, NULL), 0);
	disp = om_synth_displacement(synth);
	om_warp_source_pixels(warp, img);
	*upper = INFINITY;
	for (int c = (int)ceil(img[OM_LM_SLIT_UPPER_20][0]);
	     c <= img[OM_LM_SLIT_UPPER_80][0]; c++) {
		long v = om_warp_region_index(
			warp, (size_t)img[OM_LM_SLIT_UPPER_20][1] * COLS + c);

		if (v >= 0)
			*upper = fmin(*upper, disp[v * 3 + 1]);
	}
	for (int r = (int)img[OM_LM_SLIT_LOWER_20][1];
	     r <= img[OM_LM_SLIT_LOWER_20][1] + 2; r++)
		for (int c = (int)ceil(img[OM_LM_SLIT_UPPER_20][0]);
		     c <= img[OM_LM_SLIT_UPPER_80][0]; c++) {
			long v = om_warp_region_index(warp,
						      (size_t)r * COLS + c);

			CHECK(v >= 0);
			if (v >= 0)
				worst = fmax(worst, fabs(disp[v * 3 + 1]));
		}
	om_synth_destroy(synth);
	om_warp_destroy(warp);
	return worst;
}

static void
slit_separates_lips(void)
{
	double up_with, up_without;
	double with = lower_lip_move(true, &up_with);
	double without = lower_lip_move(false, &up_without);

	/* The upper lip's points rise 4 mm (-4 mm in rows, which grow
	 * downwards). Across the slit the lower lip feels it only through
	 * points beside the mouth that see both lips. Without the slit the
	 * upper lip's kernels are a row wide (r_45 = |p_45 p_46|) and the
	 * lip between the points hardly follows them. */
	printf("# upper lip moves >= %.3g mm, lower lip <= %.3g mm with the "
	       "slit; %.3g and %.3g mm without\n",
	       -up_with, with, -up_without, without);
	CHECK(-up_with > 3.0);
	CHECK(with < 0.1 * -up_with);
	CHECK(-up_without < -up_with);
}

static void
cartesian_is_linear(void)
{
	struct om_warp *warp = make_warp(OM_DOMAIN_CARTESIAN, true, 0.02);
	struct om_synth *s1, *s2, *s12;
	const double w1[OM_EXPR_COUNT] = { 0.5, 0, 0.25, 1.0, 0, 0 };
	const double w2[OM_EXPR_COUNT] = { 0, 0.75, 0, 0.5, 0.5, 0.25 };
	double w12[OM_EXPR_COUNT], worst = 0;

	if (!warp)
		return;
	for (int k = 0; k < OM_EXPR_COUNT; k++)
		w12[k] = w1[k] + w2[k];
	CHECK_INT_EQ(om_synth_create(warp, &s1), 0);
	CHECK_INT_EQ(om_synth_create(warp, &s2), 0);
	CHECK_INT_EQ(om_synth_create(warp, &s12), 0);
	CHECK_INT_EQ(om_synth_run(s1, w1, NULL), 0);
	CHECK_INT_EQ(om_synth_run(s2, w2, NULL), 0);
	CHECK_INT_EQ(om_synth_run(s12, w12, NULL), 0);
	for (size_t i = 0; i < om_warp_region_size(warp) * 3; i++)
		worst = fmax(worst, fabs(om_synth_displacement(s12)[i] -
					 om_synth_displacement(s1)[i] -
					 om_synth_displacement(s2)[i]));
	printf("# cartesian: max |f(w1+w2) - f(w1) - f(w2)| = %.3g mm\n",
	       worst);
	CHECK(worst <= 1e-5);
	om_synth_destroy(s1);
	om_synth_destroy(s2);
	om_synth_destroy(s12);
	om_warp_destroy(warp);
}

static void
simd_equals_portable(void)
{
	struct om_warp *warp = make_warp(OM_DOMAIN_IMAGE, true, 0.02);
	struct om_synth *a, *b;
	double worst = 0;

	if (!warp)
		return;
	CHECK_INT_EQ(om_synth_create(warp, &a), 0);
	CHECK_INT_EQ(om_synth_create(warp, &b), 0);
	CHECK_INT_EQ(om_synth_set_kernel(a, OM_KERNEL_PORTABLE), 0);
	if (om_synth_set_kernel(b, OM_KERNEL_AVX2) == -ENOTSUP) {
		printf("# no AVX2+FMA on this CPU: only the portable kernel\n");
		CHECK_INT_EQ(om_synth_set_kernel(b, OM_KERNEL_AUTO), 0);
	}
	CHECK_INT_EQ(om_synth_run(a, w_mix, NULL), 0);
	CHECK_INT_EQ(om_synth_run(b, w_mix, NULL), 0);
	for (size_t i = 0; i < om_warp_region_size(warp) * 3; i++)
		worst = fmax(worst, fabs(om_synth_displacement(a)[i] -
					 om_synth_displacement(b)[i]));
	printf("# max |avx2 - portable| = %.3g mm\n", worst);
	CHECK(worst <= 1e-5);
	om_synth_destroy(a);
	om_synth_destroy(b);
	om_warp_destroy(warp);
}

struct job {
	const struct om_warp *warp;
	double w[OM_EXPR_COUNT];
	float *disp;		/* copy of the result */
	int ret;
};

static void *
run_job(void *arg)
{
	struct job *job = arg;
	struct om_synth *synth;
	size_t n = om_warp_region_size(job->warp) * 3;

	job->ret = om_synth_create(job->warp, &synth);
	for (int rep = 0; rep < 3 && job->ret == 0; rep++)
		job->ret = om_synth_run(synth, job->w, NULL);
	if (job->ret == 0)
		memcpy(job->disp, om_synth_displacement(synth), n * sizeof(float));
	om_synth_destroy(synth);
	return NULL;
}

/* One warp, several threads, each with its own synth: the same results as
 * one after the other (the warp is read-only after create). */
static void
threads_share_a_warp(void)
{
	struct om_warp *warp = make_warp(OM_DOMAIN_IMAGE, true, 0.02);
	struct job jobs[3];
	pthread_t tid[3];
	size_t n;

	if (!warp)
		return;
	n = om_warp_region_size(warp) * 3;
	for (int t = 0; t < 3; t++) {
		jobs[t].warp = warp;
		for (int k = 0; k < OM_EXPR_COUNT; k++)
			jobs[t].w[k] = w_mix[k] * (t + 1) / 3.0;
		jobs[t].disp = malloc(n * sizeof(float));
		CHECK_INT_EQ(pthread_create(&tid[t], NULL, run_job, &jobs[t]), 0);
	}
	for (int t = 0; t < 3; t++)
		pthread_join(tid[t], NULL);
	for (int t = 0; t < 3; t++) {
		float *alone = malloc(n * sizeof(float));
		float *threaded = jobs[t].disp;

		CHECK_INT_EQ(jobs[t].ret, 0);
		jobs[t].disp = alone;
		run_job(&jobs[t]);
		CHECK(memcmp(alone, threaded, n * sizeof(float)) == 0);
		free(alone);
		free(threaded);
	}
	om_warp_destroy(warp);
}

static void
bad_weights_refused(void)
{
	struct om_warp *warp = make_warp(OM_DOMAIN_IMAGE, true, 0.02);
	struct om_synth *synth;
	double w[OM_EXPR_COUNT] = { 0 };
	double src[OM_POINT_MAX][3], dst[OM_POINT_MAX][3];
	LOG_CAPTURE(log);

	if (!warp)
		return;
	CHECK_INT_EQ(om_synth_create(warp, &synth), 0);
	w[OM_EXPR_FEAR] = 2.5;
	CHECK_INT_EQ(om_synth_run(synth, w, &log), -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "weight fear");
	CHECK_STR_CONTAINS(log_cap.last, "outside");
	w[OM_EXPR_FEAR] = 0;
	w[OM_EXPR_ANGER] = NAN;
	CHECK_INT_EQ(om_warp_points(warp, w, src, dst, &log), -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "weight anger: not a finite number");
	CHECK_INT_EQ(om_synth_set_kernel(synth, OM_KERNEL_PORTABLE), 0);
	om_synth_destroy(synth);
	om_warp_destroy(warp);
}

/* A hole in the scan under a point makes the warp refuse, naming it. */
static void
check_hole_refused(int id, bool all, const char *expect)
{
	struct om_scan *holed;
	struct om_landmarks l;
	struct om_warp_params params;
	struct om_warp *warp = NULL;
	double img[2];
	LOG_CAPTURE(log);

	CHECK_INT_EQ(om_scan_dup(scan, &holed), 0);
	head_landmarks(scan, &l, all);
	head_pixel(scan, id, img);
	for (int r = (int)img[1] - 1; r <= (int)img[1] + 2; r++)
		for (int c = (int)img[0] - 1; c <= (int)img[0] + 2; c++)
			holed->range[(size_t)r * COLS + c] = 0.0f;
	om_warp_params_default(&params);
	params.measured = all;
	CHECK_INT_EQ(om_warp_create(holed, &l, &model, &params, &warp, &log),
		     -EINVAL);
	CHECK(warp == NULL);
	CHECK_STR_CONTAINS(log_cap.last, expect);
	CHECK_STR_CONTAINS(log_cap.last, "no range data");
	om_scan_destroy(holed);
}

static void
point_without_data_refused(void)
{
	check_hole_refused(OM_LM_E_R, false, "point 58 (E_r)");
	check_hole_refused(OM_LM_N, false, "point 55 (N)");
	check_hole_refused(19, false, "point 20 (nose_tip) (placed from the model)");
	check_hole_refused(19, true, "point 20 (nose_tip) at column");
}

static void
missing_points_refused(void)
{
	struct om_landmarks l;
	struct om_warp_params params;
	struct om_warp *warp = NULL;
	LOG_CAPTURE(log);

	head_landmarks(scan, &l, false);
	l.present[OM_LM_SLIT_UPPER_40] = false;
	om_warp_params_default(&params);
	CHECK_INT_EQ(om_warp_create(scan, &l, &model, &params, &warp, &log),
		     -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "missing points: 47");
	head_landmarks(scan, &l, false);
	params.measured = true;
	CHECK_INT_EQ(om_warp_create(scan, &l, &model, &params, &warp, &log),
		     -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "--measured needs all 59");
	l.kind = OM_LANDMARKS_3D;
	params.measured = false;
	CHECK_INT_EQ(om_warp_create(scan, &l, &model, &params, &warp, &log),
		     -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "need image positions");
	CHECK(warp == NULL);
}

static void
measured_points_used_as_given(void)
{
	struct om_landmarks l;
	struct om_warp_params params;
	struct om_warp *warp = NULL;
	double img[OM_POINT_MAX][2];

	head_landmarks(scan, &l, true);
	l.p[19][0] += 1.5;	/* nose tip not where the model puts it */
	om_warp_params_default(&params);
	params.measured = true;
	CHECK_INT_EQ(om_warp_create(scan, &l, &model, &params, &warp, NULL), 0);
	if (!warp)
		return;
	om_warp_source_pixels(warp, img);
	CHECK_NEAR(img[19][0], l.p[19][0], 1e-12);
	CHECK_NEAR(img[OM_LM_SLIT_LOWER_40][1], l.p[OM_LM_SLIT_LOWER_40][1],
		   1e-12);
	om_warp_destroy(warp);
}

/* With the mask faded near the corners the warp still interpolates, the
 * Psi path is still eq. 4, and the lips still part in the middle. */
static void
faded_slit(void)
{
	double up, low;
	struct om_warp_params params;
	struct om_warp *warp = NULL;
	LOG_CAPTURE(log);

	/* the earlier default and the default (the widest fade) */
	for (int k = 0; k < 2; k++) {
		fade = k == 0 ? 0.25 : 0.5;
		check_interpolates(OM_DOMAIN_IMAGE, true);
		check_precomputed_is_direct(OM_DOMAIN_IMAGE);
		low = lower_lip_move(true, &up);
		printf("# faded %.2g: upper lip >= %.3g mm, lower lip <= "
		       "%.3g mm\n", fade, -up, low);
		CHECK(-up > 3.0);
		CHECK(low < 0.1 * -up);
	}
	fade = 0;
	om_warp_params_default(&params);
	params.slit_fade = 0.6;
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &params, &warp, &log),
		     -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "slit fade 0.6 is outside [0, 0.5]");
	CHECK(warp == NULL);
}

static void
domain_names_round_trip(void)
{
	enum om_domain d;

	CHECK_INT_EQ(om_domain_parse("cartesian", &d), 0);
	CHECK_INT_EQ(d, OM_DOMAIN_CARTESIAN);
	CHECK_INT_EQ(om_domain_parse(om_domain_name(OM_DOMAIN_IMAGE), &d), 0);
	CHECK_INT_EQ(d, OM_DOMAIN_IMAGE);
	CHECK_INT_EQ(om_domain_parse("polar", &d), -EINVAL);
}

static void
tests(void)
{
	RUN(interpolates_points_with_slit);
	RUN(interpolates_points_without_slit);
	RUN(precomputed_equals_direct);
	RUN(region_bound_holds);
	RUN(slit_separates_lips);
	RUN(cartesian_is_linear);
	RUN(simd_equals_portable);
	RUN(threads_share_a_warp);
	RUN(bad_weights_refused);
	RUN(point_without_data_refused);
	RUN(missing_points_refused);
	RUN(measured_points_used_as_given);
	RUN(faded_slit);
	RUN(domain_names_round_trip);
}

int
main(void)
{
	return head_fixture_main(COLS, ROWS, &scan, &lm, &model, tests);
}
