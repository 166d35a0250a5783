/*
 * The mouth slit (slit.c) for the warp's other sections.
 * Private to core/warp/.
 */
#ifndef OM_WARP_SLIT_H
#define OM_WARP_SLIT_H

#include <stdbool.h>
#include <stdint.h>

#include "state.h"

/* slit.c: the mouth slit from the source points; a kernel's weight across
 * it (1 when p-q does not cross it); whether no segment from pixel (c, r)
 * to one within `reach` pixels can cross it. om_warp_across is public. */
void om__slit_build(struct om_warp *warp);
double om__slit_mask(const struct om_warp *warp, const double p[2],
		     const double q[2]);
bool om__slit_far(const struct om_warp *warp, int c, int r, int reach);
/* The side (-1, 0, 1) of each slit segment p is on; om__slit_mask of p and
 * source point j from p's sides (the precompute's: once per pixel). */
void om__slit_sides(const struct om_warp *warp, const double p[2],
		    int8_t side[SLIT_VERTS - 1]);
double om__slit_mask_point(const struct om_warp *warp, const double p[2],
			   const int8_t *ps, int j);

/* True when p and q are both above, below, left or right of the slit's
 * bounding box: p-q cannot cross it (om__slit_mask is 1). Inline: the
 * precompute asks it for every pixel and point. */
static inline bool
om__slit_apart(const struct om_warp *warp, const double p[2],
	       const double q[2])
{
	const double *box = warp->slit_box;

	return (p[1] < box[1] && q[1] < box[1]) ||
	       (p[1] > box[3] && q[1] > box[3]) ||
	       (p[0] < box[0] && q[0] < box[0]) ||
	       (p[0] > box[2] && q[0] > box[2]);
}

#endif
