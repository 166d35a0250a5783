/*
 * bench_solve: the cost of a COEFFS frame's solve (om_synth_solve: the
 * targets of six weights and alpha = inverse b), what the server spends
 * per avatar frame for COEFFS viewers (server/README.md). K synths of the
 * demo avatar with the default model, each with its own inverse, solved
 * in turn as a server's K avatars are (their inverses out of the caches
 * at K of hundreds), with each kernel; the alphas' largest difference
 * from om_synth_run's dgetrs (the reference) and between the kernels.
 * Prints one JSON object.
 *
 *   bench_solve [--synths K] [--rounds R] [--model M.tsv]
 */
#include "config.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/exr.h"
#include "core/warp.h"
#include "bench_util.h"

static const char *const kernel_names[] = { "portable", "avx2" };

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

int
main(int argc, char **argv)
{
	const char *model_path = OMOTE_SRC_DATADIR "/" OM_MODEL_DEFAULT_FILE;
	struct om_warp_params params;
	struct om_scan *scan = NULL;
	struct om_landmarks lm;
	static struct om_model model;
	struct om_warp *warp = NULL;
	struct om_synth **s;
	int k_synths = 256, rounds = 20, n;
	double us[2], ref[OM_POINT_MAX * 3], got[2][OM_POINT_MAX * 3];
	double err[2], amax = 0, w[OM_EXPR_COUNT];

	for (int i = 1; i + 1 < argc; i += 2) {
		if (!strcmp(argv[i], "--synths"))
			k_synths = atoi(argv[i + 1]);
		else if (!strcmp(argv[i], "--rounds"))
			rounds = atoi(argv[i + 1]);
		else if (!strcmp(argv[i], "--model"))
			model_path = argv[i + 1];
		else
			goto usage;
	}
	if (argc % 2 == 0 || k_synths < 1 || k_synths > 4096 || rounds < 1)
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
	for (int k = 0; s && k < k_synths; k++)
		if (om_synth_create(warp, &s[k]) < 0)
			return 1;
	if (!s)
		return 1;
	/* the reference: om_synth_run's dgetrs on the factors */
	blend(7, w);
	if (om_synth_run(s[0], w, NULL) < 0)
		return 1;
	memcpy(ref, om_synth_alpha(s[0]), n * 3 * sizeof(*ref));
	for (int i = 0; i < n * 3; i++)
		amax = fmax(amax, fabs(ref[i]));
	for (int kn = 0; kn < 2; kn++) {
		enum om_kernel kernel = kn ? OM_KERNEL_AVX2 : OM_KERNEL_PORTABLE;
		double t[64], t0;
		int f = 0;

		blend(7, w);
		for (int k = 0; k < k_synths; k++)
			if (om_synth_set_kernel(s[k], kernel) < 0 ||
			    om_synth_solve(s[k], w, NULL) < 0)
				return 1;	/* the inverses made */
		memcpy(got[kn], om_synth_alpha(s[0]), n * 3 * sizeof(double));
		err[kn] = max_diff(got[kn], ref, (size_t)n * 3);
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
	       "\"solve_us\": {\"%s\": %.2f, \"%s\": %.2f}, "
	       "\"alpha_max_abs\": %.4g, \"alpha_diff_from_dgetrs\": "
	       "{\"%s\": %.3g, \"%s\": %.3g}, \"alpha_diff_kernels\": %.3g}\n",
	       n, k_synths, rounds, kernel_names[0], us[0], kernel_names[1],
	       us[1], amax, kernel_names[0], err[0], kernel_names[1], err[1],
	       max_diff(got[0], got[1], (size_t)n * 3));
	for (int k = 0; k < k_synths; k++)
		om_synth_destroy(s[k]);
	free(s);
	om_warp_destroy(warp);
	om_scan_destroy(scan);
	return 0;
usage:
	fprintf(stderr, "usage: bench_solve [--synths K (1-4096)] "
		"[--rounds R] [--model M.tsv]\n");
	return 2;
}
