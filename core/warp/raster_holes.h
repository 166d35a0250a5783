/*
 * The raster's holes (raster_holes.c).
 * Private to core/warp/.
 */
#ifndef OM_WARP_RASTER_HOLES_H
#define OM_WARP_RASTER_HOLES_H

#include <stddef.h>

#include "pass.h"

/* raster_holes.c: point i's target of the last run in pixel coordinates;
 * the pixels no triangle covered. */
void om__raster_target_px(const struct om_synth *synth, int i, double px[2]);
/* The slit's row and lip colour per scan column (warp->lip) for
 * mouth_pixel, at create: 0 or -ENOMEM. */
int om__raster_lip_build(struct om_warp *warp);
void om__raster_fill_holes(struct om_synth *synth, struct om_scan *out,
			   size_t n_open, struct box *touched);

#endif
