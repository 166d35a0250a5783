/* core/scan: the pixel <-> point conventions and bilinear range lookup. */
#include "config.h"

#include <errno.h>
#include <math.h>

#include "core/scan.h"
#include "test.h"

static void
centre_column_looks_forward(void)
{
	struct om_scan *scan;
	double p[3];

	CHECK_INT_EQ(om_scan_create(512, 450, &scan), 0);
	scan->pitch = 0.7;
	scan->top_y = 150.0;
	om_scan_point(scan, 256, 0, 100.0, p);
	CHECK_NEAR(p[0], 0.0, 1e-12);
	CHECK_NEAR(p[1], 150.0, 1e-12);
	CHECK_NEAR(p[2], 100.0, 1e-12);
	/* a quarter turn toward higher columns is the subject's left (+x) */
	om_scan_point(scan, 256 + 128, 10, 100.0, p);
	CHECK_NEAR(p[0], 100.0, 1e-9);
	CHECK_NEAR(p[1], 150.0 - 7.0, 1e-12);
	CHECK_NEAR(p[2], 0.0, 1e-9);
	om_scan_destroy(scan);
}

static void
point_cylinder_round_trip(void)
{
	struct om_scan *scan;

	CHECK_INT_EQ(om_scan_create(360, 200, &scan), 0);
	scan->pitch = 1.5;
	scan->top_y = 40.0;
	for (double c = 0.25; c < 360; c += 17.3)
		for (double r = 0; r < 200; r += 23.7) {
			double p[3], c2, r2, rho2;

			om_scan_point(scan, c, r, 87.5, p);
			om_scan_cylinder(scan, p, &c2, &r2, &rho2);
			CHECK_NEAR(c2, c, 1e-9);
			CHECK_NEAR(r2, r, 1e-9);
			CHECK_NEAR(rho2, 87.5, 1e-9);
		}
	om_scan_destroy(scan);
}

static void
bilinear_range_and_holes(void)
{
	struct om_scan *scan;
	double rho = -1;

	CHECK_INT_EQ(om_scan_create(4, 3, &scan), 0);
	for (int r = 0; r < 3; r++)
		for (int c = 0; c < 4; c++)
			scan->range[r * 4 + c] = (float)(10 + c + 10 * r);
	CHECK_INT_EQ(om_scan_range_at(scan, 1.25, 0.5, &rho), 0);
	CHECK_NEAR(rho, 10 + 1.25 + 5, 1e-6);
	/* columns wrap: between column 3 and column 0 */
	CHECK_INT_EQ(om_scan_range_at(scan, 3.5, 0, &rho), 0);
	CHECK_NEAR(rho, (13 + 10) / 2.0, 1e-6);
	CHECK_INT_EQ(om_scan_range_at(scan, 1, 2.5, &rho), -ERANGE);
	CHECK_INT_EQ(om_scan_range_at(scan, 1, -0.1, &rho), -ERANGE);
	scan->range[1 * 4 + 2] = 0;	/* a hole */
	rho = -1;
	CHECK_INT_EQ(om_scan_range_at(scan, 1.5, 0.5, &rho), -ENODATA);
	CHECK(rho == -1);
	scan->range[1 * 4 + 2] = NAN;
	CHECK_INT_EQ(om_scan_range_at(scan, 2.0, 1.0, &rho), -ENODATA);
	om_scan_destroy(scan);
}

static void
absurd_sizes_are_refused(void)
{
	struct om_scan *scan = NULL;

	CHECK_INT_EQ(om_scan_create(0, 10, &scan), -EINVAL);
	CHECK_INT_EQ(om_scan_create(10, OM_SCAN_MAX_ROWS + 1, &scan), -EINVAL);
	CHECK(scan == NULL);
	om_scan_destroy(NULL);
}

int
main(void)
{
	RUN(centre_column_looks_forward);
	RUN(point_cylinder_round_trip);
	RUN(bilinear_range_and_holes);
	RUN(absurd_sizes_are_refused);
	return test_done();
}
