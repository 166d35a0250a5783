/*
 * The warp's points (points.c) for the warp's other sections.
 * Private to core/warp/.
 */
#ifndef OM_WARP_POINTS_H
#define OM_WARP_POINTS_H

#include <stddef.h>

#include "state.h"
#include "points_rest.h"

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
/*
 * om_synth_solve's right-hand side, split: b = targets - sources =
 * sum_k w_k b_k + res, b_k = J vec_k (om__points_solve_linear, column-major
 * n x 3), J the domain mapping's Jacobian at each source point (the
 * identity in the cartesian domain), res the image domain's non-linear
 * rest (points_rest.h's kernels, column-major n x 2: the column's and the
 * range's; the row is linear in y, and the cartesian domain has none).
 * The targets are om__points_targets's within rounding: the column from
 * the source point's and the small angle between them (a series, no
 * atan2), the weights that are 0 skipped. om__points_solve_src makes what
 * the rest reads at each point (points_rest.h's SOLVE_FIELDS rows of n
 * doubles), om__points_solve_c0 its c0; the rest is points_rest.h's,
 * vectorised by ops.c's kernels.
 */
void om__points_solve_src(const struct om_warp *warp, double *pts);
void om__points_solve_linear(const struct om_warp *warp, int k, double *b);
double om__points_solve_c0(const struct om_warp *warp);

#endif
