/*
 * om_warp_create: the precompute, step by step, each in its section's file
 * (points.c, slit.c, rbf.c, lattice.c, grid.c; Psi in half precision with
 * psi.c and a kernel of ops.c's table).
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>

#include "state.h"
#include "grid.h"
#include "lattice.h"
#include "ops.h"
#include "points.h"
#include "psi.h"
#include "rbf.h"
#include "slit.h"
#include "eyes.h"
#include "eyeball.h"
#include "raster_holes.h"

#define N (warp->n)
#define P WARP_PANEL

/* Psi in half precision (om_warp_params.half), converted by the widest
 * kernel the CPU has (ops.c); -ENOTSUP without F16C. */
static int
half_make(struct om_warp *warp)
{
	struct om__warp_ops ops;
	int ret = om__warp_ops_select(OM_KERNEL_AUTO, &ops);

	if (ret == 0 && !ops.psi_convert)
		ret = -ENOTSUP;
	if (ret == 0)
		ret = om__psi_half_make(warp->psi, (warp->panels + 1) * N * P,
					ops.psi_convert, &warp->psi_h,
					&warp->psi_scale);
	if (ret < 0)
		return ret;
	free(warp->psi);
	warp->psi = NULL;
	return 0;
}

int
om_warp_create(const struct om_scan *scan, const struct om_landmarks *lm,
	       const struct om_model *model,
	       const struct om_warp_params *params, struct om_warp **out,
	       const struct om_log *log)
{
	struct om_warp *warp;
	int ret;

	if (!(params->mu < 0) || !isfinite(params->mu)) {
		om_log_error(log, "warp: mu must be negative (got %g)",
			     params->mu);
		return -EINVAL;
	}
	if (!isfinite(params->threshold_mm) || !(params->r_fixed >= 0)) {
		om_log_error(log, "warp: bad threshold or fixed radius");
		return -EINVAL;
	}
	if (!(params->slit_fade >= 0 && params->slit_fade <= 0.5)) {
		om_log_error(log, "warp: slit fade %g is outside [0, 0.5]",
			     params->slit_fade);
		return -EINVAL;
	}
	if (om_model_points(model) < OM_LANDMARK_COUNT ||
	    om_model_points(model) > OM_POINT_MAX) {
		om_log_error(log, "warp: the model has %d points, not %d .. %d",
			     om_model_points(model), OM_LANDMARK_COUNT,
			     OM_POINT_MAX);
		return -EINVAL;
	}
	if (params->pixels) {
		size_t npx = (size_t)scan->cols * scan->rows;

		for (size_t i = 0; i < params->pixel_count; i++)
			if (params->pixels[i] >= npx ||
			    (i && params->pixels[i] <= params->pixels[i - 1])) {
				om_log_error(log, "warp: subset pixel %zu (%u) "
					     "is not ascending within the "
					     "%d x %d grid", i,
					     params->pixels[i], scan->cols,
					     scan->rows);
				return -EINVAL;
			}
	}
	warp = calloc(1, sizeof(*warp));
	if (!warp)
		return -ENOMEM;
	warp->params = *params;
	warp->params.pixels = NULL;	/* borrowed for this call only */
	warp->subset = params->pixels != NULL;
	warp->n = om_model_points(model);
	ret = om_scan_dup(scan, &warp->scan);
	if (ret < 0)
		goto err;
	ret = om__points_place(warp, lm, model, log);
	if (ret < 0)
		goto err;
	om__slit_build(warp);
	ret = om__raster_lip_build(warp);
	if (ret < 0)
		goto err;
	om__eyes_build(warp, lm);
	om__eyeball_build(warp, lm);
	ret = om__rbf_factor(warp, log);
	if (ret < 0)
		goto err;
	ret = om__rbf_region(warp, params->pixels, params->pixel_count);
	if (ret == 0 && params->coarse && !params->pixels)
		ret = om__lattice_build(warp);
	if (ret == 0 && params->half) {
		ret = half_make(warp);
		if (ret == -ENOTSUP)
			om_log_error(log, "warp: half-precision Psi needs a "
					  "CPU with AVX2, FMA and F16C");
	}
	if (ret < 0)
		goto err;
	ret = om__grid_quads(warp);
	if (ret < 0)
		goto err;
	ret = om__grid_grad(warp);
	if (ret < 0)
		goto err;
	if (params->pixels && params->pixel_count == 0)	/* grid and slit only */
		om_log_info(log, "warp: %s domain, slit %s, geometry only "
				 "(no pixels asked for)",
			    om_domain_name(params->domain),
			    warp->slit_on ? "on" : "off");
	else
		om_log_info(log, "warp: %s domain, slit %s, %d points, %zu of "
				 "%d x %d pixels can move (bound %g mm), Psi "
				 "%.1f MB",
			    om_domain_name(params->domain),
			    warp->slit_on ? "on" : "off", warp->n,
			    warp->region_n,
			    scan->cols, scan->rows, params->threshold_mm,
			    om_warp_psi_bytes(warp) / 1e6);
	om_log_info(log, "warp: right eye %s; left eye %s",
		    om__eyes_state(warp, 0), om__eyes_state(warp, 1));
	*out = warp;
	return 0;
err:
	om_warp_destroy(warp);
	return ret;
}
