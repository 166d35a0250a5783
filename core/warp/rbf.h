/*
 * The RBF system, the region and its Psi (rbf.c) for the warp's other
 * sections.
 * Private to core/warp/.
 */
#ifndef OM_WARP_RBF_H
#define OM_WARP_RBF_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "state.h"

/* rbf.c: the RBF system's factors, the region bound (om__rbf_bound_setup's lin
 * and beta; om__rbf_batch_bounds of WARP_BATCH-row batches), the region and its
 * Psi. */
int om__rbf_factor(struct om_warp *warp, const struct om_log *log);
int om__rbf_inverse(const struct om_warp *warp, double **inv);
int om__rbf_bound_setup(const struct om_warp *warp, double *lin,
			double beta[WARP_MAX], bool *all);
void om__rbf_batch_bounds(const struct om_warp *warp, const double *rows,
			  size_t nb, const double *lin,
			  const double beta[WARP_MAX], double *prod,
			  double bound[WARP_BATCH]);
void om__rbf_pixel_domain(const struct om_warp *warp, size_t px,
			  double p[3]);
int om__rbf_region(struct om_warp *warp, const uint32_t *subset, size_t n);
void om__rbf_psi_finish(struct om_warp *warp, size_t n, size_t allocated);

#endif
