/*
 * Folds and wrinkles (the thesis's future work, 6.2): the colour of a
 * warped frame darkened where this scan's own warp compresses the skin and
 * lightened a little where it stretches. The shading is a property of the
 * skin: it comes from the strain of the displacement field on the neutral
 * surface and moves with the skin into the frame.
 *
 * A struct om_folds is one thread's scratch for one full-grid warp: its
 * om_folds_apply draws a synth's frame in place of om_synth_frame. Nothing
 * here changes a frame unless om_folds_apply is called: frames without
 * folds are the same bytes.
 */
#ifndef OM_FOLDS_H
#define OM_FOLDS_H

#include "core/kernel.h"
#include "core/scan.h"
#include "core/warp.h"

struct om_folds_params {
	/* Compression c = 1 - (the smaller principal stretch of the skin):
	 * below `onset` nothing is shaded (so a still region stays the
	 * neutral's bytes); from there the colour darkens smoothly to
	 * (1 - dark) at c >= `full`. The darkening is strongest along the
	 * ridge of the compression, the line a fold forms along (its
	 * `line` share, 0 .. 1; the rest shades the compressed band). */
	double dark;		/* 0 .. 0.9, default 0.4 */
	double line;		/* 0 .. 1, default 0.85 */
	double onset;		/* default 0.03 */
	double full;		/* > onset, default 0.15 */
	/* Stretch e = (the larger principal stretch) - 1 lightens the colour
	 * by up to `light` at e >= `full`, from `onset` on. */
	double light;		/* 0 .. 0.5, default 0.05 */
};

void om_folds_params_default(struct om_folds_params *p);

/* Checks a parameter set; returns 0 or -EINVAL with a message. */
int om_folds_params_check(const struct om_folds_params *p,
			  const struct om_log *log);

struct om_folds;

/*
 * Precomputes the neutral surface's metric at every region vertex of
 * `warp` (borrowed: it must outlive the folds). Returns 0, -EINVAL (a
 * subset warp, or bad params, with a message) or -ENOMEM.
 */
int om_folds_create(const struct om_warp *warp,
		    const struct om_folds_params *params,
		    struct om_folds **out, const struct om_log *log);
void om_folds_destroy(struct om_folds *folds);

/* Which implementation computes the strain (core/kernel.h; made with the
 * widest): all give the same bytes. Returns 0 or -ENOTSUP when the CPU
 * lacks the kernel asked for. */
int om_folds_set_kernel(struct om_folds *folds, enum om_kernel kernel);

/*
 * Draws synth's frame into `out` as om_synth_frame does (`synth` a synth of
 * the folds' warp, after om_synth_run), shaded by the strain of that run:
 * the colour of the skin is scaled by its shade before the raster moves it,
 * so each pixel shows the shade of the skin the warp brought there. Where
 * the skin is neither compressed nor stretched past the onset the frame is
 * om_synth_frame's. If rect is not NULL it gets om_synth_frame's changed
 * rectangle grown to hold every pixel shaded. Returns 0 or om_synth_frame's
 * errors (-EINVAL also for another warp's synth).
 */
int om_folds_apply(struct om_folds *folds, struct om_synth *synth,
		   struct om_scan *out, int rect[4]);

/* The shade (colour factor, 1: unchanged) of the skin at neutral pixel
 * position (c, r) in the last om_folds_apply, for tests and tools. */
float om_folds_shade_at(const struct om_folds *folds, double c, double r);

/* The factor (1: unchanged) by which the last om_folds_apply darkened
 * output pixel (c, r) for the crease under a lowered brow and the brow's
 * shadow (core/warp/folds_brow.c: over each eye, from the scan's own brow
 * edge, as far as the warp lowers that brow), for tests and tools. */
float om_folds_crease_at(const struct om_folds *folds, double c, double r);

#endif
