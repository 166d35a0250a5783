/*
 * om_synth_frame: the warped range + colour image on the scan's own cylinder
 * grid. The displaced grid is forward-rasterised as triangles (outermost
 * surface wins, colours travel with their pixels, thesis 4.2.3); only the
 * triangles of vertices that moved this frame are drawn, the rest is the
 * neutral scan. The opened mouth gets a dark, recessed cavity. This file runs
 * the passes (pass.h), each variant chosen from ops.c's table.
 */
#include "config.h"

#include <errno.h>
#include <stdint.h>
#include <string.h>

#include "pass.h"
#include "raster_first.h"
#include "raster_holes.h"
#include "eyes.h"
#include "eyeball.h"
#include "raster_place.h"
#include "raster_ring.h"

/* First region vertex at pixel >= px, searched in [lo, region_n). */
static size_t
region_lower(const struct om_warp *warp, size_t lo, size_t px)
{
	size_t hi = warp->region_n;

	while (lo < hi) {
		size_t mid = lo + (hi - lo) / 2;

		if (warp->region[mid] < px)
			lo = mid + 1;
		else
			hi = mid;
	}
	return lo;
}

/* Rows per band of the fused copy-and-place pass: the band's output and
 * the scan rows its resampling reads (two more above and below) stay in
 * L2, where the scalar MOVE_NEAR path otherwise waits on L3. */
#define BAND_ROWS 8

/*
 * Every pixel gets the neutral scan, then every region vertex its tier
 * and, for the resampled tiers, its new range and colour. Done band by
 * band: copying a band and placing its vertices right away touches each
 * output pixel while it is in cache.
 */
static void
place_vertices(struct om_synth *synth, struct om_scan *out,
	       struct box *touched)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	float eps = warp->params.threshold_mm > 0 ?
			    (float)warp->params.threshold_mm : 0.0f;
	float inv_c = (float)(1.0 / warp->s_c), inv_r = (float)(1.0 / warp->s_r);
	struct place_acc acc = { SIZE_MAX, 0, { 0 }, scan->cols, -1 };
	/* the SIMD passes know the image domain only */
	om__place_fn place = warp->params.domain == OM_DOMAIN_IMAGE ?
				     synth->ops.place :
				     om__raster_place_portable;
	size_t cols = (size_t)scan->cols, v = 0;
	double copy = 0;

	for (int r = 0; r < scan->rows; r++) {
		synth->lrow[2 * r] = scan->cols;
		synth->lrow[2 * r + 1] = -1;
	}
	for (int r0 = 0; r0 < scan->rows; r0 += BAND_ROWS) {
		int r1 = r0 + BAND_ROWS < scan->rows ? r0 + BAND_ROWS : scan->rows;
		size_t p0 = r0 * cols, n = (r1 - r0) * cols;
		size_t end = region_lower(warp, v, p0 + n);
		double t = now_s();

		memcpy(out->range + p0, scan->range + p0, n * sizeof(float));
		memcpy(out->rgb + p0 * 3, synth->rgb + p0 * 3,
		       n * 3 * sizeof(float));
		copy += now_s() - t;
		place(synth, out, v, end, eps, inv_c, inv_r, &acc);
		v = end;
	}
	synth->stats.copy_s = copy;
	synth->n_large = acc.count[MOVE_LARGE];
	synth->stats.still = warp->region_n - acc.count[MOVE_SMALL] -
			     acc.count[MOVE_NEAR] - acc.count[MOVE_LARGE];
	synth->stats.resampled = acc.count[MOVE_SMALL] + acc.count[MOVE_NEAR];
	synth->stats.near = acc.count[MOVE_NEAR];
	synth->stats.rasterised = acc.count[MOVE_LARGE];
	if (acc.first != SIZE_MAX) {
		box_add(touched, acc.cmin, warp->region_cr[acc.first * 2 + 1]);
		box_add(touched, acc.cmax, warp->region_cr[acc.last * 2 + 1]);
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
	size_t nq, n1, n_open;
	struct box touched = { cols, scan->rows, -1, -1 };
	double t0, t2;
	int ret;

	if (!synth->ran || out->cols != cols || out->rows != scan->rows)
		return -EINVAL;
	t0 = now_s();
	out->pitch = scan->pitch;
	out->top_y = scan->top_y;

	/* A far-moving vertex's own pixel is redrawn from the triangles;
	 * every other pixel starts as the neutral surface (or its first-order
	 * update), which a moving triangle replaces only where it lies
	 * outside it. */
	place_vertices(synth, out, &touched);
	t2 = now_s();
	/* the quads of the far-moving vertices, row by row (with AVX2 four
	 * at a time, with AVX-512 eight), then the ring their uncovered
	 * pixels need */
	om__raster_mark_first(synth);
	ret = om__raster_land_build(synth);
	if (ret < 0)
		return ret;
	n1 = synth->ops.first(synth, out, &touched);
	nq = 0;
	ret = synth->ops.open(synth, out, &n_open);
	if (ret == 0)
		ret = om__raster_ring_collect(synth, n_open, &nq);
	if (ret < 0)
		return ret;
	om__raster_ring_draw(synth, out, 0, nq, &touched);
	synth->stats.quads = n1 + nq;
	synth->stats.cavity = synth->stats.lip = synth->stats.teeth = 0;
	synth->stats.uncovered = 0;
	/* the pixels the ring left open: of those open before it, since a
	 * triangle only ever raises a pixel's range */
	n_open = om__raster_still_open(synth, out, n_open);
	om__raster_fill_holes(synth, out, n_open, &touched);
	om__eyes_reveal(synth, out, &touched);
	om__eyeball_paint(synth, out, &touched);
	if (rect)
		changed_rect(&touched, rect);
	synth->stats.resample_s = t2 - t0 - synth->stats.copy_s;
	synth->stats.triangles_s = now_s() - t2;
	return 0;
}

void
om_synth_stats(const struct om_synth *synth, struct om_synth_stats *out)
{
	*out = synth->stats;
}
