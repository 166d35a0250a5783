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
#include "core/landmarks.h"
#include "core/scan.h"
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

int
main(void)
{
	RUN(demo_scan_and_landmarks);
	RUN(demo_scan_carries_credit);
	return test_done();
}
