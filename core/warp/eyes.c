/*
 * The open eyes (issue 20 item 6): the eyeball does not move with the
 * lids. Between the upper and the lower lid a scan with open eyes shows
 * the eyeball, which the face's muscles do not move; the RBF would carry
 * it along with the lids (in surprise the iris rose by half the upper
 * lid's 3.3 mm on `ict`, so the eye moved rather than opened). Here every
 * kernel of a pixel inside an opening is weighted down from 1 on the lids'
 * outline to 0 a fraction EYE_RAMP of the opening inside it: the lids slide
 * over a still eyeball, which is what widens the eye in surprise and fear
 * (AU5) and narrows it in happiness (AU6/7). The weight multiplies the
 * pixel's basis row (rbf.c), so Psi, the region's bound, om_warp_eval and
 * every mode that ships Psi (COEFFS, the view mesh, the glTF morph
 * targets) see the same field, and each point still moves exactly (the
 * lid points and corners are on the outline, weight 1).
 *
 * An opening is the region between two arcs from the inner corner (M_r,
 * M_l) to the outer one (eye_outer): the upper one through the upper lid
 * point, the lower one through the lower lid point, each the corner line's
 * offset times t (1 - t) (t the position along it), in millimetres (the
 * image domain's s_c, s_r). The warp's own points give the arcs; the
 * landmarks only say whether the eye is open: its lid points given and at
 * least EYE_OPEN_MM apart. A scan whose eyes are closed (the demo: its
 * lid points coincide on the lash line) or landmarks with only the
 * enrolled points have no opening, and their warp is the thesis's; a
 * closed eye's lid line opens in the frame instead (eyeball.c).
 */
#include "config.h"

#include <math.h>
#include <string.h>

#include "eyes.h"
#include "raster_holes.h"

#define EYE_OPEN_MM 2.0
#define EYE_INSET 0.15
#define EYE_RAMP 0.15
#define EYE_SCLERA_GAIN 1.25
/* The uncovered sclera fades in from 4 t (1 - t) = REVEAL_FADE (t 0.1 or
 * 0.9 along the corner line) to full at twice that. */
#define REVEAL_FADE 0.35

static const int eye_ids[2][4] = {	/* inner, outer corner, upper, lower lid */
	{ OM_LM_M_R, OM_LM_EYE_OUTER_R, OM_LM_LID_UPPER_R, OM_LM_LID_LOWER_R },
	{ OM_LM_M_L, OM_LM_EYE_OUTER_L, OM_LM_LID_UPPER_L, OM_LM_LID_LOWER_L },
};

static bool
lm_open(const struct om_warp *warp, const struct om_landmarks *lm,
	const int id[4])
{
	double dc, dr;

	for (int k = 2; k < 4; k++)
		if (!lm->present[id[k]] || !isfinite(lm->p[id[k]][0]) ||
		    !isfinite(lm->p[id[k]][1]))
			return false;
	dc = (lm->p[id[2]][0] - lm->p[id[3]][0]) * warp->s_c;
	dr = (lm->p[id[2]][1] - lm->p[id[3]][1]) * warp->s_r;
	return hypot(dc, dr) >= EYE_OPEN_MM;
}

/* Position t along the corner line and signed offset n from it (mm) of
 * pixel (c, r). */
static void
eye_coords(const struct om_warp *warp, const struct om_warp_eye *e, double c,
	   double r, double *t, double *n)
{
	double x = c * warp->s_c - e->a[0], y = r * warp->s_r - e->a[1];

	*t = (x * e->u[0] + y * e->u[1]) / e->len;
	*n = y * e->u[0] - x * e->u[1];
}

/* Where pixel (c, r) is across an opening whose lids' arcs are ku and kl:
 * 0 on the upper arc, 1 on the lower one, inside between; NAN off the
 * corners' span. */
static double
across(const struct om_warp *warp, const struct om_warp_eye *e, double ku,
       double kl, double c, double r, double *f_out)
{
	double t, n, f;

	eye_coords(warp, e, c, r, &t, &n);
	f = t * (1 - t);
	if (f_out)
		*f_out = f;
	if (!(t > 0 && t < 1))
		return NAN;
	return (n - ku * f) / ((kl - ku) * f);
}

/* The pixel box (c0 r0 c1 r1, inclusive, within the scan) of an opening
 * with arcs ku and kl and of one with ku2 and kl2. */
static void
eye_box(const struct om_warp *warp, const struct om_warp_eye *e,
	const double k[4], int box[4])
{
	double x0 = e->a[0], x1 = x0, y0 = e->a[1], y1 = y0;
	double bx = e->a[0] + e->len * e->u[0], by = e->a[1] + e->len * e->u[1];

	x0 = fmin(x0, bx);
	x1 = fmax(x1, bx);
	y0 = fmin(y0, by);
	y1 = fmax(y1, by);
	for (int j = 0; j < 4; j++) {	/* the arcs' middles, t = 1/2 */
		double mx = (e->a[0] + bx) / 2 - k[j] / 4 * e->u[1];
		double my = (e->a[1] + by) / 2 + k[j] / 4 * e->u[0];

		x0 = fmin(x0, mx);
		x1 = fmax(x1, mx);
		y0 = fmin(y0, my);
		y1 = fmax(y1, my);
	}
	box[0] = (int)fmax(floor(x0 / warp->s_c) - 1, 0);
	box[1] = (int)fmax(floor(y0 / warp->s_r) - 1, 0);
	box[2] = (int)fmin(ceil(x1 / warp->s_c) + 1, warp->scan->cols - 1);
	box[3] = (int)fmin(ceil(y1 / warp->s_r) + 1, warp->scan->rows - 1);
}

/* The eye's sclera colour: the mean of the opening's pixels at least 0.85
 * of its brightest one's luminance. False when the opening shows no eyeball:
 * that is not EYE_SCLERA_GAIN x brighter than the lid above it (s from
 * -0.6 to -0.2 of the opening), as on a scan whose openings are closed
 * by skin (tests/fidelity's people). */
static bool
sclera(const struct om_warp *warp, struct om_warp_eye *e)
{
	const struct om_scan *scan = warp->scan;
	double k[4] = { e->ku, e->kl, e->ku - 0.6 * (e->kl - e->ku), e->kl };
	double best = -1, lid = 0, sum[3] = { 0 };
	int box[4], n = 0, nlid = 0;

	eye_box(warp, e, k, box);
	for (int pass = 0; pass < 2; pass++)
		for (int r = box[1]; r <= box[3]; r++)
			for (int c = box[0]; c <= box[2]; c++) {
				size_t px = (size_t)r * scan->cols + c;
				const float *rgb = scan->rgb + px * 3;
				double s = across(warp, e, e->ku, e->kl, c, r, NULL);
				double lum = 0.2126 * rgb[0] + 0.7152 * rgb[1] +
					     0.0722 * rgb[2];

				if (!om_range_valid(scan->range[px]))
					continue;
				if (pass == 0 && s >= -0.6 && s <= -0.2) {
					lid += lum;
					nlid++;
				}
				if (!(s > 0 && s < 1))
					continue;
				if (pass == 0) {
					best = fmax(best, lum);
				} else if (lum >= 0.85 * best) {
					for (int d = 0; d < 3; d++)
						sum[d] += rgb[d];
					n++;
				}
			}
	for (int d = 0; d < 3; d++)
		e->sclera[d] = n ? (float)(sum[d] / n) : 0.0f;
	return n > 0 && nlid > 0 && best > EYE_SCLERA_GAIN * lid / nlid;
}

void
om__eyes_build(struct om_warp *warp, const struct om_landmarks *lm)
{
	for (int k = 0; k < 2; k++) {
		struct om_warp_eye *e = &warp->eyes[k];
		const double (*p)[2] = (const double (*)[2])warp->src_img;
		const int *id = eye_ids[k];
		double bx, by, tu, tl, nu, nl;

		memset(e, 0, sizeof(*e));
		if (!warp->params.eyes || warp->n <= OM_LM_M_L ||
		    lm->kind != OM_LANDMARKS_IMAGE || !lm_open(warp, lm, id))
			continue;
		e->a[0] = p[id[0]][0] * warp->s_c;
		e->a[1] = p[id[0]][1] * warp->s_r;
		bx = p[id[1]][0] * warp->s_c - e->a[0];
		by = p[id[1]][1] * warp->s_r - e->a[1];
		e->len = hypot(bx, by);
		if (!(e->len > EYE_OPEN_MM))
			continue;
		e->u[0] = bx / e->len;
		e->u[1] = by / e->len;
		eye_coords(warp, e, p[id[2]][0], p[id[2]][1], &tu, &nu);
		eye_coords(warp, e, p[id[3]][0], p[id[3]][1], &tl, &nl);
		/* the lids inside the corners' span, on either side */
		if (!(tu > 0.1 && tu < 0.9 && tl > 0.1 && tl < 0.9 &&
		      nu * nl < 0 && fabs(nu - nl) >= EYE_OPEN_MM))
			continue;
		e->ku = nu / (tu * (1 - tu));
		e->kl = nl / (tl * (1 - tl));
		e->open = sclera(warp, e);
	}
}

const char *
om__eyes_state(const struct om_warp *warp, int k)
{
	const struct om_warp_eye *e = &warp->eyes[k];

	if (!warp->params.eyes)
		return "as the warp takes them (--no-eyes)";
	return e->open ? "open (a still eyeball under the lids)" :
	       e->closed ? "closed (a lid slit: a rising lid shows an eyeball)" :
			   "not given (no lid points)";
}

double
om__eyes_weight(const struct om_warp *warp, double c, double r)
{
	for (int k = 0; k < 2; k++) {
		const struct om_warp_eye *e = &warp->eyes[k];
		double s, x;

		if (!e->open)
			continue;
		s = across(warp, e, e->ku, e->kl, c, r, NULL);
		if (!(s > 0 && s < 1))
			continue;
		x = (fmin(s, 1 - s) - EYE_INSET) / EYE_RAMP;
		if (x <= 0)
			continue;
		return x >= 1 ? 0.0 : 1.0 - x * x * (3 - 2 * x);
	}
	return 1.0;
}

/* An arc through the last run's target of lid point id, in e's corner
 * frame (the neutral's: the corners hardly move); false off the span. */
static bool
target_arc(const struct om_synth *synth, const struct om_warp_eye *e, int id,
	   double *k)
{
	double px[2], t, n;

	om__raster_target_px(synth, id, px);
	eye_coords(synth->warp, e, px[0], px[1], &t, &n);
	if (!(t > 0.05 && t < 0.95))
		return false;
	*k = n / (t * (1 - t));
	return true;
}

/*
 * Where the upper lid rose past the neutral opening, the frame shows the
 * eyeball the neutral scan never saw (it was under the lid): the triangles
 * from the lid to the still eyeball stretch the iris's or the sclera's top
 * over it. A wide eye shows sclera there (AU5's "white above the iris"),
 * so those pixels take this eye's sclera colour; their range is the
 * triangles'.
 */
void
om__eyes_reveal(const struct om_synth *synth, struct om_scan *out,
		struct box *touched)
{
	const struct om_warp *warp = synth->warp;

	for (int k = 0; k < 2; k++) {
		const struct om_warp_eye *e = &warp->eyes[k];
		double arc[4] = { e->ku, e->kl, 0, 0 };
		int box[4];

		if (!e->open || !target_arc(synth, e, eye_ids[k][2], &arc[2]) ||
		    !target_arc(synth, e, eye_ids[k][3], &arc[3]))
			continue;
		eye_box(warp, e, arc, box);
		for (int r = box[1]; r <= box[3]; r++)
			for (int c = box[0]; c <= box[2]; c++) {
				size_t px = (size_t)r * out->cols + c;
				double f, a;
				double s0 = across(warp, e, arc[0], arc[1], c, r,
						   NULL);
				double s1 = across(warp, e, arc[2], arc[3], c, r,
						   &f);
				float *rgb = out->rgb + px * 3;

				/* above the neutral upper lid only: the
				 * lower lid's arc is rougher at the outer
				 * corner, and no recipe lowers it */
				if (!(s1 > 0 && s1 < 1) || !(s0 < 0) ||
				    !om_range_valid(out->range[px]))
					continue;
				/* faded out towards the corners, where
				 * the arcs leave the lids' real outline */
				a = (4 * f - REVEAL_FADE) / REVEAL_FADE;
				if (!(a > 0))
					continue;
				a = a >= 1 ? 1.0 : a * a * (3 - 2 * a);
				for (int d = 0; d < 3; d++)
					rgb[d] += (float)a * (e->sclera[d] - rgb[d]);
				box_add(touched, c, r);
			}
	}
}
