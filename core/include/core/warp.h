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
	bool measured;		/* landmarks hold all 59 points: use as given */
	double threshold_mm;	/* a vertex whose bound stays below it is fixed */
};

void om_warp_params_default(struct om_warp_params *params);

/* "image" / "cartesian" <-> enum; parse returns -EINVAL for anything else. */
const char *om_domain_name(enum om_domain domain);
int om_domain_parse(const char *name, enum om_domain *out);

struct om_warp;

/*
 * Precomputes the warp of `scan` with image landmarks `lm` (at least the 11
 * enrolled points, or all 59 with params->measured) and `model`. The warp
 * keeps its own copy of the scan. Errors (-EINVAL, -EDOM, -ENOMEM) name the
 * point or the reason: a reference point without range data, a degenerate
 * head frame, a singular RBF matrix.
 */
int om_warp_create(const struct om_scan *scan, const struct om_landmarks *lm,
		   const struct om_model *model,
		   const struct om_warp_params *params, struct om_warp **out,
		   const struct om_log *log);

void om_warp_destroy(struct om_warp *warp);

const struct om_scan *om_warp_scan(const struct om_warp *warp);
const struct om_warp_params *om_warp_params(const struct om_warp *warp);

/* Scales of the image domain: s_c = R0 * 2 pi / cols, s_r = pitch (mm). */
void om_warp_scales(const struct om_warp *warp, double *s_c, double *s_r);

/* Number of region vertices, their pixel indices (r * cols + c, ascending). */
size_t om_warp_region_size(const struct om_warp *warp);
const uint32_t *om_warp_region(const struct om_warp *warp);

/* Bytes of Psi read per frame. */
size_t om_warp_psi_bytes(const struct om_warp *warp);

/*
 * Source and target points for six weights, in domain coordinates.
 * Returns 0 or -EINVAL (bad weights, with a message).
 */
int om_warp_points(const struct om_warp *warp, const double w[OM_EXPR_COUNT],
		   double src[OM_LANDMARK_COUNT][3],
		   double dst[OM_LANDMARK_COUNT][3], const struct om_log *log);

/* Per-thread scratch and outputs of one frame. */
struct om_synth;

int om_synth_create(const struct om_warp *warp, struct om_synth **out);
void om_synth_destroy(struct om_synth *synth);

/*
 * Computes the displacement of every region vertex for weights w (checked
 * with om_weights_check). Returns 0, -EINVAL or -EDOM.
 */
int om_synth_run(struct om_synth *synth, const double w[OM_EXPR_COUNT],
		 const struct om_log *log);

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
 * the neutral scan; the opened mouth filled with a dark recessed cavity).
 * If rect is not NULL it receives the bounding box [c0, r0, c1, r1) of the
 * pixels that differ from the neutral scan (empty: c0 == c1).
 */
int om_synth_frame(struct om_synth *synth, struct om_scan *out, int rect[4]);

#endif
