/*
 * The raster's holes: the pixels of far-moving vertices that no triangle
 * covered, the opened mouth's dark recessed cavity or the backward
 * resampling of the surface that came from there.
 */
#include "config.h"

#include <math.h>
#include <string.h>

#include "pass.h"
#include "raster_holes.h"
#include "raster_place.h"

/* The mouth cavity: how far behind the neutral surface, and its colour
 * (linear RGB: a dark red-brown, the inside of a mouth in shadow). */
#define CAVITY_RECESS_MM 6.0f
static const float cavity_rgb[3] = { 0.035f, 0.008f, 0.006f };

/* Point i's target of the last run in pixel coordinates (column, row). */
void
om__raster_target_px(const struct om_synth *synth, int i, double px[2])
{
	const struct om_warp *warp = synth->warp;
	const double *q = synth->q[i];
	double c, r, rho;

	if (warp->params.domain == OM_DOMAIN_IMAGE) {
		px[0] = q[0] / warp->s_c;
		px[1] = q[1] / warp->s_r;
		return;
	}
	om_scan_cylinder(warp->scan, q, &c, &r, &rho);
	c += warp->scan->cols *
	     round((warp->src_img[i][0] - c) / warp->scan->cols);
	px[0] = c;
	px[1] = r;
}

/* The opened mouth: the target slit points in pixel coordinates, in order
 * around the opening (43, upper lip 45..51, 44, lower lip 52..46). */
static void
mouth_polygon(const struct om_synth *synth, double poly[10][2])
{
	static const int order[10] = { 42, 44, 46, 48, 50, 43, 51, 49, 47, 45 };

	for (int k = 0; k < 10; k++)
		om__raster_target_px(synth, order[k], poly[k]);
}

static bool
inside(const double poly[10][2], double c, double r)
{
	bool in = false;

	for (int i = 0, j = 9; i < 10; j = i++)
		if ((poly[i][1] > r) != (poly[j][1] > r) &&
		    c < (poly[j][0] - poly[i][0]) * (r - poly[i][1]) /
				    (poly[j][1] - poly[i][1]) + poly[i][0])
			in = !in;
	return in;
}

/* Holes left where vertices moved away: the mouth cavity inside the opened
 * slit. Elsewhere a hole can only come from dropped triangles: the wedges
 * at the mouth corners where the closed slit's triangles are gone, or the
 * edge of the data. These take the surface that came from p - d(p), the
 * backward resampling of place_vertices, or stay neutral when that falls
 * off the scan. */
void
om__raster_fill_holes(struct om_synth *synth, struct om_scan *out,
		      size_t n_open, struct box *touched)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	double poly[10][2];

	mouth_polygon(synth, poly);
	for (size_t k = 0; k < n_open; k++) {
		size_t px = synth->open[k], v = (size_t)warp->region_of[px];
		int c = warp->region_cr[v * 2], r = warp->region_cr[v * 2 + 1];

		if (warp->slit_on && inside(poly, c, r)) {
			out->range[px] = scan->range[px] - CAVITY_RECESS_MM;
			memcpy(out->rgb + px * 3, cavity_rgb, sizeof(cavity_rgb));
			synth->stats.cavity++;
		} else {
			const float *d = synth->disp + v * 3;
			double sc = c, sr = r, drho = d[2];
			float rho;

			if (warp->params.domain == OM_DOMAIN_IMAGE) {
				sc -= d[0] / warp->s_c;
				sr -= d[1] / warp->s_r;
			} else {
				const float *t = synth->tgt + v * 3;

				sc -= t[0] - c;
				sr -= t[1] - r;
				drho = t[2] - scan->range[px];
			}
			synth->stats.uncovered++;
			if (sr >= 0 && sr < scan->rows - 1 &&
			    om__raster_sample(scan, sc, sr, &rho,
					      out->rgb + px * 3))
				out->range[px] = (float)(rho + drho);
			if (!(out->range[px] > 0)) {
				out->range[px] = scan->range[px];
				memcpy(out->rgb + px * 3, scan->rgb + px * 3,
				       3 * sizeof(float));
			}
		}
		box_add(touched, c, r);
	}
}
