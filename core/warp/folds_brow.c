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
 */
#include "config.h"

#include <math.h>
#include <string.h>

#include "core/crease.h"
#include "folds_brow.h"
#include "ramp.h"

_Static_assert(OM__BROW_SAMPLES <= OM_CREASE_SAMPLES,
	       "core/crease.h's om_crease holds every sample");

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
/* How far below a crease its shadow is drawn, mm (SHADOW_DARK e^-4.5 is
 * under a step of 8-bit colour). */
#define SHADOW_REACH_MM (4.5 * SHADOW_MM)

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

void
om__brow_build(const struct om_warp *warp, struct om__brow *b)
{
	memset(b, 0, sizeof(*b));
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
			be->s[i] = g1 < g0 ? om__smooth01((fall - FALL_ONSET) /
					(FALL_FULL - FALL_ONSET)) : 0;
			any |= be->s[i] > 0;
		}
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
crease_factor(double v, double gap, double s)
{
	double line = exp(-(v * v) / (LINE_MM * LINE_MM)), sh = 0;

	if (v > 0)
		sh = SHADOW_DARK * exp(-v / SHADOW_MM);
	else if (-v < gap)
		sh = BROW_SHADE * -v / gap;
	return 1 - s * (CREASE_DARK * line + sh * (1 - line));
}

/* The factor of one eye's crease at output pixel (c, r). */
static double
eye_factor(const struct om_warp *warp, const struct om__brow_eye *be,
	   double c, double r)
{
	double row, brow, s, cs;

	if (!crease_col(warp, be, c, &row, &brow, &s, &cs) || !(s > 0))
		return 1;
	return crease_factor((r - row) * warp->s_r * cs,
			     (row - brow) * warp->s_r * cs, s);
}

float
om__brow_shade_at(const struct om_warp *warp, const struct om__brow *b,
		  double c, double r)
{
	double f = 1;

	for (int k = 0; k < 2; k++)
		if (b->eye[k].on)
			f *= eye_factor(warp, &b->eye[k], c, r);
	return (float)f;
}

void
om__brow_apply(const struct om_warp *warp, const struct om__brow *b,
	       struct om_scan *out, int box[4])
{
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
			for (int r = r0; r <= r1; r++) {
				size_t px = (size_t)r * out->cols + c;
				float f, *rgb = out->rgb + px * 3;

				if (warp->region_of[px] < 0 ||
				    !om_range_valid(out->range[px]))
					continue;
				f = (float)crease_factor(
					(r - row) * warp->s_r * cs,
					(row - brow) * warp->s_r * cs, s);
				if (f >= 1.0f - 1.0f / 512)
					continue;
				for (int ch = 0; ch < 3; ch++)
					rgb[ch] *= f;
				box[0] = c < box[0] ? c : box[0];
				box[1] = r < box[1] ? r : box[1];
				box[2] = c > box[2] ? c : box[2];
				box[3] = r > box[3] ? r : box[3];
			}
		}
	}
}

int
om_folds_crease_lines(const struct om_warp *warp, struct om_crease *out)
{
	struct om__brow b;

	memset(out, 0, sizeof(*out));
	om__brow_build(warp, &b);
	out->s_c = warp->s_c;
	out->s_r = warp->s_r;
	out->fall_onset_mm = FALL_ONSET;
	out->fall_full_mm = FALL_FULL;
	out->line_mm = LINE_MM;
	out->shadow_mm = SHADOW_MM;
	out->crease_dark = CREASE_DARK;
	out->shadow_dark = SHADOW_DARK;
	out->brow_shade = BROW_SHADE;
	for (int k = 0; k < 2; k++) {
		const struct om__brow_eye *be = &b.eye[k];
		struct om_crease_eye *o = &out->eye[out->n_eyes];

		if (!be->on)
			continue;
		o->side = k;
		o->up[0] = be->up[0];
		o->up[1] = be->up[1];
		for (int i = 0; i < OM__BROW_SAMPLES; i++) {
			if (!be->ok[i])
				continue;
			memcpy(o->lid[o->n], be->lid[i], sizeof(o->lid[0]));
			memcpy(o->crease[o->n], be->crease[i],
			       sizeof(o->crease[0]));
			memcpy(o->brow[o->n], be->brow[i], sizeof(o->brow[0]));
			o->n++;
		}
		out->n_eyes++;
	}
	return out->n_eyes;
}
