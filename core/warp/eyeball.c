/*
 * The closed eyes (issue 20 item 6): a scan whose eyes are shut (the demo:
 * its upper and lower lid landmarks are one point on the lash line) has no
 * eyeball to show, so when the model raises the upper lid (surprise, fear:
 * AU5) the lid skin could only stretch. Here, like the mouth's slit lets
 * the mouth open, the closed lid line is a slit: when the upper lid point
 * rises above the lower one, the frame shows the band between the lash
 * line, where the warp takes the lower lid, and the upper lid's new edge
 * (tapering to the corners as t (1 - t), an almond), and paints into it a
 * synthesised eyeball that stays still: sclera shaded darker towards the
 * corners, an iris 11.7 mm wide on a 30 mm eye (sized from this eye's
 * corner distance) with a darker limbal ring and radial fibres, a pupil, a
 * small specular highlight, the upper lid's lash line and its shadow on
 * the eyeball. The iris is centred between the corners as seen from the
 * front (their 3-D points' x: the face turns away towards the outer
 * corner, so the lid line's middle is further out), looking forward, its
 * bottom IRIS_UNDER_MM under the lower lid (as in an open eye looking
 * ahead).
 *
 * How far the eye opens: where the model's own lids are. The model's
 * neutral has open eyes (its lid points a0 apart: 10.8 mm on the demo) and
 * an expression raises the upper lid by `rise` over the lower one (the
 * demo's surprise 2.6 mm, fear 2.7 mm). A closed scan starts at 0, so the
 * first OPEN_RAMP_MM of rise lift the lid to the model's neutral opening
 * (AU5 opens a closed eye: the levator acts on the lid, not on a gap) and
 * from there the lid is where the model puts it, a0 + rise: 13.4 mm in
 * the demo's surprise, a wide eye's size, never more. Opening only by the
 * rise (a 2.6 mm slit) read as downcast, half-shut eyes: face-api called
 * the demo's fear sad (core/data/README.md). Where the lid does not rise
 * (neutral, anger, happiness) nothing is painted, so those frames are the
 * warp's own bytes.
 *
 * The lid line is the arc from the inner corner (M_r, M_l) through the
 * lid landmark to the outer one (eye_outer): the corners' line's offset
 * times t (1 - t), in millimetres (s_c, s_r), as eyes.c's openings.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <string.h>

#include "core/eyeball.h"
#include "eyeball.h"
#include "raster_holes.h"

#define CLOSED_MM 1.0		/* lid landmarks nearer: a closed eye */
#define OPEN_MIN_MM OM_EYE_OPEN_MIN_MM	/* smaller rises paint nothing */
#define IRIS_OF_WIDTH (11.7 / 30.0)	/* iris diameter / eye width */
#define PUPIL_OF_IRIS 0.32
#define LIMBUS_OF_IRIS 0.18	/* the darker ring's width */
#define LASH_MM 0.7		/* the upper lid's lash line */
#define SHADOW_MM 1.8		/* the lid's shadow on the eyeball */
#define RECESS_MM 0.6		/* the eyeball behind the lid margin */
#define SAMPLES OM_EYE_SAMPLES	/* lash line moves evaluated along it */
#define OPEN_RAMP_MM OM_EYE_OPEN_RAMP_MM	/* opens a closed eye to a0 */
#define IRIS_UNDER_MM 0.5	/* the iris's bottom under the lower lid */

/* Linear RGB: a slightly warm white, a medium brown iris, the pupil, the
 * lashes. */
static const float sclera_rgb[3] = { 0.47f, 0.43f, 0.40f };
static const float corner_rgb[3] = { 0.42f, 0.25f, 0.22f };
static const float iris_rgb[3] = { 0.105f, 0.055f, 0.026f };
static const float pupil_rgb[3] = { 0.008f, 0.007f, 0.007f };
static const float lash_rgb[3] = { 0.025f, 0.018f, 0.015f };

/* The eye's "up" (towards the brow) unit, across its corner line u. */
static void
up_unit(const double u[2], double w[2])
{
	w[0] = -u[1];
	w[1] = u[0];
	if (w[1] > 0) {		/* rows grow downwards */
		w[0] = -w[0];
		w[1] = -w[1];
	}
}

/* Along (t, 0 .. 1 from the inner corner) and up (h, mm) of the point
 * (x, y) (mm) in closed eye e's frame. */
static void
build_th(const struct om_warp_eye *e, double x, double y, double *t, double *h)
{
	double w[2];

	up_unit(e->u, w);
	x -= e->a[0];
	y -= e->a[1];
	*t = (x * e->u[0] + y * e->u[1]) / e->len;
	*h = x * w[0] + y * w[1];
}

/* The 3-D x (mm, across the face) of the lid line at t, or NAN. */
static double
line_x(const struct om_warp *warp, const struct om_warp_eye *e, double t)
{
	double w[2], hl = e->kc * t * (1 - t), c, r, rho, xyz[3];

	up_unit(e->u, w);
	c = (e->a[0] + t * e->len * e->u[0] + hl * w[0]) / warp->s_c;
	r = (e->a[1] + t * e->len * e->u[1] + hl * w[1]) / warp->s_r;
	if (om_scan_range_at(warp->scan, c, r, &rho) < 0)
		return NAN;
	om_scan_point(warp->scan, c, r, rho, xyz);
	return xyz[0];
}

/* Where along the lid line (t) the front view's middle of the corners
 * is; 1/2 when the scan has no range there. */
static double
front_middle(const struct om_warp *warp, const struct om_warp_eye *e)
{
	double mid = (line_x(warp, e, 0) + line_x(warp, e, 1)) / 2, best = 0.5;
	double err = INFINITY;

	for (int k = 20; k <= 80 && isfinite(mid); k++) {
		double x = line_x(warp, e, k / 100.0);

		if (isfinite(x) && fabs(x - mid) < err) {
			err = fabs(x - mid);
			best = k / 100.0;
		}
	}
	return best;
}

static const int eye_ids[2][4] = {	/* inner, outer corner, upper, lower lid */
	{ OM_LM_M_R, OM_LM_EYE_OUTER_R, OM_LM_LID_UPPER_R, OM_LM_LID_LOWER_R },
	{ OM_LM_M_L, OM_LM_EYE_OUTER_L, OM_LM_LID_UPPER_L, OM_LM_LID_LOWER_L },
};

/* Whether the lid landmarks id say the eye is closed, and then its lid
 * line into e. */
static bool
closed_build(const struct om_warp *warp, const struct om_landmarks *lm,
	     const int id[4], struct om_warp_eye *e)
{
	double p[3][2], t, h;

	memset(e, 0, sizeof(*e));
	if (lm->kind != OM_LANDMARKS_IMAGE)
		return false;
	for (int k = 0; k < 4; k++)
		if (!lm->present[id[k]] || !isfinite(lm->p[id[k]][0]) ||
		    !isfinite(lm->p[id[k]][1]))
			return false;
	if (hypot((lm->p[id[2]][0] - lm->p[id[3]][0]) * warp->s_c,
		  (lm->p[id[2]][1] - lm->p[id[3]][1]) * warp->s_r) >= CLOSED_MM)
		return false;
	for (int k = 0; k < 2; k++) {
		p[k][0] = lm->p[id[k]][0] * warp->s_c;
		p[k][1] = lm->p[id[k]][1] * warp->s_r;
	}
	p[2][0] = (lm->p[id[2]][0] + lm->p[id[3]][0]) / 2 * warp->s_c;
	p[2][1] = (lm->p[id[2]][1] + lm->p[id[3]][1]) / 2 * warp->s_r;
	memcpy(e->a, p[0], sizeof(e->a));
	e->len = hypot(p[1][0] - p[0][0], p[1][1] - p[0][1]);
	if (!(e->len > 4 * CLOSED_MM))
		return false;
	e->u[0] = (p[1][0] - p[0][0]) / e->len;
	e->u[1] = (p[1][1] - p[0][1]) / e->len;
	build_th(e, p[2][0], p[2][1], &t, &h);
	if (!(t > 0.1 && t < 0.9))
		return false;
	e->kc = h / (t * (1 - t));
	e->iris_r = IRIS_OF_WIDTH * e->len / 2;
	/* the model's neutral opening: its lid points' distance, up */
	{
		double w[2];

		up_unit(e->u, w);
		e->a0 = fmax(0, (warp->src_img[id[2]][0] - warp->src_img[id[3]][0]) *
					warp->s_c * w[0] +
				(warp->src_img[id[2]][1] - warp->src_img[id[3]][1]) *
					warp->s_r * w[1]);
	}
	e->tc = front_middle(warp, e);
	e->closed = true;
	return true;
}

void
om__eyeball_build(struct om_warp *warp, const struct om_landmarks *lm)
{
	for (int k = 0; k < 2; k++)
		if (warp->params.eyes && !warp->eyes[k].open &&
		    warp->n > OM_LM_M_L)
			closed_build(warp, lm, eye_ids[k], &warp->eyes[k]);
}

/* The public view of closed eye k. */
static void
eye_of(const struct om_warp *warp, int k, struct om_eye *o)
{
	const struct om_warp_eye *e = &warp->eyes[k];

	*o = (struct om_eye){ .side = k, .len = e->len, .kc = e->kc,
			      .a0 = e->a0, .tc = e->tc, .iris_r = e->iris_r,
			      .s_c = warp->s_c, .s_r = warp->s_r,
			      .upper = eye_ids[k][2], .lower = eye_ids[k][3] };
	memcpy(o->a, e->a, sizeof(o->a));
	memcpy(o->u, e->u, sizeof(o->u));
	up_unit(e->u, o->up);
	memcpy(o->iris_rgb, iris_rgb, sizeof(o->iris_rgb));
}

int
om_warp_closed_eyes(const struct om_warp *warp, struct om_eye eyes[2])
{
	int n = 0;

	if (!warp->params.eyes || warp->params.domain != OM_DOMAIN_IMAGE)
		return 0;
	for (int k = 0; k < 2; k++)
		if (warp->eyes[k].closed)
			eye_of(warp, k, &eyes[n++]);
	return n;
}

/* Along (t) and up (h, mm) of (x, y) (mm) in eye e's frame. */
static void
eye_th(const struct om_eye *e, double x, double y, double *t, double *h)
{
	x -= e->a[0];
	y -= e->a[1];
	*t = (x * e->u[0] + y * e->u[1]) / e->len;
	*h = x * e->up[0] + y * e->up[1];
}

/* The lash line's sample k (0 .. SAMPLES - 1): its place (mm) and the
 * pixel it falls on; false off the scan or without range there. */
static bool
lash_sample(const struct om_warp *warp, const struct om_eye *e, int k,
	    double img[2], double p[3])
{
	const struct om_scan *scan = warp->scan;
	double t = (k + 1.0) / (SAMPLES + 1), hl = e->kc * t * (1 - t);
	double x = e->a[0] + t * e->len * e->u[0] + hl * e->up[0];
	double y = e->a[1] + t * e->len * e->u[1] + hl * e->up[1];
	int c, r;

	img[0] = x / warp->s_c;
	img[1] = y / warp->s_r;
	c = (int)lround(img[0]);
	r = (int)lround(img[1]);
	if (c < 0 || r < 0 || c >= scan->cols || r >= scan->rows)
		return false;
	p[0] = x;
	p[1] = y;
	p[2] = scan->range[(size_t)r * scan->cols + c];
	return om_range_valid((float)p[2]);
}

/* Upward move (mm) of warp point i in the last run. */
static double
point_rise(const struct om_synth *synth, const struct om_eye *e, int i)
{
	const struct om_warp *warp = synth->warp;
	double px[2];

	om__raster_target_px(synth, i, px);
	return (px[0] - warp->src_img[i][0]) * warp->s_c * e->up[0] +
	       (px[1] - warp->src_img[i][1]) * warp->s_r * e->up[1];
}

/* The rise, then the upward move (mm) of the lash line at SAMPLES places
 * along it, from the warp's own field (image domain: the closed lid's
 * skin, the lower lid's edge, goes where the warp takes it). */
bool
om_synth_eye_lifts(const struct om_synth *synth, const struct om_eye *e,
		   double lift[OM_EYE_LIFTS])
{
	const struct om_warp *warp = synth->warp;

	if (warp->params.domain != OM_DOMAIN_IMAGE)
		return false;
	lift[0] = point_rise(synth, e, e->upper) -
		  point_rise(synth, e, e->lower);
	for (int k = 0; k < SAMPLES; k++) {
		double img[2], p[3], d[3];

		if (!lash_sample(warp, e, k, img, p))
			return false;
		om_warp_eval(warp, synth->alpha, img, p, d);
		lift[1 + k] = d[0] * e->up[0] + d[1] * e->up[1];
	}
	return true;
}

/* Psi (n floats) at scan position img, domain point p. */
static void
psi_row(const struct om_warp *warp, const double img[2], const double p[3],
	float *row)
{
	double alpha[WARP_MAX * 3] = { 0 }, d[3];

	for (int i = 0; i < warp->n; i++) {
		alpha[i] = 1;
		om_warp_eval(warp, alpha, img, p, d);
		row[i] = (float)d[0];
		alpha[i] = 0;
	}
}

int
om_eye_lift_rows(const struct om_warp *warp, const struct om_eye *e,
		 float *rows)
{
	const int n = warp->n;
	float *lo = rows + (size_t)n;	/* scratch: row 1, rewritten below */

	psi_row(warp, warp->src_img[e->upper], warp->src[e->upper], rows);
	psi_row(warp, warp->src_img[e->lower], warp->src[e->lower], lo);
	for (int i = 0; i < n; i++)
		rows[i] -= lo[i];
	for (int k = 0; k < SAMPLES; k++) {
		double img[2], p[3];

		if (!lash_sample(warp, e, k, img, p))
			return -EINVAL;
		psi_row(warp, img, p, rows + (size_t)(1 + k) * n);
	}
	return 0;
}

/* m at t, linear between the samples, flat beyond the end ones. */
static double
lash_at(const double m[SAMPLES], double t)
{
	double s = t * (SAMPLES + 1) - 1;
	int k = (int)floor(s);

	if (k < 0)
		return m[0];
	if (k >= SAMPLES - 1)
		return m[SAMPLES - 1];
	return m[k] + (s - k) * (m[k + 1] - m[k]);
}

static double
smooth(double e0, double e1, double x)
{
	double s = (x - e0) / (e1 - e0);

	s = s < 0 ? 0 : s > 1 ? 1 : s;
	return s * s * (3 - 2 * s);
}

static void
mix3(float *dst, const float *src, double a)
{
	for (int d = 0; d < 3; d++)
		dst[d] += (float)a * (src[d] - dst[d]);
}

/* The eyeball's colour at x (mm along the eye from its middle, towards the
 * outer corner) and y (mm up from the iris's centre); t along the eye. */
static void
eyeball_rgb(const struct om_eye *e, double x, double y, double t,
	    float rgb[3])
{
	double half = e->len / 2, R = e->iris_r, rr = hypot(x, y);
	/* a sphere lit from the front: darker away from the iris, most
	 * towards the corners */
	double shade = 1 - 0.6 * pow(fmin(fabs(x) / half, 1), 1.5) -
		       0.12 * fmin(y * y / (R * R), 1);
	double ang = atan2(y, x), fib, lim, a;
	/* the highlight: up and towards the nose of the iris's centre */
	double hx = x + 0.3 * R * (e->u[0] < 0 ? -1 : 1), hy = y - 0.35 * R;

	for (int d = 0; d < 3; d++)
		rgb[d] = (float)(sclera_rgb[d] * shade);
	/* the pink inner corner (caruncle) and the reddish outer one */
	mix3(rgb, corner_rgb, 0.8 * (1 - smooth(0.0, 0.16, t)));
	mix3(rgb, corner_rgb, 0.35 * smooth(0.88, 1.0, t));
	if (rr < R + 0.3) {
		float iris[3];

		/* radial fibres, a lighter collarette, the limbal ring */
		fib = 0.82 + 0.18 * sin(ang * 19 + 1.3 * sin(ang * 7)) *
				     (0.6 + 0.4 * sin(rr * 5.1));
		fib *= 1 + 0.45 * exp(-pow((rr / R - 0.48) / 0.1, 2));
		lim = 1 - 0.6 * smooth(1 - 2 * LIMBUS_OF_IRIS, 1.0, rr / R);
		for (int d = 0; d < 3; d++)
			iris[d] = (float)(e->iris_rgb[d] * fib * lim);
		mix3(rgb, iris, 1 - smooth(R - 0.3, R + 0.3, rr));
		mix3(rgb, pupil_rgb,
		     1 - smooth(PUPIL_OF_IRIS * R - 0.25, PUPIL_OF_IRIS * R + 0.25, rr));
		a = 0.85 * exp(-(hx * hx + hy * hy) / (2 * 0.45 * 0.45));
		for (int d = 0; d < 3; d++)
			rgb[d] += (float)a * (0.95f - rgb[d]);
	}
}

double
om_eye_open(const struct om_eye *e, double rise)
{
	if (!(rise > OPEN_MIN_MM))
		return 0;
	return rise + e->a0 * fmin(1, rise / OPEN_RAMP_MM);
}

/*
 * Where a closed eye's upper lid rose (its point's rise above the lower
 * lid point's), the eyeball shows: the band from the moved lash line up
 * to the lid's new edge takes the eyeball's colour (the edges antialiased
 * over aa), and the skin over the new edge the lash line.
 */
double
om_eye_shade(const struct om_eye *e, const double lift[OM_EYE_LIFTS],
	     double x, double y, double aa, float rgb[3])
{
	const double *m = lift + 1;
	double open = om_eye_open(e, lift[0]), t, h, lo, hi, cov, cy;
	float ball[3];

	if (!(open > 0))
		return 0;
	eye_th(e, x, y, &t, &h);
	if (!(t > 0 && t < 1))
		return 0;
	lo = e->kc * t * (1 - t) + lash_at(m, t);
	hi = lo + open * 4 * t * (1 - t);
	if (h > hi && h < hi + LASH_MM + aa) {
		/* the upper lid's margin: its lashes */
		double a = (1 - smooth(0, LASH_MM + aa, h - hi)) *
			   smooth(0, 0.08, t * (1 - t)) * 0.85 *
			   fmin(1, open / 0.8);

		mix3(rgb, lash_rgb, a);
		return -1;
	}
	cov = smooth(-aa / 2, aa / 2, h - lo) * smooth(-aa / 2, aa / 2, hi - h);
	if (!(cov > 0))
		return 0;
	/* the iris's centre, up from the corners' line: its bottom under the
	 * neutral lash line in the middle */
	cy = e->kc / 4 + e->iris_r - IRIS_UNDER_MM;
	eyeball_rgb(e, (t - e->tc) * e->len, h - cy, t, ball);
	/* the lid's shadow from above, a softer one from the lower lid */
	for (int d = 0; d < 3; d++)
		ball[d] *= (float)((0.4 + 0.6 * smooth(0, SHADOW_MM, hi - h)) *
				   (0.7 + 0.3 * smooth(0, 0.8, h - lo)));
	mix3(rgb, ball, cov);
	return cov;
}

/* The frame's eyeball of closed eye e: om_eye_shade over the box of the
 * corners and the lid's edge, the eyeball's range RECESS_MM behind the
 * lid's; touched grows to hold what changed. */
static void
paint(const struct om_synth *synth, const struct om_eye *e,
      struct om_scan *out, struct box *touched)
{
	const struct om_warp *warp = synth->warp;
	double lift[OM_EYE_LIFTS], open, aa = 1.5 * fmax(warp->s_c, warp->s_r);
	double x0, x1, y0, y1, bx, by, mid;
	int c0, c1, r0, r1;

	if (!om_synth_eye_lifts(synth, e, lift))
		return;
	open = om_eye_open(e, lift[0]);
	if (!(open > 0))
		return;
	mid = lift[1 + SAMPLES / 2];
	/* the box: the corners, and the lid's edge's top */
	bx = e->a[0] + e->len * e->u[0];
	by = e->a[1] + e->len * e->u[1];
	x0 = fmin(e->a[0], bx);
	x1 = fmax(e->a[0], bx);
	y0 = fmin(e->a[1], by) - fabs(e->kc) / 4 - open - 3 * LASH_MM -
	     fabs(mid) - 2;
	y1 = fmax(e->a[1], by) + fabs(e->kc) / 4 + fabs(mid) + 2;
	c0 = (int)fmax(floor(x0 / warp->s_c) - 1, 0);
	c1 = (int)fmin(ceil(x1 / warp->s_c) + 1, out->cols - 1);
	r0 = (int)fmax(floor(y0 / warp->s_r) - 1, 0);
	r1 = (int)fmin(ceil(y1 / warp->s_r) + 1, out->rows - 1);
	for (int r = r0; r <= r1; r++)
		for (int c = c0; c <= c1; c++) {
			size_t px = (size_t)r * out->cols + c;
			double cov;

			if (!om_range_valid(out->range[px]))
				continue;
			cov = om_eye_shade(e, lift, c * warp->s_c,
					   r * warp->s_r, aa,
					   out->rgb + px * 3);
			if (cov == 0)
				continue;
			if (cov > 0)
				out->range[px] -= (float)(RECESS_MM * cov);
			box_add(touched, c, r);
		}
}

void
om__eyeball_paint(const struct om_synth *synth, struct om_scan *out,
		  struct box *touched)
{
	struct om_eye eyes[2];
	int n = om_warp_closed_eyes(synth->warp, eyes);

	for (int k = 0; k < n; k++)
		paint(synth, &eyes[k], out, touched);
}
