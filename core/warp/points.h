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
/* om_synth_solve's targets: om__points_targets's within rounding, the
 * image domain's column from the source point's (`col`, made once by
 * om__points_solve_cols) and the small angle between them (a series, no
 * atan2), the weights that are 0 skipped. */
void om__points_solve_cols(const struct om_warp *warp, double col[WARP_MAX]);
void om__points_targets_near(const struct om_warp *warp,
			     const double w[OM_EXPR_COUNT],
			     const double col[WARP_MAX],
			     double q[WARP_MAX][3]);

#endif
