/*
 * The embedded demo avatar (core/data/demo, made by core/data/make-demo.sh):
 * the scan loads, carries its credit, and its landmarks sit on data, at
 * plausible physical distances, and build a valid head frame.
 */
#include "config.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/exr.h"
#include "core/frame.h"
#include "core/import.h"
#include "core/landmarks.h"
#include "core/model.h"
#include "core/scan.h"
#include "core/warp.h"
#include "log_capture.h"
#include "test.h"

#define DEMO OMOTE_SRC_DATADIR "/demo/"

static double
dist(const double a[3], const double b[3])
{
	return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
		    (a[2] - b[2]) * (a[2] - b[2]));
}

static void
demo_scan_and_landmarks(void)
{
	LOG_CAPTURE(log);
	struct om_scan *scan = NULL;
	struct om_landmarks img, lm = { .kind = OM_LANDMARKS_3D };
	struct om_frame frame;
	size_t filled = 0;
	int ret;

	CHECK_INT_EQ(om_exr_read_file(DEMO "scan.exr", &scan, &log), 0);
	CHECK_INT_EQ(om_landmarks_read_file(DEMO "landmarks.tsv", OM_NEED_ALL,
					    &img, &log), 0);
	if (!scan)
		return;
	CHECK_INT_EQ(scan->cols, 512);
	CHECK_INT_EQ(scan->rows, 450);
	CHECK_NEAR(scan->pitch, 0.8475, 1e-3);	/* 48 mm per glTF unit */
	for (size_t i = 0; i < 512 * 450; i++)
		filled += om_range_valid(scan->range[i]);
	CHECK(filled > 0.95 * 512 * 450);
	CHECK(img.kind == OM_LANDMARKS_IMAGE);
	for (int id = 0; id < OM_LANDMARK_COUNT; id++) {
		double rho;

		ret = om_scan_range_at(scan, img.p[id][0], img.p[id][1], &rho);
		CHECK_INT_EQ(ret, 0);
		if (ret < 0)
			continue;
		om_scan_point(scan, img.p[id][0], img.p[id][1], rho, lm.p[id]);
		lm.present[id] = true;
	}
	/* The lower slit points are one row below the upper ones. */
	for (int id = OM_LM_SLIT_UPPER_20; id <= OM_LM_SLIT_LOWER_80; id += 2) {
		CHECK_NEAR(img.p[id + 1][1] - img.p[id][1], 1.0, 0.01);
		CHECK_NEAR(img.p[id + 1][0], img.p[id][0], 0.01);
	}
	/* The face is on the centre column, the nose tip in front. */
	CHECK_NEAR(img.p[19][0], 256, 2);
	CHECK(img.p[OM_LM_N][1] > img.p[OM_LM_M_R][1]);	/* rows grow down */
	/* Physical sizes of an adult head at 48 mm per unit. */
	CHECK(dist(lm.p[OM_LM_M_R], lm.p[OM_LM_M_L]) > 25);
	CHECK(dist(lm.p[OM_LM_M_R], lm.p[OM_LM_M_L]) < 36);
	CHECK(dist(lm.p[OM_LM_E_R], lm.p[OM_LM_E_L]) > 120);
	CHECK(dist(lm.p[OM_LM_E_R], lm.p[OM_LM_E_L]) < 160);
	CHECK_INT_EQ(om_frame_init_landmarks(&frame, &lm, &log), 0);
	CHECK(frame.cond > 1 && frame.cond < 20);
	om_scan_destroy(scan);
}

static void
demo_scan_carries_credit(void)
{
	FILE *f = fopen(DEMO "scan.exr", "rb");
	char head[4096] = "";
	size_t n;

	CHECK(f != NULL);
	if (!f)
		return;
	n = fread(head, 1, sizeof(head) - 1, f);
	fclose(f);
	/* The header is uncompressed: look for the attribute and its text. */
	CHECK(memmem(head, n, "omoteCredit", 11) != NULL);
	CHECK(memmem(head, n, "Infinite, 3D Head Scan by Lee Perry-Smith",
		     41) != NULL);
}

/* The default model on the demo avatar: weight 0 gives the neutral scan
 * back, and happiness moves the mouth corners up (rows shrink). */
static void
demo_synthesis_at_zero_is_neutral(void)
{
	LOG_CAPTURE(log);
	const double zero[OM_EXPR_COUNT] = { 0 };
	const double happy[OM_EXPR_COUNT] = { [OM_EXPR_HAPPINESS] = 1 };
	struct om_scan *scan = NULL, *out = NULL;
	struct om_landmarks lm;
	struct om_model model;
	struct om_warp_params params;
	struct om_warp *warp = NULL;
	struct om_synth *synth = NULL;
	double src[OM_POINT_MAX][3], dst[OM_POINT_MAX][3], worst = 0;
	size_t n;

	CHECK_INT_EQ(om_exr_read_file(DEMO "scan.exr", &scan, &log), 0);
	CHECK_INT_EQ(om_landmarks_read_file(DEMO "landmarks.tsv",
					    OM_NEED_ENROLLED, &lm, &log), 0);
	CHECK_INT_EQ(om_model_read_file(OMOTE_SRC_DATADIR "/" OM_MODEL_DEFAULT_FILE,
					&model, &log), 0);
	if (!scan)
		return;
	om_warp_params_default(&params);
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &params, &warp, &log), 0);
	if (!warp) {
		printf("# %s\n", log_cap.last);
		om_scan_destroy(scan);
		return;
	}
	CHECK_INT_EQ(om_synth_create(warp, &synth), 0);
	CHECK_INT_EQ(om_scan_dup(scan, &out), 0);
	CHECK_INT_EQ(om_synth_run(synth, zero, &log), 0);
	CHECK_INT_EQ(om_synth_frame(synth, out, NULL), 0);
	n = (size_t)scan->cols * (size_t)scan->rows;
	for (size_t i = 0; i < n; i++)
		worst = fmax(worst, fabs(out->range[i] - scan->range[i]));
	CHECK(worst <= 1e-4);
	CHECK(memcmp(out->rgb, scan->rgb, n * 3 * sizeof(float)) == 0);
	/* Image domain: [1] is the row (mm). Smiling lifts the corners. */
	CHECK_INT_EQ(om_warp_points(warp, happy, src, dst, &log), 0);
	CHECK(dst[OM_LM_MOUTH_CORNER_R][1] < src[OM_LM_MOUTH_CORNER_R][1] - 1);
	CHECK(dst[OM_LM_MOUTH_CORNER_L][1] < src[OM_LM_MOUTH_CORNER_L][1] - 1);
	om_synth_destroy(synth);
	om_warp_destroy(warp);
	om_scan_destroy(out);
	om_scan_destroy(scan);
}

/* fran_cut (face only, no ears) cannot be enrolled: the warp refuses it
 * naming the missing reference points. */
static void
fran_warp_refused(void)
{
	LOG_CAPTURE(log);
	FILE *f = fopen(OMOTE_SRC_DATADIR "/third_party/fran/fran_cut.vtk", "rb");
	struct om_import_mesh *mesh = NULL;
	struct om_import_params p;
	struct om_import_geometry geo;
	struct om_scan *scan = NULL;
	struct om_landmarks lm;
	struct om_model model;
	struct om_warp_params params;
	struct om_warp *warp = (void *)&log;
	char *buf;
	long len;

	CHECK(f != NULL);
	if (!f)
		return;
	fseek(f, 0, SEEK_END);
	len = ftell(f);
	rewind(f);
	buf = malloc((size_t)len);
	CHECK(fread(buf, 1, (size_t)len, f) == (size_t)len);
	fclose(f);
	CHECK_INT_EQ(om_import_parse(buf, (size_t)len, "fran", OM_IMPORT_AUTO,
				     &mesh, &log), 0);
	free(buf);
	om_import_params_init(&p);
	p.axis_given = p.yaw_given = true;
	p.yaw = 133.6 * M_PI / 180;
	p.mm_per_unit = 1000;
	CHECK_INT_EQ(om_import_cast(mesh, &p, &scan, &geo, &log), 0);
	CHECK_INT_EQ(om_landmarks_read_file(OMOTE_SRC_DATADIR
		"/../../tests/data/fran-landmarks.tsv", OM_NEED_NONE, &lm, &log),
		0);
	CHECK_INT_EQ(om_model_read_file(OMOTE_SRC_DATADIR "/" OM_MODEL_DEFAULT_FILE,
					&model, &log), 0);
	om_warp_params_default(&params);
	if (scan) {
		CHECK(om_warp_create(scan, &lm, &model, &params, &warp,
				     &log) < 0);
		CHECK(warp == (void *)&log);
		CHECK_STR_CONTAINS(log_cap.last,
				   "missing points: 58 (E_r) 59 (E_l)");
	}
	om_scan_destroy(scan);
	om_import_mesh_destroy(mesh);
}

int
main(void)
{
	RUN(demo_scan_and_landmarks);
	RUN(demo_scan_carries_credit);
	RUN(demo_synthesis_at_zero_is_neutral);
	RUN(fran_warp_refused);
	return test_done();
}
