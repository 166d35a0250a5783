/*
 * Internals shared by the files of core/warp/: the precomputed warp (warp.c
 * and the sections it calls: slit.c, points.c, rbf.c, lattice.c, grid.c),
 * the per-thread synth state (synth.c, raster*.c) and the grid mesh
 * (mesh.c). Not a public header: nothing outside core/warp/ includes it.
 */
#ifndef OM_WARP_STATE_H
#define OM_WARP_STATE_H

#include <lapacke.h>
#include <stdbool.h>
#include <stdint.h>
#include <time.h>

#include "core/warp.h"
#include "kernels.h"
#include "psi.h"

#define WARP_MAX OM_POINT_MAX	/* room for points; a warp has n of them */
#define WARP_PANEL PSI_PANEL
#define WARP_BATCH 256		/* pixels per dgemm of the region bound */
#define SLIT_VERTS 6		/* 43, four lip midpoints, 44 */
#define WARP_NEAR_PX 2		/* backward resampling's reach, pixels */

/*
 * Flags of grid quad (c, r)-(c+1, r)-(c, r+1)-(c+1, r+1), indexed by its
 * top-left pixel; c + 1 wraps around the cylinder. With corners a = (c, r),
 * b = (c+1, r), d = (c, r+1), e = (c+1, r+1), triangle 1 is (a, e, b) and
 * triangle 2 is (a, d, e), both counter-clockwise seen from outside. A
 * triangle is usable when its three corners have data and none of its
 * edges properly crosses the mouth slit.
 */
enum {
	QUAD_TRI1 = 1,
	QUAD_TRI2 = 2,
};

/* How a coarse warp gets a region vertex's displacement (lattice.c): level 1
 * (even column and row, off the nodes at every fourth) from nodes 2 pixels
 * away, level 0 (the rest) from level-1 vertices or nodes 1 pixel away. */
enum {
	LAT_EXACT,	/* from Psi */
	LAT_ROW,	/* off the next level's columns: mean of the left and
			   right neighbours */
	LAT_COL,	/* off its rows: of the ones above and below */
	LAT_CELL,	/* off both: of the four diagonal neighbours */
};

/* An open eye's opening (eyes.c): corner line from a (inner corner, mm in
 * the image domain) along unit u for len mm; the upper and lower lids'
 * arcs are offsets ku t (1 - t) and kl t (1 - t) across it. */
struct om_warp_eye {
	bool open;
	double a[2], u[2], len, ku, kl;
	float sclera[3];	/* the opening's brightest colour, linear */
	/* A closed eye (eyeball.c): its lid line's offset kc t (1 - t) from
	 * the corners' line (mm, up positive), the iris's radius and the
	 * model's neutral opening there (its lid points' distance, mm); tc
	 * the iris's place along the line (eyeball.c). */
	bool closed;
	double kc, iris_r, a0, tc;
};

/* A scan column's neutral slit row s and the upper lip's linear colour
 * above it (ok false: no data, the opened mouth's cavity there). */
struct om_warp_lip {
	double s;
	float rgb[3];
	bool ok;
};

struct om_warp {
	struct om_scan *scan;		/* own copy of the neutral scan */
	struct om_warp_params params;
	bool subset;			/* made with params.pixels */
	double s_c, s_r;		/* image-domain scales, mm per pixel */
	double r0;			/* mean range of N, M_r, M_l, mm */
	int n;				/* points: the model's (om_model_points) */

	double src[WARP_MAX][3];		/* source points, domain coordinates */
	double src_xyz[WARP_MAX][3];	/* the same as 3-D points, mm */
	double src_img[WARP_MAX][2];	/* (col, row) on the scan */
	double vec[OM_EXPR_COUNT][WARP_MAX][3];	/* 3-D move per unit weight */
	double radius[WARP_MAX];		/* r_i, domain units */
	bool across[WARP_MAX][WARP_MAX];	/* pair separated by the slit */

	bool slit_on;
	double slit[SLIT_VERTS][2];	/* polyline, (col, row) */
	double slit_box[4];		/* its bounding box c0 r0 c1 r1 */
	double slit_at[SLIT_VERTS];	/* arc length to each vertex / total */
	int8_t slit_side[WARP_MAX][SLIT_VERTS - 1]; /* om__slit_sides of src_img */
	double mask[WARP_MAX][WARP_MAX];	/* weight of pair i, j (1: not across) */
	struct om_warp_eye eyes[2];	/* right, left: open ones (eyes.c) */
	/* slit_on: per scan column, the neutral slit's row and the upper
	 * lip's colour there (raster_holes.c, once per warp), else NULL */
	struct om_warp_lip *lip;

	double lu[WARP_MAX * WARP_MAX];	/* dgetrf factors, column-major,
					   n x n, leading dimension n */
	lapack_int ipiv[WARP_MAX];

	size_t region_n, panels;	/* panels = ceil(region_n / 16) */
	uint32_t *region;		/* region vertex -> pixel, ascending */
	int32_t *region_of;		/* pixel -> region vertex, or -1 */
	uint16_t *region_cr;		/* region_n x 2: column, row */
	/* Psi in panels: element (vertex v, point i) at
	 * psi[((v / 16) * n + i) * 16 + v % 16]; rows past region_n 0 */
	float *psi;			/* NULL when params.half */
	uint16_t *psi_h;		/* params.half: Psi * psi_scale, binary16 */
	float psi_scale;
	uint8_t *quad;			/* rows * cols QUAD_* flags */
	float *grad;			/* region_n x 2: d range / d col, / d row
					   (mm per pixel; not across the slit) */
	/* params.coarse (else NULL, Psi in region order): the LAT_EXACT
	 * region vertices, those Psi holds, in its order, padded to whole
	 * panels with region_n (a spare slot of om_synth.disp); and the
	 * others as runs (struct lat_run), level 1 then level 0 */
	uint32_t *exact;
	size_t exact_n;
	struct lat_run *runs;
	size_t runs_n;
	uint8_t *interior;		/* region_n: its neighbours up to
					   WARP_NEAR_PX away have data, none
					   across the slit */
};

/*
 * n interpolated vertices v0, v0 + step, ..., each the mean of the m (2 or
 * 4) vertices at region offsets off[0 .. m) from it: the far field's rows
 * of one kind need a few of these, where a list naming every vertex's
 * neighbours took 12 or 20 bytes a vertex to read each frame.
 */
struct lat_run {
	uint32_t v0;
	uint16_t n;
	uint8_t m, step;
	int32_t off[4];
};

/* Monotonic clock, seconds, for the phase split in om_synth_stats: the
 * vDSO makes it a few tens of nanoseconds, negligible against a frame. */
static inline double
now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* How a region vertex moves in one frame (om_synth.moving). */
enum {
	MOVE_NONE,	/* under the threshold: drawn where it was */
	MOVE_SMALL,	/* under a quarter pixel: first-order range */
	MOVE_NEAR,	/* under a pixel, smooth field: resampled backwards */
	MOVE_LARGE,	/* rasterised as triangles */
};

struct om_synth {
	const struct om_warp *warp;
	struct om__warp_ops ops;	/* om_synth_set_kernel's choice */
	bool ran;			/* a run om_synth_frame can draw: false
					   for a subset warp (raster.c) */
	bool xyz_valid;
	/* om_synth_solve's, made at its first call: the system's inverse
	 * and the exact alphas of the expressions' linear parts in one
	 * block (solve.h), and what the image domain's non-linear rest
	 * reads at each point (om__points_solve_src), in one allocation
	 * (solve_pts, solve inside it); and what it needs of the warp,
	 * here beside ops, in the lines it reads anyway: at a server's
	 * hundreds of avatars the warp and its scan are out of the caches,
	 * each a wait for memory before the solve could start */
	bool solve_image;		/* the image domain: a rest to add */
	int solve_n;			/* warp->n */
	double solve_c0;		/* om__points_solve_c0 */
	float *solve;
	double *solve_pts;
	double q[WARP_MAX][3];		/* targets of the last run, domain */
	double alpha[WARP_MAX * 3];	/* column-major n x 3 */
	/* alpha[i][d] at i * 3 + d, om_synth_run's only (om_synth_solve
	 * leaves it) */
	float alpha_f[WARP_MAX * 3];
	float *disp;			/* region_n (padded to 16) x 3 */
	/* The colour the raster moves: the neutral scan's, or for the one
	 * frame om_folds_apply draws, its copy shaded by the folds (the
	 * skin's shade travels with its colour). */
	const float *rgb;
	float *xyz;			/* region_n x 3 */

	/* rasteriser scratch */
	float *tgt;			/* region_n x 3: col, row, range of a
					   moved vertex (cartesian domain) */
	/* MOVE_* of every pixel this frame (MOVE_NONE outside the region),
	 * rows tier_stride apart: cols, then a copy of column 0 (a quad's
	 * right corners need no wrap test) and room for 4-byte reads. Per
	 * pixel, not per region vertex, so that the quads of the far-moving
	 * vertices are found from two rows of bytes. */
	uint8_t *tier;
	size_t tier_stride;
	int32_t *lrow;			/* per pixel row: first and last column
					   of a MOVE_LARGE vertex */
	uint32_t *large;		/* the MOVE_LARGE vertices of the frame */
	size_t n_large;
	uint32_t *stamp;		/* rows * cols: ring quad listed in
					   frame # */
	uint32_t frame_no;
	struct om_synth_stats stats;	/* of the last frame */
	uint32_t *quads;		/* the ring pass's quads */
	size_t quads_cap;
	uint32_t *open;			/* far-moving vertices' pixels no
					   triangle covers yet */
	size_t open_cap;
	/* The first pass's quads, drawn row by row: quad row r's columns
	 * span[2r] .. span[2r + 1] (empty when first > last) hold them, and
	 * their corners, each computed once (a vertex is a corner of four
	 * quads), sit in land: three planes of land_cap (column, row,
	 * range), corner row r's from index land_at[2r] on, starting at
	 * unwrapped column land_at[2r + 1]. */
	int32_t *span, *land_at;
	int span_r0, span_r1;
	double *land;
	size_t land_cap, land_n;	/* room, and corners this frame */
};

#endif
