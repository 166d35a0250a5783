/*
 * omote synth: warps a neutral scan into a blend of the six expressions
 * (thesis 4.2.3) and writes the warped scan, optionally the displacement
 * field of eq. 4 and the source and target feature points.
 */
#include "config.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "commands.h"
#include "core/exr.h"
#include "core/folds.h"
#include "core/holes.h"
#include "core/landmarks.h"
#include "core/model.h"
#include "core/warp.h"
#include "opts.h"

static void
usage(FILE *out)
{
	fprintf(out,
		"usage: omote synth --scan S.exr --landmarks L.tsv [--model M.tsv]\n"
		"                   --weights anger=0.5,happiness=1 -o OUT.exr\n"
		"                   [--displacement D.exr] [--points P.tsv]\n"
		"                   [--domain image|cartesian] [--no-slit] [--no-eyes]\n"
		"                   [--measured]\n"
		"                   [--threshold MM] [--r-fixed R] [--slit-fade F]\n"
		"                   [--no-folds]\n"
		"\n"
		"Warps the neutral scan S into the blend of expressions given by\n"
		"--weights (anger, disgust, fear, happiness, sadness, surprise; each\n"
		"in [%g, %g], missing ones 0) and writes the warped range + colour\n"
		"scan to OUT.\n"
		"\n"
		"  --landmarks L     image landmarks (col row) with the 11 enrolled\n"
		"                    points (5 reference + 43, 44, 45, 47, 49, 51)\n"
		"  --model M         expression model (default: the project's\n"
		"                    " OM_MODEL_DEFAULT_FILE ")\n"
		"  --displacement D  EXR with float channels dx dy dz = f(p) - p of\n"
		"                    eq. 4 at every pixel, domain coordinates\n"
		"                    (0 where there is no data)\n"
		"  --points P        TSV of the model's source and target points,\n"
		"                    domain coordinates\n"
		"  --domain          image (thesis: column, row, range in mm; default)\n"
		"                    or cartesian (x, y, z)\n"
		"  --no-slit         no mouth discontinuity\n"
		"  --no-eyes         open eyes' eyeballs move with the lids\n"
		"                    (by default they stay still and the lids\n"
		"                    slide over them: core/warp/eyes.c), and\n"
		"                    closed eyes stay shut (by default a rising\n"
		"                    upper lid opens them on a synthesised\n"
		"                    eyeball: core/warp/eyeball.c)\n"
		"  --measured        L holds all the model's points: use them as given\n"
		"  --threshold MM    region threshold (default 0.02 mm)\n"
		"  --r-fixed R       every kernel width r_i = R (cross-checks)\n"
		"  --slit-fade F     let the slit's mask fade out over the fraction F\n"
		"                    (0 .. 0.5) of its length next to each mouth\n"
		"                    corner (default 0.5; 0 is the thesis's hard mask,\n"
		"                    which creases the skin along rays through them)\n"
		"  --no-folds        no fold shading: by default the colour darkens\n"
		"                    where the warp compresses the skin (folds and\n"
		"                    wrinkles) and lightens a little where it stretches\n",
		OM_WEIGHT_MIN, OM_WEIGHT_MAX);
}

static int
write_points(const char *path, const struct om_warp *warp,
	     const double w[OM_EXPR_COUNT])
{
	double src[OM_POINT_MAX][3], dst[OM_POINT_MAX][3];
	double s_c, s_r, r[OM_POINT_MAX];
	FILE *f;

	if (om_warp_points(warp, w, src, dst, &cli_log) < 0)
		return -EINVAL;
	om_warp_scales(warp, &s_c, &s_r);
	om_warp_radii(warp, r);
	f = fopen(path, "w");
	if (!f) {
		cli_error("%s: %s", path, strerror(errno));
		return -errno;
	}
	fprintf(f, "# omote synth points, domain %s: s_c %.9g s_r %.9g (mm per "
		   "column, row)\n",
		om_domain_name(om_warp_params(warp)->domain), s_c, s_r);
	fprintf(f, "index\tname\tsx\tsy\tsz\ttx\tty\ttz\tr\n");
	for (int i = 0; i < om_warp_point_count(warp); i++)
		fprintf(f, "%d\t%s\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\n",
			i + 1, om_landmark_info(i)->name, src[i][0], src[i][1],
			src[i][2], dst[i][0], dst[i][1], dst[i][2], r[i]);
	if (fclose(f) != 0) {
		cli_error("%s: %s", path, strerror(errno));
		return -EIO;
	}
	return 0;
}

static int
write_displacement(const char *path, struct om_synth *synth,
		   const struct om_scan *scan, const double w[OM_EXPR_COUNT])
{
	static const char *const names[3] = { "dx", "dy", "dz" };
	size_t n = (size_t)scan->cols * scan->rows;
	float *disp = malloc(n * 3 * sizeof(float));
	float *planes = malloc(n * 3 * sizeof(float));
	const float *p[3];
	int ret = -ENOMEM;

	if (!disp || !planes)
		goto err;
	ret = om_synth_direct(synth, w, disp, &cli_log);
	if (ret < 0)
		goto err;
	for (size_t i = 0; i < n; i++)
		for (int d = 0; d < 3; d++)
			planes[d * n + i] = disp[i * 3 + d];
	for (int d = 0; d < 3; d++)
		p[d] = planes + d * n;
	ret = om_exr_write_channels(path, scan->cols, scan->rows, 3, names, p,
				    &cli_log);
err:
	free(disp);
	free(planes);
	return ret;
}

int
cmd_synth(int argc, char **argv)
{
	const char *scan_path = NULL, *lm_path = NULL, *model_path = NULL;
	const char *weights = NULL, *out_path = NULL, *disp_path = NULL;
	const char *points_path = NULL;
	struct om_warp_params params;
	double w[OM_EXPR_COUNT];
	struct om_scan *scan = NULL, *out = NULL;
	struct om_landmarks lm;
	struct om_model *model = NULL;
	struct om_warp *warp = NULL;
	struct om_synth *synth = NULL;
	struct om_folds_params fp;
	struct om_folds *folds = NULL;
	bool want_folds = true;
	int status = 1;
	const struct opt opts[] = {
		OPT_AVATAR_FILES(&scan_path, &lm_path, &model_path),
		OPT_STR("weights", &weights),
		OPT_OUTPUT(&out_path),
		OPT_STR("displacement", &disp_path),
		OPT_STR("points", &points_path),
		OPT_DOMAIN(&params.domain),
		OPT_NO("no-slit", &params.slit),
		OPT_NO("no-eyes", &params.eyes),
		OPT_YES("measured", &params.measured),
		OPT_NUM("threshold", &params.threshold_mm),
		OPT_POSITIVE("r-fixed", &params.r_fixed, "must be positive"),
		OPT_NUM("slit-fade", &params.slit_fade),
		OPT_NO("no-folds", &want_folds),
	};

	om_warp_params_default(&params);
	if (OPTS_PARSE(argc, argv, opts, usage, &status))
		return status;
	if (optind < argc) {
		cli_error("unexpected argument '%s'", argv[optind]);
		return 2;
	}
	if (!scan_path || !lm_path || !weights || !out_path) {
		cli_error("--scan, --landmarks, --weights and -o are required "
			  "(see --help)");
		return 2;
	}
	if (cli_parse_weights(weights, w) < 0)
		return 2;
	if (!model_path) {
		model_path = cli_data_path(OM_MODEL_DEFAULT_FILE);
		if (access(model_path, R_OK) != 0) {
			cli_error("no --model given, and the default model %s "
				  "is missing (it is built by the data work); "
				  "pass --model M.tsv", model_path);
			return 1;
		}
	}
	model = malloc(sizeof(*model));
	if (!model) {
		cli_error("out of memory");
		return 1;
	}
	/* holes filled as the server does on enrolment */
	if (om_exr_read_file(scan_path, &scan, &cli_log) < 0 ||
	    om_holes_fill(scan, 0, NULL, NULL, &cli_log) < 0 ||
	    om_landmarks_read_file(lm_path,
				   params.measured ? OM_NEED_ALL : OM_NEED_ENROLLED,
				   &lm, &cli_log) < 0 ||
	    om_model_read_file(model_path, model, &cli_log) < 0)
		goto out;
	if (om_warp_create(scan, &lm, model, &params, &warp, &cli_log) < 0)
		goto out;
	if (om_synth_create(warp, &synth) < 0 ||
	    om_scan_create(scan->cols, scan->rows, &out) < 0) {
		cli_error("out of memory");
		goto out;
	}
	om_folds_params_default(&fp);
	if (want_folds && om_folds_create(warp, &fp, &folds, &cli_log) < 0) {
		cli_error("folds: cannot prepare (out of memory?)");
		goto out;
	}
	if (om_synth_run(synth, w, &cli_log) < 0 ||
	    (folds ? om_folds_apply(folds, synth, out, NULL) :
		     om_synth_frame(synth, out, NULL)) < 0)
		goto out;
	if (om_exr_write_file(out_path, out, NULL, &cli_log) < 0)
		goto out;
	if (disp_path && write_displacement(disp_path, synth, scan, w) < 0)
		goto out;
	if (points_path && write_points(points_path, warp, w) < 0)
		goto out;
	status = 0;
out:
	om_scan_destroy(out);
	om_folds_destroy(folds);
	om_synth_destroy(synth);
	om_warp_destroy(warp);
	om_scan_destroy(scan);
	free(model);
	return status;
}
