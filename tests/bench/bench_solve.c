/*
 * bench_solve: the cost of a COEFFS frame's solve (om_synth_solve: the
 * targets of six weights and alpha = inverse b), what the server spends
 * per avatar frame for COEFFS viewers (server/README.md). K synths of the
 * demo avatar with the default model, each with its own inverse and, as a
 * server's avatars, its own warp (of no pixels, as server/engine.c's view
 * warp holds few; --shared-warp: one for all), solved in turn as a
 * server's K avatars are (their data out of the caches at K of hundreds:
 * the default 1,000 are past a 32 MB L3), with each
 * kernel this CPU runs (null: not here); the alphas' largest difference
 * from om_synth_run's dgetrs (the reference) and from the portable
 * kernel's, and the largest difference that makes in Psi alpha at a
 * region vertex (mm, what a COEFFS viewer computes). Prints one JSON
 * object.
 *
 *   bench_solve [--synths K] [--rounds R] [--kernel NAME] [--model M.tsv]
 *               [--shared-warp]
 *
 * --kernel: that kernel only (portable, avx2 or avx512), the others null.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/exr.h"
#include "core/warp.h"
#include "bench_util.h"
#include "psi_diff.h"

#define KERNELS 3

static const char *const kernel_names[KERNELS] = { "portable", "avx2",
						   "avx512" };
static const enum om_kernel kernels[KERNELS] = {
	OM_KERNEL_PORTABLE, OM_KERNEL_AVX2, OM_KERNEL_AVX512
};

/* Frame f's blend: three weights swinging, as omote load's publishers. */
static void
blend(int f, double w[OM_EXPR_COUNT])
{
	memset(w, 0, OM_EXPR_COUNT * sizeof(*w));
	w[OM_EXPR_HAPPINESS] = 0.6 + 0.6 * sin(0.07 * f);
	w[OM_EXPR_SURPRISE] = 0.6 + 0.6 * cos(0.043 * f);
	w[OM_EXPR_SADNESS] = 0.2 + 0.2 * sin(0.023 * f);
}

static double
max_diff(const double *a, const double *b, size_t n)
{
	double m = 0;

	for (size_t i = 0; i < n; i++)
		m = fmax(m, fabs(a[i] - b[i]));
	return m;
}

/* ", name: value" (to `digits`), or null where the kernel did not run; no comma
 * before the first of a list */
static void
print_kernel(int kn, bool first, bool ran, int digits, double v)
{
	printf("%s\"%s\": ", first ? "" : ", ", kernel_names[kn]);
	if (ran)
		printf("%.*g", digits, v);
	else
		printf("null");
}

int
main(int argc, char **argv)
{
	const char *model_path = OMOTE_SRC_DATADIR "/" OM_MODEL_DEFAULT_FILE;
	struct om_warp_params params;
	struct om_scan *scan = NULL;
	struct om_landmarks lm;
	static struct om_model model;
	struct om_warp *warp = NULL, **own = NULL;
	struct om_synth **s, *ref_synth;
	static const uint32_t none[1];
	bool shared = false;
	const char *only = NULL;
	bool only_ok = false;
	int k_synths = 1000, rounds = 20, n;
	double us[KERNELS], ref[OM_POINT_MAX * 3];
	double got[KERNELS][OM_POINT_MAX * 3];
	double err[KERNELS], disp[KERNELS], amax = 0, w[OM_EXPR_COUNT];
	float *psi;
	size_t nv;
	bool ran[KERNELS] = { false };

	for (int i = 1; i < argc; i += 2) {
		if (!strcmp(argv[i], "--shared-warp")) {
			shared = true;
			i--;
		} else if (i + 1 == argc) {
			goto usage;
		} else if (!strcmp(argv[i], "--synths"))
			k_synths = atoi(argv[i + 1]);
		else if (!strcmp(argv[i], "--rounds"))
			rounds = atoi(argv[i + 1]);
		else if (!strcmp(argv[i], "--kernel"))
			only = argv[i + 1];
		else if (!strcmp(argv[i], "--model"))
			model_path = argv[i + 1];
		else
			goto usage;
	}
	if (k_synths < 1 || k_synths > 4096 || rounds < 1)
		goto usage;
	for (int kn = 0; only && kn < KERNELS; kn++)
		if (!strcmp(only, kernel_names[kn]))
			only_ok = true;
	if (only && !only_ok)
		goto usage;
	om_warp_params_default(&params);
	if (om_exr_read_file(OMOTE_SRC_DATADIR "/demo/scan.exr", &scan,
			     NULL) < 0 ||
	    om_landmarks_read_file(OMOTE_SRC_DATADIR "/demo/landmarks.tsv",
				   OM_NEED_ENROLLED, &lm, NULL) < 0 ||
	    om_model_read_file(model_path, &model, NULL) < 0 ||
	    om_warp_create(scan, &lm, &model, &params, &warp, NULL) < 0) {
		fprintf(stderr, "bench_solve: cannot make the demo's warp\n");
		return 1;
	}
	n = om_warp_point_count(warp);
	s = calloc(k_synths, sizeof(*s));
	own = calloc(k_synths, sizeof(*own));
	if (!s || !own || om_synth_create(warp, &ref_synth) < 0)
		return 1;
	params.pixels = none;
	params.pixel_count = 0;
	for (int k = 0; k < k_synths; k++)
		if ((!shared && om_warp_create(scan, &lm, &model, &params,
					       &own[k], NULL) < 0) ||
		    om_synth_create(own[k] ? own[k] : warp, &s[k]) < 0)
			return 1;
	nv = om_warp_region_size(warp);
	psi = malloc(nv * n * sizeof(*psi));
	if (!psi || om_warp_psi_rows(warp, psi) < 0)
		return 1;
	/* the reference: om_synth_run's dgetrs on the factors */
	blend(7, w);
	if (om_synth_run(ref_synth, w, NULL) < 0)
		return 1;
	memcpy(ref, om_synth_alpha(ref_synth), n * 3 * sizeof(*ref));
	for (int i = 0; i < n * 3; i++)
		amax = fmax(amax, fabs(ref[i]));
	for (int kn = 0; kn < KERNELS; kn++) {
		double t[64], t0;
		int f = 0;

		if ((only && strcmp(only, kernel_names[kn])) ||
		    om_synth_set_kernel(s[0], kernels[kn]) == -ENOTSUP)
			continue;
		blend(7, w);
		for (int k = 0; k < k_synths; k++)
			if (om_synth_set_kernel(s[k], kernels[kn]) < 0 ||
			    om_synth_solve(s[k], w, NULL) < 0)
				return 1;	/* the inverses made */
		ran[kn] = true;
		memcpy(got[kn], om_synth_alpha(s[0]), n * 3 * sizeof(double));
		err[kn] = max_diff(got[kn], ref, (size_t)n * 3);
		disp[kn] = psi_diff(psi, nv, n, got[kn], ref);
		for (int r = 0; r < rounds && r < 64; r++) {
			t0 = bench_now();
			for (int k = 0; k < k_synths; k++) {
				blend(f++, w);
				om_synth_solve(s[k], w, NULL);
			}
			t[r] = (bench_now() - t0) / k_synths;
		}
		us[kn] = 1e6 * bench_median(t, rounds < 64 ? rounds : 64);
	}
	printf("{\"points\": %d, \"synths\": %d, \"rounds\": %d, "
	       "\"alpha_max_abs\": %.4g", n, k_synths, rounds, amax);
	printf(", \"solve_us\": {");
	for (int kn = 0; kn < KERNELS; kn++)
		print_kernel(kn, kn == 0, ran[kn], 4, us[kn]);
	printf("}, \"alpha_diff_from_dgetrs\": {");
	for (int kn = 0; kn < KERNELS; kn++)
		print_kernel(kn, kn == 0, ran[kn], 3, err[kn]);
	printf("}, \"psi_alpha_diff_mm\": {");
	for (int kn = 0; kn < KERNELS; kn++)
		print_kernel(kn, kn == 0, ran[kn], 3, disp[kn]);
	printf("}, \"alpha_diff_from_portable\": {");
	for (int kn = 1; kn < KERNELS; kn++)
		print_kernel(kn, kn == 1, ran[kn] && ran[0], 3,
			     max_diff(got[kn], got[0], (size_t)n * 3));
	printf("}}\n");
	for (int k = 0; k < k_synths; k++) {
		om_synth_destroy(s[k]);
		om_warp_destroy(own[k]);
	}
	om_synth_destroy(ref_synth);
	free(s);
	free(own);
	free(psi);
	om_warp_destroy(warp);
	om_scan_destroy(scan);
	return 0;
usage:
	fprintf(stderr, "usage: bench_solve [--synths K (1-4096)] "
		"[--rounds R] [--kernel portable|avx2|avx512] [--model M.tsv] "
		"[--shared-warp]\n");
	return 2;
}
