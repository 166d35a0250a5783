/*
 * The mouth's interior where the warp parts the lips (teeth.c): the teeth
 * and the dark cavity between them.
 * Private to core/warp/.
 */
#ifndef OM_WARP_TEETH_H
#define OM_WARP_TEETH_H

#include <stdbool.h>

#include "pass.h"

/* One frame's opened mouth, from the last run's targets (om__teeth_frame):
 * the warped upper and lower lip edges (scan columns and rows, 43 to 44),
 * how far the lips parted at each of those columns (mm, the lips'
 * distance less the neutral's), the jaw's opening (mm, the chin's drop, 0
 * or more) and the neutral mouth's middle column and half width (mm). */
struct om__mouth {
	double upper[SLIT_VERTS][2], lower[SLIT_VERTS][2];
	double parted[SLIT_VERTS][2];
	double jaw_mm, c_mid, half_mm;
};

/* The row of the polyline p[0..n-1] (column, row; columns ascending or
 * descending) at column c, its end rows beyond its ends. */
static inline double
om__polyline_row(const double (*p)[2], int n, double c)
{
	bool up = p[n - 1][0] >= p[0][0];

	if ((c <= p[0][0]) == up)
		return p[0][1];
	for (int k = 0; k + 1 < n; k++) {
		double c0 = p[k][0], c1 = p[k + 1][0];

		if ((c <= c1) == up && c1 != c0)
			return p[k][1] + (c - c0) / (c1 - c0) *
					 (p[k + 1][1] - p[k][1]);
	}
	return p[n - 1][1];
}

enum om__tooth {
	OM_TOOTH_NONE,		/* no tooth here: the lip's or the cavity's */
	OM_TOOTH_UPPER,
	OM_TOOTH_LOWER,
	OM_TOOTH_CAVITY,	/* between the rows of teeth: the dark inside */
};

/* poly: the opened mouth's target points (raster_holes.c's mouth_polygon:
 * 43, the upper lip's 45..51, 44, the lower lip's 52..46), chin the chin
 * tip's target, scan columns and rows. */
void om__teeth_frame(const struct om_warp *warp, const double poly[10][2],
		     const double chin[2], struct om__mouth *m);
/* What the opened mouth shows at (c, r), s the neutral slit's row there;
 * a tooth's linear colour into rgb. */
enum om__tooth om__teeth_pixel(const struct om_warp *warp,
			       const struct om__mouth *m, double s, int c,
			       int r, float rgb[3]);

#endif
