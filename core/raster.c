/*
 * om_synth_frame: the warped range + colour image on the scan's own cylinder
 * grid. The displaced grid is forward-rasterised as triangles (outermost
 * surface wins, colours travel with their pixels, thesis 4.2.3); only the
 * triangles of vertices that moved this frame are drawn, the rest is the
 * neutral scan. The opened mouth gets a dark, recessed cavity.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "warp_priv.h"

/* The mouth cavity: how far behind the neutral surface, and its colour
 * (linear RGB: a dark red-brown, the inside of a mouth in shadow). */
#define CAVITY_RECESS_MM 6.0f
static const float cavity_rgb[3] = { 0.035f, 0.008f, 0.006f };

/* A triangle larger than this (pixels) is a vertex gone astray, not skin. */
#define MAX_TRI_SPAN 256.0

/* floor and ceil of values well inside int range; libm's are calls on
 * x86-64 without SSE4.1, and these run several times per triangle. */
static inline int
ifloor(double x)
{
	int i = (int)x;

	return i - (x < i);
}

static inline int
iceil(double x)
{
	int i = (int)x;

	return i + (x > i);
}

struct vtx {
	double c, r, rho;
	const float *rgb;
};

struct box {
	int c0, r0, c1, r1;	/* inclusive; empty when c0 > c1 */
};

static void
box_add(struct box *b, int c, int r)
{
	if (c < b->c0)
		b->c0 = c;
	if (c > b->c1)
		b->c1 = c;
	if (r < b->r0)
		b->r0 = r;
	if (r > b->r1)
		b->r1 = r;
}

/*
 * Where each region vertex lands this frame and how it is drawn. A vertex
 * that moves less than the region threshold is drawn where it was, like the
 * vertices outside the region, so the frame is exactly the neutral scan
 * wherever nothing visible happens. Most of the region is the kernels' far
 * field, moving a fraction of a pixel; rasterising its triangles would cost
 * more than the rest of a frame, and for a smooth sub-pixel move the
 * rasteriser's answer is a resampling anyway. So a vertex that moves less
 * than SMALL_PX in column and row gets the first-order range
 * range(p) + d_range - grad . d and keeps its colour; one that moves less
 * than NEAR_PX (= WARP_NEAR_PX, the reach of om_warp.interior) with all its
 * neighbours on the same side of the slit is resampled backwards, range and
 * colour bilinear at p - d, taking d(p - d) as d(p): off by |grad d| |d|,
 * a tenth of a pixel where the field bends most outside the lips, which
 * move further and are rasterised. Larger moves are cleared for
 * rasterising.
 */
#define SMALL_PX 0.25
#define NEAR_PX WARP_NEAR_PX

/* Pixel indices of the four neighbours of (c, r) and their weights. */
static inline void
bilinear(const struct om_scan *scan, float c, float r, size_t px[4],
	 float w[4])
{
	int cols = scan->cols, c0 = ifloor(c), r0 = ifloor(r), c1;
	float fc = c - c0, fr = r - r0;

	w[0] = (1 - fc) * (1 - fr);
	w[1] = fc * (1 - fr);
	w[2] = (1 - fc) * fr;
	w[3] = fc * fr;
	c0 = c0 < 0 ? c0 + cols : c0 >= cols ? c0 - cols : c0;
	c1 = c0 + 1 == cols ? 0 : c0 + 1;
	px[0] = (size_t)r0 * cols + c0;
	px[1] = (size_t)r0 * cols + c1;
	px[2] = px[0] + cols;
	px[3] = px[1] + cols;
}

/* Bilinear range and colour of the neutral scan at (c, r), a position
 * whose four neighbours are inside the scan and have data. */
static inline void
sample_fast(const struct om_scan *scan, const size_t px[4], const float w[4],
	    float *rho, float *rgb)
{
	const float *g = scan->range, *t = scan->rgb;

	*rho = w[0] * g[px[0]] + w[1] * g[px[1]] + w[2] * g[px[2]] +
	       w[3] * g[px[3]];
	for (int d = 0; d < 3; d++)
		rgb[d] = w[0] * t[px[0] * 3 + d] + w[1] * t[px[1] * 3 + d] +
			 w[2] * t[px[2] * 3 + d] + w[3] * t[px[3] * 3 + d];
}

/* The same at any (c, r) with 0 <= r < rows - 1: false, outputs untouched,
 * when a neighbour has no data. */
static bool
sample(const struct om_scan *scan, double c, double r, float *rho, float *rgb)
{
	size_t px[4];
	float w[4];

	bilinear(scan, (float)c, (float)r, px, w);
	for (int k = 0; k < 4; k++)
		if (!om_range_valid(scan->range[px[k]]))
			return false;
	sample_fast(scan, px, w, rho, rgb);
	return true;
}

/* Tier of a vertex moving (dc, dr) pixels, and its pixel's new range and
 * colour for the resampled tiers. */
static inline uint8_t
place_one(const struct om_warp *warp, struct om_scan *out, size_t v,
	  size_t px, float c, float r, float dc, float dr, float drho)
{
	const struct om_scan *scan = warp->scan;
	float adc = fabsf(dc), adr = fabsf(dr);
	size_t nb[4];
	float w[4], s;

	if (adc <= SMALL_PX && adr <= SMALL_PX) {
		if (!warp->interior[v]) {	/* next to a hole or the slit */
			out->range[px] = scan->range[px] + drho -
					 warp->grad[v * 2] * dc -
					 warp->grad[v * 2 + 1] * dr;
			return MOVE_SMALL;
		}
		/* the same bilinear range as MOVE_NEAR, so that the two tiers
		 * meet without a crease (shading shows 0.05 mm steps) */
		bilinear(scan, c - dc, r - dr, nb, w);
		out->range[px] = w[0] * scan->range[nb[0]] +
				 w[1] * scan->range[nb[1]] +
				 w[2] * scan->range[nb[2]] +
				 w[3] * scan->range[nb[3]] + drho;
		return MOVE_SMALL;
	}
	if (adc < NEAR_PX && adr < NEAR_PX && warp->interior[v]) {
		/* interior: the four neighbours have data */
		bilinear(scan, c - dc, r - dr, nb, w);
		sample_fast(scan, nb, w, &s, out->rgb + px * 3);
		out->range[px] = s + drho;
		return MOVE_NEAR;
	}
	out->range[px] = 0.0f;
	return MOVE_LARGE;
}

static void
place_vertices(struct om_synth *synth, struct om_scan *out,
	       struct box *touched)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	float eps = warp->params.threshold_mm > 0 ?
			    (float)warp->params.threshold_mm : 0.0f;
	float inv_c = (float)(1.0 / warp->s_c), inv_r = (float)(1.0 / warp->s_r);
	bool image = warp->params.domain == OM_DOMAIN_IMAGE;
	int cmin = scan->cols, cmax = -1;
	size_t first = SIZE_MAX, last = 0, count[4] = { 0 };

	for (size_t v = 0; v < warp->region_n; v++) {
		size_t px = warp->region[v];
		const float *d = synth->disp + v * 3;
		int ic = warp->region_cr[v * 2], ir = warp->region_cr[v * 2 + 1];
		float dc, dr, drho;

		if (!(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > eps * eps)) {
			synth->moving[v] = MOVE_NONE;
			continue;
		}
		if (image) {
			dc = d[0] * inv_c;
			dr = d[1] * inv_r;
			drho = d[2];
		} else {
			double x[3], tc, tr, trho, rho = scan->range[px];
			float *t = synth->tgt + v * 3;

			om_scan_point(scan, ic, ir, rho, x);
			for (int k = 0; k < 3; k++)
				x[k] += d[k];
			om_scan_cylinder(scan, x, &tc, &tr, &trho);
			tc += scan->cols * round((ic - tc) / scan->cols);
			t[0] = (float)tc;	/* corner() reads these */
			t[1] = (float)tr;
			t[2] = (float)trho;
			dc = (float)(tc - ic);
			dr = (float)(tr - ir);
			drho = (float)(trho - rho);
		}
		/* region rows ascend: the first and last moving vertex bound
		 * the rows, columns need a min and max */
		first = first == SIZE_MAX ? v : first;
		last = v;
		cmin = ic < cmin ? ic : cmin;
		cmax = ic > cmax ? ic : cmax;
		uint8_t tier = place_one(warp, out, v, px, ic, ir, dc, dr, drho);

		synth->moving[v] = tier;
		if (tier == MOVE_LARGE)
			synth->large[count[MOVE_LARGE]] = (uint32_t)v;
		count[tier]++;
	}
	synth->n_large = count[MOVE_LARGE];
	synth->stats.still = warp->region_n - count[MOVE_SMALL] -
			     count[MOVE_NEAR] - count[MOVE_LARGE];
	synth->stats.resampled = count[MOVE_SMALL] + count[MOVE_NEAR];
	synth->stats.rasterised = count[MOVE_LARGE];
	if (first != SIZE_MAX) {
		box_add(touched, cmin, warp->region_cr[first * 2 + 1]);
		box_add(touched, cmax, warp->region_cr[last * 2 + 1]);
	}
}

static int
push_quad(struct om_synth *synth, size_t *n, uint32_t q)
{
	if (*n == synth->quads_cap) {
		size_t cap = synth->quads_cap ? synth->quads_cap * 2 : 4096;
		uint32_t *p = realloc(synth->quads, cap * sizeof(*p));

		if (!p)
			return -ENOMEM;
		synth->quads = p;
		synth->quads_cap = cap;
	}
	synth->quads[(*n)++] = q;
	return 0;
}

/* Adds the quads with top-left corner (c + dc, r + dr), lo <= dc, dr <= hi,
 * that have a usable triangle and are not listed yet. */
static int
add_quads(struct om_synth *synth, size_t *n, int c, int r, int lo, int hi)
{
	const struct om_warp *warp = synth->warp;
	int cols = warp->scan->cols, rows = warp->scan->rows;

	for (int dr = lo; dr <= hi; dr++)
		for (int dc = lo; dc <= hi; dc++) {
			int qr = r + dr, qc = c + dc;
			size_t q;

			if (qr < 0 || qr + 1 >= rows)
				continue;
			qc = qc < 0 ? qc + cols : qc >= cols ? qc - cols : qc;
			q = (size_t)qr * cols + qc;
			if (!warp->quad[q] || synth->stamp[q] == synth->frame_no)
				continue;
			synth->stamp[q] = synth->frame_no;
			/* packed column | row << 16 (both < 8192) */
			if (push_quad(synth, n, (uint32_t)qc | (uint32_t)qr << 16) < 0)
				return -ENOMEM;
		}
	return 0;
}

/*
 * The quads to rasterise, each once. First those with a far-moving corner.
 * Then, around each far-moving vertex whose pixel nothing covered, every
 * quad within NEAR_PX: the surface that lands there may come from a quad
 * whose corners all moved less than NEAR_PX, which is not drawn otherwise.
 * `ring` says which pass; new quads are appended at *count.
 */
static int
collect_quads(struct om_synth *synth, const struct om_scan *out, bool ring,
	      size_t *count)
{
	const struct om_warp *warp = synth->warp;
	int ret = 0;

	if (!ring && ++synth->frame_no == 0) {	/* stamps wrapped: start afresh */
		memset(synth->stamp, 0, (size_t)warp->scan->cols *
						warp->scan->rows *
						sizeof(*synth->stamp));
		synth->frame_no = 1;
	}
	for (size_t k = 0; k < synth->n_large && ret == 0; k++) {
		size_t v = synth->large[k];
		int c = warp->region_cr[v * 2], r = warp->region_cr[v * 2 + 1];

		if (!ring)
			ret = add_quads(synth, count, c, r, -1, 0);
		else if (!(out->range[warp->region[v]] > 0))
			ret = add_quads(synth, count, c, r, -NEAR_PX - 1,
					NEAR_PX);
	}
	return ret;
}

/* Corner at pixel (col mod cols, r) whose unwrapped column is `col`. */
static inline void
corner(const struct om_synth *synth, int col, int r, struct vtx *out)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	int cols = scan->cols, c = col % cols;
	size_t px = (size_t)r * cols + c;
	int32_t v = warp->region_of[px];

	out->rgb = scan->rgb + px * 3;
	if (v >= 0 && synth->moving[v] != MOVE_NONE &&
	    warp->params.domain == OM_DOMAIN_IMAGE) {
		const float *d = synth->disp + (size_t)v * 3;

		out->c = col + d[0] / warp->s_c;
		out->r = r + d[1] / warp->s_r;
		out->rho = scan->range[px] + d[2];
	} else if (v >= 0 && synth->moving[v] != MOVE_NONE) {
		const float *t = synth->tgt + (size_t)v * 3;

		out->c = t[0] + (col - c);
		out->r = t[1];
		out->rho = t[2];
	} else {
		out->c = col;
		out->r = r;
		out->rho = scan->range[px];
	}
}

static inline double
min3(double a, double b, double c)
{
	double m = a < b ? a : b;

	return m < c ? m : c;
}

static inline double
max3(double a, double b, double c)
{
	double m = a > b ? a : b;

	return m > c ? m : c;
}

/*
 * Draws one triangle into out: a grid pixel inside it (edges included)
 * takes the interpolated range and colour when that is outermost. The
 * barycentric weights are affine in (c, r): set up once per triangle.
 */
static inline void
draw(struct om_scan *out, const struct vtx *v0, const struct vtx *v1,
     const struct vtx *v2, struct box *touched)
{
	const struct vtx *v[3] = { v0, v1, v2 };
	int cols = out->cols, rows = out->rows;
	double area = (v1->c - v0->c) * (v2->r - v0->r) -
		      (v1->r - v0->r) * (v2->c - v0->c);
	double cmin = min3(v0->c, v1->c, v2->c), cmax = max3(v0->c, v1->c, v2->c);
	double rmin = min3(v0->r, v1->r, v2->r), rmax = max3(v0->r, v1->r, v2->r);
	const double tol = 1e-9;
	double ea[3], eb[3], ec[3], inv;
	int c0, c1, r0, r1;

	if (fabs(area) < 1e-12 || cmax - cmin > MAX_TRI_SPAN ||
	    rmax - rmin > MAX_TRI_SPAN)
		return;
	c0 = iceil(cmin - tol);
	c1 = ifloor(cmax + tol);
	r0 = iceil(rmin - tol);
	r1 = ifloor(rmax + tol);
	r0 = r0 < 0 ? 0 : r0;
	r1 = r1 > rows - 1 ? rows - 1 : r1;
	if (c0 > c1 || r0 > r1)
		return;		/* covers no grid point */
	inv = 1.0 / area;
	/* w_k(c, r) = ea c + eb r + ec: the edge opposite vertex k over area */
	for (int k = 0; k < 3; k++) {
		const struct vtx *a = v[(k + 1) % 3], *b = v[(k + 2) % 3];

		ea[k] = -(b->r - a->r) * inv;
		eb[k] = (b->c - a->c) * inv;
		ec[k] = ((b->r - a->r) * a->c - (b->c - a->c) * a->r) * inv;
	}
	for (int r = r0; r <= r1; r++)
		for (int c = c0; c <= c1; c++) {
			double w0 = ea[0] * c + eb[0] * r + ec[0];
			double w1 = ea[1] * c + eb[1] * r + ec[1];
			double w2 = ea[2] * c + eb[2] * r + ec[2];
			int cc;
			size_t px;
			float rho;

			if (w0 < -tol || w1 < -tol || w2 < -tol)
				continue;
			cc = c < 0 ? c + cols : c >= cols ? c - cols : c;
			px = (size_t)r * cols + cc;
			rho = (float)(w0 * v0->rho + w1 * v1->rho + w2 * v2->rho);
			if (!(rho > out->range[px]))
				continue;
			out->range[px] = rho;
			for (int k = 0; k < 3; k++)
				out->rgb[px * 3 + k] =
					(float)(w0 * v0->rgb[k] + w1 * v1->rgb[k] +
						w2 * v2->rgb[k]);
			box_add(touched, cc, r);
		}
}

/* The opened mouth: the target slit points in pixel coordinates, in order
 * around the opening (43, upper lip 45..51, 44, lower lip 52..46). */
static void
mouth_polygon(const struct om_synth *synth, double poly[10][2])
{
	static const int order[10] = { 42, 44, 46, 48, 50, 43, 51, 49, 47, 45 };
	const struct om_warp *warp = synth->warp;

	for (int k = 0; k < 10; k++) {
		const double *q = synth->q[order[k]];
		double c, r, rho;

		if (warp->params.domain == OM_DOMAIN_IMAGE) {
			poly[k][0] = q[0] / warp->s_c;
			poly[k][1] = q[1] / warp->s_r;
			continue;
		}
		om_scan_cylinder(warp->scan, q, &c, &r, &rho);
		c += warp->scan->cols *
		     round((warp->src_img[order[k]][0] - c) / warp->scan->cols);
		poly[k][0] = c;
		poly[k][1] = r;
	}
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
static void
fill_holes(struct om_synth *synth, struct om_scan *out, struct box *touched)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	double poly[10][2];

	mouth_polygon(synth, poly);
	for (size_t k = 0; k < synth->n_large; k++) {
		size_t v = synth->large[k], px = warp->region[v];
		int c = warp->region_cr[v * 2], r = warp->region_cr[v * 2 + 1];

		if (out->range[px] > 0)
			continue;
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
			    sample(scan, sc, sr, &rho, out->rgb + px * 3))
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

/* The rectangle of every pixel written this frame ([c0, r0, c1, r1)):
 * outside it the frame is the neutral scan. */
static void
changed_rect(const struct box *b, int rect[4])
{
	if (b->c0 > b->c1) {
		rect[0] = rect[1] = rect[2] = rect[3] = 0;
		return;
	}
	rect[0] = b->c0;
	rect[1] = b->r0;
	rect[2] = b->c1 + 1;
	rect[3] = b->r1 + 1;
}

static void
draw_quads(const struct om_synth *synth, struct om_scan *out, size_t from,
	   size_t to, struct box *touched)
{
	const struct om_warp *warp = synth->warp;
	int cols = warp->scan->cols;

	for (size_t k = from; k < to; k++) {
		int c = (int)(synth->quads[k] & 0xffff);
		int r = (int)(synth->quads[k] >> 16);
		uint8_t f = warp->quad[(size_t)r * cols + c];
		struct vtx a, b, d, e;

		corner(synth, c, r, &a);
		corner(synth, c + 1, r, &b);
		corner(synth, c, r + 1, &d);
		corner(synth, c + 1, r + 1, &e);
		if (f & QUAD_TRI1)
			draw(out, &a, &e, &b, touched);
		if (f & QUAD_TRI2)
			draw(out, &a, &d, &e, touched);
	}
}

int
om_synth_frame(struct om_synth *synth, struct om_scan *out, int rect[4])
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	int cols = scan->cols;
	size_t npx = (size_t)cols * scan->rows, nq, n1;
	struct box touched = { cols, scan->rows, -1, -1 };
	int ret;

	if (!synth->ran || out->cols != cols || out->rows != scan->rows)
		return -EINVAL;
	out->pitch = scan->pitch;
	out->top_y = scan->top_y;
	memcpy(out->range, scan->range, npx * sizeof(*out->range));
	memcpy(out->rgb, scan->rgb, npx * 3 * sizeof(*out->rgb));

	/* A far-moving vertex's own pixel is redrawn from the triangles;
	 * every other pixel starts as the neutral surface (or its first-order
	 * update), which a moving triangle replaces only where it lies
	 * outside it. */
	place_vertices(synth, out, &touched);
	nq = 0;
	ret = collect_quads(synth, out, false, &nq);
	if (ret < 0)
		return ret;
	draw_quads(synth, out, 0, nq, &touched);
	n1 = nq;
	ret = collect_quads(synth, out, true, &nq);
	if (ret < 0)
		return ret;
	draw_quads(synth, out, n1, nq, &touched);
	synth->stats.quads = nq;
	synth->stats.cavity = synth->stats.uncovered = 0;
	fill_holes(synth, out, &touched);
	if (rect)
		changed_rect(&touched, rect);
	return 0;
}

void
om_synth_stats(const struct om_synth *synth, struct om_synth_stats *out)
{
	*out = synth->stats;
}
