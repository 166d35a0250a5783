/*
 * Previews of an enrolment (issue 21): the face in the six expressions at
 * weight 1, warped from the neutral scan with its landmarks, as small sRGB
 * pictures for people checking the points (omote enroll --preview, the
 * server's Propose for the web client's enrolment page).
 */
#ifndef OM_PREVIEW_H
#define OM_PREVIEW_H

#include <stdint.h>

#include "core/expr.h"
#include "core/landmarks.h"
#include "core/log.h"
#include "core/model.h"
#include "core/scan.h"

struct om_preview {
	int width, height;		/* of each picture */
	uint8_t *rgb[OM_EXPR_COUNT];	/* height x width x 3, sRGB 8-bit,
					 * in the weights' order */
};

/*
 * Renders the six pictures, each `width` (1 .. scan->cols) pixels wide: the
 * box of the enrolled points but the ears, widened 0.9 of its width to
 * either side, 1.1 of its height up and 0.7 down (clipped to the scan),
 * box-averaged to that width. The warp is made with the default
 * parameters. Returns 0, -EINVAL (a bad width, or as om_warp_create) or
 * -ENOMEM; *out (om_preview_fini) is written only on success.
 */
int om_preview_expressions(const struct om_scan *scan,
			   const struct om_landmarks *lm,
			   const struct om_model *model, int width,
			   struct om_preview *out, const struct om_log *log);

void om_preview_fini(struct om_preview *p);

#endif
