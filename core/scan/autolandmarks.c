/*
 * Automatic landmarks (core/autolandmarks.h): the nose tip from the range's
 * relief, a statistical face model fitted to the range along the cylinder
 * rays, the points read off the model and two of them refined on the
 * profile and the lip crease.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lapacke.h>

#include "core/autolandmarks.h"
#include "core/file.h"
#include "base/tsv.h"
#include "scan/face_fit.h"

#define RELIEF_MM 20.0		/* the nose tip's neighbourhood */
#define MIN_RELIEF_MM 4.0
#define FACE_DEG 60.0
#define MIN_COVERAGE 0.85
#define REGIONS 6

/* ---- the nose tip ------------------------------------------------------ */

/* Range at (c, r), or NAN without data or outside the rows. */
static double
rho_at(const struct om_scan *s, double c, double r)
{
	double rho;

	return om_scan_range_at(s, c, r, &rho) == 0 ? rho : NAN;
}

/* How far (c, r) stands out: from the points RELIEF_MM to either side, and
 * from those above and below; the smaller of the two, less the asymmetry
 * of the row about the pixel out to 40 mm (a nose lies on the face's
 * mirror line; the flare of a shoulder or an ear does not). */
static double
relief(const struct om_scan *s, int c, int r)
{
	double rho = s->range[(size_t)r * s->cols + c], dc, dr, h, v,
	       asym = 0;

	if (!om_range_valid(rho))
		return NAN;
	dc = RELIEF_MM / (2.0 * M_PI * rho / s->cols);
	dr = RELIEF_MM / s->pitch;
	h = rho - fmax(rho_at(s, c - dc, r), rho_at(s, c + dc, r));
	v = rho - fmax(rho_at(s, c, r - dr), rho_at(s, c, r + dr));
	if (!(fmin(h, v) >= MIN_RELIEF_MM))
		return fmin(h, v);	/* NAN when a neighbour has no data */
	for (int k = 1; k <= 4; k++) {
		double d = 0.5 * k * dc;

		asym += fabs(rho_at(s, c - d, r) - rho_at(s, c + d, r));
	}
	return fmin(h, v) - 0.5 * asym / 4;
}

static int
find_nose(const struct om_scan *s, double nose[2], const struct om_log *log)
{
	double best = -INFINITY, deg;
	int bc = 0, br = 0;

	/* The front half first (a side view's ear stands out too), then all
	 * round when nothing there is near the centre column, to tell a head
	 * that faces away from one with no face. */
	for (int pass = 0; pass < 2 && (!(best >= MIN_RELIEF_MM) ||
					fabs(om_scan_theta(s, bc)) * 180.0 /
						M_PI > FACE_DEG); pass++)
		for (int r = s->rows / 10; r < s->rows - s->rows / 10; r++)
			for (int c = 0; c < s->cols; c++) {
				double v;

				if (!pass && fabs(om_scan_theta(s, c)) >
					     0.5 * M_PI)
					continue;
				v = relief(s, c, r);
				if (v > best) {
					best = v;
					bc = c;
					br = r;
				}
			}
	if (!(best >= MIN_RELIEF_MM)) {
		om_log_error(log, "no face found: nothing on the scan stands "
			     "out like a nose (the most is %.1f mm, a nose "
			     "tip stands %.0f mm or more above its "
			     "surroundings)", isfinite(best) ? best : 0.0,
			     MIN_RELIEF_MM);
		return -EINVAL;
	}
	/* The most prominent pixel of the nose: refine to the most forward
	 * one within a few millimetres. */
	{
		int w = (int)ceil(4.0 / s->pitch) + 1, c0 = bc, r0 = br;
		double far = -INFINITY;

		for (int r = r0 - w; r <= r0 + w; r++)
			for (int d = -w; d <= w; d++) {
				int c = ((c0 + d) % s->cols + s->cols) % s->cols;
				double rho;

				if (r < 0 || r >= s->rows)
					continue;
				rho = s->range[(size_t)r * s->cols + c];
				if (om_range_valid(rho) && rho > far) {
					far = rho;
					bc = c;
					br = r;
				}
			}
	}
	deg = om_scan_theta(s, bc) * 180.0 / M_PI;
	if (fabs(deg) > FACE_DEG) {
		om_log_error(log, "facing away: the nose tip is at column %d, "
			     "row %d, %.0f degrees from the centre column; "
			     "the face must look toward the centre column "
			     "(omote import --yaw turns it)", bc, br, deg);
		return -EINVAL;
	}
	nose[0] = bc;
	nose[1] = br;
	return 0;
}

/* Share of a box 120 mm wide, 70 mm above and 80 mm below the nose tip
 * with range data. */
static double
coverage(const struct om_scan *s, const double nose[2])
{
	double rho = s->range[(size_t)nose[1] * s->cols + (size_t)nose[0]];
	int dc = (int)(60.0 / (2.0 * M_PI * rho / s->cols));
	size_t have = 0, all = 0;

	for (int r = (int)(nose[1] - 70.0 / s->pitch);
	     r <= (int)(nose[1] + 80.0 / s->pitch); r++)
		for (int d = -dc; d <= dc; d++) {
			int c = (((int)nose[0] + d) % s->cols + s->cols) %
				s->cols;

			all++;
			if (r >= 0 && r < s->rows &&
			    om_range_valid(s->range[(size_t)r * s->cols + c]))
				have++;
		}
	return all ? (double)have / (double)all : 0.0;
}

/* ---- refinements -------------------------------------------------------- */

/* The 3-D point of pixel (c, r), false without data. */
static bool
point_at(const struct om_scan *s, double c, double r, double x[3])
{
	double rho;

	if (om_scan_range_at(s, c, r, &rho) < 0)
		return false;
	om_scan_point(s, c, r, rho, x);
	return true;
}

/* N: the deepest point of the profile through the nose tip (the face's
 * midline) under the chord from the tip to the most forward point of the
 * upper lip, within 6 mm of the model's N. */
static void
refine_n(const struct om_scan *s, const double nose[2], double n[2])
{
	double tip[3], ls[3], x[3], best = -INFINITY, bz = -INFINITY;
	int r_tip = (int)nose[1], r_ls = -1, r_best = -1;
	int r0 = (int)floor(n[1] - 6.0 / s->pitch),
	    r1 = (int)ceil(n[1] + 6.0 / s->pitch);
	double c = nose[0];	/* the profile through the nose tip */

	if (!point_at(s, c, r_tip, tip))
		return;
	/* upper lip: the most forward point 2 .. 20 mm below N */
	for (int r = (int)(n[1] + 2.0 / s->pitch);
	     r <= (int)(n[1] + 20.0 / s->pitch); r++)
		if (point_at(s, c, r, x) && x[2] > bz) {
			bz = x[2];
			r_ls = r;
			memcpy(ls, x, sizeof(x));
		}
	if (r_ls < 0)
		return;
	for (int r = r0 > r_tip ? r0 : r_tip + 1; r <= r1 && r < r_ls; r++) {
		double dy = ls[1] - tip[1], dz = ls[2] - tip[2];
		double len = hypot(dy, dz), depth;

		if (!point_at(s, c, r, x) || len <= 0)
			continue;
		/* distance behind the chord (toward the axis) */
		depth = ((x[2] - tip[2]) * dy - (x[1] - tip[1]) * dz) / len;
		if (depth > best) {
			best = depth;
			r_best = r;
		}
	}
	if (r_best >= 0) {
		n[0] = c;
		n[1] = r_best;
	}
}

/* How sharply the range bends inward at (c, r) along the column. */
static double
bend(const struct om_scan *s, double c, int r)
{
	double b = rho_at(s, c, r - 1) + rho_at(s, c, r + 1) -
		   2 * rho_at(s, c, r);

	return isfinite(b) ? b : -INFINITY;
}

/* The crease in column c: the row of the sharpest inward bend within w
 * rows of r0, -1 when nothing bends inward. */
static int
crease_row(const struct om_scan *s, double c, double r0, int w, double *b)
{
	int rb = -1;

	*b = 0;
	for (int r = (int)lrint(r0) - w; r <= (int)lrint(r0) + w; r++) {
		double v = bend(s, c, r);

		if (v > *b) {
			*b = v;
			rb = r;
		}
	}
	return rb;
}

/*
 * The mouth from the crease between the lips: found in the middle column
 * within 7 mm of the model's slit, followed sideways a column at a time
 * (a row up or down at most), the corners where it fades (under a quarter
 * of its bend in the middle) or at 1.5 times the model's half-width; the
 * upper slit points at 20, 40, 60, 80 % between the corners, on the
 * crease (their lower partners, a row below, are the lower lip). Left as the model put them when no crease is found.
 */
static void
refine_mouth(const struct om_scan *s, struct om_landmarks *lm)
{
	double *cr = lm->p[OM_LM_MOUTH_CORNER_R], *cl = lm->p[OM_LM_MOUTH_CORNER_L];
	double mid = 0.5 * (cr[0] + cl[0]), half = 0.5 * (cl[0] - cr[0]), b0,
	       slit_row = 0, end[2];
	int w = (int)ceil(7.0 / s->pitch), r0;

	double model_row[2] = { cr[1], cl[1] }, mm_per_col;

	for (int k = 0; k < 4; k++)
		slit_row += 0.25 * lm->p[OM_LM_SLIT_UPPER_20 + 2 * k][1];
	mm_per_col = 2 * M_PI * rho_at(s, mid, slit_row) / s->cols;
	if (!isfinite(mm_per_col))
		return;
	r0 = crease_row(s, mid, slit_row, w, &b0);
	if (r0 < 0 || !(half > 1))
		return;
	for (int side = 0; side < 2; side++) {
		int dir = side ? 1 : -1, r = r0;
		double c = mid;

		end[side] = mid;
		for (int k = 1; k <= (int)(1.5 * half); k++) {
			double b;
			int rr = crease_row(s, mid + dir * k, r, 1, &b);

			if (rr < 0 || b < 0.3 * b0)
				break;
			r = rr;
			c = mid + dir * k;
			end[side] = c;
			lm->p[side ? OM_LM_MOUTH_CORNER_L :
				     OM_LM_MOUTH_CORNER_R][1] = rr;
		}
	}
	if (end[1] - end[0] < 0.5 * (cl[0] - cr[0]))
		return;		/* a short crease: not the mouth */
	/* a crease running on into a cheek fold: the model's corner */
	for (int side = 0; side < 2; side++) {
		double *corner = side ? cl : cr, c = side ? end[1] : end[0];

		if (fabs(c - corner[0]) * mm_per_col <= 6.0)
			corner[0] = c;
		else
			corner[1] = model_row[side];
	}
	for (int k = 0; k < 4; k++) {
		double *p = lm->p[OM_LM_SLIT_UPPER_20 + 2 * k], b;
		int rr;

		p[0] = cr[0] + 0.2 * (k + 1) * (cl[0] - cr[0]);
		rr = crease_row(s, p[0], r0, w, &b);
		if (rr >= 0)
			p[1] = rr;
	}
}

/*
 * E: the tragus, the front wall of the ear hole. The hole is the pit the
 * cylinder's rays fall into within 30 mm of the model's E (ICT's E sits
 * where the helix meets the head, above it): the pixels 5 mm or more below
 * the mean of a ring 8 mm round them, the pit their deepest connected part
 * by rows. E is the first pixel in front of the pit's middle row (toward
 * the face) that is back on the surface. Left where the model put it
 * without a pit.
 */
static void
refine_tragus(const struct om_scan *s, double e[2], double face_col)
{
	double rho0 = rho_at(s, e[0], e[1]), mm_c, best = 0;
	int wc, wr, bc = -1, br = -1, dir, lo, hi;

	if (!isfinite(rho0))
		return;
	mm_c = 2 * M_PI * rho0 / s->cols;
	wc = (int)(30.0 / mm_c);
	wr = (int)(30.0 / s->pitch);
	dir = face_col > e[0] ? 1 : -1;
	for (int r = (int)e[1] - wr / 3; r <= (int)e[1] + wr; r++)
		for (int c = (int)e[0] - wc; c <= (int)e[0] + wc; c++) {
			double ring = 0, v = rho_at(s, c, r), d;
			int n = 0;

			if (!isfinite(v))
				continue;
			for (int k = 0; k < 8; k++) {
				double a = k * M_PI / 4,
				       q = rho_at(s, c + 8.0 / mm_c * cos(a),
						  r + 8.0 / s->pitch * sin(a));

				if (isfinite(q)) {
					ring += q;
					n++;
				}
			}
			if (n < 6)
				continue;
			d = ring / n - v;
			if (d > best) {
				best = d;
				bc = c;
				br = r;
			}
		}
	if (bc < 0 || best < 5.0)
		return;
	/* the pit's rows in its deepest column: where it stays 5 mm deep */
	lo = hi = br;
	while (lo > 0 && rho_at(s, bc, lo - 1) < rho_at(s, bc, br) + 0.5 * best)
		lo--;
	while (hi < s->rows - 1 &&
	       rho_at(s, bc, hi + 1) < rho_at(s, bc, br) + 0.5 * best)
		hi++;
	br = (lo + hi) / 2;
	/* forward to the pit's front wall */
	for (int k = 1; k <= wc; k++) {
		double v = rho_at(s, bc + dir * k, br);

		if (isfinite(v) && v >= rho_at(s, bc, br) + 0.7 * best) {
			e[0] = bc + dir * k;
			e[1] = br;
			return;
		}
	}
}

/* ---- the proposal -------------------------------------------------------- */

static int
check_template(const struct om_face_template *t, const struct om_log *log)
{
	if (!t || !t->mean || t->vertex_count < 100 || t->mode_count < 0 ||
	    t->mode_count > OM_TEMPLATE_MAX_MODES ||
	    (t->mode_count && !t->mode) || !(t->mm_per_unit > 0) ||
	    t->nose_tip >= t->vertex_count) {
		om_log_error(log, "face template: incomplete (vertices, modes, "
			     "scale or nose tip)");
		return -EINVAL;
	}
	for (int id = 0; id < OM_LANDMARK_COUNT; id++)
		if (om_landmark_is_enrolled(id) &&
		    t->point[id] >= t->vertex_count) {
			om_log_error(log, "face template: no vertex for point "
				     "%d (%s)", id + 1,
				     om_landmark_info(id)->name);
			return -EINVAL;
		}
	return 0;
}

int
om_autolandmarks_propose(const struct om_scan *scan,
			 const struct om_face_template *t,
			 struct om_autolandmarks *out,
			 const struct om_log *log)
{
	struct om_autolandmarks a;
	struct fit f = { .scan = scan, .t = t };
	double nose[2], tipx[3], tn[3], R[9], cov, shift[REGIONS][3];
	int ret, region[OM_LANDMARK_COUNT];

	ret = check_template(t, log);
	if (ret < 0)
		return ret;
	memset(&a, 0, sizeof(a));
	ret = find_nose(scan, nose, log);
	if (ret < 0)
		return ret;
	cov = coverage(scan, nose);
	if (cov < MIN_COVERAGE) {
		om_log_error(log, "too little coverage: %.0f %% of the face "
			     "round the nose tip (column %.0f, row %.0f) has "
			     "range data, %.0f %% is needed", 100 * cov,
			     nose[0], nose[1], 100 * MIN_COVERAGE);
		return -EINVAL;
	}
	f.idx = malloc(t->vertex_count * sizeof(*f.idx));
	f.shape = malloc(t->vertex_count * 3 * sizeof(*f.shape));
	f.res = malloc(t->vertex_count * sizeof(*f.res));
	f.trial = malloc(t->vertex_count * sizeof(*f.trial));
	if (!f.idx || !f.shape || !f.res || !f.trial) {
		ret = -ENOMEM;
		goto out;
	}
	for (size_t v = 0; v < t->vertex_count; v++)
		if (!t->fit || t->fit[v])
			f.idx[f.n++] = (uint32_t)v;
	/* Start: the model's nose tip on the scan's, turned to face it. */
	if (!point_at(scan, nose[0], nose[1], tipx)) {
		ret = -EINVAL;
		goto out;
	}
	f.p[1] = om_scan_theta(scan, nose[0]);
	f.p[6] = log1p(t->mm_per_unit - 1.0);
	om__fit_rotation(f.p, R);
	om__fit_shape_of(t, t->nose_tip, NULL, 0, tn);
	{
		double q[3];

		f.p[3] = f.p[4] = f.p[5] = 0;
		om__fit_place(f.p, R, tn, q);
		for (int k = 0; k < 3; k++)
			f.p[3 + k] = tipx[k] - q[k];
	}
	/* Rigid and scale first, then the modes too. */
	f.np = RIGID;
	ret = om__fit_solve(&f, 20);
	if (ret == 0) {
		f.np = RIGID + t->mode_count;
		ret = om__fit_solve(&f, 40);
	}
	if (ret < 0)
		goto out;
	{
		double sw = 0, swr = 0;

		for (size_t i = 0; i < f.n; i++) {
			double w = om__fit_weight(f.res[i]);

			if (w == 0)
				continue;
			a.fitted++;
			sw += w;
			swr += w * f.res[i] * f.res[i];
		}
		a.rms_mm = sw > 0 ? sqrt(swr / sw) : INFINITY;
	}
	if (a.fitted < f.n / 2 || !(a.rms_mm < 4.0)) {
		om_log_error(log, "no face found: the face model does not fit "
			     "the scan (%zu of %zu model points meet it, "
			     "residual %.1f mm)", a.fitted, f.n, a.rms_mm);
		ret = -EINVAL;
		goto out;
	}
	a.scale = exp(f.p[6]);
	a.coverage = cov;
	a.nose[0] = nose[0];
	a.nose[1] = nose[1];
	a.lm.kind = OM_LANDMARKS_IMAGE;
	om__fit_rotation(f.p, R);
	/* Regions refitted on their own: the mouth (round the midpoint of
	 * its corners), the nose base, each inner eye corner, each ear. */
	{
		static const int centre_of[REGIONS][2] = {
			{ OM_LM_MOUTH_CORNER_R, OM_LM_MOUTH_CORNER_L },
			{ OM_LM_N, OM_LM_N }, { OM_LM_M_R, OM_LM_M_R },
			{ OM_LM_M_L, OM_LM_M_L }, { OM_LM_E_R, OM_LM_E_R },
			{ OM_LM_E_L, OM_LM_E_L } };
		static const double radius[REGIONS] = { 25, 15, 15, 15, 25,
							25 };

		for (int id = 0; id < OM_LANDMARK_COUNT; id++)
			region[id] = -1;
		for (int g = 0; g < REGIONS; g++) {
			double c3[3] = { 0, 0, 0 };

			for (int e = 0; e < 2; e++) {
				double x[3], q[3];

				om__fit_shape_of(t, t->point[centre_of[g][e]], f.p + RIGID,
					 t->mode_count, x);
				om__fit_place(f.p, R, x, q);
				for (int k = 0; k < 3; k++)
					c3[k] += 0.5 * q[k];
			}
			om__fit_local_shift(&f, R, c3, radius[g], shift[g]);
		}
		region[OM_LM_MOUTH_CORNER_R] = region[OM_LM_MOUTH_CORNER_L] = 0;
		for (int k = 0; k < 4; k++)
			region[OM_LM_SLIT_UPPER_20 + 2 * k] =
				region[OM_LM_SLIT_LOWER_20 + 2 * k] = 0;
		region[OM_LM_N] = 1;
		region[OM_LM_M_R] = 2;
		region[OM_LM_M_L] = 3;
		region[OM_LM_E_R] = 4;
		region[OM_LM_E_L] = 5;
	}
	for (int id = 0; id < OM_LANDMARK_COUNT; id++) {
		double x[3], q[3], c, r, rho, sum = 0, cnt = 0, hit = 0;
		uint32_t v = t->point[id];

		if (v >= t->vertex_count)
			continue;
		om__fit_shape_of(t, v, f.p + RIGID, t->mode_count, x);
		om__fit_place(f.p, R, x, q);
		if (region[id] >= 0)
			for (int k = 0; k < 3; k++)
				q[k] += shift[region[id]][k];
		om_scan_cylinder(scan, q, &c, &r, &rho);
		c += scan->cols * round((nose[0] - c) / scan->cols);
		a.lm.present[id] = true;
		a.lm.p[id][0] = c;
		a.lm.p[id][1] = r;
		/* confidence: the fit's residual within 12 mm of the point */
		for (size_t i = 0; i < f.n; i++) {
			double d[3], y[3];

			om__fit_place(f.p, R, f.shape + 3 * i, y);
			for (int k = 0; k < 3; k++)
				d[k] = y[k] - q[k];
			if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > 144.0)
				continue;
			cnt++;
			if (!(fabs(f.res[i]) < 5.0))
				continue;	/* a miss (NAN too) */
			sum += f.res[i] * f.res[i];
			hit++;
		}
		/* the share of the model's points there that meet the scan
		 * within 5 mm, times a falloff of their RMS residual */
		a.confidence[id] = hit ? hit / cnt / (1.0 + sum / hit / 2.25) :
					 0.0;
		if (om_scan_range_at(scan, c, r, &rho) < 0)
			a.confidence[id] = 0.0;
	}
	refine_n(scan, nose, a.lm.p[OM_LM_N]);
	refine_mouth(scan, &a.lm);
	refine_tragus(scan, a.lm.p[OM_LM_E_R], nose[0]);
	refine_tragus(scan, a.lm.p[OM_LM_E_L], nose[0]);
	*out = a;
	ret = 0;
out:
	free(f.idx);
	free(f.shape);
	free(f.res);
	free(f.trial);
	return ret;
}

static void
put_autolandmarks(FILE *f, const void *data)
{
	const struct om_autolandmarks *a = data;

	fputs("index\tname\tcol\trow\tconfidence\n", f);
	for (int id = 0; id < OM_LANDMARK_COUNT; id++) {
		if (!a->lm.present[id] || !om_landmark_is_enrolled(id))
			continue;
		fprintf(f, "%d\t%s\t", id + 1, om_landmark_info(id)->name);
		om_tsv_put_number(f, a->lm.p[id][0]);
		fputc('\t', f);
		om_tsv_put_number(f, a->lm.p[id][1]);
		fprintf(f, "\t%.2f\n", a->confidence[id]);
	}
}

int
om_autolandmarks_format(const struct om_autolandmarks *a, const char *comment,
			char **text, size_t *len)
{
	return om_tsv_format(comment, put_autolandmarks, a, text, len);
}

int
om_autolandmarks_write_file(const char *path, const struct om_autolandmarks *a,
			    const char *comment, const struct om_log *log)
{
	return om_tsv_write_file(path, comment, put_autolandmarks, a, log);
}
