/*
 * The warp per frame: six weights -> targets -> alpha (dgetrs on the
 * precomputed factors) -> Psi alpha with the kernel ops.c chose, and the
 * displacements that come of it. The frame's raster is raster.c.
 */
#include "config.h"

#include <errno.h>
#include <lapacke.h>
#include <stdlib.h>
#include <string.h>

#include "core/mem.h"
#include "state.h"
#include "lattice.h"
#include "ops.h"
#include "points.h"
#include "rbf.h"
#include "solve.h"

#define N (warp->n)
#define P WARP_PANEL

int
om_synth_create(const struct om_warp *warp, struct om_synth **out)
{
	struct om_synth *synth = calloc(1, sizeof(*synth));
	size_t npx = (size_t)warp->scan->cols * warp->scan->rows;
	size_t nr = warp->region_n ? warp->region_n : 1;

	if (!synth)
		return -ENOMEM;
	synth->warp = warp;
	synth->rgb = warp->scan->rgb;
	/* AUTO cannot fail */
	om__warp_ops_select(OM_KERNEL_AUTO, &synth->ops);
	synth->disp = calloc(((warp->region_n + P - 1) / P + 1) * P * 3,
			     sizeof(float));
	synth->xyz = calloc(nr * 3, sizeof(float));
	synth->tgt = calloc(nr * 3, sizeof(float));
	synth->large = calloc(nr, sizeof(*synth->large));
	/* Only the raster uses the per-pixel tiers and stamps: a subset warp
	 * cannot draw (1.1 MB saved per view synth of a 512 x 450 scan). */
	synth->tier_stride = (size_t)warp->scan->cols + 8;
	synth->tier = calloc(warp->subset ? 1 : synth->tier_stride *
						    warp->scan->rows, 1);
	synth->lrow = calloc(warp->subset ? 2 : (size_t)warp->scan->rows * 2,
			     sizeof(*synth->lrow));
	synth->stamp = calloc(warp->subset ? 1 : npx, sizeof(*synth->stamp));
	synth->span = calloc(warp->subset ? 2 : (size_t)warp->scan->rows * 2,
			     sizeof(*synth->span));
	synth->land_at = calloc(warp->subset ? 2 : (size_t)warp->scan->rows * 2,
				sizeof(*synth->land_at));
	if (!synth->disp || !synth->xyz || !synth->tgt || !synth->tier ||
	    !synth->lrow || !synth->large || !synth->stamp || !synth->span ||
	    !synth->land_at) {
		om_synth_destroy(synth);
		return -ENOMEM;
	}
	*out = synth;
	return 0;
}

void
om_synth_destroy(struct om_synth *synth)
{
	if (!synth)
		return;
	OM_FREE_ALL(synth->disp, synth->xyz, synth->tgt, synth->tier,
		    synth->lrow, synth->large, synth->stamp, synth->quads,
		    synth->open, synth->span, synth->land_at, synth->land,
		    synth->solve_pts, synth);
}

int
om_synth_set_kernel(struct om_synth *synth, enum om_kernel kernel)
{
	return om__warp_ops_select(kernel, &synth->ops);
}

const double *
om_synth_alpha(const struct om_synth *synth)
{
	return synth->alpha;
}

/* Weights -> targets -> the system's right-hand side b (column-major
 * n x 3): target minus source at each point. */
static int
rhs(struct om_synth *synth, const double w[OM_EXPR_COUNT], double *b,
    const struct om_log *log)
{
	const struct om_warp *warp = synth->warp;
	int ret = om_weights_check(w, log);

	if (ret < 0)
		return ret;
	om__points_targets(warp, w, synth->q);
	for (int d = 0; d < 3; d++)
		for (int i = 0; i < N; i++)
			b[i + d * N] = synth->q[i][d] - warp->src[i][d];
	return 0;
}

static void
set_alpha(struct om_synth *synth, const double *b)
{
	const struct om_warp *warp = synth->warp;

	memcpy(synth->alpha, b, N * 3 * sizeof(*b));
	for (int i = 0; i < N; i++)
		for (int d = 0; d < 3; d++)
			synth->alpha_f[i * 3 + d] = (float)b[i + d * N];
}

/* Weights -> targets -> alpha (dgetrs on the precomputed factors). */
static int
solve_alpha(struct om_synth *synth, const double w[OM_EXPR_COUNT],
	    const struct om_log *log)
{
	const struct om_warp *warp = synth->warp;
	double b[WARP_MAX * 3];
	lapack_int info;
	int ret = rhs(synth, w, b, log);

	if (ret < 0)
		return ret;
	/* _work: no NaN scan of the n x n factors every frame; dgetrf's
	 * input was scanned when they were made, and the weights above */
	info = LAPACKE_dgetrs_work(LAPACK_COL_MAJOR, 'N', N, 3, warp->lu, N,
				   warp->ipiv, b, N);
	if (info != 0) {
		om_log_error(log, "warp: dgetrs failed (%d)", (int)info);
		return -EDOM;
	}
	set_alpha(synth, b);
	return 0;
}

/*
 * om_synth_solve's alpha: the inverse of the system (dgetrs on the identity
 * once per synth) times b, a plain n x n by n x 3 product. For a 59 x 59
 * system with three right-hand sides OpenBLAS's dgetrs spends most of its
 * time packing the factors for its blocked kernels, every frame: the
 * product is several times faster. At a server's hundreds of avatars the
 * inverses do not fit the caches and the product streams from memory, so
 * it reads as little as it can: b = sum_k w_k b_k + res
 * (points_rest.h), the b_k's alphas lin_k = inverse b_k made once
 * in double, and only the non-linear rest res (none in the cartesian
 * domain, none in the row, small in the column and the range) through the
 * inverse rounded to float (solve.h): the float's rounding scales with
 * |res|, not |b|. Not om_synth_run's way, whose frames are the reference
 * (and hashed by test_frames_golden): the two alphas differ in rounding
 * only (test_solve measures how much).
 */
static int
make_inverse(struct om_synth *synth, const struct om_log *log)
{
	const struct om_warp *warp = synth->warp;
	/* one block, the points' fields then the panels, 64-byte aligned
	 * (panels start on cache lines, solve.h): a frame reads it in
	 * order, as few pages as it can (from memory the TLB's misses cost
	 * as much as the bytes) */
	size_t pts = ((size_t)N * SOLVE_FIELDS * sizeof(double) + 63) / 64 * 64;
	size_t bytes = (pts + om__solve_size(N) * sizeof(float) + 63) / 64 * 64;
	double *inv, *lin = NULL;
	lapack_int info;
	int ret = om__rbf_inverse(warp, &inv);

	if (ret == -EINVAL) {
		om_log_error(log, "warp: dgetrs failed on the identity");
		return -EDOM;
	}
	if (ret < 0)
		return ret;
	lin = malloc((size_t)N * SOLVE_LIN * sizeof(*lin));
	synth->solve_pts = aligned_alloc(64, bytes);
	if (!lin || !synth->solve_pts) {
		ret = -ENOMEM;
		goto err;
	}
	for (int k = 0; k < OM_EXPR_COUNT; k++)
		om__points_solve_linear(warp, k, lin + (size_t)k * 3 * N);
	info = LAPACKE_dgetrs_work(LAPACK_COL_MAJOR, 'N', N, SOLVE_LIN,
				   warp->lu, N, warp->ipiv, lin, N);
	if (info != 0) {
		om_log_error(log, "warp: dgetrs failed (%d)", (int)info);
		ret = -EDOM;
		goto err;
	}
	synth->solve_image = warp->params.domain == OM_DOMAIN_IMAGE;
	synth->solve_n = N;
	synth->solve_c0 = om__points_solve_c0(warp);
	synth->solve = (float *)((char *)synth->solve_pts + pts);
	om__solve_pack(inv, lin, N, synth->solve);
	om__points_solve_src(warp, synth->solve_pts);
	free(inv);
	free(lin);
	return 0;
err:
	free(inv);
	free(lin);
	free(synth->solve_pts);
	synth->solve_pts = NULL;
	return ret;
}

/*
 * Asks for the start of what a frame's solve reads, all at once: the rows
 * of the points' fields the rest reads (those of the weights that are not
 * 0) and the block's first SOLVE_AHEAD bytes, which arrive while the rest
 * runs; the kernels' own prefetches take over from there (solve.h).
 */
static void
prefetch_solve(const struct om_synth *synth, const double w[OM_EXPR_COUNT])
{
	const char *pts = (const char *)synth->solve_pts;
	const char *blk = (const char *)synth->solve;
	size_t row = (size_t)synth->solve_n * sizeof(double);
	size_t head = om__solve_size(synth->solve_n) * sizeof(float);

	for (size_t at = 0; synth->solve_image && at < SOLVE_V * row; at += 64)
		__builtin_prefetch(pts + at);
	for (int k = 0; synth->solve_image && k < OM_EXPR_COUNT; k++)
		for (size_t at = 0; w[k] != 0 && at < 2 * row; at += 64)
			__builtin_prefetch(pts + (SOLVE_V + 2 * k) * row + at);
	head = head < SOLVE_AHEAD ? head : SOLVE_AHEAD;
	for (size_t at = 0; at < head; at += 64)
		__builtin_prefetch(blk + at);
}

int
om_synth_solve(struct om_synth *synth, const double w[OM_EXPR_COUNT],
	       const struct om_log *log)
{
	double res[WARP_MAX * 2], x[WARP_MAX * 3];
	int ret = om_weights_check(w, log);

	if (ret < 0)
		return ret;
	if (!synth->solve && (ret = make_inverse(synth, log)) < 0)
		return ret;
	/* from here on the synth's lines and its block only (state.h) */
	prefetch_solve(synth, w);
	if (synth->solve_image)
		synth->ops.rest(synth->solve_pts, synth->solve_n, w,
				synth->solve_c0, res);
	synth->ops.solve(synth->solve, synth->solve_n, w,
			 synth->solve_image ? res : NULL, x);
	memcpy(synth->alpha, x, synth->solve_n * 3 * sizeof(*x));
	synth->ran = false;	/* no displacement (nor targets) of these
				   weights */
	return 0;
}

int
om_synth_run(struct om_synth *synth, const double w[OM_EXPR_COUNT],
	     const struct om_log *log)
{
	const struct om_warp *warp = synth->warp;
	double t0, t1;
	int ret = solve_alpha(synth, w, log);

	if (ret < 0)
		return ret;
	t0 = now_s();
	if (warp->psi_h) {
		float a[WARP_MAX * 3];

		/* undo the scale on the n x 3 coefficients, not the 13 M
		 * products */
		for (int i = 0; i < N * 3; i++)
			a[i] = synth->alpha_f[i] / warp->psi_scale;
		synth->ops.psi_half(warp->psi_h, warp->panels, N, a,
				    warp->exact, synth->disp);
	} else {
		synth->ops.psi(warp->psi, warp->panels, N, synth->alpha_f,
			       warp->exact, synth->disp);
	}
	t1 = now_s();
	if (warp->exact)
		om__lattice_expand(warp, synth->disp);
	synth->stats.psi_s = t1 - t0;
	synth->stats.means_s = now_s() - t1;
	/* om_synth_frame rasterises only after a run of a full warp: a
	 * subset warp's displacements leave holes in the grid. */
	synth->ran = !warp->subset;
	synth->xyz_valid = false;
	return 0;
}

const float *
om_synth_displacement(const struct om_synth *synth)
{
	return synth->disp;
}

const float *
om_synth_displacement_xyz(struct om_synth *synth)
{
	const struct om_warp *warp = synth->warp;
	const struct om_scan *scan = warp->scan;

	if (synth->xyz_valid)
		return synth->xyz;
	for (size_t v = 0; v < warp->region_n; v++) {
		size_t px = warp->region[v];
		const float *d = synth->disp + v * 3;
		double c = (double)(px % scan->cols), r = (double)(px / scan->cols);
		double rho = scan->range[px], a[3], b[3];

		if (warp->params.domain == OM_DOMAIN_CARTESIAN) {
			memcpy(synth->xyz + v * 3, d, 3 * sizeof(float));
			continue;
		}
		om_scan_point(scan, c, r, rho, a);
		om_scan_point(scan, c + d[0] / warp->s_c, r + d[1] / warp->s_r,
			      rho + d[2], b);
		for (int k = 0; k < 3; k++)
			synth->xyz[v * 3 + k] = (float)(b[k] - a[k]);
	}
	synth->xyz_valid = true;
	return synth->xyz;
}

int
om_synth_direct(struct om_synth *synth, const double w[OM_EXPR_COUNT],
		float *disp, const struct om_log *log)
{
	const struct om_warp *warp = synth->warp;
	size_t npx = (size_t)warp->scan->cols * warp->scan->rows;
	int ret = solve_alpha(synth, w, log);

	if (ret < 0)
		return ret;
	for (size_t px = 0; px < npx; px++) {
		double p[3], f[3];
		double img[2] = { (double)(px % warp->scan->cols),
				  (double)(px / warp->scan->cols) };

		if (!om_range_valid(warp->scan->range[px])) {
			memset(disp + px * 3, 0, 3 * sizeof(float));
			continue;
		}
		om__rbf_pixel_domain(warp, px, p);
		om_warp_eval(warp, synth->alpha, img, p, f);
		for (int d = 0; d < 3; d++)
			disp[px * 3 + d] = (float)f[d];
	}
	return 0;
}
