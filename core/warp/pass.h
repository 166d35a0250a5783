/*
 * Internals of the raster (om_synth_frame), shared by its passes: the
 * per-vertex pass (raster_place*.c), the first pass of triangles
 * (raster_first*.c), the ring (raster_ring*.c), the triangles themselves
 * (raster_tri.c) and the holes (raster_holes.c), each declared in its own
 * header; raster.c runs them. This one has what they share.
 * Private to core/warp/.
 */
#ifndef OM_WARP_PASS_H
#define OM_WARP_PASS_H

#include <stdbool.h>
#include <stdint.h>

#include "state.h"

/* A triangle larger than this (pixels) is a vertex gone astray, not skin. */
#define MAX_TRI_SPAN 256.0

#define TRI_TOL 1e-9	/* of a pixel, and of a barycentric weight */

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

static inline void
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

/* What place_vertices gathers while it goes: the moving vertices' rows
 * (region rows ascend, so the first and last bound them), their columns,
 * and the count of each tier. */
struct place_acc {
	size_t first, last, count[4];
	int cmin, cmax;
};

/* Widens pixel row r's bounds of far-moving columns to c0 .. c1. */
static inline void
lrow_add(struct om_synth *synth, int r, int c0, int c1)
{
	int32_t *b = synth->lrow + 2 * r;

	b[0] = c0 < b[0] ? c0 : b[0];
	b[1] = c1 > b[1] ? c1 : b[1];
}

/* The bookkeeping of place_note for a block of the SIMD paths: vertex v
 * at column c0i of row ri and the next ones, moving where `moved` has a
 * bit, in the tiers of the other masks (columns ascend). */
static inline void
place_count(struct om_synth *synth, struct place_acc *acc, size_t v, int c0i,
	    int ri, uint32_t moved, uint32_t small, uint32_t near,
	    uint32_t large)
{
	int lo = __builtin_ctz(moved), hi = 31 - __builtin_clz(moved);

	acc->first = acc->first == SIZE_MAX ? v + lo : acc->first;
	acc->last = v + hi;
	acc->cmin = c0i + lo < acc->cmin ? c0i + lo : acc->cmin;
	acc->cmax = c0i + hi > acc->cmax ? c0i + hi : acc->cmax;
	acc->count[MOVE_SMALL] += __builtin_popcount(small);
	acc->count[MOVE_NEAR] += __builtin_popcount(near);
	for (uint32_t m = large; m; m &= m - 1)
		synth->large[acc->count[MOVE_LARGE]++] =
			(uint32_t)(v + __builtin_ctz(m));
	if (large)
		lrow_add(synth, ri, c0i + __builtin_ctz(large),
			 c0i + 31 - __builtin_clz(large));
}

/* How many vertices from v (< end) make a block of the SIMD paths, at
 * most `width`: consecutive pixels of one row, at columns 2 .. cols - 3
 * and not in the first or last row. 0 when v itself is not in those. */
static inline int
place_block(const struct om_warp *warp, size_t v, size_t end, int width)
{
	const int cols = warp->scan->cols, rows = warp->scan->rows;
	size_t px0 = warp->region[v];
	int c = warp->region_cr[v * 2], r = warp->region_cr[v * 2 + 1];
	int k = 1;

	if (c < 2 || c > cols - 3 || r < 1 || r + 1 >= rows)
		return 0;
	/* region ascends: a full block is one difference */
	if (v + width <= end && warp->region[v + width - 1] - px0 ==
					(size_t)width - 1 &&
	    c + width - 1 <= cols - 3)
		return width;
	while (k < width && v + k < end && warp->region[v + k] == px0 + k &&
	       c + k <= cols - 3)
		k++;
	return k;
}

/* Whether quad (qc, qr) has a far-moving corner: the first pass draws it (when
 * it has a usable triangle). The right corners of quad cols - 1 are in column
 * 0: wrapped here, where om__raster_first_avx2 reads om__raster_mark_first's
 * copy of column 0 instead, so comparing the two checks the copy. */
static inline bool
quad_first(const struct om_synth *synth, int qc, int qr)
{
	const uint8_t *t = synth->tier + (size_t)qr * synth->tier_stride;
	const uint8_t *u = t + synth->tier_stride;
	int qc1 = qc + 1 == synth->warp->scan->cols ? 0 : qc + 1;

	return (t[qc] == MOVE_LARGE) | (t[qc1] == MOVE_LARGE) |
	       (u[qc] == MOVE_LARGE) | (u[qc1] == MOVE_LARGE);
}

/* The scan as the passes that take one read it: its geometry and range,
 * the synth's colour (state.h). */
static inline struct om_scan
colour_view(const struct om_synth *synth)
{
	struct om_scan view = *synth->warp->scan;

	view.rgb = (float *)synth->rgb;
	return view;
}

/* Corner at pixel (col mod cols, r) whose unwrapped column is `col`;
 * inv: 1 / s_c, 1 / s_r (a multiply, not a division, per corner). */
static inline void
corner(const struct om_synth *synth, const double inv[2], int col, int r,
       struct vtx *out)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	/* col < 2 cols: no division, which costs more than the rest here */
	int cols = scan->cols, c = col >= cols ? col - cols : col;
	size_t px = (size_t)r * cols + c;
	bool moved = synth->tier[(size_t)r * synth->tier_stride + c] != MOVE_NONE;
	int32_t v = moved ? warp->region_of[px] : -1;

	out->rgb = synth->rgb + px * 3;
	if (moved && warp->params.domain == OM_DOMAIN_IMAGE) {
		const float *d = synth->disp + (size_t)v * 3;

		out->c = col + d[0] * inv[0];
		out->r = r + d[1] * inv[1];
		out->rho = scan->range[px] + d[2];
	} else if (moved) {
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

/* Where corner (col, r) is in each plane of land. */
static inline size_t
land_index(const struct om_synth *synth, int col, int r)
{
	return (size_t)(synth->land_at[2 * r] + (col - synth->land_at[2 * r + 1]));
}

/* The corner at unwrapped column col, row r, from land. */
static inline void
land_vtx(const struct om_synth *synth, int col, int r, struct vtx *v)
{
	const struct om_scan *scan = synth->warp->scan;
	size_t i = land_index(synth, col, r);
	int cols = scan->cols, c = col >= cols ? col - cols : col;

	v->c = synth->land[i];
	v->r = synth->land[synth->land_cap + i];
	v->rho = synth->land[2 * synth->land_cap + i];
	v->rgb = synth->rgb + ((size_t)r * cols + c) * 3;
}

#endif
