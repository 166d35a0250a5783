/*
 * The warp's points (points.c) for the warp's other sections.
 * Private to core/warp/.
 */
#ifndef OM_WARP_POINTS_H
#define OM_WARP_POINTS_H

#include <stddef.h>

#include "state.h"

/* points.c: the 59 source points from the landmarks and the model; domain
 * coordinates of pixel position (c, r) at range rho; a frame's targets;
 * a point's name for messages. */
int om__points_place(struct om_warp *warp, const struct om_landmarks *lm,
		     const struct om_model *model, const struct om_log *log);
void om__points_name(int id, char *buf, size_t len);
void om__points_to_domain(const struct om_warp *warp, double c, double r,
			  double rho, double out[3]);
void om__points_targets(const struct om_warp *warp,
			const double w[OM_EXPR_COUNT], double q[WARP_MAX][3]);

#endif
