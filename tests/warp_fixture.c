/*
 * The synthetic head of tests/unit/head_fixture.h as files, for the CLI and
 * cross-check tests:
 *   warp_fixture write DIR [COLS ROWS]   scan.exr, landmarks.tsv (the 11
 *                                        enrolled points), landmarks59.tsv,
 *                                        model.tsv
 *   warp_fixture samples DIR R W1..W6    samples.tsv: domain point and the
 *                                        precomputed (Psi) displacement at a
 *                                        subsample of pixels, no slit, all
 *                                        r_i = R
 */
#include "config.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/exr.h"
#include "core/warp.h"
#include "unit/head_fixture.h"


static int
write_files(const char *dir, int cols, int rows)
{
	char path[4096];
	struct om_scan *scan = head_scan(cols, rows);
	struct om_landmarks lm;
	struct om_model model;
	int ret = 0;

	if (!scan)
		return 1;
	snprintf(path, sizeof(path), "%s/scan.exr", dir);
	ret |= om_exr_write_file(path, scan, "omote synthetic test head", NULL);
	head_landmarks(scan, &lm, false);
	snprintf(path, sizeof(path), "%s/landmarks.tsv", dir);
	ret |= om_landmarks_write_file(path, &lm, "synthetic head", NULL);
	head_landmarks(scan, &lm, true);
	snprintf(path, sizeof(path), "%s/landmarks59.tsv", dir);
	ret |= om_landmarks_write_file(path, &lm, "synthetic head", NULL);
	head_model(scan, &model);
	snprintf(path, sizeof(path), "%s/model.tsv", dir);
	ret |= om_model_write_file(path, &model, "synthetic model", NULL);
	om_scan_destroy(scan);
	return ret ? 1 : 0;
}

static int
write_samples(const char *dir, double r, const double w[OM_EXPR_COUNT])
{
	char path[4096];
	struct om_scan *scan = NULL;
	struct om_landmarks lm;
	struct om_model model;
	struct om_warp_params params;
	struct om_warp *warp = NULL;
	struct om_synth *synth = NULL;
	double s_c, s_r;
	const float *d;
	FILE *f;

	snprintf(path, sizeof(path), "%s/scan.exr", dir);
	if (om_exr_read_file(path, &scan, NULL) < 0)
		return 1;
	snprintf(path, sizeof(path), "%s/landmarks.tsv", dir);
	if (om_landmarks_read_file(path, OM_NEED_ENROLLED, &lm, NULL) < 0)
		return 1;
	snprintf(path, sizeof(path), "%s/model.tsv", dir);
	if (om_model_read_file(path, &model, NULL) < 0)
		return 1;
	om_warp_params_default(&params);
	params.slit = false;
	params.r_fixed = r;
	params.threshold_mm = 0;	/* every pixel with data */
	if (om_warp_create(scan, &lm, &model, &params, &warp, NULL) < 0 ||
	    om_synth_create(warp, &synth) < 0 || om_synth_run(synth, w, NULL) < 0)
		return 1;
	om_warp_scales(warp, &s_c, &s_r);
	d = om_synth_displacement(synth);
	snprintf(path, sizeof(path), "%s/samples.tsv", dir);
	f = fopen(path, "w");
	if (!f)
		return 1;
	fprintf(f, "px\tpx_\tpy\tpz\tdx\tdy\tdz\n");
	for (size_t v = 0; v < om_warp_region_size(warp); v += 7) {
		size_t px = om_warp_region(warp)[v];
		int c = (int)(px % scan->cols), row = (int)(px / scan->cols);

		fprintf(f, "%zu\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\n", px,
			c * s_c, row * s_r, (double)scan->range[px], d[v * 3],
			d[v * 3 + 1], d[v * 3 + 2]);
	}
	fclose(f);
	om_synth_destroy(synth);
	om_warp_destroy(warp);
	om_scan_destroy(scan);
	return 0;
}

int
main(int argc, char **argv)
{
	if (argc >= 3 && !strcmp(argv[1], "write"))
		return write_files(argv[2], argc > 4 ? atoi(argv[3]) : 192,
				   argc > 4 ? atoi(argv[4]) : 160);
	if (argc == 10 && !strcmp(argv[1], "samples")) {
		double w[OM_EXPR_COUNT];

		for (int k = 0; k < OM_EXPR_COUNT; k++)
			w[k] = atof(argv[4 + k]);
		return write_samples(argv[2], atof(argv[3]), w);
	}
	fprintf(stderr, "usage: warp_fixture write DIR [COLS ROWS] | "
			"samples DIR R W1 .. W6\n");
	return 2;
}
