/*
 * The warp's kernels: a portable reference and, for x86-64, AVX2, F16C and
 * AVX-512 variants, each instruction set in its own files built as its own
 * static library with its own flags (core/warp/meson.build). ops.c holds
 * the one table that picks them at run time (om_synth_set_kernel), as
 * PipeWire's spa/plugins/audioconvert fmt-ops does. This header has the
 * kernels' types; the lookup is ops.h, the variants are declared beside
 * their references (psi.h, raster_place.h, raster_first.h, raster_ring.h).
 * Private to core/warp/.
 */
#ifndef OM_WARP_KERNELS_H
#define OM_WARP_KERNELS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "core/warp.h"
#include "folds_strain.h"

/* om_synth_solve's non-linear rest of n points (points_rest.h): res
 * (n x 2) of pts for weights w; c0 = s_c cols / (2 pi). Declared here,
 * not there, so that state.h's readers do not include the rest's module. */
typedef void (*om__rest_fn)(const double *pts, int n, const double *w,
			    double c0, double *res);

struct om_synth;
struct om_scan;
struct box;
struct place_acc;

/* disp (Psi's vertex k at PSI_TO(to, k), 3 floats each) = Psi alpha,
 * Psi in panels of n points (state.h), alpha n x 3 row by row. */
typedef void (*om__psi_fn)(const float *psi, size_t panels, int n,
			   const float *alpha, const uint32_t *to,
			   float *disp);
/* The same with Psi in binary16, alpha already divided by its scale. */
typedef void (*om__psi_half_fn)(const uint16_t *psi, size_t panels, int n,
				const float *alpha, const uint32_t *to,
				float *disp);
/* dst = binary16 of src * scale, n a multiple of 16, both 32-byte
 * aligned. */
typedef void (*om__psi_convert_fn)(const float *src, uint16_t *dst,
				   size_t n, float scale);
/* The raster's per-vertex pass over region vertices v .. end - 1 (raster.c
 * calls it band by band). */
typedef void (*om__place_fn)(struct om_synth *synth, struct om_scan *out,
			     size_t v, size_t end, float eps, float inv_c,
			     float inv_r, struct place_acc *acc);
/* The first pass's corners of row r from column a, w of them, into row's
 * three planes; returns how many it did, the rest go through corner(). */
typedef int (*om__land_row_fn)(const struct om_synth *synth,
			       const double inv[2], int a, int r, int w,
			       double *row);
/* The first pass's quads; returns how many it drew. */
typedef size_t (*om__first_fn)(const struct om_synth *synth,
			       struct om_scan *out, struct box *touched);
/* The far-moving vertices' pixels still uncovered, at synth->open. */
typedef int (*om__open_fn)(struct om_synth *synth, const struct om_scan *out,
			   size_t *n);
typedef void (*om__solve_fn)(const float *blk, int n, const double *w,
			     const double *res, double *x);

/* What one synth runs; every pointer is set except psi_convert (NULL: no
 * half-precision Psi on this CPU) and land_row (NULL: corner() for all). */
struct om__warp_ops {
	om__psi_fn psi;
	om__psi_half_fn psi_half;
	om__psi_convert_fn psi_convert;
	om__place_fn place;
	om__land_row_fn land_row;
	om__first_fn first;
	om__open_fn open;
	om__strain_fn strain;	/* the folds' strain (folds_strain.h) */
	om__solve_fn solve;	/* om_synth_solve's product (solve.h) */
	om__rest_fn rest;	/* and its non-linear rest (points_rest.h) */
	bool simd;		/* the raster's plain-C shortcuts that go with
				   the SIMD kernels (raster_ring.c) */
};

#endif
