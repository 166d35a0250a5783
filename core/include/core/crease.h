#ifndef OM_CREASE_H
#define OM_CREASE_H

#include "core/warp.h"

/*
 * The crease under a lowered brow (core/warp/folds_brow.c, drawn in FRAME
 * by om_folds_apply) as the mesh modes need it (sent once in
 * MeshInit.crease): over each eye of `warp` (an image-domain warp, any
 * subset: only its neutral scan and eyes are read) the samples
 * folds_brow.c draws from, each with its neutral lid point, crease and
 * brow edge (scan pixels: column, row), from the inner corner outwards;
 * and that file's figures. Per frame a sample's strength is
 *   s = smooth01((fall - fall_onset_mm) / (fall_full_mm - fall_onset_mm))
 * (smooth01(x) = x^2 (3 - 2x) on [0, 1]), fall = -(the displacement at the
 * brow point, mm) . up, where the lid-brow gap shrinks, else 0; the two end
 * samples' 0. The crease and the brow edge move with the skin; at an output
 * pixel of the column where the moved crease lies at row `row` and its
 * moved brow edge at `brow` (linear between samples), with cs the cosine of
 * the crease's slope, v = (r - row) s_r cs and gap = (row - brow) s_r cs
 * (mm), the colour is scaled by
 *   1 - s (crease_dark L + sh (1 - L)),  L = exp(-v^2 / line_mm^2),
 *   sh = shadow_dark exp(-v / shadow_mm) (v > 0),
 *        brow_shade (-v) / gap (0 <= -v < gap), else 0.
 * Returns the number of eyes (0: none, as for the cartesian domain).
 */
#define OM_CREASE_SAMPLES 17

struct om_crease_eye {
	int side;			/* 0: the avatar's right eye, 1: left */
	double up[2];			/* unit towards the brow, mm */
	int n;				/* samples (2 .. OM_CREASE_SAMPLES) */
	double lid[OM_CREASE_SAMPLES][2], crease[OM_CREASE_SAMPLES][2];
	double brow[OM_CREASE_SAMPLES][2];
};

struct om_crease {
	int n_eyes;
	struct om_crease_eye eye[2];
	double s_c, s_r;		/* mm per column (at R0) and row */
	double fall_onset_mm, fall_full_mm, line_mm, shadow_mm;
	double crease_dark, shadow_dark, brow_shade;
};

int om_folds_crease_lines(const struct om_warp *warp, struct om_crease *out);

#endif
