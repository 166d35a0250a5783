/*
 * The expression warp (thesis 4.2, eq. 3-6) split into what depends only on
 * the subject (precomputed once: the LU factors of the RBF matrix and the
 * masked basis functions Psi at every vertex that can move) and what changes
 * per frame (six weights -> targets -> alpha -> Psi alpha).
 *
 * A struct om_warp is read-only after om_warp_create(): any number of threads
 * may synthesise from it at once, each with its own struct om_synth.
 */
#ifndef OM_WARP_H
#define OM_WARP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "core/kernel.h"
#include "core/landmarks.h"
#include "core/log.h"
#include "core/model.h"
#include "core/scan.h"

enum om_domain {
	OM_DOMAIN_IMAGE,	/* (c * s_c, r * s_r, rho): the thesis's */
	OM_DOMAIN_CARTESIAN,	/* (x, y, z): displacement linear in w */
};

struct om_warp_params {
	enum om_domain domain;
	double mu;		/* kernel exponent, default -1 */
	bool slit;		/* mouth discontinuity, default true */
	bool measured;		/* landmarks hold all the model's points:
				   use them as given */
	double threshold_mm;	/* a vertex whose bound stays below it is fixed;
				   <= 0: every pixel with data is in the region */
	double r_fixed;		/* > 0: every r_i is this (domain units), for
				   cross-checks; 0: the rule of
				   core/warp/rbf.c */
	bool half;		/* Psi in half precision (needs F16C, else
				   om_warp_create fails with -ENOTSUP): half
				   the bytes per frame and per avatar */
	bool coarse;		/* Psi only on a lattice of every fourth
				   column and row, and where the lattice
				   cannot stand in: the other region
				   vertices get the mean of their 2 or 4
				   neighbours 2 (even column and row) or 1
				   pixel away, when none is across the slit
				   or outside the region and the error of
				   that mean is bounded by
				   OM_WARP_COARSE_TOL_MM for all weights
				   (the image domain: its part linear in w;
				   measured figures in BENCHMARKS.md), else
				   they are computed exactly. Lattice nodes
				   equal the exact field bit for bit. 0.27
				   of Psi's bytes on the demo avatar. Full
				   warps only (ignored with pixels); default
				   false */
	double slit_fade;	/* 0: the thesis's mask, a point
				   across the slit is left out; f in (0, 0.5]:
				   its weight fades back to 1 over the fraction
				   f of the slit's length next to each corner,
				   so the surface has no crease along the rays
				   through points 43 and 44; default 0.5 */
	bool eyes;		/* the eyeballs of open eyes stay still
				   while the lids move over them
				   (core/warp/eyes.c; only when the
				   landmarks give lid points apart), and
				   closed eyes (lid points together) open
				   on a synthesised eyeball when the upper
				   lid rises (core/warp/eyeball.c; image
				   domain); default true */
	const uint32_t *pixels;	/* NULL: every pixel; else a subset warp:
				   the region is the bound's within these
				   pixel indices (r * cols + c, strictly
				   ascending, pixel_count of them; pixels
				   without data are skipped), and Psi is
				   built for them only. om_synth_run and
				   the displacements work as for a full warp;
				   om_synth_frame refuses (-EINVAL), its
				   raster needs the whole grid. Borrowed by
				   om_warp_create only: om_warp_params() of
				   the warp has pixels NULL, pixel_count kept */
	size_t pixel_count;
};

void om_warp_params_default(struct om_warp_params *params);

/* om_warp_params.coarse: the largest error bound an interpolated vertex may
 * have, mm of displacement (a fifth of the frame's 0.05 mm range quantum). */
#define OM_WARP_COARSE_TOL_MM 0.01

/* "image" / "cartesian" <-> enum; parse returns -EINVAL for anything else. */
const char *om_domain_name(enum om_domain domain);
int om_domain_parse(const char *name, enum om_domain *out);

struct om_warp;

/*
 * Precomputes the warp of `scan` with image landmarks `lm` (at least the 11
 * enrolled points, or all the model's with params->measured) and `model`.
 * The warp keeps its own copy of the scan. Errors (-EINVAL, -EDOM,
 * -ENOMEM) name the point or the reason: a reference point without range
 * data, a degenerate head frame, a singular RBF matrix.
 */
int om_warp_create(const struct om_scan *scan, const struct om_landmarks *lm,
		   const struct om_model *model,
		   const struct om_warp_params *params, struct om_warp **out,
		   const struct om_log *log);

/* True for a warp made with params->pixels (a subset warp). */
bool om_warp_is_subset(const struct om_warp *warp);

/* Frees a warp; NULL is a no-op. Every synth made from it must be gone. */
void om_warp_destroy(struct om_warp *warp);

const struct om_scan *om_warp_scan(const struct om_warp *warp);
const struct om_warp_params *om_warp_params(const struct om_warp *warp);

/* Scales of the image domain: s_c = R0 * 2 pi / cols, s_r = pitch (mm). */
void om_warp_scales(const struct om_warp *warp, double *s_c, double *s_r);

/* Number of region vertices, their pixel indices (r * cols + c, ascending). */
size_t om_warp_region_size(const struct om_warp *warp);
const uint32_t *om_warp_region(const struct om_warp *warp);

/* Its points n: the model's (om_model_points): the thesis's 59 and the
 * model's extra standard points. Arrays of points below have room for
 * OM_POINT_MAX, n of them are used. */
int om_warp_point_count(const struct om_warp *warp);

/* Bytes of Psi read per frame. */
size_t om_warp_psi_bytes(const struct om_warp *warp);

/*
 * Psi of every region vertex, for a viewer that evaluates Psi alpha itself
 * (the wire's COEFFS mode): out (region-size x n floats, n the point count,
 * vertex-major: element (v, i) at v * n + i), so that out[v] . alpha is
 * om_synth_displacement's vertex v. Returns 0, or -EINVAL for a warp made
 * with params.half (its Psi is rounded) or params.coarse (Psi holds only
 * some of its vertices).
 */
int om_warp_psi_rows(const struct om_warp *warp, float *out);

/* Bytes of the coarse lattice's vertex lists (0 without params.coarse):
 * memory a warp holds besides Psi, read once per frame too. */
size_t om_warp_lattice_bytes(const struct om_warp *warp);

/*
 * Source and target points for six weights, in domain coordinates.
 * Returns 0 or -EINVAL (bad weights, with a message).
 */
int om_warp_points(const struct om_warp *warp, const double w[OM_EXPR_COUNT],
		   double src[OM_POINT_MAX][3], double dst[OM_POINT_MAX][3],
		   const struct om_log *log);

/* The kernel width r_i of each point (domain units), for tests and tools. */
void om_warp_radii(const struct om_warp *warp, double r[OM_POINT_MAX]);

/* The (col, row) of each source point on the scan. */
void om_warp_source_pixels(const struct om_warp *warp,
			   double img[OM_POINT_MAX][2]);

/*
 * f(p) - p of eq. 4 for coefficients alpha (column-major n x 3, e.g. from
 * om_synth_alpha) at the point with scan position img (col, row) and domain
 * coordinates p; points across the slit from img are left out.
 */
void om_warp_eval(const struct om_warp *warp, const double *alpha,
		  const double img[2], const double p[3], double out[3]);

/*
 * The mouth slit's bounding box on the scan (columns and rows c0 r0 c1 r1)
 * into box; false, box untouched, when the warp has no slit
 * (params.slit off).
 */
bool om_warp_slit_box(const struct om_warp *warp, double box[4]);

/*
 * The colour om_synth_frame gives the gap a raised upper lip opens above
 * the neutral slit (core/warp/raster_holes.c), for callers that draw it
 * themselves (the glTF export's cavity sheet; where the lips parted over
 * the teeth the frame draws those instead, core/warp/teeth.c, and the
 * export stands its own teeth in front of the sheet, core/teeth.h). The
 * slit needs the warp's
 * slit (om_warp_slit_box true):
 * om_warp_slit_row: the neutral slit's row at scan column c (its end rows
 * beyond its ends); a pixel above it (a smaller row) shows the lip, one on
 * or below it the dark cavity.
 * om_warp_lip_rgb: the upper lip's linear colour at column c, sampled in
 * the neutral scan 1.5-3.5 mm above the slit; false when none has data
 * (the pixel stays the cavity's).
 * om_warp_lip_shade: the factor on that colour at row r above the slit, from
 * 1 - OM_WARP_LIP_SHADE on the slit rising linearly to 1 at
 * OM_WARP_LIP_SHADE_MM above it (the lip's underside, turned away).
 * Both, lip and cavity, lie OM_WARP_CAVITY_RECESS_MM behind the neutral
 * surface.
 */
#define OM_WARP_LIP_SHADE 0.35
#define OM_WARP_LIP_SHADE_MM 4.0
#define OM_WARP_CAVITY_RECESS_MM 6.0
double om_warp_slit_row(const struct om_warp *warp, double c);
bool om_warp_lip_rgb(const struct om_warp *warp, double c, float rgb[3]);
double om_warp_lip_shade(const struct om_warp *warp, double c, double r);

/*
 * True when the segment p-q (scan columns and rows) properly crosses the
 * mouth slit (false without one): the rule that keeps the warp's triangles
 * and kernels from spanning the mouth, for callers that build their own
 * grids over the scan (the glTF export's coarse grid).
 */
bool om_warp_across(const struct om_warp *warp, const double p[2],
		    const double q[2]);

/* Region vertex of pixel index r * cols + c, or -1 when it cannot move. */
long om_warp_region_index(const struct om_warp *warp, size_t pixel);

/* Per-thread scratch and outputs of one frame. */
struct om_synth;

/* A synth borrows `warp` (which must outlive it); one thread uses it at a
 * time. Returns 0 or -ENOMEM. */
int om_synth_create(const struct om_warp *warp, struct om_synth **out);
void om_synth_destroy(struct om_synth *synth);

/*
 * Computes the displacement of every region vertex for weights w (checked
 * with om_weights_check). Returns 0, -EINVAL or -EDOM.
 */
int om_synth_run(struct om_synth *synth, const double w[OM_EXPR_COUNT],
		 const struct om_log *log);

/* Selects the kernel; -ENOTSUP when the CPU lacks what it needs. */
int om_synth_set_kernel(struct om_synth *synth, enum om_kernel kernel);

/*
 * Only the per-frame solve of om_synth_run: targets and alpha, no Psi
 * alpha; om_synth_alpha then holds them, the displacements are left as they
 * were (and om_synth_frame refuses until the next om_synth_run). alpha is
 * the system's inverse (made at the first call) times the right-hand side:
 * om_synth_run's dgetrs within rounding, several times faster. Returns as
 * om_synth_run.
 */
int om_synth_solve(struct om_synth *synth, const double w[OM_EXPR_COUNT],
		   const struct om_log *log);

/* RBF coefficients of the last run: column-major n x 3, domain units. */
const double *om_synth_alpha(const struct om_synth *synth);

/*
 * Evaluates eq. 4 directly (no Psi, no region) at every grid pixel with data
 * for weights w: disp (rows * cols * 3, caller's) gets f(p) - p in domain
 * coordinates, 0 where there is no data. The naive way, for checks, the
 * --displacement output and the benchmark. Returns as om_synth_run.
 */
int om_synth_direct(struct om_synth *synth, const double w[OM_EXPR_COUNT],
		    float *disp, const struct om_log *log);

/* Displacements of the last run, region-size x 3, domain coordinates. */
const float *om_synth_displacement(const struct om_synth *synth);

/*
 * The same as 3-D displacements (mm) of each region vertex's surface point,
 * region-size x 3, whatever the domain. Valid after om_synth_run.
 */
const float *om_synth_displacement_xyz(struct om_synth *synth);

/*
 * Rasterises the warped grid of the last run into `out`, a scan of the same
 * size (range and colour overwritten; pixels outside the region copied from
 * the neutral scan; the opened mouth filled with the teeth where the lips
 * part off them, a dark recessed cavity between the rows of teeth where the
 * jaw opened, and the upper lip's colour where the upper lip rose beyond
 * the teeth: core/warp/teeth.c).
 * If rect is not NULL it receives a rectangle [c0, r0, c1, r1) outside which
 * every pixel equals the neutral scan: the bounding box of the pixels this
 * frame rewrote (empty, c0 == c1, when nothing moved). Returns 0, -EINVAL
 * (no run yet, `out` not the scan's size, or a subset warp: see
 * om_warp_params.pixels) or -ENOMEM.
 */
int om_synth_frame(struct om_synth *synth, struct om_scan *out, int rect[4]);

/* What the last om_synth_frame did with the region, for tests and tuning. */
struct om_synth_stats {
	size_t still;		/* vertices that moved less than the threshold */
	size_t resampled;	/* moved under two pixels: resampled in place */
	size_t rasterised;	/* moved further: drawn as triangles */
	size_t quads;		/* grid quads drawn */
	size_t cavity;		/* pixels filled as the mouth's cavity */
	size_t lip;		/* of the opened mouth, above the neutral
				   slit: the raised upper lip's colour */
	size_t teeth;		/* of the opened mouth: a tooth's colour */
	size_t uncovered;	/* pixels nothing covered outside the mouth,
				   left neutral */
	size_t near;		/* of `resampled`: moved over a quarter
				   pixel, colour resampled too */
	/* wall time (CLOCK_MONOTONIC) of the frame's phases, seconds: the
	 * neutral copies, the per-vertex pass (resampling), and the
	 * triangles with the hole filling */
	double copy_s, resample_s, triangles_s;
	/* and of the last om_synth_run's: Psi alpha, and a coarse warp's
	 * means (0 without params.coarse) */
	double psi_s, means_s;
};

void om_synth_stats(const struct om_synth *synth, struct om_synth_stats *out);

#endif
