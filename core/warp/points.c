/*
 * The warp's points: the model's n source points on the scan (the enrolled
 * ones as picked, the others, the thesis's standard points and any extra
 * ones, from the model's neutral face moved onto the surface), their
 * domain coordinates, and each frame's targets.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/frame.h"
#include "state.h"
#include "points.h"
#include "points_rest.h"

#define N (warp->n)

/* "point 15 (...)", for messages (rbf.c too). */
void
om__points_name(int id, char *buf, size_t len)
{
	const struct om_landmark_info *info = om_landmark_info(id);

	snprintf(buf, len, "point %d (%s)", info->index, info->name);
}

/* Bilinear range at (c, r) or an error naming the point. */
static int
read_range(const struct om_scan *scan, int id, double c, double r,
	   const char *how, double *rho, const struct om_log *log)
{
	char name[64];
	int ret = om_scan_range_at(scan, c, r, rho);

	if (ret == 0)
		return 0;
	om__points_name(id, name, sizeof(name));
	om_log_error(log,
		     "%s%s at column %.2f, row %.2f: %s", name, how, c, r,
		     ret == -ERANGE ? "outside the scan's rows" :
				      "no range data around it");
	return -EINVAL;
}

static int
check_landmarks(const struct om_landmarks *lm, bool measured, int n,
		const struct om_log *log)
{
	char missing[512] = "";

	if (lm->kind != OM_LANDMARKS_IMAGE) {
		om_log_error(log, "landmarks: need image positions (col row), "
				  "not 3-D points");
		return -EINVAL;
	}
	for (int i = 0; i < n; i++) {
		bool need = measured || om_landmark_is_enrolled(i);

		if (!need || (lm->present[i] && isfinite(lm->p[i][0]) &&
			      isfinite(lm->p[i][1])))
			continue;
		snprintf(missing + strlen(missing),
			 sizeof(missing) - strlen(missing), " %d (%s)",
			 om_landmark_info(i)->index, om_landmark_info(i)->name);
	}
	if (missing[0]) {
		if (measured)
			om_log_error(log, "landmarks: missing points:%s "
				     "(--measured needs all %d of the "
				     "model's)", missing, n);
		else
			om_log_error(log, "landmarks: missing points:%s",
				     missing);
		return -EINVAL;
	}
	return 0;
}

/* The domain coordinates of pixel position (c, r) at range rho. */
void
om__points_to_domain(const struct om_warp *warp, double c, double r, double rho,
		     double out[3])
{
	if (warp->params.domain == OM_DOMAIN_IMAGE) {
		out[0] = c * warp->s_c;
		out[1] = r * warp->s_r;
		out[2] = rho;
	} else {
		om_scan_point(warp->scan, c, r, rho, out);
	}
}

/* Pixel coordinates of 3-D point x, its column unwrapped to lie within half
 * a turn of column `near` (the face never straddles the seam, but the
 * cylinder's column wraps). */
static void
to_pixel(const struct om_scan *scan, const double x[3], double near,
	 double *c, double *r, double *rho)
{
	om_scan_cylinder(scan, x, c, r, rho);
	*c += scan->cols * round((near - *c) / scan->cols);
}

int
om__points_place(struct om_warp *warp, const struct om_landmarks *lm,
		 const struct om_model *model, const struct om_log *log)
{
	static const int lower[4] = { OM_LM_SLIT_LOWER_20, OM_LM_SLIT_LOWER_40,
				      OM_LM_SLIT_LOWER_60, OM_LM_SLIT_LOWER_80 };
	const struct om_scan *scan = warp->scan;
	bool measured = warp->params.measured;
	double rho[WARP_MAX];
	bool placed[WARP_MAX] = { false };
	struct om_frame frame;
	int ret;

	ret = check_landmarks(lm, measured, N, log);
	if (ret < 0)
		return ret;
	/* Points picked on the scan, and the lower lip one row below. */
	for (int i = 0; i < N; i++) {
		if (!measured && !om_landmark_is_enrolled(i))
			continue;
		warp->src_img[i][0] = lm->p[i][0];
		warp->src_img[i][1] = lm->p[i][1];
		placed[i] = true;
	}
	if (!measured)
		for (int k = 0; k < 4; k++) {
			warp->src_img[lower[k]][0] = warp->src_img[lower[k] - 1][0];
			warp->src_img[lower[k]][1] =
				warp->src_img[lower[k] - 1][1] + 1.0;
			placed[lower[k]] = true;
		}
	for (int i = 0; i < N; i++) {
		if (!placed[i])
			continue;
		ret = read_range(scan, i, warp->src_img[i][0],
				 warp->src_img[i][1], "", &rho[i], log);
		if (ret < 0)
			return ret;
		om_scan_point(scan, warp->src_img[i][0], warp->src_img[i][1],
			      rho[i], warp->src_xyz[i]);
	}
	ret = om_frame_init(&frame, warp->src_xyz[OM_LM_N],
			    warp->src_xyz[OM_LM_M_R], warp->src_xyz[OM_LM_M_L],
			    warp->src_xyz[OM_LM_E_R], warp->src_xyz[OM_LM_E_L],
			    log);
	if (ret < 0)
		return ret;
	/* The others from the standard neutral parameters, then along the
	 * cylinder radius onto the surface: theta and height kept, range
	 * read from the scan (DESIGN.md's second refinement: a point floating
	 * off the skin would drag the surface towards it). */
	for (int i = 0; i < N; i++) {
		double x[3], c, r, rr;

		if (placed[i])
			continue;
		om_frame_decode(&frame, model->neutral[i], x);
		to_pixel(scan, x, scan->cols / 2.0, &c, &r, &rr);
		ret = read_range(scan, i, c, r, " (placed from the model)",
				 &rho[i], log);
		if (ret < 0)
			return ret;
		warp->src_img[i][0] = c;
		warp->src_img[i][1] = r;
		om_scan_point(scan, c, r, rho[i], warp->src_xyz[i]);
	}
	for (int k = 0; k < OM_EXPR_COUNT; k++)
		for (int i = 0; i < N; i++)
			om_frame_vector(&frame, model->change[k][i],
					warp->vec[k][i]);

	warp->r0 = (rho[OM_LM_N] + rho[OM_LM_M_R] + rho[OM_LM_M_L]) / 3.0;
	warp->s_c = warp->r0 * 2.0 * M_PI / scan->cols;
	warp->s_r = scan->pitch;
	for (int i = 0; i < N; i++)
		om__points_to_domain(warp, warp->src_img[i][0],
				     warp->src_img[i][1], rho[i], warp->src[i]);
	return 0;
}

/* Targets q_i = source + sum_k w_k (da A + db B + dc C), domain coords. */
void
om__points_targets(const struct om_warp *warp, const double w[OM_EXPR_COUNT],
		   double q[WARP_MAX][3])
{
	for (int i = 0; i < N; i++) {
		double x[3], c, r, rho;

		for (int d = 0; d < 3; d++) {
			x[d] = warp->src_xyz[i][d];
			for (int k = 0; k < OM_EXPR_COUNT; k++)
				x[d] += w[k] * warp->vec[k][i][d];
		}
		if (warp->params.domain == OM_DOMAIN_CARTESIAN) {
			memcpy(q[i], x, sizeof(x));
			continue;
		}
		to_pixel(warp->scan, x, warp->src_img[i][0], &c, &r, &rho);
		om__points_to_domain(warp, c, r, rho, q[i]);
	}
}

/* d (s_c column, range) / d (x, z) at source point i: (j[0], j[1]) for
 * the column, (j[2], j[3]) for the range (the row's is -1 in y); the
 * rest (points_rest.h) subtracts the same from 1 / rho. */
static void
jacobian(const struct om_warp *warp, int i, double j[4])
{
	const double *s = warp->src_xyz[i];
	double c0 = warp->s_c * (warp->scan->cols / (2.0 * M_PI));
	double rr = s[0] * s[0] + s[2] * s[2];

	j[0] = c0 * s[2] / rr;
	j[1] = -c0 * s[0] / rr;
	j[2] = s[0] / sqrt(rr);
	j[3] = s[2] / sqrt(rr);
}

void
om__points_solve_src(const struct om_warp *warp, double *pts)
{
	for (int i = 0; i < N; i++) {
		const double *s = warp->src_xyz[i];
		double col, r, rho;

		to_pixel(warp->scan, s, warp->src_img[i][0], &col, &r, &rho);
		pts[SOLVE_S0 * N + i] = s[0];
		pts[SOLVE_S2 * N + i] = s[2];
		pts[SOLVE_Q0 * N + i] = col * warp->s_c - warp->src[i][0];
		pts[SOLVE_Q2 * N + i] = -warp->src[i][2];
		pts[SOLVE_U * N + i] = 1.0 / rho;	/* hypot(x, z) */
		for (int k = 0; k < OM_EXPR_COUNT; k++) {
			pts[(SOLVE_V + 2 * k) * N + i] = warp->vec[k][i][0];
			pts[(SOLVE_V + 2 * k + 1) * N + i] = warp->vec[k][i][2];
		}
	}
}

void
om__points_solve_linear(const struct om_warp *warp, int k, double *b)
{
	for (int i = 0; i < N; i++) {
		const double *v = warp->vec[k][i];
		double j[4];

		if (warp->params.domain != OM_DOMAIN_IMAGE) {
			for (int d = 0; d < 3; d++)
				b[i + d * N] = v[d];
			continue;
		}
		jacobian(warp, i, j);
		b[i] = j[0] * v[0] + j[1] * v[2];
		b[i + N] = -v[1];
		b[i + 2 * N] = j[2] * v[0] + j[3] * v[2];
	}
}

void
om__points_rest_portable(const double *pts, int n, const double *w,
			 double c0, double *res)
{
	om__rest_all(pts, n, w, c0, res);
}

/* The rest's c0 (points_rest.h): s_c cols / (2 pi), mm per radian. */
double
om__points_solve_c0(const struct om_warp *warp)
{
	return warp->s_c * (warp->scan->cols / (2.0 * M_PI));
}

int
om_warp_points(const struct om_warp *warp, const double w[OM_EXPR_COUNT],
	       double src[OM_POINT_MAX][3], double dst[OM_POINT_MAX][3],
	       const struct om_log *log)
{
	int ret = om_weights_check(w, log);

	if (ret < 0)
		return ret;
	memcpy(src, warp->src, sizeof(warp->src));
	om__points_targets(warp, w, dst);
	return 0;
}

void
om_warp_source_pixels(const struct om_warp *warp, double img[WARP_MAX][2])
{
	memcpy(img, warp->src_img, sizeof(warp->src_img));
}
