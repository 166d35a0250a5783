/*
 * The mouth slit (thesis 4.2.2): the polyline from mouth corner 43 through
 * the lip midpoints to 44, and the tests the warp's sections apply to it:
 * whether a segment crosses it, and the kernels' weight across it.
 */
#include "config.h"

#include <math.h>
#include <string.h>

#include "state.h"
#include "slit.h"

static double
orient(const double a[2], const double b[2], const double c[2])
{
	return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

static int
sgn(double v)
{
	return (v > 0) - (v < 0);
}

/* Cheap rejection: both ends on one side of the slit's bounding box, or
 * the segment's columns inside the box's rows miss the box. */
static inline bool
slit_box_misses(const struct om_warp *warp, const double p[2],
		const double q[2])
{
	const double *box = warp->slit_box;
	double t0, t1, c0, c1;

	if (om__slit_apart(warp, p, q))
		return true;
	if (p[1] == q[1])
		return false;
	t0 = (box[1] - p[1]) / (q[1] - p[1]);
	t1 = (box[3] - p[1]) / (q[1] - p[1]);
	/* fmin(fmax(t, 0), 1) for finite t, without libm's calls */
	t0 = t0 < 0.0 ? 0.0 : t0 > 1.0 ? 1.0 : t0;
	t1 = t1 < 0.0 ? 0.0 : t1 > 1.0 ? 1.0 : t1;
	c0 = p[0] + t0 * (q[0] - p[0]);
	c1 = p[0] + t1 * (q[0] - p[0]);
	return (c0 < box[0] && c1 < box[0]) || (c0 > box[2] && c1 > box[2]);
}

/* pass.h's slit.h: the side of each slit segment p is on. */
void
om__slit_sides(const struct om_warp *warp, const double p[2],
	       int8_t side[SLIT_VERTS - 1])
{
	const double (*s)[2] = warp->slit;

	for (int k = 0; k + 1 < SLIT_VERTS; k++)
		side[k] = (int8_t)sgn(orient(s[k], s[k + 1], p));
}

/*
 * The full test, once the bounding box could not rule a crossing out:
 * where along the slit (0 at point 43, 1 at point 44, by arc length) the
 * segment p-q first properly crosses it, or -1; ps, qs: the sides of p
 * and q (om__slit_sides).
 */
static double
crossing(const struct om_warp *warp, const double p[2], const int8_t *ps,
	 const double q[2], const int8_t *qs)
{
	const double (*s)[2] = warp->slit;

	for (int k = 0; k + 1 < SLIT_VERTS; k++) {
		double oa, ob;
		int a, b;

		if (ps[k] * qs[k] >= 0)
			continue;	/* p, q not strictly either side */
		oa = orient(p, q, s[k]);
		ob = orient(p, q, s[k + 1]);
		a = sgn(oa);
		b = sgn(ob);
		if (a * b < 0)
			return warp->slit_at[k] + oa / (oa - ob) *
				(warp->slit_at[k + 1] - warp->slit_at[k]);
		/* p-q runs through the inner vertex s[k+1] (the segment 45-46
		 * does, through their midpoint): it crosses when the slit
		 * goes on to the other side. Through 43 or 44 (k + 1 the last
		 * vertex, or a == 0 at k == 0) is touching, not crossing. */
		if (b == 0 && k + 2 < SLIT_VERTS &&
		    a * sgn(orient(p, q, s[k + 2])) < 0)
			return warp->slit_at[k + 1];
	}
	return -1.0;
}

/* Whether some segment has p and q strictly on its two sides: without
 * one, p-q cannot cross the slit (crossing is -1). */
static inline bool
sides_differ(const int8_t *ps, const int8_t *qs)
{
	int any = 0;

	for (int k = 0; k + 1 < SLIT_VERTS; k++)
		any |= ps[k] * qs[k] < 0;
	return any;
}

static double
crossing_of(const struct om_warp *warp, const double p[2], const double q[2])
{
	int8_t ps[SLIT_VERTS - 1], qs[SLIT_VERTS - 1];

	om__slit_sides(warp, p, ps);
	om__slit_sides(warp, q, qs);
	return crossing(warp, p, ps, q, qs);
}

static bool
crosses(const struct om_warp *warp, const double p[2], const double q[2])
{
	return crossing_of(warp, p, q) >= 0;
}

/* The mask from the crossing at u along the slit (or -1). */
static double
mask_at(const struct om_warp *warp, double u)
{
	double x, fade = warp->params.slit_fade;

	if (u < 0)
		return 1.0;
	if (!(fade > 0))
		return 0.0;
	x = fmin(u, 1.0 - u) / fade;
	return x >= 1.0 ? 0.0 : 1.0 - x * x * (3.0 - 2.0 * x);
}

/* Weight of the kernel of a point at q seen from p: 1 when the segment
 * does not cross the slit, 0 when it does (thesis 4.2.2), or with
 * params.slit_fade a smooth step back to 1 as the crossing nears a
 * corner: the hard mask jumps along the rays from each point through 43
 * and 44, and the warped surface shows those rays as creases. */
double
om__slit_mask(const struct om_warp *warp, const double p[2], const double q[2])
{
	if (!warp->slit_on || slit_box_misses(warp, p, q))
		return 1.0;
	return mask_at(warp, crossing_of(warp, p, q));
}

/* om__slit_mask of p and source point j, with p's sides ps
 * (om__slit_sides): the same value, the sides of the two made once. */
double
om__slit_mask_point(const struct om_warp *warp, const double p[2],
		    const int8_t *ps, int j)
{
	const double *q = warp->src_img[j];

	if (!warp->slit_on || !sides_differ(ps, warp->slit_side[j]) ||
	    slit_box_misses(warp, p, q))
		return 1.0;
	return mask_at(warp, crossing(warp, p, ps, q, warp->slit_side[j]));
}

/* True when the segment p-q (scan columns and rows) properly crosses the
 * slit polyline: core/warp.h. */
bool
om_warp_across(const struct om_warp *warp, const double p[2], const double q[2])
{
	return warp->slit_on && !slit_box_misses(warp, p, q) &&
	       crosses(warp, p, q);
}

bool
om_warp_slit_box(const struct om_warp *warp, double box[4])
{
	if (!warp->slit_on)
		return false;
	memcpy(box, warp->slit_box, sizeof(warp->slit_box));
	return true;
}

/* True when no segment from pixel (c, r) to one within `reach` pixels can
 * cross the slit: the pixel is that far from the slit's bounding box. */
bool
om__slit_far(const struct om_warp *warp, int c, int r, int reach)
{
	const double *box = warp->slit_box;

	return !warp->slit_on || c + reach < box[0] || c - reach > box[2] ||
	       r + reach < box[1] || r - reach > box[3];
}

void
om__slit_build(struct om_warp *warp)
{
	static const int upper[4] = { OM_LM_SLIT_UPPER_20, OM_LM_SLIT_UPPER_40,
				      OM_LM_SLIT_UPPER_60, OM_LM_SLIT_UPPER_80 };
	double (*s)[2] = warp->slit;

	memcpy(s[0], warp->src_img[OM_LM_MOUTH_CORNER_R], sizeof(s[0]));
	for (int k = 0; k < 4; k++)
		for (int d = 0; d < 2; d++)
			s[k + 1][d] = (warp->src_img[upper[k]][d] +
				       warp->src_img[upper[k] + 1][d]) / 2.0;
	memcpy(s[5], warp->src_img[OM_LM_MOUTH_CORNER_L], sizeof(s[5]));
	warp->slit_box[0] = warp->slit_box[2] = s[0][0];
	warp->slit_box[1] = warp->slit_box[3] = s[0][1];
	for (int k = 1; k < SLIT_VERTS; k++) {
		warp->slit_box[0] = fmin(warp->slit_box[0], s[k][0]);
		warp->slit_box[1] = fmin(warp->slit_box[1], s[k][1]);
		warp->slit_box[2] = fmax(warp->slit_box[2], s[k][0]);
		warp->slit_box[3] = fmax(warp->slit_box[3], s[k][1]);
	}
	warp->slit_on = warp->params.slit;
	for (int j = 0; j < warp->n; j++)
		om__slit_sides(warp, warp->src_img[j], warp->slit_side[j]);
	warp->slit_at[0] = 0.0;
	for (int k = 1; k < SLIT_VERTS; k++)
		warp->slit_at[k] = warp->slit_at[k - 1] +
				   hypot(s[k][0] - s[k - 1][0], s[k][1] - s[k - 1][1]);
	for (int k = 1; k < SLIT_VERTS; k++)
		warp->slit_at[k] /= warp->slit_at[SLIT_VERTS - 1] > 0 ?
				    warp->slit_at[SLIT_VERTS - 1] : 1.0;
}
