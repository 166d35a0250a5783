/*
 * The folds under a lowered brow (folds_brow.c), for folds.c: over each
 * eye the warp knows (open or closed), the upper lid's crease where the
 * skin between the lid and the scan's own brow is pushed together, and the
 * brow's shadow above it. Private to core/warp/.
 */
#ifndef OM_WARP_FOLDS_BROW_H
#define OM_WARP_FOLDS_BROW_H

#include <stdbool.h>

#include "state.h"

/* Samples along each eye's lid, from near the inner corner to the outer. */
#define OM__BROW_SAMPLES 17

struct om__brow_eye {
	bool on;			/* the eye has a lid and a brow above it */
	double up[2];			/* unit towards the brow, mm */
	int n;				/* samples found (the rest off) */
	/* per sample: the neutral lid's point (its margin, a little up),
	 * the crease's and the brow's lower edge (pixels, column and row),
	 * and whether the sample has both */
	double lid[OM__BROW_SAMPLES][2], crease[OM__BROW_SAMPLES][2];
	double brow[OM__BROW_SAMPLES][2];
	bool ok[OM__BROW_SAMPLES];
	/* per frame: how much the gap lid-brow closed (0 .. 1 of full
	 * strength) and the crease's and brow's moved places (pixels) */
	double s[OM__BROW_SAMPLES], at[OM__BROW_SAMPLES][2];
	double bat[OM__BROW_SAMPLES][2];
};

struct om__brow {
	struct om__brow_eye eye[2];
};

/* Finds each eye's lid and brow on the warp's neutral scan (image
 * domain only: the cartesian warp gets none). */
void om__brow_build(const struct om_warp *warp, struct om__brow *b);
/* This frame's strength at each sample (the brow's fall towards the lid,
 * while the gap between them closes) from the displacement disp (per
 * region vertex); returns true when some sample shades. */
bool om__brow_frame(const struct om_warp *warp, const float *disp,
		    struct om__brow *b);
/* Darkens out's skin along each crease and under each brow; grows box
 * (c0, r0, c1, r1, inclusive) over the pixels it changed. */
void om__brow_apply(const struct om_warp *warp, const struct om__brow *b,
		    struct om_scan *out, int box[4]);
/* The brow factor (1: none) at output pixel (c, r) in the last frame. */
float om__brow_shade_at(const struct om_warp *warp, const struct om__brow *b,
			double c, double r);

#endif
