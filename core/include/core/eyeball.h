/*
 * A closed eye's synthesised eyeball (core/warp/eyeball.c) for a viewer
 * that draws it itself: the mesh modes (MESH, COEFFS) of the wire carry
 * each closed eye's om_eye in MeshInit, and per frame its lifts (the
 * upper lid's rise over the lower one and the lash line's moves), so a
 * client shades the same eye FRAME paints (proto/omote.proto, MeshEye).
 * FRAME's own paint uses these functions, so the two cannot drift apart.
 *
 * Coordinates are the image domain's millimetres on the cylinder grid:
 * pixel (c, r) is (c * s_c, r * s_r), rows growing downwards.
 */
#ifndef OM_EYEBALL_H
#define OM_EYEBALL_H

#include <stdbool.h>
#include <stddef.h>

#include "core/warp.h"

/* Lifts per eye: the rise, then the lash line's moves at t = k / 6,
 * k = 1 .. 5 along it. */
#define OM_EYE_SAMPLES 5
#define OM_EYE_LIFTS (1 + OM_EYE_SAMPLES)
/* The rise (mm) that opens a closed eye to the model's neutral gap, and
 * the smallest rise that shows anything. */
#define OM_EYE_OPEN_RAMP_MM 2.0
#define OM_EYE_OPEN_MIN_MM 0.05

struct om_eye {
	int side;		/* 0: the avatar's right, 1: its left */
	double a[2];		/* inner corner, mm */
	double u[2];		/* unit from the inner to the outer corner */
	double up[2];		/* unit towards the brow, across u */
	double len;		/* corner distance, mm */
	double kc;		/* the lid line's offset kc t (1 - t), mm, up */
	double a0;		/* the model's neutral lid gap, mm */
	double tc;		/* the iris's centre along the line (t) */
	double iris_r;		/* mm */
	double s_c, s_r;	/* the grid's mm per column and row */
	int upper, lower;	/* the model's lid points that drive it */
	float iris_rgb[3];	/* linear */
};

/* The warp's closed eyes that open on an eyeball (0 .. 2 of them, in
 * side order) into eyes; 0 without params.eyes or in the cartesian
 * domain (FRAME paints none there). */
int om_warp_closed_eyes(const struct om_warp *warp, struct om_eye eyes[2]);

/*
 * Rows (OM_EYE_LIFTS x n floats, n the point count) from which a viewer
 * holding the RBF coefficients alpha (n x 3, alpha[i * 3 + k], the wire's
 * Coeffs order) gets the eye's lifts:
 *   lift_j = sum_i rows[j * n + i] * (up_0 alpha[3 i] + up_1 alpha[3 i + 1])
 * Row 0 is Psi at the upper lid point minus Psi at the lower one (the RBF
 * interpolates its points, so that is the rise of their targets), rows
 * 1 .. 5 Psi at the lash line's samples. Returns 0, or -EINVAL when the
 * scan has no range at a sample.
 */
int om_eye_lift_rows(const struct om_warp *warp, const struct om_eye *e,
		     float *rows);

/* The eye's lifts (mm) of synth's last run (what FRAME paints with);
 * false when the scan has no range at a sample. */
bool om_synth_eye_lifts(const struct om_synth *synth, const struct om_eye *e,
			double lift[OM_EYE_LIFTS]);

/*
 * The eye over the skin colour rgb (linear, changed in place) at (x, y)
 * (mm) for lifts `lift`, antialiased over aa mm: the lashes above the
 * opened lid, the eyeball in the opening. Returns the eyeball's coverage
 * (0 .. 1; the surface there lies behind the lid: FRAME recesses its
 * range by 0.6 mm times it), or -1 for a lash pixel, or 0 where nothing
 * changed.
 */
double om_eye_shade(const struct om_eye *e, const double lift[OM_EYE_LIFTS],
		    double x, double y, double aa, float rgb[3]);

/* The opening (mm) a rise gives: 0 below OM_EYE_OPEN_MIN_MM, else
 * rise + a0 * min(1, rise / OM_EYE_OPEN_RAMP_MM). */
double om_eye_open(const struct om_eye *e, double rise);

#endif
