/*
 * The open eyes (eyes.c) for the warp's other sections.
 * Private to core/warp/.
 */
#ifndef OM_WARP_EYES_H
#define OM_WARP_EYES_H

#include "core/landmarks.h"
#include "pass.h"
#include "state.h"

/* eyes.c: which eyes the scan shows open (from the landmarks' lids) and
 * their openings from the warp's points; the weight of a pixel's kernels
 * (1 outside an opening, down to 0 on the eyeball inside it). */
void om__eyes_build(struct om_warp *warp, const struct om_landmarks *lm);
/* What eye k (0 right, 1 left) is to the warp, in words. */
const char *om__eyes_state(const struct om_warp *warp, int k);
double om__eyes_weight(const struct om_warp *warp, double c, double r);
/* The frame's pixels the lids uncovered (outside the neutral opening,
 * inside the one of the last run's lid points) take the eye's sclera
 * colour; touched grows to hold them. */
void om__eyes_reveal(const struct om_synth *synth, struct om_scan *out,
		     struct box *touched);

#endif
