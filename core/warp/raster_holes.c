/*
 * The raster's holes: the pixels of far-moving vertices that no triangle
 * covered, the opened mouth's teeth and dark recessed cavity (teeth.c; or,
 * where the upper lip rose off the neutral slit beyond the teeth, the lip's
 * own colour) or the backward resampling of the surface that came from
 * there.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/teeth.h"
#include "pass.h"
#include "raster_holes.h"
#include "raster_place.h"
#include "teeth.h"

/* The mouth cavity: how far behind the neutral surface, and its colour
 * (linear RGB: a dark red-brown, the inside of a mouth in shadow). */
#define CAVITY_RECESS_MM ((float)OM_WARP_CAVITY_RECESS_MM)
static const float cavity_rgb[3] = OM_TEETH_CAVITY_RGB;

/*
 * The gap a raised upper lip opens (issue 20: disgust's AU10, anger's AU9)
 * is not the mouth's inside: a real upper lip that rises off a closed
 * mouth curls its red over the gap (ICT's truth shows the lips and a tooth
 * there), and a dark gap reads as an open mouth (surprise). The thesis
 * opens the mouth where the jaw drops (4.2.3: anger, surprise, fear,
 * happiness); here the cavity stays only where the jaw's opening explains
 * it, below the neutral slit's row (the lower lip moved down off it). Where
 * the lips parted, the teeth come first (teeth.c): the rows of teeth, the
 * cavity between them where the jaw opened. Above the neutral slit's row,
 * past the upper teeth's crowns (the gum) or where the lips did not part,
 * the pixel is where the upper lip was: it takes the upper lip's
 * colour at that column, sampled LIP_SAMPLE_MM above the neutral slit (the
 * lip's own rows, not the slit's dark line), darker by up to LIP_SHADE
 * over the LIP_SHADE_MM above the neutral slit (the lip's underside, turned
 * away). The range stays the cavity's: only the colour differs. The web
 * client's mesh modes draw the same lip, cavity and both rows of teeth
 * (clients/web/lib/lipgap.js; the lower row from MeshInit.chin).
 */
#define LIP_SAMPLE_MM0 1.5
#define LIP_SAMPLE_MM1 3.5
#define LIP_SAMPLES 3
#define LIP_SHADE OM_WARP_LIP_SHADE
#define LIP_SHADE_MM OM_WARP_LIP_SHADE_MM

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

double
om_warp_slit_row(const struct om_warp *warp, double c)
{
	return om__polyline_row(warp->slit, SLIT_VERTS, c);
}

/* The upper lip's colour at column c, whose neutral slit row is s, sampled
 * in the neutral scan between LIP_SAMPLE_MM0 and LIP_SAMPLE_MM1 above the
 * slit: core/warp.h. */
static bool
lip_rgb(const struct om_warp *warp, double c, double s, float rgb[3])
{
	float sum[3] = { 0 }, rho, px[3];
	int n = 0;

	for (int k = 0; k < LIP_SAMPLES; k++) {
		double mm = LIP_SAMPLE_MM0 + (LIP_SAMPLE_MM1 - LIP_SAMPLE_MM0) *
						     k / (LIP_SAMPLES - 1);
		double r = s - mm / warp->s_r;

		if (r >= 0 && r < warp->scan->rows - 1 &&
		    om__raster_sample(warp->scan, c, r, &rho, px)) {
			for (int d = 0; d < 3; d++)
				sum[d] += px[d];
			n++;
		}
	}
	for (int d = 0; d < 3 && n; d++)
		rgb[d] = sum[d] / n;
	return n > 0;
}

/* s: the neutral slit's row at the pixel's column */
static double
lip_shade(const struct om_warp *warp, double s, double r)
{
	return 1.0 - LIP_SHADE * fmax(1.0 - (s - r) * warp->s_r / LIP_SHADE_MM,
				      0.0);
}

bool
om_warp_lip_rgb(const struct om_warp *warp, double c, float rgb[3])
{
	return lip_rgb(warp, c, om_warp_slit_row(warp, c), rgb);
}

double
om_warp_lip_shade(const struct om_warp *warp, double c, double r)
{
	return lip_shade(warp, om_warp_slit_row(warp, c), r);
}

/* The slit's row and the lip's colour at every scan column, once per warp
 * (with the slit): mouth_pixel's, the same values as om_warp_slit_row and
 * om_warp_lip_rgb at that column. */
int
om__raster_lip_build(struct om_warp *warp)
{
	int cols = warp->scan->cols;

	if (!warp->slit_on)
		return 0;
	warp->lip = calloc((size_t)cols, sizeof(*warp->lip));
	if (!warp->lip)
		return -ENOMEM;
	for (int c = 0; c < cols; c++) {
		struct om_warp_lip *l = &warp->lip[c];

		l->s = om_warp_slit_row(warp, c);
		l->ok = lip_rgb(warp, c, l->s, l->rgb);
	}
	return 0;
}

/* A pixel of the opened mouth at (c, r): the teeth and the cavity between
 * them (teeth.c), else the cavity where the jaw's opening explains it and
 * the raised upper lip's colour above the neutral slit (see LIP_SHADE),
 * from the column's om_warp_lip (om__raster_lip_build); m: this frame's
 * mouth (om__teeth_frame). */
static void
mouth_pixel(struct om_synth *synth, const struct om__mouth *m,
	    struct om_scan *out, size_t px, int c, int r)
{
	const struct om_warp *warp = synth->warp;
	const struct om_warp_lip *l = &warp->lip[c];
	float *rgb = out->rgb + px * 3, f;
	enum om__tooth t;

	out->range[px] = warp->scan->range[px] - CAVITY_RECESS_MM;
	t = om__teeth_pixel(warp, m, l->s, c, r, rgb);
	if (t == OM_TOOTH_UPPER || t == OM_TOOTH_LOWER) {
		synth->stats.teeth++;
		return;
	}
	if (t == OM_TOOTH_CAVITY || !(r < l->s) || !l->ok) {
		memcpy(rgb, cavity_rgb, sizeof(cavity_rgb));
		synth->stats.cavity++;
		return;
	}
	memcpy(rgb, l->rgb, sizeof(l->rgb));
	f = (float)lip_shade(warp, l->s, r);
	for (int d = 0; d < 3; d++)
		rgb[d] *= f;
	synth->stats.lip++;
}

/* Holes left where vertices moved away: the teeth and the mouth cavity
 * inside the opened slit (or the raised upper lip's colour: mouth_pixel). Elsewhere a hole can only come from dropped triangles: the wedges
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
	struct om__mouth m;

	mouth_polygon(synth, poly);
	if (warp->slit_on) {
		double chin[2];

		om__raster_target_px(synth, OM_LM_CHIN_TIP, chin);
		om__teeth_frame(warp, poly, chin, &m);
	}
	for (size_t k = 0; k < n_open; k++) {
		size_t px = synth->open[k], v = (size_t)warp->region_of[px];
		int c = warp->region_cr[v * 2], r = warp->region_cr[v * 2 + 1];

		if (warp->slit_on && inside(poly, c, r)) {
			mouth_pixel(synth, &m, out, px, c, r);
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
