/*
 * omote landmarks: proposes the 11 enrolled points of a scan from the scan
 * itself (core/autolandmarks.h), with a confidence per point; optionally
 * measures them against known points and draws them.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "core/autolandmarks.h"
#include "core/exr.h"
#include "core/holes.h"
#include "core/landmarks.h"
#include "opts.h"
#include "preview.h"

static void
usage(FILE *out)
{
	fprintf(out,
"usage: omote landmarks SCAN.exr -o L.tsv [--preview PNG] [--truth T.tsv]\n"
"                       [--face-model DIR]\n"
"\n"
"Proposes the 11 points an enrolment needs (N, M_r, M_l, E_r, E_l, the\n"
"mouth corners and the four upper slit points) from the scan itself: the\n"
"nose tip from the range's relief, then the ICT Face Model fitted to the\n"
"range (rotation, position, scale, 20 identity modes), the subnasale and\n"
"the slit refined on the profile and the lip crease. Holes are filled\n"
"first, as on enrolment. Writes image landmarks with a confidence column.\n"
"\n"
"  -o, --output L.tsv   the proposed points (index name col row confidence)\n"
"  --preview PNG        the colour image with the points (yellow)\n"
"  --truth T.tsv        image landmarks to measure against: prints the\n"
"                       error of each point in mm (3-D, on the scan)\n"
"  --face-model DIR     the ICT-FaceKit files (default: the data dir's\n"
"                       third_party/ict-facekit)\n"
"Refuses a scan with no face, one facing away from the centre column, or\n"
"too little of the face scanned, saying which.\n");
}

/* The 3-D point of image point p on the scan, false without data. */
static bool
surface_point(const struct om_scan *s, const double p[2], double x[3])
{
	double rho;

	if (om_scan_range_at(s, p[0], p[1], &rho) < 0)
		return false;
	om_scan_point(s, p[0], p[1], rho, x);
	return true;
}

/* Prints "index name error_mm confidence" for each enrolled point and the
 * mean and worst; returns -1 when a truth point is missing. */
static int
measure(const struct om_scan *scan, const struct om_autolandmarks *a,
	const struct om_landmarks *truth)
{
	double sum = 0, worst = 0;
	int n = 0;

	printf("index\tname\terror_mm\tconfidence\n");
	for (int id = 0; id < OM_LANDMARK_COUNT; id++) {
		double x[3], y[3], e;

		if (!om_landmark_is_enrolled(id))
			continue;
		if (!truth->present[id] ||
		    !surface_point(scan, truth->p[id], y) ||
		    !surface_point(scan, a->lm.p[id], x)) {
			cli_error("--truth: point %d (%s) missing or off the "
				  "scan", id + 1, om_landmark_info(id)->name);
			return -1;
		}
		e = sqrt((x[0] - y[0]) * (x[0] - y[0]) +
			 (x[1] - y[1]) * (x[1] - y[1]) +
			 (x[2] - y[2]) * (x[2] - y[2]));
		printf("%d\t%s\t%.2f\t%.2f\n", id + 1,
		       om_landmark_info(id)->name, e, a->confidence[id]);
		sum += e;
		worst = fmax(worst, e);
		n++;
	}
	printf("# mean %.2f mm, worst %.2f mm over %d points\n", sum / n,
	       worst, n);
	return 0;
}

int
cmd_landmarks(int argc, char **argv)
{
	const char *output = NULL, *preview = NULL, *truth_path = NULL,
		   *model_dir = NULL;
	struct om_ict_model ft = { 0 };
	struct om_autolandmarks a;
	struct om_landmarks truth;
	struct om_scan *scan = NULL;
	char comment[512];
	int status = 1;
	const struct opt opts[] = {
		OPT_OUTPUT(&output),
		OPT_STR("preview", &preview),
		OPT_STR("truth", &truth_path),
		OPT_STR("face-model", &model_dir),
	};

	if (OPTS_PARSE(argc, argv, opts, usage, &status))
		return status;
	if (optind != argc - 1 || (!output && !truth_path && !preview)) {
		cli_error("need one SCAN.exr and -o L.tsv (see --help)");
		return 2;
	}
	if (truth_path && om_landmarks_read_file(truth_path, OM_NEED_ENROLLED,
						 &truth, &cli_log) < 0)
		return 1;
	if (om_exr_read_file(argv[optind], &scan, &cli_log) < 0 ||
	    om_holes_fill(scan, 0, NULL, NULL, &cli_log) < 0 ||
	    om_ict_model_load(model_dir ? model_dir :
			      cli_data_path("third_party/ict-facekit"), &ft,
			      &cli_log) < 0)
		goto out;
	if (om_autolandmarks_propose(scan, &ft.t, &a, &cli_log) < 0)
		goto out;
	fprintf(stderr, "omote landmarks: nose tip at column %.0f, row %.0f; "
		"face model fitted to %zu points, residual %.2f mm, %.2f mm "
		"per cm\n", a.nose[0], a.nose[1], a.fitted, a.rms_mm,
		a.scale);
	snprintf(comment, sizeof(comment),
		 "proposed by omote landmarks from %s (the ICT Face Model "
		 "fitted to the range, residual %.2f mm)\nconfidence: 1 = "
		 "the model meets the scan closely around the point",
		 argv[optind], a.rms_mm);
	if (output && om_autolandmarks_write_file(output, &a, comment,
						  &cli_log) < 0)
		goto out;
	if (preview && cli_preview_landmarks(preview, scan, &a.lm) < 0)
		goto out;
	if (truth_path && measure(scan, &a, &truth) < 0)
		goto out;
	status = 0;
out:
	om_ict_model_fini(&ft);
	om_scan_destroy(scan);
	return status;
}
