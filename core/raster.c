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

/* Where each region vertex lands this frame, and whether it moved at all. */
static void
place_vertices(struct om_synth *synth)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	/* A vertex that moves less than the region threshold is drawn where
	 * it was, like the vertices outside the region, so that the frame is
	 * exactly the neutral scan wherever nothing visible happens. */
	double eps = warp->params.threshold_mm > 0 ? warp->params.threshold_mm
						   : 0.0;

	for (size_t v = 0; v < warp->region_n; v++) {
		size_t px = warp->region[v];
		const float *d = synth->disp + v * 3;
		double c = (double)(px % scan->cols), r = (double)(px / scan->cols);
		double rho = scan->range[px];
		float *t = synth->tgt + v * 3;

		synth->moving[v] = sqrt((double)d[0] * d[0] + (double)d[1] * d[1] +
					(double)d[2] * d[2]) > eps;
		if (!synth->moving[v])
			continue;
		if (warp->params.domain == OM_DOMAIN_IMAGE) {
			t[0] = (float)(c + d[0] / warp->s_c);
			t[1] = (float)(r + d[1] / warp->s_r);
			t[2] = (float)(rho + d[2]);
		} else {
			double x[3], tc, tr, trho;

			om_scan_point(scan, c, r, rho, x);
			for (int k = 0; k < 3; k++)
				x[k] += d[k];
			om_scan_cylinder(scan, x, &tc, &tr, &trho);
			tc += scan->cols * round((c - tc) / scan->cols);
			t[0] = (float)tc;
			t[1] = (float)tr;
			t[2] = (float)trho;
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

/* The quads (by top-left pixel) that have a moving corner, each once. */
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

		if (!synth->moving[v])
			continue;
		c = (int)(warp->region[v] % cols);
		r = (int)(warp->region[v] / cols);
		for (int dr = -1; dr <= 0; dr++)
			for (int dc = -1; dc <= 0; dc++) {
				int qr = r + dr, qc = (c + dc + cols) % cols;
				size_t q = (size_t)qr * cols + qc;

				if (qr < 0 || qr + 1 >= rows || !warp->quad[q] ||
				    synth->stamp[q] == synth->frame_no)
					continue;
				synth->stamp[q] = synth->frame_no;
				if (push_quad(synth, &n, (uint32_t)q) < 0)
					return -ENOMEM;
			}
	}
	*count = n;
	return 0;
}

/* Corner at pixel (col mod cols, r) whose unwrapped column is `col`. */
static void
corner(const struct om_synth *synth, int col, int r, struct vtx *out)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	int cols = scan->cols, c = col % cols;
	size_t px = (size_t)r * cols + c;
	int32_t v = warp->region_of[px];

	out->rgb = scan->rgb + px * 3;
	if (v >= 0 && synth->moving[v]) {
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

static double
edge(const struct vtx *a, const struct vtx *b, double c, double r)
{
	return (b->c - a->c) * (r - a->r) - (b->r - a->r) * (c - a->c);
}

/* Draws one triangle into out: a grid pixel inside it (edges included)
 * takes the interpolated range and colour when that is outermost. */
static void
draw(struct om_scan *out, const struct vtx *v0, const struct vtx *v1,
     const struct vtx *v2, struct box *touched)
{
	int cols = out->cols, rows = out->rows;
	double area = edge(v0, v1, v2->c, v2->r);
	double cmin = fmin(v0->c, fmin(v1->c, v2->c));
	double cmax = fmax(v0->c, fmax(v1->c, v2->c));
	double rmin = fmin(v0->r, fmin(v1->r, v2->r));
	double rmax = fmax(v0->r, fmax(v1->r, v2->r));
	const double tol = 1e-9;
	int c0, c1, r0, r1;

	if (fabs(area) < 1e-12 || cmax - cmin > MAX_TRI_SPAN ||
	    rmax - rmin > MAX_TRI_SPAN)
		return;
	c0 = (int)ceil(cmin - tol);
	c1 = (int)floor(cmax + tol);
	r0 = (int)fmax(ceil(rmin - tol), 0.0);
	r1 = (int)fmin(floor(rmax + tol), rows - 1.0);
	for (int r = r0; r <= r1; r++)
		for (int c = c0; c <= c1; c++) {
			double w0 = edge(v1, v2, c, r) / area;
			double w1 = edge(v2, v0, c, r) / area;
			double w2 = edge(v0, v1, c, r) / area;
			int cc = ((c % cols) + cols) % cols;
			size_t px = (size_t)r * cols + cc;
			float rho;

			if (w0 < -tol || w1 < -tol || w2 < -tol)
				continue;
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
		int c = (int)(px % scan->cols), r = (int)(px / scan->cols);

		if (!synth->moving[v] || out->range[px] > 0)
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

/* The bounding box of the pixels in `b` that differ from the neutral. */
static void
changed_rect(const struct om_scan *scan, const struct om_scan *out,
	     const struct box *b, int rect[4])
{
	struct box d = { scan->cols, scan->rows, -1, -1 };

	for (int r = b->r0; r <= b->r1; r++)
		for (int c = b->c0; c <= b->c1; c++) {
			size_t px = (size_t)r * scan->cols + c;

			if (out->range[px] != scan->range[px] ||
			    memcmp(out->rgb + px * 3, scan->rgb + px * 3,
				   3 * sizeof(float)) != 0)
				box_add(&d, c, r);
		}
	if (d.c0 > d.c1) {
		rect[0] = rect[1] = rect[2] = rect[3] = 0;
		return;
	}
	rect[0] = d.c0;
	rect[1] = d.r0;
	rect[2] = d.c1 + 1;
	rect[3] = d.r1 + 1;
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

	place_vertices(synth);
	ret = collect_quads(synth, &nq);
	if (ret < 0)
		return ret;
	/* A moving vertex's own pixel is redrawn from the triangles; every
	 * other pixel starts as the neutral surface, which a moving triangle
	 * replaces only where it lies outside it. */
	for (size_t v = 0; v < warp->region_n; v++)
		if (synth->moving[v])
			out->range[warp->region[v]] = 0.0f;
	for (size_t k = 0; k < nq; k++) {
		int c = (int)(synth->quads[k] % cols);
		int r = (int)(synth->quads[k] / cols);
		uint8_t f = warp->quad[synth->quads[k]];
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
		changed_rect(scan, out, &touched, rect);
	return 0;
}
