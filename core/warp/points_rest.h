/*
 * om_synth_solve's non-linear rest (points.h) over the points in columns
 * (one array per quantity): the portable reference (points.c, also the
 * AVX2 kernel's) and AVX-512's intrinsics (points_rest_avx512.c; ops.c
 * picks one), the same double operations in the same order. Private to
 * core/warp/.
 */
#ifndef OM_WARP_POINTS_REST_H
#define OM_WARP_POINTS_REST_H

#include <math.h>

#include "core/expr.h"
#include "core/layout.h"
#include "kernels.h"

/* What the rest reads at each point: SOLVE_FIELDS rows of n doubles
 * (om__points_solve_src). */
enum {
	SOLVE_S0, SOLVE_S2,	/* the source point's x and z */
	SOLVE_Q0, SOLVE_Q2,	/* s_c column - source, - source range */
	SOLVE_U,		/* 1 / rho, rho = hypot(x, z): with x and z
				 * points.c's jacobian() */
	SOLVE_V,		/* 2 per expression: vec's x and z */
	SOLVE_FIELDS = SOLVE_V + 2 * OM_EXPR_COUNT,
};

/* res (n x 2) of pts for weights w; c0 = s_c cols / (2 pi): the
 * kernels of kernels.h's om__rest_fn. */
void om__points_rest_portable(const double *pts, int n, const double *w,
			      double c0, double *res);
void om__points_rest_avx512(const double *pts, int n, const double *w,
			    double c0, double *res);

/* atan(t) for |t| <= ATAN_T: its series to t^29, below double's rounding
 * there (0.25^31 / 31 < 2^-60 of |t|). */
#define ATAN_T 0.25

#define ATAN_C(k) (((k) % 2 ? -1.0 : 1.0) / (2 * (k) + 1))

/* The series' 14 terms in t^2 by Estrin's scheme: a chain of four
 * multiply-adds on the powers t^4, t^8, t^16 instead of Horner's 14 (each
 * waiting for the last). */
static inline double
om__atan_small(double t)
{
	double t2 = t * t, t4 = t2 * t2, t8 = t4 * t4, t16 = t8 * t8;
	double p0 = ATAN_C(1) + ATAN_C(2) * t2, p1 = ATAN_C(3) + ATAN_C(4) * t2;
	double p2 = ATAN_C(5) + ATAN_C(6) * t2, p3 = ATAN_C(7) + ATAN_C(8) * t2;
	double p4 = ATAN_C(9) + ATAN_C(10) * t2;
	double p5 = ATAN_C(11) + ATAN_C(12) * t2;
	double p6 = ATAN_C(13) + ATAN_C(14) * t2;
	double r0 = (p0 + p1 * t4) + (p2 + p3 * t4) * t8;
	double r1 = (p4 + p5 * t4) + p6 * t8;

	return t + t * t2 * (r0 + r1 * t16);
}

/* The rows of pts by name. */
struct om__rest_rows {
	const double *s0, *s2, *q0, *q2, *u;
};

static inline struct om__rest_rows
om__rest_rows(const double *pts, int n)
{
	return (struct om__rest_rows){
		pts + SOLVE_S0 * n, pts + SOLVE_S2 * n, pts + SOLVE_Q0 * n,
		pts + SOLVE_Q2 * n, pts + SOLVE_U * n,
	};
}

/* Point i's move (dx, dz) from the weights that are not 0. */
static inline void
om__rest_move(const double *pts, int n, const double *w, double *dx,
	      double *dz)
{
	for (int i = 0; i < n; i++)
		dx[i] = dz[i] = 0;
	for (int k = 0; k < OM_EXPR_COUNT; k++) {
		const double *vx = pts + (SOLVE_V + 2 * k) * n, *vz = vx + n;
		double wk = w[k];

		if (wk == 0)
			continue;
		for (int i = 0; i < n; i++) {
			dx[i] += wk * vx[i];
			dz[i] += wk * vz[i];
		}
	}
}

/* The column's rest of the points whose angle is out of the series'
 * reach (or past a quarter turn), with atan2. */
static inline void
om__rest_far(const double *pts, int n, const double *w, double c0,
	     double *res)
{
	struct om__rest_rows p = om__rest_rows(pts, n);
	double dx[OM_POINT_MAX], dz[OM_POINT_MAX];

	om__rest_move(pts, n, w, dx, dz);
	for (int i = 0; i < n; i++) {
		double x = p.s0[i] + dx[i], z = p.s2[i] + dz[i];
		double cross = p.s2[i] * x - p.s0[i] * z;
		double dot = p.s0[i] * x + p.s2[i] * z;

		if (dot > 0 && fabs(cross / dot) <= ATAN_T)
			continue;
		res[i] = p.q0[i] + c0 * atan2(cross, dot) -
			 c0 * (p.u[i] * p.u[i]) *
			 (p.s2[i] * dx[i] - p.s0[i] * dz[i]);
	}
}

/*
 * Each point's move, then its rest: the column's from the angle between
 * the moved and the source point (the series for every point, a
 * branch-free loop; om__rest_far redoes the few out of its reach), the
 * range's from hypot; both less the Jacobian's linear part, made from
 * the source point and 1 / rho (one row read instead of jacobian()'s
 * four): c0 (z dx - x dz) / rho^2 in the column, (x dx + z dz) / rho in
 * the range. The row has no rest (linear in y).
 */
static inline void
om__rest_all(const double *pts, int n, const double *w, double c0,
	     double *res)
{
	struct om__rest_rows p = om__rest_rows(pts, n);
	double dx[OM_POINT_MAX], dz[OM_POINT_MAX], *r0 = res, *r2 = res + n;
	int far = 0;

	om__rest_move(pts, n, w, dx, dz);
	for (int i = 0; i < n; i++) {
		double x = p.s0[i] + dx[i], z = p.s2[i] + dz[i];
		double cross = p.s2[i] * x - p.s0[i] * z;
		double dot = p.s0[i] * x + p.s2[i] * z;
		double t = cross / dot;

		far += !(dot > 0 && fabs(t) <= ATAN_T);
		r0[i] = p.q0[i] + c0 * om__atan_small(t) -
			c0 * (p.u[i] * p.u[i]) *
			(p.s2[i] * dx[i] - p.s0[i] * dz[i]);
		r2[i] = p.q2[i] + sqrt(x * x + z * z) -
			p.u[i] * (p.s0[i] * dx[i] + p.s2[i] * dz[i]);
	}
	if (far)
		om__rest_far(pts, n, w, c0, res);
}

#endif
