/*
 * The RBF system (thesis eq. 3-6): the masked kernels' matrix and its LU
 * factors, the bound on how far each pixel can move (which pixels make the
 * region), and the region's masked basis Psi in panels.
 */
#include "config.h"

#include <cblas.h>
#include <errno.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#include "state.h"
#include "points.h"
#include "rbf.h"
#include "slit.h"
#include "eyes.h"

#define N (warp->n)
#define P WARP_PANEL
#define BATCH WARP_BATCH

/* The largest |w_k| a frame may use: the region bound holds for all. */
#define wmax (-OM_WEIGHT_MIN > OM_WEIGHT_MAX ? -OM_WEIGHT_MIN : OM_WEIGHT_MAX)

static double
dist2(const double a[3], const double b[3])
{
	double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];

	return dx * dx + dy * dy + dz * dz;
}

static double
kernel(double d2, double r2, double mu)
{
	return mu == -1.0 ? 1.0 / (d2 + r2) : pow(d2 + r2, mu);
}

int
om__rbf_factor(struct om_warp *warp, const struct om_log *log)
{
	double mu = warp->params.mu;
	lapack_int info;

	for (int i = 0; i < N; i++)
		for (int j = 0; j < N; j++)
			warp->across[i][j] = i != j &&
				om_warp_across(warp, warp->src_img[i],
					       warp->src_img[j]);
	for (int i = 0; i < N; i++)
		for (int j = 0; j < N; j++)
			warp->mask[i][j] = i == j ? 1.0 :
				om__slit_mask(warp, warp->src_img[i],
					      warp->src_img[j]);
	/*
	 * r_i = the distance to the nearest point that is not across the slit
	 * from p_i. This refines eq. 6 deliberately: with the slit, the
	 * literal min over all j makes r_45 the one-row gap to point 46, a
	 * needle-thin kernel, though 46 cannot influence 45 at all (their
	 * matrix entry is zero). A point across the slit should not set the
	 * width of a kernel it never meets.
	 */
	for (int i = 0; i < N; i++) {
		double best = INFINITY;

		for (int j = 0; j < N; j++)
			if (j != i && !warp->across[i][j])
				best = fmin(best, dist2(warp->src[i],
							warp->src[j]));
		warp->radius[i] = warp->params.r_fixed > 0 ? warp->params.r_fixed
							   : sqrt(best);
		if (!(warp->radius[i] > 0) || !isfinite(warp->radius[i])) {
			char name[64];

			om__points_name(i, name, sizeof(name));
			om_log_error(log, "%s coincides with another point "
					  "(kernel width 0)", name);
			return -EDOM;
		}
	}
	/* Phi_ij = (d_ij^2 + r_j^2)^mu, 0 across the slit (or the faded
	 * weight); column-major. */
	for (int j = 0; j < N; j++)
		for (int i = 0; i < N; i++)
			warp->lu[i + j * N] = warp->mask[i][j] *
				kernel(dist2(warp->src[i], warp->src[j]),
				       warp->radius[j] * warp->radius[j], mu);
	info = LAPACKE_dgetrf(LAPACK_COL_MAJOR, N, N, warp->lu, N, warp->ipiv);
	if (info < 0)
		return -EINVAL;	/* an illegal argument: our bug */
	if (info > 0) {
		om_log_error(log, "warp: the RBF matrix is singular (pivot %d); "
				  "check the feature points",
			     (int)info);
		return -EDOM;
	}
	return 0;
}

/* Jacobian of x -> image-domain coordinates at 3-D point x (row-major). */
static void
image_jacobian(const struct om_warp *warp, const double x[3], double j[3][3])
{
	double rr = x[0] * x[0] + x[2] * x[2], rho = sqrt(rr);

	memset(j, 0, 9 * sizeof(double));
	j[0][0] = warp->r0 * x[2] / rr;	/* R0 d atan2(x, z) */
	j[0][2] = -warp->r0 * x[0] / rr;
	j[1][1] = -1.0;			/* row * pitch = top_y - y */
	j[2][0] = x[0] / rho;		/* d hypot(x, z) */
	j[2][2] = x[2] / rho;
}

/* The system's inverse, column-major n x n, into a new *inv (the caller
 * frees it): dgetrs on the identity. Returns 0, -ENOMEM or -EINVAL. */
int
om__rbf_inverse(const struct om_warp *warp, double **inv)
{
	lapack_int info;

	*inv = calloc((size_t)N * N, sizeof(**inv));
	if (!*inv)
		return -ENOMEM;
	for (int i = 0; i < N; i++)
		(*inv)[i + i * N] = 1.0;
	info = LAPACKE_dgetrs_work(LAPACK_COL_MAJOR, 'N', N, N, warp->lu, N,
				   warp->ipiv, *inv, N);
	if (info != 0) {
		free(*inv);
		*inv = NULL;
		return -EINVAL;
	}
	return 0;
}

/*
 * The region bound. Over weights with |w_k| <= wmax the domain move of
 * point j is u_j(w) = L_j(w) + R_j(w): L linear in w, R the rest. In the
 * cartesian domain u = sum_k w_k vec_k exactly, R = 0. In the image domain
 * L_j = J_j vec_k (J the Jacobian of x -> (R0 theta, top_y - y, rho) at p_j)
 * and |R_j| <= |v|^2 / 2 * sqrt((R0 / rho_m^2)^2 + (1 / rho_m)^2), with
 * |v| <= M_j = wmax sum_k |vec_kj| and rho_m = rho_j - M_j, by Taylor with
 * the Hessian norms of R0 atan2 (R0 / rho^2) and hypot (1 / rho).
 * With alpha = Phi^-1 u, the move of vertex v is
 *   |psi(v) alpha| <= wmax sum_k |psi(v) A_k| + sum_j |psi_j(v)| beta_j,
 * A_k = Phi^-1 L_k (n x 3), beta = |Phi^-1| |R|. lin (n x 18, column-
 * major: column 3k + d) receives the A_k, beta the beta_j; *all is set when
 * no bound exists (a point could reach the axis) and every vertex moves.
 */
int
om__rbf_bound_setup(const struct om_warp *warp, double *lin,
		    double beta[WARP_MAX], bool *all)
{
	double *inv = NULL, rem[WARP_MAX];
	lapack_int info;
	bool image = warp->params.domain == OM_DOMAIN_IMAGE;
	int ret;

	*all = false;
	memset(beta, 0, N * sizeof(double));
	for (int k = 0; k < OM_EXPR_COUNT; k++)
		for (int j = 0; j < N; j++) {
			double jac[3][3];

			if (image)
				image_jacobian(warp, warp->src_xyz[j], jac);
			for (int d = 0; d < 3; d++) {
				const double *v = warp->vec[k][j];

				lin[j + (3 * k + d) * N] = image ?
					jac[d][0] * v[0] + jac[d][1] * v[1] +
						jac[d][2] * v[2] :
					v[d];
			}
		}
	info = LAPACKE_dgetrs(LAPACK_COL_MAJOR, 'N', N, 3 * OM_EXPR_COUNT,
			      warp->lu, N, warp->ipiv, lin, N);
	if (info != 0)
		return -EINVAL;
	if (!image)
		return 0;

	for (int j = 0; j < N; j++) {
		double m = 0, rho = hypot(warp->src_xyz[j][0],
					  warp->src_xyz[j][2]);
		double rm;

		for (int k = 0; k < OM_EXPR_COUNT; k++)
			m += wmax * sqrt(dist2(warp->vec[k][j],
					       (const double[3]){ 0, 0, 0 }));
		rm = rho - m;
		if (!(rm > 0.1 * rho)) {
			*all = true;
			return 0;
		}
		rem[j] = m * m / 2 *
			 hypot(warp->r0 / (rm * rm), 1.0 / rm);
	}
	ret = om__rbf_inverse(warp, &inv);
	if (ret < 0)
		return ret;
	for (int j = 0; j < N; j++)
		for (int l = 0; l < N; l++)
			beta[j] += fabs(inv[j + l * N]) * rem[l];
	free(inv);
	return 0;
}

/*
 * The bound of om__rbf_bound_setup for nb rows psi (BATCH x n, column-major,
 * in rows): one dgemm for their linear parts (prod, BATCH x 18), then bound[b]
 * = wmax sum_k |psi_b A_k| + sum_j |psi_bj| beta_j (no second term when beta is
 * NULL).
 */
void
om__rbf_batch_bounds(const struct om_warp *warp, const double *rows,
		     size_t nb, const double *lin, const double beta[WARP_MAX],
		     double *prod, double bound[BATCH])
{
	cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, (int)nb,
		    3 * OM_EXPR_COUNT, N, 1.0, rows, BATCH, lin, N, 0.0, prod,
		    BATCH);
	for (size_t b = 0; b < nb; b++) {
		bound[b] = 0;
		for (int k = 0; k < OM_EXPR_COUNT; k++) {
			double x = prod[b + (3 * k) * BATCH];
			double y = prod[b + (3 * k + 1) * BATCH];
			double z = prod[b + (3 * k + 2) * BATCH];

			bound[b] += wmax * sqrt(x * x + y * y + z * z);
		}
		for (int j = 0; beta && j < N; j++)
			bound[b] += fabs(rows[b + j * BATCH]) * beta[j];
	}
}

/* Masked basis row psi_j(p) of pixel (c, r) at domain point p, weighted
 * down on an open eye's eyeball (eyes.c). */
static void
basis_row(const struct om_warp *warp, double c, double r, const double p[3],
	  double *row, size_t stride)
{
	double img[2] = { c, r }, mu = warp->params.mu;
	double eye = om__eyes_weight(warp, c, r);
	int8_t side[SLIT_VERTS - 1];

	if (warp->slit_on)
		om__slit_sides(warp, img, side);
	for (int j = 0; j < N; j++) {
		double rj = warp->radius[j];
		/* om__slit_mask is 1 when the two are apart: not called */
		double m = !warp->slit_on ||
			   om__slit_apart(warp, img, warp->src_img[j]) ? eye :
			   eye * om__slit_mask_point(warp, img, side, j);

		row[j * stride] = m == 0.0 ? 0.0 :
			m * kernel(dist2(p, warp->src[j]), rj * rj, mu);
	}
}

void
om__rbf_pixel_domain(const struct om_warp *warp, size_t px, double p[3])
{
	int cols = warp->scan->cols;

	om__points_to_domain(warp, (double)(px % cols), (double)(px / cols),
			     warp->scan->range[px], p);
}

/* Appends the batch's pixels keep[0 .. nk) (indices into px[] and the
 * batch `rows`, BATCH x n, column-major, ascending) to the region and
 * their basis rows to the panels. Point by point: a batch row of the
 * batch is read in order and a panel's row is written in order (vertex by
 * vertex, the batch's rows BATCH doubles apart missed the L1 on every
 * point: 0.2 s of the 100-point precompute). */
static void
region_add(struct om_warp *warp, const size_t *px, const uint16_t *keep,
	   size_t nk, const double *rows)
{
	size_t v0 = warp->region_n;

	for (size_t k = 0; k < nk; k++) {
		size_t v = v0 + k, p = px[keep[k]];

		warp->region[v] = (uint32_t)p;
		warp->region_of[p] = (int32_t)v;
		warp->region_cr[v * 2] = (uint16_t)(p % warp->scan->cols);
		warp->region_cr[v * 2 + 1] = (uint16_t)(p / warp->scan->cols);
	}
	for (int j = 0; j < N; j++) {
		const double *row = rows + (size_t)j * BATCH;

		for (size_t k = 0; k < nk; k++) {
			size_t v = v0 + k;

			warp->psi[(v / P) * N * P + (size_t)j * P + v % P] =
				(float)row[keep[k]];
		}
	}
	warp->region_n += nk;
}

/*
 * Psi's storage: tens of megabytes written once and streamed every frame,
 * 64-byte aligned for the kernel's aligned loads, its pages made at once
 * (MADV_POPULATE_WRITE, Linux 5.14; elsewhere it fails and each page is
 * made as it is first written): one system call instead of a page fault
 * per 4 KB, which on a paravirtualised guest costs more than the page
 * (the 100-point model's 90 MB: 0.64 -> 0.57 s of precompute). (Advising
 * huge pages made filling it faster still, 0.44 s, but stalled the
 * server's precompute in direct compaction when the machine was busy: not
 * done.)
 */
static float *
psi_alloc(const struct om_warp *warp, size_t panels)
{
	size_t bytes = panels * N * P * sizeof(float);
	float *psi = aligned_alloc(64, bytes);
#ifdef MADV_POPULATE_WRITE
	const uintptr_t page = 4096;
	uintptr_t a = ((uintptr_t)psi + page - 1) & ~(page - 1);
	uintptr_t b = ((uintptr_t)psi + bytes) & ~(page - 1);

	if (psi && b > a)
		(void)madvise((void *)a, b - a, MADV_POPULATE_WRITE);
#endif
	return psi;
}

/*
 * Psi holds its first n vertices in `allocated` panels: panels = the ones
 * they fill; the rows past n in the last and one spare panel are set to 0
 * (not memset before: touching 50 MB twice costs a tenth of a second), and
 * Psi is moved to a tight allocation when that is smaller.
 */
void
om__rbf_psi_finish(struct om_warp *warp, size_t n, size_t allocated)
{
	float *tight;

	warp->panels = (n + P - 1) / P;
	for (size_t v = n; v < (warp->panels + 1) * P; v++)
		for (int j = 0; j < N; j++)
			warp->psi[((v / P) * N + j) * P + v % P] = 0.0f;
	if (warp->panels + 1 >= allocated)
		return;
	tight = psi_alloc(warp, warp->panels + 1);
	if (tight) {
		memcpy(tight, warp->psi,
		       (warp->panels + 1) * N * P * sizeof(float));
		free(warp->psi);
		warp->psi = tight;
	}
}

/*
 * The region: pixels with data (all of them, or those of `subset`, n
 * ascending indices) whose bound exceeds the threshold. A subset warp
 * evaluates the kernels at its own pixels only, so a view mesh of a few
 * thousand vertices costs a few milliseconds, not the whole grid's 0.3 s.
 */
int
om__rbf_region(struct om_warp *warp, const uint32_t *subset, size_t n)
{
	const struct om_scan *scan = warp->scan;
	size_t npx = (size_t)scan->cols * scan->rows, ndata = 0, nb = 0;
	size_t end = subset ? n : npx;
	double *lin = NULL, *rows = NULL, *prod = NULL;
	double beta[WARP_MAX], bound[BATCH];
	size_t batch[BATCH], nk;
	uint16_t keep[BATCH];
	bool all;
	double thr = warp->params.threshold_mm;
	int ret;

	for (size_t i = 0; i < end; i++)
		ndata += om_range_valid(scan->range[subset ? subset[i] : i]);
	warp->region_of = malloc(npx * sizeof(*warp->region_of));
	warp->region = malloc((ndata ? ndata : 1) * sizeof(*warp->region));
	warp->region_cr = malloc((ndata ? ndata : 1) * 2 *
				 sizeof(*warp->region_cr));
	warp->psi = psi_alloc(warp, (ndata + P - 1) / P + 1);
	lin = malloc(N * 3 * OM_EXPR_COUNT * sizeof(*lin));
	rows = malloc(BATCH * N * sizeof(*rows));
	prod = malloc(BATCH * 3 * OM_EXPR_COUNT * sizeof(*prod));
	ret = -ENOMEM;
	if (!warp->region_of || !warp->region || !warp->region_cr ||
	    !warp->psi || !lin || !rows || !prod)
		goto err;
	memset(warp->region_of, 0xff, npx * sizeof(*warp->region_of));
	ret = om__rbf_bound_setup(warp, lin, beta, &all);
	if (ret < 0)
		goto err;

	/* Batches of pixels: basis rows (BATCH x n, column-major), then one
	 * dgemm for the linear part of every pixel's bound. */
	for (size_t i = 0; i <= end; i++) {
		size_t px = i < end ? (subset ? subset[i] : i) : npx;

		if (px < npx && om_range_valid(scan->range[px])) {
			double p[3];

			om__rbf_pixel_domain(warp, px, p);
			basis_row(warp, (double)(px % scan->cols),
				  (double)(px / scan->cols), p, rows + nb,
				  BATCH);
			batch[nb++] = px;
		}
		if (nb < BATCH && i < end)
			continue;
		if (nb == 0)
			break;
		/* with no bound or no threshold every pixel is in */
		if (!all && thr > 0)
			om__rbf_batch_bounds(warp, rows, nb, lin, beta, prod,
					     bound);
		nk = 0;
		for (size_t b = 0; b < nb; b++)
			if (all || thr <= 0 || bound[b] > thr)
				keep[nk++] = (uint16_t)b;
		region_add(warp, batch, keep, nk, rows);
		nb = 0;
	}
	/* the worst case assumed every pixel with data (kept when the
	 * region is within a panel of it) */
	om__rbf_psi_finish(warp, warp->region_n, (ndata + P - 1) / P);
	ret = 0;
err:
	free(lin);
	free(rows);
	free(prod);
	return ret;
}

void
om_warp_eval(const struct om_warp *warp, const double *alpha,
	     const double img[2], const double p[3], double out[3])
{
	double row[WARP_MAX];

	basis_row(warp, img[0], img[1], p, row, 1);
	out[0] = out[1] = out[2] = 0;
	for (int j = 0; j < N; j++)
		for (int d = 0; d < 3; d++)
			out[d] += alpha[j + d * N] * row[j];
}

void
om_warp_radii(const struct om_warp *warp, double r[OM_POINT_MAX])
{
	memcpy(r, warp->radius, sizeof(warp->radius));
}
