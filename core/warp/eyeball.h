/*
 * The closed eyes' lid slit and synthesised eyeball (eyeball.c) for the
 * warp's other sections. Private to core/warp/.
 */
#ifndef OM_WARP_EYEBALL_H
#define OM_WARP_EYEBALL_H

#include "core/landmarks.h"
#include "pass.h"
#include "state.h"

/* After om__eyes_build: the eyes it found not open whose lid landmarks
 * are together (closed) get their lid line. */
void om__eyeball_build(struct om_warp *warp, const struct om_landmarks *lm);
/* The frame's eyeball where a closed eye's upper lid rose above its lower
 * one; touched grows to hold the pixels painted. */
void om__eyeball_paint(const struct om_synth *synth, struct om_scan *out,
		       struct box *touched);

#endif
