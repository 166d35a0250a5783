/*
 * The RBF warp with a mouth discontinuity (thesis 4.2.1-4.2.3, eq. 3-6),
 * split into a precompute (source points, LU of the RBF matrix, the region
 * of vertices that can move and the masked basis Psi there) and a per-frame
 * part (synth.c: weights -> targets -> dgetrs -> Psi alpha) that touches no
 * kernel. This file has the warp's parameters, its destructor and its
 * accessors; create.c makes it, each step in its section's file.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/mem.h"
#include "state.h"

#define N (warp->n)
#define P WARP_PANEL

void
om_warp_params_default(struct om_warp_params *params)
{
	params->domain = OM_DOMAIN_IMAGE;
	params->mu = -1.0;
	params->slit = true;
	params->measured = false;
	/* 0.02 mm: a tenth of a typical 0.2 mm range quantum of a Cyberware
	 * scanner, and a twentieth of the 0.4 mm column spacing at the face,
	 * so a vertex left out never moves visibly. */
	params->threshold_mm = 0.02;
	params->r_fixed = 0.0;
	params->half = false;
	params->coarse = false;
	/* A third deliberate refinement of the thesis (after r_i and the
	 * radial placement): the mask fades out from the middle of the slit
	 * to each corner (f = 0.5; it was 0.25, the quarter next to each).
	 * The lips still part (the mask is 0 at the middle and below a half
	 * over the middle half), the surface no longer creases along every
	 * ray from a feature point through 43 or 44 (seen on the demo avatar
	 * at happiness 1), and the cheeks beside the corners are no longer
	 * cut off from the other lip's points, which lowers the held-out
	 * shape error (tests/fidelity/README.md). 0 gives
	 * the thesis's hard mask (--slit-fade 0). */
	params->slit_fade = 0.5;
	/* A fourth (issue 20 item 6): an open eye's eyeball does not move
	 * with its lids (core/warp/eyes.c). */
	params->eyes = true;
	params->pixels = NULL;
	params->pixel_count = 0;
}

const char *
om_domain_name(enum om_domain domain)
{
	return domain == OM_DOMAIN_CARTESIAN ? "cartesian" : "image";
}

int
om_domain_parse(const char *name, enum om_domain *out)
{
	if (strcmp(name, "image") == 0)
		*out = OM_DOMAIN_IMAGE;
	else if (strcmp(name, "cartesian") == 0)
		*out = OM_DOMAIN_CARTESIAN;
	else
		return -EINVAL;
	return 0;
}

void
om_warp_destroy(struct om_warp *warp)
{
	if (!warp)
		return;
	om_scan_destroy(warp->scan);
	OM_FREE_ALL(warp->region, warp->region_of, warp->region_cr, warp->psi,
		    warp->psi_h, warp->quad, warp->grad, warp->interior,
		    warp->exact, warp->runs, warp->lip, warp);
}

bool
om_warp_is_subset(const struct om_warp *warp)
{
	return warp->subset;
}

const struct om_scan *
om_warp_scan(const struct om_warp *warp)
{
	return warp->scan;
}

const struct om_warp_params *
om_warp_params(const struct om_warp *warp)
{
	return &warp->params;
}

void
om_warp_scales(const struct om_warp *warp, double *s_c, double *s_r)
{
	*s_c = warp->s_c;
	*s_r = warp->s_r;
}

size_t
om_warp_region_size(const struct om_warp *warp)
{
	return warp->region_n;
}

const uint32_t *
om_warp_region(const struct om_warp *warp)
{
	return warp->region;
}

long
om_warp_region_index(const struct om_warp *warp, size_t pixel)
{
	if (pixel >= (size_t)warp->scan->cols * warp->scan->rows)
		return -1;
	return warp->region_of[pixel];
}

int
om_warp_point_count(const struct om_warp *warp)
{
	return warp->n;
}

size_t
om_warp_psi_bytes(const struct om_warp *warp)
{
	return warp->panels * N * P *
	       (warp->psi_h ? sizeof(uint16_t) : sizeof(float));
}

int
om_warp_psi_rows(const struct om_warp *warp, float *out)
{
	if (warp->exact || !warp->psi)
		return -EINVAL;
	for (size_t v = 0; v < warp->region_n; v++)
		for (int i = 0; i < N; i++)
			out[v * N + i] = warp->psi[((v / P) * N + i) * P +
						   v % P];
	return 0;
}

size_t
om_warp_lattice_bytes(const struct om_warp *warp)
{
	if (!warp->exact)
		return 0;
	return warp->panels * P * sizeof(*warp->exact) +
	       warp->runs_n * sizeof(*warp->runs);
}
