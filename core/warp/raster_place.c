/*
 * The raster's per-vertex pass, the portable reference: where each region
 * vertex lands this frame and how it is drawn (pass.h); its AVX2
 * and AVX-512 variants match it bit for bit.
 */
#include "config.h"

#include <math.h>
#include <stdint.h>

#include "pass.h"
#include "raster_place.h"

/* Pixel indices of the four neighbours of (c, r) and their weights. */
static inline void
bilinear(const struct om_scan *scan, float c, float r, size_t px[4],
	 float w[4])
{
	int cols = scan->cols, c0 = ifloor(c), r0 = ifloor(r), c1;
	float fc = c - c0, fr = r - r0;

	w[0] = (1 - fc) * (1 - fr);
	w[1] = fc * (1 - fr);
	w[2] = (1 - fc) * fr;
	w[3] = fc * fr;
	c0 = c0 < 0 ? c0 + cols : c0 >= cols ? c0 - cols : c0;
	c1 = c0 + 1 == cols ? 0 : c0 + 1;
	px[0] = (size_t)r0 * cols + c0;
	px[1] = (size_t)r0 * cols + c1;
	px[2] = px[0] + cols;
	px[3] = px[1] + cols;
}

/* Bilinear range of the neutral scan and colour of t (the scan's or the
 * synth's, state.h) at (c, r), a position whose four neighbours are inside
 * the scan and have data. */
static inline void
sample_fast(const struct om_scan *scan, const float *t, const size_t px[4],
	    const float w[4], float *rho, float *rgb)
{
	const float *g = scan->range;

	*rho = w[0] * g[px[0]] + w[1] * g[px[1]] + w[2] * g[px[2]] +
	       w[3] * g[px[3]];
	for (int d = 0; d < 3; d++)
		rgb[d] = w[0] * t[px[0] * 3 + d] + w[1] * t[px[1] * 3 + d] +
			 w[2] * t[px[2] * 3 + d] + w[3] * t[px[3] * 3 + d];
}

/* The same at any (c, r) with 0 <= r < rows - 1: false, outputs untouched,
 * when a neighbour has no data. */
bool
om__raster_sample(const struct om_scan *scan, double c, double r, float *rho,
		  float *rgb)
{
	size_t px[4];
	float w[4];

	bilinear(scan, (float)c, (float)r, px, w);
	for (int k = 0; k < 4; k++)
		if (!om_range_valid(scan->range[px[k]]))
			return false;
	sample_fast(scan, scan->rgb, px, w, rho, rgb);
	return true;
}

/* Tier of a vertex moving (dc, dr) pixels, and its pixel's new range and
 * colour for the resampled tiers. */
static inline uint8_t
place_one(const struct om_warp *warp, const float *rgb, struct om_scan *out,
	  size_t v, size_t px, float c, float r, float dc, float dr, float drho)
{
	const struct om_scan *scan = warp->scan;
	float adc = fabsf(dc), adr = fabsf(dr);
	size_t nb[4];
	float w[4], s;

	if (adc <= SMALL_PX && adr <= SMALL_PX) {
		if (!warp->interior[v]) {	/* next to a hole or the slit */
			out->range[px] = scan->range[px] + drho -
					 warp->grad[v * 2] * dc -
					 warp->grad[v * 2 + 1] * dr;
			return MOVE_SMALL;
		}
		/* the same bilinear range as MOVE_NEAR, so that the two tiers
		 * meet without a crease (shading shows 0.05 mm steps) */
		bilinear(scan, c - dc, r - dr, nb, w);
		out->range[px] = w[0] * scan->range[nb[0]] +
				 w[1] * scan->range[nb[1]] +
				 w[2] * scan->range[nb[2]] +
				 w[3] * scan->range[nb[3]] + drho;
		return MOVE_SMALL;
	}
	if (adc < NEAR_PX && adr < NEAR_PX && warp->interior[v]) {
		/* interior: the four neighbours have data */
		bilinear(scan, c - dc, r - dr, nb, w);
		sample_fast(scan, rgb, nb, w, &s, out->rgb + px * 3);
		out->range[px] = s + drho;
		return MOVE_NEAR;
	}
	out->range[px] = 0.0f;
	return MOVE_LARGE;
}

/* Records vertex v (column ic, row ir), moving, in tier `tier`. */
static inline void
place_note(struct om_synth *synth, struct place_acc *acc, size_t v, int ic,
	   int ir, uint8_t tier)
{
	acc->first = acc->first == SIZE_MAX ? v : acc->first;
	acc->last = v;
	acc->cmin = ic < acc->cmin ? ic : acc->cmin;
	acc->cmax = ic > acc->cmax ? ic : acc->cmax;
	synth->tier[(size_t)ir * synth->tier_stride + ic] = tier;
	if (tier == MOVE_LARGE) {
		synth->large[acc->count[MOVE_LARGE]] = (uint32_t)v;
		lrow_add(synth, ir, ic, ic);
	}
	acc->count[tier]++;
}

/* One region vertex, any domain: the reference the AVX2 and AVX-512
 * kernels match bit for bit. */
void
om__raster_place_scalar(struct om_synth *synth, struct om_scan *out, size_t v,
			float eps, float inv_c, float inv_r,
			struct place_acc *acc)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;
	size_t px = warp->region[v];
	const float *d = synth->disp + v * 3;
	int ic = warp->region_cr[v * 2], ir = warp->region_cr[v * 2 + 1];
	float dc, dr, drho;

	if (!(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > eps * eps)) {
		synth->tier[(size_t)ir * synth->tier_stride + ic] = MOVE_NONE;
		return;
	}
	if (warp->params.domain == OM_DOMAIN_IMAGE) {
		dc = d[0] * inv_c;
		dr = d[1] * inv_r;
		drho = d[2];
	} else {
		double x[3], tc, tr, trho, rho = scan->range[px];
		float *t = synth->tgt + v * 3;

		om_scan_point(scan, ic, ir, rho, x);
		for (int k = 0; k < 3; k++)
			x[k] += d[k];
		om_scan_cylinder(scan, x, &tc, &tr, &trho);
		tc += scan->cols * round((ic - tc) / scan->cols);
		t[0] = (float)tc;	/* corner() reads these */
		t[1] = (float)tr;
		t[2] = (float)trho;
		dc = (float)(tc - ic);
		dr = (float)(tr - ir);
		drho = (float)(trho - rho);
	}
	place_note(synth, acc, v, ic, ir,
		   place_one(warp, synth->rgb, out, v, px, ic, ir, dc, dr,
			     drho));
}

/* Vertices v .. end - 1, one by one (kernels.h). */
void
om__raster_place_portable(struct om_synth *synth, struct om_scan *out,
			  size_t v, size_t end, float eps, float inv_c,
			  float inv_r, struct place_acc *acc)
{
	for (size_t u = v; u < end; u++)
		om__raster_place_scalar(synth, out, u, eps, inv_c, inv_r, acc);
}
