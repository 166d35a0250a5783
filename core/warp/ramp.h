/*
 * The smooth ramp the shading shares: folds.c's shade, the crease's
 * strength (folds_brow.c) and the teeth's light (teeth.c).
 * Private to core/warp/.
 */
#ifndef OM_WARP_RAMP_H
#define OM_WARP_RAMP_H

/* 0 up to x = 0, 1 from x = 1, smooth between (x^2 (3 - 2x)). */
static inline double
om__smooth01(double x)
{
	x = x < 0 ? 0 : x > 1 ? 1 : x;
	return x * x * (3 - 2 * x);
}

#endif
