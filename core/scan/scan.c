/*
 * The cylindrical scan and its pixel <-> 3-D conventions (core/scan.h).
 * Everything that turns a pixel into a point goes through here so that the
 * importer, the warp, the renderer and the exporter cannot disagree.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/mem.h"
#include "core/scan.h"

int
om_scan_create(int cols, int rows, struct om_scan **out)
{
	struct om_scan *scan;
	size_t n;

	if (cols < 1 || rows < 1 || cols > OM_SCAN_MAX_COLS ||
	    rows > OM_SCAN_MAX_ROWS)
		return -EINVAL;
	n = (size_t)cols * (size_t)rows;
	scan = calloc(1, sizeof(*scan));
	if (!scan)
		return -ENOMEM;
	scan->cols = cols;
	scan->rows = rows;
	scan->pitch = 1.0;
	scan->top_y = 0.0;
	scan->range = calloc(n, sizeof(*scan->range));
	scan->rgb = calloc(n * 3, sizeof(*scan->rgb));
	if (!scan->range || !scan->rgb) {
		om_scan_destroy(scan);
		return -ENOMEM;
	}
	*out = scan;
	return 0;
}

int
om_scan_dup(const struct om_scan *scan, struct om_scan **out)
{
	struct om_scan *copy;
	size_t n = (size_t)scan->cols * (size_t)scan->rows;
	int ret;

	ret = om_scan_create(scan->cols, scan->rows, &copy);
	if (ret < 0)
		return ret;
	copy->pitch = scan->pitch;
	copy->top_y = scan->top_y;
	memcpy(copy->range, scan->range, n * sizeof(*scan->range));
	memcpy(copy->rgb, scan->rgb, n * 3 * sizeof(*scan->rgb));
	*out = copy;
	return 0;
}

void
om_scan_destroy(struct om_scan *scan)
{
	if (!scan)
		return;
	OM_FREE_ALL(scan->range, scan->rgb, scan);
}

double
om_scan_theta(const struct om_scan *scan, double c)
{
	return (c - scan->cols / 2.0) * 2.0 * M_PI / scan->cols;
}

double
om_scan_column(const struct om_scan *scan, double theta)
{
	double c = theta * scan->cols / (2.0 * M_PI) + scan->cols / 2.0;

	/* wrap into [0, cols): the cylinder has no seam */
	c = fmod(c, (double)scan->cols);
	if (c < 0)
		c += scan->cols;
	return c;
}

double
om_scan_height(const struct om_scan *scan, double r)
{
	return scan->top_y - r * scan->pitch;
}

double
om_scan_row(const struct om_scan *scan, double y)
{
	return (scan->top_y - y) / scan->pitch;
}

void
om_scan_point(const struct om_scan *scan, double c, double r, double rho,
	      double xyz[3])
{
	double theta = om_scan_theta(scan, c);

	xyz[0] = rho * sin(theta);
	xyz[1] = om_scan_height(scan, r);
	xyz[2] = rho * cos(theta);
}

void
om_scan_cylinder(const struct om_scan *scan, const double xyz[3], double *c,
		 double *r, double *rho)
{
	double rr = hypot(xyz[0], xyz[2]);

	*c = rr > 0 ? om_scan_column(scan, atan2(xyz[0], xyz[2])) :
		      scan->cols / 2.0;
	*r = om_scan_row(scan, xyz[1]);
	*rho = rr;
}

int
om_scan_range_at(const struct om_scan *scan, double c, double r, double *rho)
{
	int c0, c1, r0, r1;
	double fc, fr, v00, v01, v10, v11;

	if (!(r >= 0.0 && r <= scan->rows - 1) || !isfinite(c))
		return -ERANGE;
	c = fmod(c, (double)scan->cols);
	if (c < 0)
		c += scan->cols;
	c0 = (int)floor(c);
	r0 = (int)floor(r);
	fc = c - c0;
	fr = r - r0;
	c0 %= scan->cols;
	c1 = (c0 + 1) % scan->cols;
	r1 = r0 + 1 < scan->rows ? r0 + 1 : r0;

	v00 = scan->range[(size_t)r0 * scan->cols + c0];
	v01 = scan->range[(size_t)r0 * scan->cols + c1];
	v10 = scan->range[(size_t)r1 * scan->cols + c0];
	v11 = scan->range[(size_t)r1 * scan->cols + c1];
	/* A neighbour with weight 0 still has to have data: the caller asked
	 * about this cell, and a hole next to it makes the value meaningless. */
	if (!om_range_valid((float)v00) || !om_range_valid((float)v01) ||
	    !om_range_valid((float)v10) || !om_range_valid((float)v11))
		return -ENODATA;
	*rho = (1 - fr) * ((1 - fc) * v00 + fc * v01) +
	       fr * ((1 - fc) * v10 + fc * v11);
	return 0;
}
