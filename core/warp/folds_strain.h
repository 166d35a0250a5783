/*
 * The folds' strain pass (folds.c) over nodes in columns (one array per
 * quantity, so that a compiler vectorises it): the portable reference and
 * (folds_strain.c) and the AVX2 and AVX-512 builds of the same source
 * (folds_strain_avx2.c, folds_strain_avx512.c; ops.c picks one), the same
 * float operations in the same order, so the same bits (test_folds
 * compares them).
 * Private to core/warp/.
 */
#ifndef OM_WARP_FOLDS_STRAIN_H
#define OM_WARP_FOLDS_STRAIN_H

#include <math.h>
#include <stdbool.h>
#include <stddef.h>

/* Node k's values are element k of each array (n of them, padded to a
 * multiple of OM__STRAIN_PAD). Neighbours: L, R, U, D. */
#define OM__STRAIN_PAD 16
struct om__strain {
	size_t n;
	bool cartesian;
	float dtheta, inv_sc, inv_sr, pitch;
	/* per node, made once: each neighbour's neutral place relative to
	 * the node (struct node's a), has[i] 1 when neighbour i exists (0:
	 * no data or across the slit), the node's range, its stillness
	 * threshold, 1 / pixels spanned along the column and the row, the
	 * inverse neutral metric (cc, cr, rr) */
	float *a[4][3], *has[4], *rho, *still, *inv[2], *gi[3];
	/* per frame: the node's displacement and its neighbours' (0 for a
	 * still or missing one) */
	float *dv[3], *dn[4][3];
	/* out: compression (0 where still), larger stretch - 1, and the
	 * compression's direction over (column, row) */
	float *comp, *stretch, *dir[2];
};

typedef void (*om__strain_fn)(const struct om__strain *s);

void om__folds_strain_portable(const struct om__strain *s);
void om__folds_strain_avx2(const struct om__strain *s);
void om__folds_strain_avx512(const struct om__strain *s);

/*
 * Neighbour i of node k relative to it, moved (folds.c's rel): the image
 * domain's (rho dtheta, dy, drho) at the node's moved range, the
 * cartesian's 3-D difference; 0 for a missing neighbour.
 */
#define OM__STRAIN_REL(s, k, i, cart, o0, o1, o2) do {			\
	float d0_ = (s)->dn[i][0][k] - (s)->dv[0][k];			\
	float d1_ = (s)->dn[i][1][k] - (s)->dv[1][k];			\
	float d2_ = (s)->dn[i][2][k] - (s)->dv[2][k];			\
	float h_ = (s)->has[i][k];					\
	if (cart) {							\
		o0 = (s)->a[i][0][k] + d0_;				\
		o1 = (s)->a[i][1][k] + d1_;				\
	} else {							\
		o0 = ((s)->rho[k] + (s)->dv[2][k]) * (s)->dtheta *	\
		     ((s)->a[i][0][k] + d0_ * (s)->inv_sc);		\
		o1 = -(s)->pitch * ((s)->a[i][1][k] + d1_ * (s)->inv_sr); \
	}								\
	o2 = (s)->a[i][2][k] + d2_;					\
	o0 = h_ != 0 ? o0 : 0.0f;					\
	o1 = h_ != 0 ? o1 : 0.0f;					\
	o2 = h_ != 0 ? o2 : 0.0f;					\
} while (0)

/* No dependence between a loop's iterations (GCC's pragma; clang
 * vectorises these loops without it). */
#if defined(__GNUC__) && !defined(__clang__)
#define OM__IVDEP _Pragma("GCC ivdep")
#else
#define OM__IVDEP
#endif

/* Node k's principal stretches (folds.c's strain, one node). */
static inline __attribute__((always_inline)) void
om__strain_node(const struct om__strain *s, size_t k, bool cart)
{
	float most = 0, l[3], r[3], u[3], d[3], tc[3], tr[3], g[3], m[4];
	float tr_m, det, disc, lmin, lmax, dc, dr, len, q, comp, stretch, d0, d3;
	bool swap;

	for (int i = 0; i < 4; i++)
		for (int e = 0; e < 3; e++) {
			float x = fabsf(s->dn[i][e][k] - s->dv[e][k]);

			x = s->has[i][k] != 0 ? x : 0.0f;
			most = x > most ? x : most;
		}
	OM__STRAIN_REL(s, k, 0, cart, l[0], l[1], l[2]);
	OM__STRAIN_REL(s, k, 1, cart, r[0], r[1], r[2]);
	OM__STRAIN_REL(s, k, 2, cart, u[0], u[1], u[2]);
	OM__STRAIN_REL(s, k, 3, cart, d[0], d[1], d[2]);
	for (int e = 0; e < 3; e++) {
		tc[e] = (r[e] - l[e]) * s->inv[0][k];
		tr[e] = (d[e] - u[e]) * s->inv[1][k];
	}
	g[0] = tc[0] * tc[0] + tc[1] * tc[1] + tc[2] * tc[2];
	g[1] = tc[0] * tr[0] + tc[1] * tr[1] + tc[2] * tr[2];
	g[2] = tr[0] * tr[0] + tr[1] * tr[1] + tr[2] * tr[2];
	/* M = G^-1 g: its eigenvalues are the squared principal stretches,
	 * its eigenvectors their directions over (column, row) */
	m[0] = s->gi[0][k] * g[0] + s->gi[1][k] * g[1];
	m[1] = s->gi[0][k] * g[1] + s->gi[1][k] * g[2];
	m[2] = s->gi[1][k] * g[0] + s->gi[2][k] * g[1];
	m[3] = s->gi[1][k] * g[1] + s->gi[2][k] * g[2];
	tr_m = m[0] + m[3];
	det = m[0] * m[3] - m[1] * m[2];
	disc = 0.25f * tr_m * tr_m - det;
	/* each sqrt and division on an operand that cannot trap (the
	 * compiler then vectorises; the same values as testing after) */
	disc = sqrtf(disc > 0 ? disc : 0);
	lmin = 0.5f * tr_m - disc;
	lmax = 0.5f * tr_m + disc;
	comp = 1 - sqrtf(lmin > 0 ? lmin : 0);
	stretch = sqrtf(lmax > 0 ? lmax : 0) - 1;
	/* (M - lmin I) d = 0 */
	/* (every arm of a choice computed before it: the compiler then
	 * vectorises without assuming that floating point cannot trap) */
	swap = fabsf(m[1]) > fabsf(m[2]);
	d0 = lmin - m[3];
	d3 = lmin - m[0];
	dc = swap ? m[1] : d0;
	dr = swap ? d3 : m[2];
	len = sqrtf(dc * dc + dr * dr);
	q = len > 0 ? len : 1.0f;
	d0 = dc / q;
	d3 = dr / q;
	s->dir[0][k] = len > 0 ? d0 : 1.0f;
	s->dir[1][k] = len > 0 ? d3 : 0.0f;
	/* a node that moves almost rigidly has no strain */
	s->comp[k] = most < s->still[k] ? 0.0f : comp;
	s->stretch[k] = most < s->still[k] ? 0.0f : stretch;
}

/* All nodes: one loop per domain, so that each vectorises (from a copy
 * of the columns' pointers, which the stores then cannot alias). */
static inline void
om__strain_all(const struct om__strain *in)
{
	const struct om__strain s = *in;

	if (s.cartesian) {
		OM__IVDEP
		for (size_t k = 0; k < s.n; k++)
			om__strain_node(&s, k, true);
	} else {
		OM__IVDEP
		for (size_t k = 0; k < s.n; k++)
			om__strain_node(&s, k, false);
	}
}

#endif
