/*
 * The folds under a lowered brow (folds_brow.h). A brow that comes down
 * (AU4) pushes the skin between it and the upper lid together, and that
 * skin folds along the lid's crease: a sharp dark line under the brow with
 * the fold's shadow on the lid below it. The strain lattice (folds.c,
 * every fourth pixel) cannot draw a line one pixel wide, so this is drawn
 * at the frame's own pixels, from this scan and this warp:
 *  - where: over each eye the warp knows (open: eyes.c, closed:
 *    eyeball.c), the lid's line and, above it along the eye's "up", the
 *    lower edge of the scan's own brow (the first place its colour turns
 *    dark: not the model's brow points, which on a scan without picked
 *    brows are estimates); the crease lies CREASE_AT of the way up;
 *  - how much: how far the warp closes the gap between the lid and that
 *    brow edge (the folds' onset and full strain), so a frame whose brows
 *    do not come down has none;
 *  - where in the frame: the crease moves with the skin (its neutral
 *    place plus the warp's displacement there).
 * And the glabellar lines: two short vertical lines between the brows'
 * inner ends (the scan's, as above), as dark as the warp draws those ends
 * together while it lowers them (AU4's corrugator; the brows of sadness
 * and fear come together too, but rise).
 */
#include "config.h"

#include <math.h>
#include <string.h>

#include "folds_brow.h"

/* The samples' span along the lid (t from the inner corner): the inner
 * end stops short of the corner, where the lid meets the nose's side. */
#define T0 0.06
#define T1 0.97
/* The brow search along "up" from the lid, mm: the skin reference over
 * the lid (REF_LO .. REF_HI), the brow's edge the first place at least
 * EDGE_MIN up whose luminance stays under BROW_DARK x the reference over
 * EDGE_RUN mm; none beyond SEARCH_MM. */
#define STEP_MM 0.5
#define REF_LO 2.0
#define REF_HI 4.5
#define EDGE_MIN 5.0
#define EDGE_RUN 1.5
#define SEARCH_MM 24.0
#define BROW_DARK 0.72
/* The lid's own point, mm up from its margin (the margin itself is the
 * opening's edge, where the lid moves over the eye). */
#define LID_UP 1.5
/* The crease: this fraction of the way from the lid's point to the brow's
 * edge; its line's half width and the shadow's fall below it, mm. */
#define CREASE_AT 0.38
#define LINE_MM 0.7
#define SHADOW_MM 2.2
/* Depths at full strength: the crease's line and its shadow. */
#define CREASE_DARK 0.7
#define SHADOW_DARK 0.18
/* The brow's fall towards the lid (mm, along the eye's "up") where the
 * crease begins and where it is full: a brow the warp lowers by less (a
 * nose wrinkle's pull, a cheek's push) has none. */
#define FALL_ONSET 2.5
#define FALL_FULL 4.5
/* The brow's shadow between the crease and the brow, at the brow. */
#define BROW_SHADE 0.25
/* The glabellar lines (AU4's corrugator pulls the brows' inner ends
 * together and down): each this fraction of the way from a brow's inner
 * end to the middle between them, GLAB_MM long up from the brows' lower
 * edge, half width GLAB_LINE_MM, GLAB_DARK deep at full strength: the
 * inner ends' distance shrunk by GLAB_ONSET .. GLAB_FULL while they fall
 * FALL_ONSET .. FALL_FULL. */
#define GLAB_AT 0.6
#define GLAB_MM 11.0
#define GLAB_LINE_MM 0.8
#define GLAB_DARK 0.5
#define GLAB_ONSET 0.04
#define GLAB_FULL 0.15
/* How far below a crease its shadow is drawn, mm (SHADOW_DARK e^-4.5 is
 * under a step of 8-bit colour). */
#define SHADOW_REACH_MM (4.5 * SHADOW_MM)

static double
smooth01(double x)
{
	x = x < 0 ? 0 : x > 1 ? 1 : x;
	return x * x * (3 - 2 * x);
}

/* The eye's "up" unit (towards the brow: rows grow downwards), across its
 * corner line u. */
static void
eye_up(const double u[2], double w[2])
{
	w[0] = -u[1];
	w[1] = u[0];
	if (w[1] > 0) {
		w[0] = -w[0];
		w[1] = -w[1];
	}
}

/* Luminance of the neutral scan at (x, y) mm; -1 off it or off data. */
static double
luma_at(const struct om_warp *warp, double x, double y)
{
	const struct om_scan *s = warp->scan;
	int c = (int)lround(x / warp->s_c), r = (int)lround(y / warp->s_r);
	const float *p;
	size_t px;

	if (c < 0 || r < 0 || c >= s->cols || r >= s->rows)
		return -1;
	px = (size_t)r * s->cols + c;
	if (!om_range_valid(s->range[px]))
		return -1;
	p = s->rgb + px * 3;
	return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
}

/* How far up from the lid point (x, y) (mm, along w) the brow's lower edge
 * is, mm; NAN when the scan shows none. */
static double
brow_edge(const struct om_warp *warp, double x, double y, const double w[2])
{
	double ref = 0;
	int nref = 0, run = 0;

	for (double h = REF_LO; h <= REF_HI + 1e-9; h += STEP_MM) {
		double l = luma_at(warp, x + h * w[0], y + h * w[1]);

		if (l < 0)
			return NAN;
		ref += l;
		nref++;
	}
	ref /= nref;
	if (!(ref > 0))
		return NAN;
	for (double h = EDGE_MIN; h <= SEARCH_MM; h += STEP_MM) {
		double l = luma_at(warp, x + h * w[0], y + h * w[1]);

		if (l < 0)
			return NAN;
		run = l < BROW_DARK * ref ? run + 1 : 0;
		if (run * STEP_MM > EDGE_RUN)
			return h - (run - 1) * STEP_MM;
	}
	return NAN;
}

/* The brow's inner end over eye k: its first sample's brow edge. */
static const double *
inner_brow(const struct om__brow *b, int k)
{
	for (int i = 0; i < OM__BROW_SAMPLES; i++)
		if (b->eye[k].ok[i])
			return b->eye[k].brow[i];
	return NULL;
}

static void
glabella_build(const struct om_warp *warp, struct om__brow *b)
{
	const double *in[2];
	double up[2];

	if (!b->eye[0].on || !b->eye[1].on)
		return;
	in[0] = inner_brow(b, 0);
	in[1] = inner_brow(b, 1);
	up[0] = (b->eye[0].up[0] + b->eye[1].up[0]) / 2;
	up[1] = (b->eye[0].up[1] + b->eye[1].up[1]) / 2;
	for (int k = 0; k < 2; k++)
		for (int d = 0; d < 2; d++) {
			double sc = d ? warp->s_r : warp->s_c;

			b->gfoot[k][d] = in[k][d] + GLAB_AT * (in[1 - k][d] -
							       in[k][d]) / 2;
			b->ghead[k][d] = b->gfoot[k][d] + GLAB_MM * up[d] / sc;
		}
	b->glabella = true;
}

void
om__brow_build(const struct om_warp *warp, struct om__brow *b)
{
	memset(b, 0, sizeof(*b));
	b->onset = FALL_ONSET;
	b->full = FALL_FULL;
	b->dark = CREASE_DARK;
	b->shadow = SHADOW_DARK;
	if (warp->params.domain != OM_DOMAIN_IMAGE)
		return;
	for (int k = 0; k < 2; k++) {
		const struct om_warp_eye *e = &warp->eyes[k];
		struct om__brow_eye *be = &b->eye[k];
		double w[2], nv[2] = { -e->u[1], e->u[0] };

		if (!(e->open || e->closed) || !(e->len > 0))
			continue;
		eye_up(e->u, w);
		be->up[0] = w[0];
		be->up[1] = w[1];
		for (int i = 0; i < OM__BROW_SAMPLES; i++) {
			double t = T0 + (T1 - T0) * i / (OM__BROW_SAMPLES - 1);
			double f = t * (1 - t), x, y, h;

			/* the upper lid's margin: an open eye's arc is ku
			 * across (n: rows down), a closed one's line kc up */
			x = e->a[0] + t * e->len * e->u[0];
			y = e->a[1] + t * e->len * e->u[1];
			if (e->open) {
				x += e->ku * f * nv[0];
				y += e->ku * f * nv[1];
			} else {
				x += e->kc * f * w[0];
				y += e->kc * f * w[1];
			}
			x += LID_UP * w[0];
			y += LID_UP * w[1];
			h = brow_edge(warp, x, y, w);
			if (!isfinite(h))
				continue;
			be->ok[i] = true;
			be->n++;
			be->lid[i][0] = x / warp->s_c;
			be->lid[i][1] = y / warp->s_r;
			be->crease[i][0] = (x + CREASE_AT * h * w[0]) / warp->s_c;
			be->crease[i][1] = (y + CREASE_AT * h * w[1]) / warp->s_r;
			be->brow[i][0] = (x + h * w[0]) / warp->s_c;
			be->brow[i][1] = (y + h * w[1]) / warp->s_r;
		}
		be->on = be->n >= 2;
	}
	glabella_build(warp, b);
}

/* The displacement at neutral pixel place p (bilinear over the region's
 * vertices, 0 where none), pixels. */
static void
shift_at(const struct om_warp *warp, const float *disp, const double p[2],
	 double out[2])
{
	const struct om_scan *s = warp->scan;
	int c = (int)floor(p[0]), r = (int)floor(p[1]);
	double fx = p[0] - c, fy = p[1] - r;

	out[0] = out[1] = 0;
	for (int j = 0; j < 2; j++)
		for (int i = 0; i < 2; i++) {
			double wt = (i ? fx : 1 - fx) * (j ? fy : 1 - fy);
			long v;

			if (c + i < 0 || r + j < 0 || c + i >= s->cols ||
			    r + j >= s->rows)
				continue;
			v = warp->region_of[(size_t)(r + j) * s->cols + c + i];
			if (v < 0)
				continue;
			out[0] += wt * disp[(size_t)v * 3] / warp->s_c;
			out[1] += wt * disp[(size_t)v * 3 + 1] / warp->s_r;
		}
}

bool
om__brow_frame(const struct om_warp *warp, const float *disp,
	       struct om__brow *b)
{
	bool any = false;

	for (int k = 0; k < 2; k++) {
		struct om__brow_eye *be = &b->eye[k];

		if (!be->on)
			continue;
		for (int i = 0; i < OM__BROW_SAMPLES; i++) {
			double dl[2], db[2], dc[2], g0 = 0, g1 = 0, fall;

			be->s[i] = 0;
			if (!be->ok[i])
				continue;
			shift_at(warp, disp, be->lid[i], dl);
			shift_at(warp, disp, be->brow[i], db);
			shift_at(warp, disp, be->crease[i], dc);
			for (int d = 0; d < 2; d++) {
				double sc = d ? warp->s_r : warp->s_c;
				double g = (be->brow[i][d] - be->lid[i][d]) * sc;

				g0 += g * g;
				g += (db[d] - dl[d]) * sc;
				g1 += g * g;
				be->at[i][d] = be->crease[i][d] + dc[d];
				be->bat[i][d] = be->brow[i][d] + db[d];
			}
			fall = -(db[0] * warp->s_c * be->up[0] +
				 db[1] * warp->s_r * be->up[1]);
			be->s[i] = g1 < g0 ? smooth01((fall - b->onset) /
						      (b->full - b->onset)) : 0;
			any |= be->s[i] > 0;
		}
	}
	b->gs = 0;
	if (b->glabella) {
		double m[2][2], d0 = 0, d1 = 0, fall = 0, st;

		for (int k = 0; k < 2; k++) {
			const double *in = inner_brow(b, k);
			const struct om__brow_eye *be = &b->eye[k];
			double sh[2];

			shift_at(warp, disp, in, sh);
			fall -= (sh[0] * warp->s_c * be->up[0] +
				 sh[1] * warp->s_r * be->up[1]) / 2;
			for (int d = 0; d < 2; d++)
				m[k][d] = in[d] + sh[d];
			shift_at(warp, disp, b->gfoot[k], sh);
			b->gat[k][0][0] = b->gfoot[k][0] + sh[0];
			b->gat[k][0][1] = b->gfoot[k][1] + sh[1];
			shift_at(warp, disp, b->ghead[k], sh);
			b->gat[k][1][0] = b->ghead[k][0] + sh[0];
			b->gat[k][1][1] = b->ghead[k][1] + sh[1];
		}
		for (int d = 0; d < 2; d++) {
			double sc = d ? warp->s_r : warp->s_c;
			double a = (inner_brow(b, 1)[d] - inner_brow(b, 0)[d]) * sc;
			double c = (m[1][d] - m[0][d]) * sc;

			d0 += a * a;
			d1 += c * c;
		}
		st = smooth01((1 - sqrt(d1 / d0) - GLAB_ONSET) /
			      (GLAB_FULL - GLAB_ONSET)) *
		     smooth01((fall - b->onset) / (b->full - b->onset));
		b->gs = st;
		any |= st > 0;
	}
	return any;
}

/* Where the moved crease crosses column c: its row, the moved brow edge's
 * row above it, the strength (tapered to 0 at the crease's two ends) and
 * the cosine of its slope (mm over mm). False off its span. */
static bool
crease_col(const struct om_warp *warp, const struct om__brow_eye *be,
	   double c, double *row, double *brow, double *s, double *cosine)
{
	int prev = -1, first = -1, last = -1;

	for (int i = 0; i < OM__BROW_SAMPLES; i++)
		if (be->ok[i]) {
			first = first < 0 ? i : first;
			last = i;
		}
	for (int i = 0; i < OM__BROW_SAMPLES; i++) {
		double x0, x1, t, sa, sb, dx, dy;

		if (!be->ok[i])
			continue;
		if (prev < 0) {
			prev = i;
			continue;
		}
		x0 = be->at[prev][0];
		x1 = be->at[i][0];
		if ((c - x0) * (c - x1) <= 0 && x0 != x1) {
			t = (c - x0) / (x1 - x0);
			sa = prev == first ? 0 : be->s[prev];
			sb = i == last ? 0 : be->s[i];
			*row = be->at[prev][1] + t * (be->at[i][1] -
						      be->at[prev][1]);
			*brow = be->bat[prev][1] + t * (be->bat[i][1] -
							be->bat[prev][1]);
			*s = sa + t * (sb - sa);
			dx = (x1 - x0) * warp->s_c;
			dy = (be->at[i][1] - be->at[prev][1]) * warp->s_r;
			*cosine = fabs(dx) / hypot(dx, dy);
			return true;
		}
		prev = i;
	}
	return false;
}

/* The factor at height v (mm, down from the crease, across it) of a crease
 * of strength s whose brow edge lies gap mm above it: the line, the fold's
 * shadow below it, the brow's shadow above it. */
static double
crease_factor(const struct om__brow *b, double v, double gap, double s)
{
	double line = exp(-(v * v) / (LINE_MM * LINE_MM)), sh = 0;

	if (v > 0)
		sh = b->shadow * exp(-v / SHADOW_MM);
	else if (-v < gap)
		sh = BROW_SHADE * -v / gap;
	return 1 - s * (b->dark * line + sh * (1 - line));
}

/* The factor of one eye's crease at output pixel (c, r). */
static double
eye_factor(const struct om_warp *warp, const struct om__brow *b,
	   const struct om__brow_eye *be, double c, double r)
{
	double row, brow, s, cs;

	if (!crease_col(warp, be, c, &row, &brow, &s, &cs) || !(s > 0))
		return 1;
	return crease_factor(b, (r - row) * warp->s_r * cs,
			     (row - brow) * warp->s_r * cs, s);
}

/* The glabellar lines' factor at output pixel (c, r): each a line along
 * its moved foot-head segment, fading to its two ends. */
static double
glabella_factor(const struct om_warp *warp, const struct om__brow *b,
		double c, double r)
{
	double f = 1;

	if (!(b->gs > 0))
		return 1;
	for (int k = 0; k < 2; k++) {
		double ax = b->gat[k][0][0] * warp->s_c;
		double ay = b->gat[k][0][1] * warp->s_r;
		double bx = b->gat[k][1][0] * warp->s_c - ax;
		double by = b->gat[k][1][1] * warp->s_r - ay;
		double px = c * warp->s_c - ax, py = r * warp->s_r - ay;
		double l2 = bx * bx + by * by, t, d2;

		if (!(l2 > 0))
			continue;
		t = (px * bx + py * by) / l2;
		if (t <= 0 || t >= 1)
			continue;
		d2 = (px - t * bx) * (px - t * bx) + (py - t * by) * (py - t * by);
		f *= 1 - b->gs * GLAB_DARK * sin(M_PI * t) *
			 exp(-d2 / (GLAB_LINE_MM * GLAB_LINE_MM));
	}
	return f;
}

float
om__brow_shade_at(const struct om_warp *warp, const struct om__brow *b,
		  double c, double r)
{
	double f = 1;

	for (int k = 0; k < 2; k++)
		if (b->eye[k].on)
			f *= eye_factor(warp, b, &b->eye[k], c, r);
	return (float)(f * glabella_factor(warp, b, c, r));
}

/* Multiplies pixel (c, r) of out by f (when it darkens by a step of
 * 8-bit colour or more, on the region's data); grows box. */
static void
darken(const struct om_warp *warp, struct om_scan *out, int c, int r,
       float f, int box[4])
{
	size_t px = (size_t)r * out->cols + c;
	float *rgb = out->rgb + px * 3;

	if (f >= 1.0f - 1.0f / 512 || warp->region_of[px] < 0 ||
	    !om_range_valid(out->range[px]))
		return;
	for (int ch = 0; ch < 3; ch++)
		rgb[ch] *= f;
	box[0] = c < box[0] ? c : box[0];
	box[1] = r < box[1] ? r : box[1];
	box[2] = c > box[2] ? c : box[2];
	box[3] = r > box[3] ? r : box[3];
}

static void
glabella_apply(const struct om_warp *warp, const struct om__brow *b,
	       struct om_scan *out, int box[4])
{
	double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
	double m = 3 * GLAB_LINE_MM;

	if (!(b->gs > 0))
		return;
	for (int k = 0; k < 2; k++)
		for (int e = 0; e < 2; e++) {
			x0 = fmin(x0, b->gat[k][e][0] - m / warp->s_c);
			x1 = fmax(x1, b->gat[k][e][0] + m / warp->s_c);
			y0 = fmin(y0, b->gat[k][e][1] - m / warp->s_r);
			y1 = fmax(y1, b->gat[k][e][1] + m / warp->s_r);
		}
	x0 = fmax(x0, 0);
	y0 = fmax(y0, 0);
	x1 = fmin(x1, out->cols - 1);
	y1 = fmin(y1, out->rows - 1);
	for (int r = (int)ceil(y0); r <= (int)floor(y1); r++)
		for (int c = (int)ceil(x0); c <= (int)floor(x1); c++)
			darken(warp, out, c, r,
			       (float)glabella_factor(warp, b, c, r), box);
}

void
om__brow_apply(const struct om_warp *warp, const struct om__brow *b,
	       struct om_scan *out, int box[4])
{
	glabella_apply(warp, b, out, box);
	for (int k = 0; k < 2; k++) {
		const struct om__brow_eye *be = &b->eye[k];
		double x0 = INFINITY, x1 = -INFINITY, most = 0;

		if (!be->on)
			continue;
		for (int i = 0; i < OM__BROW_SAMPLES; i++) {
			if (!be->ok[i])
				continue;
			x0 = fmin(x0, be->at[i][0]);
			x1 = fmax(x1, be->at[i][0]);
			most = fmax(most, be->s[i]);
		}
		if (!(most > 0))
			continue;
		for (int c = (int)ceil(x0); c <= (int)floor(x1); c++) {
			double row, brow, s, cs;
			int r0, r1;

			if (c < 0 || c >= out->cols ||
			    !crease_col(warp, be, c, &row, &brow, &s, &cs) ||
			    !(s > 0))
				continue;
			/* from the brow's edge down to where the fold's
			 * shadow is under a step of 8-bit colour */
			r0 = (int)floor(brow) - 1;
			r1 = (int)ceil(row + SHADOW_REACH_MM / (warp->s_r * cs));
			r0 = r0 < 0 ? 0 : r0;
			r1 = r1 >= out->rows ? out->rows - 1 : r1;
			for (int r = r0; r <= r1; r++)
				darken(warp, out, c, r, (float)crease_factor(
					b, (r - row) * warp->s_r * cs,
					(row - brow) * warp->s_r * cs, s), box);
		}
	}
}
