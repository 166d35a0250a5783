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

/* Bilinear range and colour of the neutral scan at (c, r), inside it. */
static void
sample(const struct om_scan *scan, double c, double r, float *rho, float *rgb)
{
	int cols = scan->cols, c0 = ifloor(c), r0 = ifloor(r), c1;
	double fc = c - c0, fr = r - r0;
	double w[4] = { (1 - fc) * (1 - fr), fc * (1 - fr), (1 - fc) * fr,
			fc * fr };
	size_t px[4];
	double acc[4] = { 0, 0, 0, 0 };

	c0 = c0 < 0 ? c0 + cols : c0 >= cols ? c0 - cols : c0;
	c1 = c0 + 1 == cols ? 0 : c0 + 1;
	px[0] = (size_t)r0 * cols + c0;
	px[1] = (size_t)r0 * cols + c1;
	px[2] = px[0] + cols;
	px[3] = px[1] + cols;
	for (int k = 0; k < 4; k++) {
		acc[0] += w[k] * scan->range[px[k]];
		for (int d = 0; d < 3; d++)
			acc[d + 1] += w[k] * scan->rgb[px[k] * 3 + d];
	}
	*rho = (float)acc[0];
	for (int d = 0; d < 3; d++)
		rgb[d] = (float)acc[d + 1];
}

static void
place_vertices(struct om_synth *synth, struct om_scan *out,
	       struct box *touched)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	double eps = warp->params.threshold_mm > 0 ? warp->params.threshold_mm
						   : 0.0;
	bool image = warp->params.domain == OM_DOMAIN_IMAGE;
	double inv_c = 1.0 / warp->s_c, inv_r = 1.0 / warp->s_r;

	for (size_t v = 0; v < warp->region_n; v++) {
		size_t px = warp->region[v];
		const float *d = synth->disp + v * 3;
		int ic = warp->region_cr[v * 2], ir = warp->region_cr[v * 2 + 1];
		double c = ic, r = ir, rho = scan->range[px], dc, dr, drho;
		float *t = synth->tgt + v * 3;

		if (!(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > eps * eps)) {
			synth->moving[v] = MOVE_NONE;
			continue;
		}
		if (image) {
			dc = d[0] * inv_c;
			dr = d[1] * inv_r;
			drho = d[2];
		} else {
			double x[3], tc, tr, trho;

			om_scan_point(scan, c, r, rho, x);
			for (int k = 0; k < 3; k++)
				x[k] += d[k];
			om_scan_cylinder(scan, x, &tc, &tr, &trho);
			tc += scan->cols * round((c - tc) / scan->cols);
			dc = tc - c;
			dr = tr - r;
			drho = trho - rho;
		}
		t[0] = (float)(c + dc);
		t[1] = (float)(r + dr);
		t[2] = (float)(rho + drho);
		box_add(touched, ic, ir);
		if (fabs(dc) <= SMALL_PX && fabs(dr) <= SMALL_PX) {
			synth->moving[v] = MOVE_SMALL;
			out->range[px] = (float)(rho + drho -
						 warp->grad[v * 2] * dc -
						 warp->grad[v * 2 + 1] * dr);
		} else if (fabs(dc) < NEAR_PX && fabs(dr) < NEAR_PX &&
			   warp->interior[v]) {
			float s;

			synth->moving[v] = MOVE_NEAR;
			sample(scan, c - dc, r - dr, &s, out->rgb + px * 3);
			out->range[px] = (float)(s + drho);
		} else {
			synth->moving[v] = MOVE_LARGE;
			out->range[px] = 0.0f;
		}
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

/* The quads (by top-left pixel) that have a corner moving far, each once. */
static int
collect_quads(struct om_synth *synth, size_t *count)
{
	const struct om_warp *warp = synth->warp;
	int cols = warp->scan->cols, rows = warp->scan->rows;
	size_t n = 0;

	if (++synth->frame_no == 0) {	/* stamps wrapped: start afresh */
		memset(synth->stamp, 0,
		       (size_t)cols * rows * sizeof(*synth->stamp));
		synth->frame_no = 1;
	}
	for (size_t v = 0; v < warp->region_n; v++) {
		int c, r;

		if (synth->moving[v] != MOVE_LARGE)
			continue;
		c = warp->region_cr[v * 2];
		r = warp->region_cr[v * 2 + 1];
		for (int dr = -1; dr <= 0; dr++)
			for (int dc = -1; dc <= 0; dc++) {
				int qr = r + dr, qc = c + dc < 0 ? cols - 1 : c + dc;
				size_t q = (size_t)qr * cols + qc;

				if (qr < 0 || qr + 1 >= rows || !warp->quad[q] ||
				    synth->stamp[q] == synth->frame_no)
					continue;
				synth->stamp[q] = synth->frame_no;
				/* packed column | row << 16 (both < 8192) */
				if (push_quad(synth, &n,
					      (uint32_t)qc | (uint32_t)qr << 16) < 0)
					return -ENOMEM;
			}
	}
	*count = n;
	return 0;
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
	if (v >= 0 && synth->moving[v] != MOVE_NONE) {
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
 * slit, the neutral surface anywhere else (a hole there can only come
 * from dropped triangles at the edge of the data). */
static void
fill_holes(const struct om_synth *synth, struct om_scan *out,
	   struct box *touched)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	double poly[10][2];

	mouth_polygon(synth, poly);
	for (size_t v = 0; v < warp->region_n; v++) {
		size_t px = warp->region[v];
		int c = warp->region_cr[v * 2], r = warp->region_cr[v * 2 + 1];

		if (synth->moving[v] != MOVE_LARGE || out->range[px] > 0)
			continue;
		if (warp->slit_on && inside(poly, c, r)) {
			out->range[px] = scan->range[px] - CAVITY_RECESS_MM;
			memcpy(out->rgb + px * 3, cavity_rgb, sizeof(cavity_rgb));
		} else {
			out->range[px] = scan->range[px];
			memcpy(out->rgb + px * 3, scan->rgb + px * 3,
			       3 * sizeof(float));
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

int
om_synth_frame(struct om_synth *synth, struct om_scan *out, int rect[4])
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	int cols = scan->cols;
	size_t npx = (size_t)cols * scan->rows, nq;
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
	ret = collect_quads(synth, &nq);
	if (ret < 0)
		return ret;
	for (size_t k = 0; k < nq; k++) {
		int c = (int)(synth->quads[k] & 0xffff);
		int r = (int)(synth->quads[k] >> 16);
		uint8_t f = warp->quad[(size_t)r * cols + c];
		struct vtx a, b, d, e;

		corner(synth, c, r, &a);
		corner(synth, c + 1, r, &b);
		corner(synth, c, r + 1, &d);
		corner(synth, c + 1, r + 1, &e);
		if (f & QUAD_TRI1)
			draw(out, &a, &e, &b, &touched);
		if (f & QUAD_TRI2)
			draw(out, &a, &d, &e, &touched);
	}
	fill_holes(synth, out, &touched);
	if (rect)
		changed_rect(&touched, rect);
	return 0;
}
