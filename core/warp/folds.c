/*
 * Folds and wrinkles from the warp's own strain (core/folds.h): at the
 * region vertices of a lattice of every fourth column and row, the
 * principal stretches of the skin between the neutral surface and the
 * warped one; compression darkens, most along its ridge (where a fold
 * forms), stretch lightens a little; the frame's pixels take the shade of
 * the skin the warp brought there (an inverse map of the displacement).
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/folds.h"
#include "core/mem.h"
#include "state.h"

/* The lattice: every LAT-th column and row (4.8 mm on the demo). The
 * strain's scale is the kernels' (centimetres), so the lattice loses
 * nothing visible and takes a sixteenth of the work. */
#define LAT 4
/* The strain's stencil: the next lattice node along the column and the
 * row (a nearer pixel where that one has no data or is across the slit).
 * Over one pixel the kinks of the RBF field (the slit mask's fade along
 * rays from the mouth corners) drew thin lines of strain where the skin
 * makes no fold; over LAT they fade into the real strain. */
#define STEP LAT
/* How far to each side of a node the ridge test looks across the
 * compression, mm: about a fold's half width on a face. */
#define RIDGE_MM 4.0
/* Fixed-point steps of the inverse map x = p - shift(x): the field is
 * smooth (|grad shift| well under 1 off the mouth). */
#define INVERSE_STEPS 2
/* Output tiles, pixels a side: only those that shaded skin reaches are
 * visited. */
#define TILE 8
/* The inverse map's spacing inside a tile, pixels (divides TILE): the
 * lattice's, whose shade it samples. */
#define OUT_STEP LAT
/* A node whose displacement differs from each neighbour's by less than
 * this per pixel between them (domain units, mm) has a strain under 1.5 %,
 * half the default onset: it is not computed (most of the region, far
 * from the features, moves almost rigidly). */
#define STILL_MM_PER_PX 0.015
/* A shade closer to 1 than this is 1: under a step of the wire's 8-bit
 * colour, and it keeps the tiles to visit to where a fold shows. */
#define SHADE_EPS (1.0 / 512)
/* Nodes of border around the lattice's region: off values for sampling. */
#define BORDER 3

enum { NB_L, NB_R, NB_U, NB_D };
/* A neighbour that has data but cannot move (displacement 0). */
#define NB_STILL (-1)
/* No neighbour: no data there, or across the mouth slit. */
#define NB_NONE (-2)

struct node {
	uint32_t v;			/* region vertex */
	uint32_t at;			/* index in the lattice planes */
	int32_t nb[4];			/* region vertex, NB_STILL or NB_NONE */
	/* each neighbour's neutral place relative to the node: the image
	 * domain's (columns, rows, range difference in mm), the cartesian's
	 * 3-D difference (mm); 0 for NB_NONE */
	float a[4][3];
	float inv[2];			/* 1 / pixels spanned along the column,
					   the row */
	float rho;			/* the node's range, mm */
	float still;			/* STILL_MM_PER_PX x the nearest
					   neighbour's distance, pixels */
	float ginv[3];			/* inverse neutral metric (cc, cr, rr)
					   over (column, row) */
	float tocr[3];			/* cartesian: the first-order (column,
					   row) shift of an xyz move: dc = t0 ux
					   + t1 uz, dr = t2 uy */
};

struct om_folds {
	const struct om_warp *warp;
	struct om_folds_params p;
	struct node *node;		/* lattice nodes that can strain */
	size_t n;
	int c0, r0, nw, nh;		/* node (i, j) is pixel (c0 + LAT i,
					   r0 + LAT j) */
	double dtheta;			/* radians per column */
	double inv_sc, inv_sr;		/* 1 / s_c, 1 / s_r */
	float dtheta_f, inv_sc_f, inv_sr_f, pitch_f;	/* the same, and the
					   scan's pitch, for the strain */
	double ridge[2];		/* RIDGE_MM in nodes along a column,
					   a row */
	bool cartesian;		/* cartesian domain: node.a and the
					   displacements are 3-D */
	float *comp;			/* lattice: compression */
	float *dir;			/* lattice x 2: its direction */
	float *stretch;			/* lattice: larger stretch - 1 */
	float *shade;			/* lattice: colour factor, 1 off it */
	float *shift;			/* lattice x 2: (column, row) move */
	uint8_t *tile;			/* output tiles to visit */
	int tw, th;
};

void
om_folds_params_default(struct om_folds_params *p)
{
	p->dark = 0.4;
	p->line = 0.85;
	p->onset = 0.03;
	p->full = 0.15;
	p->light = 0.05;
}

int
om_folds_params_check(const struct om_folds_params *p,
		      const struct om_log *log)
{
	if (!(p->dark >= 0 && p->dark <= 0.9)) {
		om_log_error(log, "folds: dark %g is not in [0, 0.9]", p->dark);
		return -EINVAL;
	}
	if (!(p->line >= 0 && p->line <= 1)) {
		om_log_error(log, "folds: line %g is not in [0, 1]", p->line);
		return -EINVAL;
	}
	if (!(p->light >= 0 && p->light <= 0.5)) {
		om_log_error(log, "folds: light %g is not in [0, 0.5]",
			     p->light);
		return -EINVAL;
	}
	if (!(p->onset >= 0 && p->full > p->onset && p->full <= 1)) {
		om_log_error(log, "folds: onset %g and full %g need "
			     "0 <= onset < full <= 1", p->onset, p->full);
		return -EINVAL;
	}
	return 0;
}

void
om_folds_destroy(struct om_folds *f)
{
	if (!f)
		return;
	OM_FREE_ALL(f->node, f->comp, f->dir, f->stretch, f->shade, f->shift,
		    f->tile, f);
}

/* Pixel `step` away from (c, r) in direction k, or -1 off the grid (the
 * cylinder's seam is behind the head: no neighbour across it). */
static long
neighbour_px(const struct om_scan *s, int c, int r, int k, int step)
{
	static const int dc[4] = { -1, 1, 0, 0 }, dr[4] = { 0, 0, -1, 1 };
	int nc = c + dc[k] * step, nr = r + dr[k] * step;

	if (nr < 0 || nr >= s->rows || nc < 0 || nc >= s->cols)
		return -1;
	return (long)nr * s->cols + nc;
}

/*
 * Neighbour k of a node relative to it (mm, a local orthonormal frame),
 * moved by the displacements dv (the node's) and dn (the neighbour's; NULL
 * for a still one), domain coordinates: the image domain's (rho dtheta,
 * dy, drho) at the node's moved range, the cartesian's 3-D difference.
 */
static inline void
rel(const struct om_folds *f, const struct node *nd, int k, const float *dv,
    const float *dn, float out[3])
{
	static const float zero[3] = { 0, 0, 0 };
	const float *a = nd->a[k];

	if (!dn)
		dn = zero;
	if (f->cartesian) {
		for (int i = 0; i < 3; i++)
			out[i] = a[i] + (dn[i] - dv[i]);
		return;
	}
	out[0] = (nd->rho + dv[2]) * f->dtheta_f *
		 (a[0] + (dn[0] - dv[0]) * f->inv_sc_f);
	out[1] = -f->pitch_f * (a[1] + (dn[1] - dv[1]) * f->inv_sr_f);
	out[2] = a[2] + (dn[2] - dv[2]);
}

/* The tangents of a node along columns and rows (mm per pixel): central
 * differences where both sides are there, else one side. disp: the run's
 * displacements (NULL: the neutral). Returns false when a direction has
 * no neighbour. */
static bool
tangents(const struct om_folds *f, const struct node *nd, const float *disp,
	 float tc[3], float tr[3])
{
	static const float zero[3] = { 0, 0, 0 };
	const float *dv = disp ? disp + (size_t)nd->v * 3 : zero;

	for (int axis = 0; axis < 2; axis++) {
		float *t = axis ? tr : tc, a[3] = { 0 }, b[3] = { 0 };
		int lo = axis ? NB_U : NB_L, hi = axis ? NB_D : NB_R;
		int32_t nl = nd->nb[lo], nh = nd->nb[hi];

		if (nl == NB_NONE && nh == NB_NONE)
			return false;
		if (nl != NB_NONE)
			rel(f, nd, lo, dv, disp && nl >= 0 ?
			    disp + (size_t)nl * 3 : NULL, a);
		if (nh != NB_NONE)
			rel(f, nd, hi, dv, disp && nh >= 0 ?
			    disp + (size_t)nh * 3 : NULL, b);
		for (int k = 0; k < 3; k++)
			t[k] = (b[k] - a[k]) * nd->inv[axis];
	}
	return true;
}

static void
metric(const float tc[3], const float tr[3], float g[3])
{
	g[0] = tc[0] * tc[0] + tc[1] * tc[1] + tc[2] * tc[2];
	g[1] = tc[0] * tr[0] + tc[1] * tr[1] + tc[2] * tr[2];
	g[2] = tr[0] * tr[0] + tr[1] * tr[1] + tr[2] * tr[2];
}

/* A lattice node's neighbours, metric and shift factors; false when it
 * has no strain (no tangent, or a degenerate surface). */
static bool
node_init(struct om_folds *f, struct node *nd, size_t v)
{
	const struct om_warp *warp = f->warp;
	const struct om_scan *s = warp->scan;
	size_t px = warp->region[v];
	int c = (int)(px % s->cols), r = (int)(px / s->cols);
	double p[2] = { c, r }, det;
	float tc[3], tr[3], g[3];

	int span[2] = { 0, 0 };

	nd->v = (uint32_t)v;
	nd->at = (uint32_t)((r - f->r0) / LAT * f->nw + (c - f->c0) / LAT);
	nd->rho = s->range[px];
	memset(nd->a, 0, sizeof(nd->a));
	for (int k = 0; k < 4; k++) {
		nd->nb[k] = NB_NONE;
		for (int st = STEP; st > 0; st--) {
			long npx = neighbour_px(s, c, r, k, st);
			double q[2];

			if (npx < 0 || !om_range_valid(s->range[npx]))
				continue;
			q[0] = (double)(npx % s->cols);
			q[1] = (double)(npx / s->cols);
			if (om_warp_across(warp, p, q))
				continue;
			nd->nb[k] = (int32_t)om_warp_region_index(warp,
								  (size_t)npx);
			if (nd->nb[k] < 0)
				nd->nb[k] = NB_STILL;
			span[k / 2] += st;
			if (f->cartesian) {
				double x0[3], x1[3];

				om_scan_point(s, c, r, s->range[px], x0);
				om_scan_point(s, q[0], q[1], s->range[npx], x1);
				for (int i = 0; i < 3; i++)
					nd->a[k][i] = (float)(x1[i] - x0[i]);
			} else {
				nd->a[k][0] = (float)(q[0] - c);
				nd->a[k][1] = (float)(q[1] - r);
				nd->a[k][2] = s->range[npx] - s->range[px];
			}
			break;
		}
	}
	nd->still = (float)STILL_MM_PER_PX;
	for (int k = 0; k < 4; k++)
		if (nd->nb[k] != NB_NONE) {
			float d = f->cartesian ? 1.0f : fabsf(nd->a[k][0]) +
						   fabsf(nd->a[k][1]);

			nd->still = fminf(nd->still,
					  (float)STILL_MM_PER_PX * d);
		}
	nd->inv[0] = span[0] ? 1.0f / span[0] : 0;
	nd->inv[1] = span[1] ? 1.0f / span[1] : 0;
	if (f->cartesian) {
		double theta = om_scan_theta(s, c), rho = s->range[px];

		nd->tocr[0] = (float)(cos(theta) / (rho * f->dtheta));
		nd->tocr[1] = (float)(-sin(theta) / (rho * f->dtheta));
		nd->tocr[2] = (float)(-1.0 / s->pitch);
	}
	if (!tangents(f, nd, NULL, tc, tr))
		return false;
	metric(tc, tr, g);
	det = (double)g[0] * g[2] - (double)g[1] * g[1];
	if (!(det > 1e-6 * ((double)g[0] + g[2]) * ((double)g[0] + g[2])))
		return false;
	nd->ginv[0] = (float)(g[2] / det);
	nd->ginv[1] = (float)(-g[1] / det);
	nd->ginv[2] = (float)(g[0] / det);
	return true;
}

int
om_folds_create(const struct om_warp *warp,
		const struct om_folds_params *params, struct om_folds **out,
		const struct om_log *log)
{
	const struct om_scan *s = warp->scan;
	struct om_folds *f;
	int cmin = s->cols, rmin = s->rows, cmax = -1, rmax = -1;
	size_t lat, nodes = 0;

	if (warp->subset) {
		om_log_error(log, "folds: a subset warp has no frame to shade");
		return -EINVAL;
	}
	if (om_folds_params_check(params, log) < 0)
		return -EINVAL;
	f = calloc(1, sizeof(*f));
	if (!f)
		return -ENOMEM;
	f->warp = warp;
	f->p = *params;
	f->dtheta = 2 * M_PI / s->cols;
	f->inv_sc = 1.0 / warp->s_c;
	f->inv_sr = 1.0 / warp->s_r;
	f->dtheta_f = (float)f->dtheta;
	f->inv_sc_f = (float)f->inv_sc;
	f->inv_sr_f = (float)f->inv_sr;
	f->pitch_f = (float)s->pitch;
	f->ridge[0] = RIDGE_MM / warp->s_c / LAT;
	f->ridge[1] = RIDGE_MM / warp->s_r / LAT;
	for (size_t v = 0; v < warp->region_n; v++) {
		int c = (int)(warp->region[v] % s->cols);
		int r = (int)(warp->region[v] / s->cols);

		cmin = c < cmin ? c : cmin;
		rmin = r < rmin ? r : rmin;
		cmax = c > cmax ? c : cmax;
		rmax = r > rmax ? r : rmax;
	}
	if (cmax < 0)
		cmin = rmin = cmax = rmax = 0;
	for (size_t v = 0; v < warp->region_n; v++)
		nodes += (warp->region[v] % s->cols - cmin) % LAT == 0 &&
			 (warp->region[v] / s->cols - rmin) % LAT == 0;
	/* a border of off nodes all round: samples need no bounds tests */
	f->c0 = cmin - BORDER * LAT;
	f->r0 = rmin - BORDER * LAT;
	f->nw = (cmax - cmin) / LAT + 1 + 2 * BORDER;
	f->nh = (rmax - rmin) / LAT + 1 + 2 * BORDER;
	lat = (size_t)f->nw * f->nh;
	f->tw = (s->cols + TILE - 1) / TILE;
	f->th = (s->rows + TILE - 1) / TILE;
	f->node = malloc((nodes + 1) * sizeof(*f->node));
	f->comp = calloc(lat, sizeof(*f->comp));
	f->dir = calloc(lat, 2 * sizeof(*f->dir));
	f->stretch = calloc(lat, sizeof(*f->stretch));
	f->shade = malloc(lat * sizeof(*f->shade));
	f->shift = calloc(lat, 2 * sizeof(*f->shift));
	f->tile = calloc((size_t)f->tw * f->th, 1);
	f->cartesian = warp->params.domain == OM_DOMAIN_CARTESIAN;
	if (!f->node || !f->comp || !f->dir || !f->stretch ||
	    !f->shade || !f->shift || !f->tile) {
		om_folds_destroy(f);
		return -ENOMEM;
	}
	for (size_t i = 0; i < lat; i++)
		f->shade[i] = 1.0f;
	for (size_t v = 0; v < warp->region_n; v++) {
		int c = (int)(warp->region[v] % s->cols);
		int r = (int)(warp->region[v] / s->cols);

		if ((c - f->c0) % LAT || (r - f->r0) % LAT)
			continue;
		if (node_init(f, &f->node[f->n], v))
			f->n++;
	}
	*out = f;
	return 0;
}

static double
smooth01(double x)
{
	x = x < 0 ? 0 : x > 1 ? 1 : x;
	return x * x * (3 - 2 * x);
}

/* Bilinear sample of a lattice plane (`k` floats a node, component `o`)
 * at lattice position (x, y), clamped into the border (off values). */
static inline float
lat_at(const struct om_folds *f, const float *plane, int k, int o, double x,
       double y)
{
	double lx = f->nw - 1.001, ly = f->nh - 1.001;
	int ix, iy;
	double fx, fy;
	const float *a;

	x = x < 0 ? 0 : x > lx ? lx : x;
	y = y < 0 ? 0 : y > ly ? ly : y;
	ix = (int)x;
	iy = (int)y;
	fx = x - ix;
	fy = y - iy;
	a = plane + ((size_t)iy * f->nw + ix) * k + o;
	return (float)((a[0] * (1 - fx) + a[k] * fx) * (1 - fy) +
		       (a[(size_t)f->nw * k] * (1 - fx) +
			a[(size_t)f->nw * k + k] * fx) * fy);
}

/* lat_at of both components of a 2-float plane. */
static inline void
lat_at2(const struct om_folds *f, const float *plane, double x, double y,
	float out[2])
{
	double lx = f->nw - 1.001, ly = f->nh - 1.001;
	int ix, iy;
	float fx, fy;
	const float *a, *b;

	x = x < 0 ? 0 : x > lx ? lx : x;
	y = y < 0 ? 0 : y > ly ? ly : y;
	ix = (int)x;
	iy = (int)y;
	fx = (float)(x - ix);
	fy = (float)(y - iy);
	a = plane + ((size_t)iy * f->nw + ix) * 2;
	b = a + (size_t)f->nw * 2;
	for (int k = 0; k < 2; k++)
		out[k] = (a[k] * (1 - fx) + a[2 + k] * fx) * (1 - fy) +
			 (b[k] * (1 - fx) + b[2 + k] * fx) * fy;
}

/* Pass 1: each node's principal stretches: compression and its
 * direction, and stretch, into the lattice planes. */
static void
strain(struct om_folds *f, const float *disp)
{
	for (size_t k = 0; k < f->n; k++) {
		const struct node *nd = &f->node[k];
		const float *gi = nd->ginv;
		float tc[3], tr[3], g[3], m[4], tr_m, det, disc, lmin, lmax;
		float dc, dr, len;
		const float *dv = disp + (size_t)nd->v * 3;
		float most = 0;

		for (int i = 0; i < 4; i++) {
			const float *dn = nd->nb[i] >= 0 ?
				disp + (size_t)nd->nb[i] * 3 : NULL;

			if (nd->nb[i] == NB_NONE)
				continue;
			for (int d = 0; d < 3; d++)
				most = fmaxf(most, fabsf((dn ? dn[d] : 0) - dv[d]));
		}
		if (most < nd->still) {
			f->comp[nd->at] = 0;
			f->stretch[nd->at] = 0;
			continue;
		}
		tangents(f, nd, disp, tc, tr);
		metric(tc, tr, g);
		/* M = G^-1 g: its eigenvalues are the squared principal
		 * stretches, its eigenvectors their directions over
		 * (column, row) */
		m[0] = gi[0] * g[0] + gi[1] * g[1];
		m[1] = gi[0] * g[1] + gi[1] * g[2];
		m[2] = gi[1] * g[0] + gi[2] * g[1];
		m[3] = gi[1] * g[1] + gi[2] * g[2];
		tr_m = m[0] + m[3];
		det = m[0] * m[3] - m[1] * m[2];
		disc = 0.25f * tr_m * tr_m - det;
		disc = disc > 0 ? sqrtf(disc) : 0;
		lmin = 0.5f * tr_m - disc;
		lmax = 0.5f * tr_m + disc;
		f->comp[nd->at] = 1 - (lmin > 0 ? sqrtf(lmin) : 0);
		f->stretch[nd->at] = sqrtf(lmax > 0 ? lmax : 0) - 1;
		if (f->comp[nd->at] <= f->p.onset)
			continue;	/* no fold: its direction is not used */
		/* (M - lmin I) d = 0 */
		if (fabsf(m[1]) > fabsf(m[2])) {
			dc = m[1];
			dr = lmin - m[0];
		} else {
			dc = lmin - m[3];
			dr = m[2];
		}
		len = sqrtf(dc * dc + dr * dr);
		f->dir[nd->at * 2] = len > 0 ? dc / len : 1.0f;
		f->dir[nd->at * 2 + 1] = len > 0 ? dr / len : 0.0f;
	}
}

/* Pass 2: each node's shade and shift; marks the output tiles its skin
 * reaches. Returns the number of shaded nodes. */
static size_t
shade(struct om_folds *f, const float *disp)
{
	const struct om_folds_params *p = &f->p;
	const struct om_warp *w = f->warp;
	double span = p->full - p->onset;
	size_t shaded = 0;

	for (size_t k = 0; k < f->n; k++) {
		const struct node *nd = &f->node[k];
		const float *u = disp + (size_t)nd->v * 3;
		int i = (int)(nd->at % f->nw), j = (int)(nd->at / f->nw);
		double c = f->comp[nd->at], e = f->stretch[nd->at], s = 1;
		double sh[2];

		if (c > p->onset) {
			double hx = f->dir[nd->at * 2] * f->ridge[0];
			double hy = f->dir[nd->at * 2 + 1] * f->ridge[1];
			double side = 0.5 * (lat_at(f, f->comp, 1, 0, i + hx,
						    j + hy) +
					     lat_at(f, f->comp, 1, 0, i - hx,
						    j - hy));
			/* how far the compression here stands above its two
			 * sides across the fold: 1 on a sharp ridge */
			double ridge = smooth01((c - side) / (0.15 * c));

			s = 1 - p->dark * smooth01((c - p->onset) / span) *
				((1 - p->line) + p->line * ridge);
		} else if (e > p->onset) {
			s = 1 + p->light * smooth01((e - p->onset) / span);
		}
		if (fabs(s - 1) < SHADE_EPS)
			s = 1;
		f->shade[nd->at] = (float)s;
		if (f->cartesian) {
			sh[0] = nd->tocr[0] * u[0] + nd->tocr[1] * u[2];
			sh[1] = nd->tocr[2] * u[1];
		} else {
			sh[0] = u[0] * f->inv_sc;
			sh[1] = u[1] * f->inv_sr;
		}
		f->shift[nd->at * 2] = (float)sh[0];
		f->shift[nd->at * 2 + 1] = (float)sh[1];
		if (s == 1)
			continue;
		shaded++;
		{
			/* the tiles where this node's skin lands: its shade
			 * reaches a lattice step around it, and the inverse
			 * map's samples are OUT_STEP apart */
			const int m = LAT + OUT_STEP;
			int pc = (int)lround(f->c0 + LAT * i + sh[0]);
			int pr = (int)lround(f->r0 + LAT * j + sh[1]);
			int x0 = (pc - m) / TILE, x1 = (pc + m) / TILE;
			int y0 = (pr - m) / TILE, y1 = (pr + m) / TILE;

			x0 = x0 < 0 ? 0 : x0;
			y0 = y0 < 0 ? 0 : y0;
			x1 = x1 >= f->tw ? f->tw - 1 : x1;
			y1 = y1 >= f->th ? f->th - 1 : y1;
			for (int y = y0; y <= y1; y++)
				for (int x = x0; x <= x1; x++)
					f->tile[(size_t)y * f->tw + x] = 1;
		}
	}
	(void)w;
	return shaded;
}

/* The pixels of one output tile: each takes the shade of the skin the
 * inverse map finds under it, computed at every OUT_STEP-th pixel of the
 * tile (and its far edges) and interpolated between: the shade's own
 * scale is the lattice's. Grows box (c0, r0, c1, r1) over the pixels it
 * changes. */
static void
shade_tile(const struct om_folds *f, struct om_scan *out, int tx, int ty,
	   int box[4])
{
	const struct om_warp *w = f->warp;
	int cols = out->cols;
	int c1 = (tx + 1) * TILE, r1 = (ty + 1) * TILE;
	const double inv = 1.0 / LAT;
	float at[TILE / OUT_STEP + 1][TILE / OUT_STEP + 1];
	bool any = false;

	for (int j = 0; j <= TILE / OUT_STEP; j++)
		for (int i = 0; i <= TILE / OUT_STEP; i++) {
			int c = tx * TILE + i * OUT_STEP;
			int r = ty * TILE + j * OUT_STEP;
			double x = (c - f->c0) * inv, y = (r - f->r0) * inv;

			for (int it = 0; it < INVERSE_STEPS; it++) {
				float d[2];

				lat_at2(f, f->shift, x, y, d);
				x = (c - d[0] - f->c0) * inv;
				y = (r - d[1] - f->r0) * inv;
			}
			at[j][i] = lat_at(f, f->shade, 1, 0, x, y);
			any |= at[j][i] != 1.0f;
		}
	if (!any)
		return;
	c1 = c1 > out->cols ? out->cols : c1;
	r1 = r1 > out->rows ? out->rows : r1;
	for (int r = ty * TILE; r < r1; r++)
		for (int c = tx * TILE; c < c1; c++) {
			size_t px = (size_t)r * cols + c;
			int i = (c - tx * TILE) / OUT_STEP;
			int j = (r - ty * TILE) / OUT_STEP;
			float fx = (float)((c - tx * TILE) % OUT_STEP) / OUT_STEP;
			float fy = (float)((r - ty * TILE) % OUT_STEP) / OUT_STEP;
			float s, *rgb = out->rgb + px * 3;

			/* off the region the frame is the neutral scan */
			if (w->region_of[px] < 0 ||
			    !om_range_valid(out->range[px]))
				continue;
			s = (at[j][i] * (1 - fx) + at[j][i + 1] * fx) *
				    (1 - fy) +
			    (at[j + 1][i] * (1 - fx) + at[j + 1][i + 1] * fx) *
				    fy;
			if (s == 1.0f)
				continue;
			for (int k = 0; k < 3; k++) {
				float v = rgb[k] * s;

				rgb[k] = v > 1.0f ? 1.0f : v;
			}
			box[0] = c < box[0] ? c : box[0];
			box[1] = r < box[1] ? r : box[1];
			box[2] = c > box[2] ? c : box[2];
			box[3] = r > box[3] ? r : box[3];
		}
}

int
om_folds_apply(struct om_folds *f, struct om_synth *synth,
	       struct om_scan *out, int rect[4])
{
	const struct om_scan *s = f->warp->scan;
	int box[4] = { s->cols, s->rows, -1, -1 };

	if (synth->warp != f->warp || !synth->ran || out->cols != s->cols ||
	    out->rows != s->rows)
		return -EINVAL;
	memset(f->tile, 0, (size_t)f->tw * f->th);
	strain(f, om_synth_displacement(synth));
	if (!shade(f, om_synth_displacement(synth)))
		return 0;
	for (int ty = 0; ty < f->th; ty++)
		for (int tx = 0; tx < f->tw; tx++)
			if (f->tile[(size_t)ty * f->tw + tx])
				shade_tile(f, out, tx, ty, box);
	if (rect && box[0] <= box[2]) {
		if (rect[0] == rect[2]) {
			rect[0] = box[0];
			rect[1] = box[1];
			rect[2] = box[2] + 1;
			rect[3] = box[3] + 1;
		} else {
			rect[0] = box[0] < rect[0] ? box[0] : rect[0];
			rect[1] = box[1] < rect[1] ? box[1] : rect[1];
			rect[2] = box[2] + 1 > rect[2] ? box[2] + 1 : rect[2];
			rect[3] = box[3] + 1 > rect[3] ? box[3] + 1 : rect[3];
		}
	}
	return 0;
}

float
om_folds_shade_at(const struct om_folds *f, double c, double r)
{
	return lat_at(f, f->shade, 1, 0, (c - f->c0) / LAT,
		      (r - f->r0) / LAT);
}
