/*
 * Folds and wrinkles from the warp's own strain (core/folds.h): at the
 * region vertices of a lattice of every fourth column and row, the
 * principal stretches of the skin between the neutral surface and the
 * warped one; compression darkens, most along its ridge (where a fold
 * forms), stretch lightens a little. The shade is the skin's: it scales
 * the colour of a copy of the neutral scan, which the raster then moves
 * into the frame as it does the neutral colour (no inverse map, no second
 * pass over the frame).
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/folds.h"
#include "core/mem.h"
#include "folds_brow.h"
#include "folds_strain.h"
#include "ops.h"
#include "ramp.h"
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
/* A node whose displacement differs from each neighbour's by less than
 * this per pixel between them (domain units, mm) has a strain under 1.5 %,
 * half the default onset: it is not computed (most of the region, far
 * from the features, moves almost rigidly). */
#define STILL_MM_PER_PX 0.015
/* A shade closer to 1 than this is 1: under a step of the wire's 8-bit
 * colour, and it keeps the lattice cells to shade to where a fold shows. */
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
};

/* What a frame reads of a node (the rest is in the strain's columns):
 * a third of struct node, so that the passes over all nodes read less. */
struct vnode {
	uint32_t v, at;
	int32_t nb[4];
};

struct om_folds {
	const struct om_warp *warp;
	struct om_folds_params p;
	struct node *node;		/* lattice nodes that can strain (while
					   made) */
	struct vnode *vn;		/* the same, as frames read them */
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
	struct om__strain st;		/* the nodes' strain, in columns */
	float *cols;			/* st's arrays */
	om__strain_fn strain;		/* ops.c's variant */
	float *comp;			/* lattice: compression */
	float *shade;			/* lattice: colour factor, 1 off it */
	/* The neutral scan's colour times the shade, where the shade is not
	 * 1: the lattice cells (node (i, j) to (i + 1, j + 1), LAT pixels a
	 * side) this frame shades are listed in cells, last frame's in prev,
	 * and cell_at[k] == frame while cell k is this frame's. */
	float *tex;
	uint32_t *cells, *prev, *cell_at, frame;
	size_t ncells, nprev;
	struct om__brow brow;		/* the crease under a lowered brow */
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
	OM_FREE_ALL(f->node, f->vn, f->cols, f->comp, f->shade, f->tex, f->cells,
		    f->prev, f->cell_at, f);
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
 * differences where both sides are there, else one side. dv: the node's
 * displacement, dn[k] neighbour k's (NULL for a still one; unused for
 * NB_NONE). Returns false when a direction has no neighbour. */
static inline bool
tangents(const struct om_folds *f, const struct node *nd, const float *dv,
	 const float *const dn[4], float tc[3], float tr[3])
{
	for (int axis = 0; axis < 2; axis++) {
		float *t = axis ? tr : tc, a[3] = { 0 }, b[3] = { 0 };
		int lo = axis ? NB_U : NB_L, hi = axis ? NB_D : NB_R;
		int32_t nl = nd->nb[lo], nh = nd->nb[hi];

		if (nl == NB_NONE && nh == NB_NONE)
			return false;
		if (nl != NB_NONE)
			rel(f, nd, lo, dv, dn[lo], a);
		if (nh != NB_NONE)
			rel(f, nd, hi, dv, dn[hi], b);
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

/* A lattice node's neighbours and metric; false when it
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
	static const float zero[3] = { 0, 0, 0 };
	const float *const none[4] = { NULL, NULL, NULL, NULL };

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
	if (!tangents(f, nd, zero, none, tc, tr))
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

/* The strain's columns (folds_strain.h) from the nodes: 44 arrays of
 * f->n rounded up, the padding's nodes all 0 (no neighbours: no strain). */
static int
columns_init(struct om_folds *f)
{
	struct om__strain *st = &f->st;
	size_t n = (f->n + OM__STRAIN_PAD - 1) / OM__STRAIN_PAD * OM__STRAIN_PAD;
	float *p;

	n = n ? n : OM__STRAIN_PAD;
	f->cols = aligned_alloc(64, 44 * n * sizeof(*f->cols));
	if (!f->cols)
		return -ENOMEM;
	memset(f->cols, 0, 44 * n * sizeof(*f->cols));
	*st = (struct om__strain){ .n = f->n, .cartesian = f->cartesian,
				   .dtheta = f->dtheta_f, .inv_sc = f->inv_sc_f,
				   .inv_sr = f->inv_sr_f, .pitch = f->pitch_f };
	p = f->cols;
	for (int i = 0; i < 4; i++) {
		for (int e = 0; e < 3; e++) {
			st->a[i][e] = p, p += n;
			st->dn[i][e] = p, p += n;
		}
		st->has[i] = p, p += n;
	}
	for (int e = 0; e < 3; e++) {
		st->gi[e] = p, p += n;
		st->dv[e] = p, p += n;
	}
	st->rho = p, p += n;
	st->still = p, p += n;
	st->inv[0] = p, p += n;
	st->inv[1] = p, p += n;
	st->comp = p, p += n;
	st->stretch = p, p += n;
	st->dir[0] = p, p += n;
	st->dir[1] = p;
	for (size_t k = 0; k < f->n; k++) {
		const struct node *nd = &f->node[k];

		for (int i = 0; i < 4; i++) {
			for (int e = 0; e < 3; e++)
				st->a[i][e][k] = nd->a[i][e];
			st->has[i][k] = nd->nb[i] != NB_NONE;
		}
		for (int e = 0; e < 3; e++)
			st->gi[e][k] = nd->ginv[e];
		st->rho[k] = nd->rho;
		st->still[k] = nd->still;
		st->inv[0][k] = nd->inv[0];
		st->inv[1][k] = nd->inv[1];
	}
	return 0;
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
	f->node = malloc((nodes + 1) * sizeof(*f->node));
	f->comp = calloc(lat, sizeof(*f->comp));
	f->shade = malloc(lat * sizeof(*f->shade));
	f->tex = malloc((size_t)s->cols * s->rows * 3 * sizeof(*f->tex));
	f->cells = malloc(lat * sizeof(*f->cells));
	f->prev = malloc(lat * sizeof(*f->prev));
	f->cell_at = calloc(lat, sizeof(*f->cell_at));
	f->cartesian = warp->params.domain == OM_DOMAIN_CARTESIAN;
	if (!f->node || !f->comp || !f->shade || !f->tex || !f->cells ||
	    !f->prev || !f->cell_at) {
		om_folds_destroy(f);
		return -ENOMEM;
	}
	memcpy(f->tex, s->rgb, (size_t)s->cols * s->rows * 3 * sizeof(*f->tex));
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
	f->vn = malloc((f->n + 1) * sizeof(*f->vn));
	if (!f->vn || columns_init(f) < 0 ||
	    om_folds_set_kernel(f, OM_KERNEL_AUTO) < 0) {
		om_folds_destroy(f);
		return -ENOMEM;
	}
	for (size_t k = 0; k < f->n; k++) {
		const struct node *nd = &f->node[k];

		f->vn[k].v = nd->v;
		f->vn[k].at = nd->at;
		memcpy(f->vn[k].nb, nd->nb, sizeof(nd->nb));
	}
	free(f->node);
	f->node = NULL;
	om__brow_build(warp, &f->brow);
	*out = f;
	return 0;
}

int
om_folds_set_kernel(struct om_folds *f, enum om_kernel kernel)
{
	struct om__warp_ops ops;
	int ret = om__warp_ops_select(kernel, &ops);

	if (ret < 0)
		return ret;
	f->strain = ops.strain;
	return 0;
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

/* Pass 1: each node's principal stretches (folds_strain.h): the node's
 * and its neighbours' displacements gathered into st's columns, the
 * kernel, then the compression into its lattice plane (the ridge test
 * samples it). */
static void
strain(struct om_folds *f, const float *disp)
{
	static const float zero[3] = { 0, 0, 0 };
	struct om__strain *st = &f->st;

	for (size_t k = 0; k < f->n; k++) {
		const struct vnode *nd = &f->vn[k];
		const float *dv = disp + (size_t)nd->v * 3;

		for (int e = 0; e < 3; e++)
			st->dv[e][k] = dv[e];
		for (int i = 0; i < 4; i++) {
			const float *dn = nd->nb[i] >= 0 ?
				disp + (size_t)nd->nb[i] * 3 : zero;

			for (int e = 0; e < 3; e++)
				st->dn[i][e][k] = dn[e];
		}
	}
	f->strain(st);
	for (size_t k = 0; k < f->n; k++)
		f->comp[f->vn[k].at] = st->comp[k];
}

/* Lists lattice cell k (of node k to k + nw + 1) for this frame. */
static inline void
cell_mark(struct om_folds *f, size_t k)
{
	if (f->cell_at[k] == f->frame)
		return;
	f->cell_at[k] = f->frame;
	f->cells[f->ncells++] = (uint32_t)k;
}

/* Pass 2: each node's shade; lists the lattice cells it is a corner of.
 * Returns the number of shaded nodes. */
static size_t
shade(struct om_folds *f)
{
	const struct om_folds_params *p = &f->p;
	double span = p->full - p->onset;
	size_t shaded = 0;

	for (size_t k = 0; k < f->n; k++) {
		const struct vnode *nd = &f->vn[k];
		double c = f->st.comp[k], e = f->st.stretch[k], s = 1;

		if (c > p->onset) {
			int i = (int)(nd->at % f->nw), j = (int)(nd->at / f->nw);
			double hx = f->st.dir[0][k] * f->ridge[0];
			double hy = f->st.dir[1][k] * f->ridge[1];
			double side = 0.5 * (lat_at(f, f->comp, 1, 0, i + hx,
						    j + hy) +
					     lat_at(f, f->comp, 1, 0, i - hx,
						    j - hy));
			/* how far the compression here stands above its two
			 * sides across the fold: 1 on a sharp ridge */
			double ridge = om__smooth01((c - side) / (0.15 * c));

			s = 1 - p->dark * om__smooth01((c - p->onset) / span) *
				((1 - p->line) + p->line * ridge);
		} else if (e > p->onset) {
			s = 1 + p->light * om__smooth01((e - p->onset) / span);
		}
		if (fabs(s - 1) < SHADE_EPS)
			s = 1;
		f->shade[nd->at] = (float)s;
		if (s == 1)
			continue;
		shaded++;
		/* the node is a corner of the four cells around it (the
		 * border keeps them on the lattice) */
		cell_mark(f, nd->at - f->nw - 1);
		cell_mark(f, nd->at - f->nw);
		cell_mark(f, nd->at - 1);
		cell_mark(f, nd->at);
	}
	return shaded;
}

/* The pixels of lattice cell k in the scan's bounds: [c0, c1) x [r0, r1). */
static void
cell_px(const struct om_folds *f, size_t k, int b[4])
{
	const struct om_scan *s = f->warp->scan;

	b[0] = f->c0 + LAT * (int)(k % f->nw);
	b[1] = f->r0 + LAT * (int)(k / f->nw);
	b[2] = b[0] + LAT < s->cols ? b[0] + LAT : s->cols;
	b[3] = b[1] + LAT < s->rows ? b[1] + LAT : s->rows;
	b[0] = b[0] < 0 ? 0 : b[0];
	b[1] = b[1] < 0 ? 0 : b[1];
}

/* Pass 3: the shaded copy of the colour. Last frame's cells that this one
 * does not shade get the neutral colour back; this frame's cells take, at
 * each region pixel, the neutral colour times the shade interpolated
 * between the cell's four nodes (the lattice's own scale), at most 1.
 * Grows box (c0, r0, c1, r1) over the cells with a pixel shaded. */
static void
texture(struct om_folds *f, int box[4])
{
	const struct om_warp *w = f->warp;
	const struct om_scan *s = w->scan;
	size_t cols = (size_t)s->cols;

	for (size_t n = 0; n < f->nprev; n++) {
		int b[4];

		if (f->cell_at[f->prev[n]] == f->frame)
			continue;
		cell_px(f, f->prev[n], b);
		for (int r = b[1]; r < b[3]; r++)
			if (b[0] < b[2])
				memcpy(f->tex + (r * cols + b[0]) * 3,
				       s->rgb + (r * cols + b[0]) * 3,
				       (size_t)(b[2] - b[0]) * 3 * sizeof(float));
	}
	for (size_t n = 0; n < f->ncells; n++) {
		size_t k = f->cells[n];
		const float *q = f->shade + k;
		float a = q[0], bb = q[1], e = q[f->nw], g = q[f->nw + 1];
		float sh[LAT][LAT];
		int b[4], cx = f->c0 + LAT * (int)(k % f->nw);
		int cy = f->r0 + LAT * (int)(k / f->nw);
		bool any = false;

		/* the shade at the cell's pixels, once for the cell */
		for (int y = 0; y < LAT; y++)
			for (int x = 0; x < LAT; x++) {
				float fx = (float)x / LAT, fy = (float)y / LAT;

				sh[y][x] = (a * (1 - fx) + bb * fx) * (1 - fy) +
					   (e * (1 - fx) + g * fx) * fy;
			}
		cell_px(f, k, b);
		for (int r = b[1]; r < b[3]; r++) {
			const float *row = sh[r - cy];
			const float *rgb = s->rgb + (r * cols + b[0]) * 3;
			float *t = f->tex + (r * cols + b[0]) * 3;
			const int32_t *reg = w->region_of + r * cols;

			for (int c = b[0]; c < b[2]; c++, rgb += 3, t += 3) {
				float v = row[c - cx];

				/* off the region the frame is the neutral
				 * scan */
				if (v == 1.0f || reg[c] < 0) {
					t[0] = rgb[0];
					t[1] = rgb[1];
					t[2] = rgb[2];
					continue;
				}
				for (int d = 0; d < 3; d++) {
					float x = rgb[d] * v;

					t[d] = x > 1.0f ? 1.0f : x;
				}
				any = true;
			}
		}
		if (any) {	/* the cell's bounds: a rectangle may be wider */
			box[0] = b[0] < box[0] ? b[0] : box[0];
			box[1] = b[1] < box[1] ? b[1] : box[1];
			box[2] = b[2] - 1 > box[2] ? b[2] - 1 : box[2];
			box[3] = b[3] - 1 > box[3] ? b[3] - 1 : box[3];
		}
	}
}

int
om_folds_apply(struct om_folds *f, struct om_synth *synth,
	       struct om_scan *out, int rect[4])
{
	const struct om_scan *s = f->warp->scan;
	int box[4] = { s->cols, s->rows, -1, -1 }, ret;
	uint32_t *t;

	if (synth->warp != f->warp || !synth->ran || out->cols != s->cols ||
	    out->rows != s->rows)
		return -EINVAL;
	if (++f->frame == 0) {	/* wrapped: no cell is this frame's */
		memset(f->cell_at, 0, (size_t)f->nw * f->nh *
				      sizeof(*f->cell_at));
		f->frame = 1;
	}
	t = f->prev;		/* this frame's cells become the last */
	f->prev = f->cells;
	f->cells = t;
	f->nprev = f->ncells;
	f->ncells = 0;
	strain(f, om_synth_displacement(synth));
	shade(f);
	texture(f, box);
	synth->rgb = f->tex;
	ret = om_synth_frame(synth, out, rect);
	synth->rgb = s->rgb;
	if (ret < 0)
		return ret;
	if (om__brow_frame(f->warp, om_synth_displacement(synth), &f->brow))
		om__brow_apply(f->warp, &f->brow, out, box);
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

float
om_folds_crease_at(const struct om_folds *f, double c, double r)
{
	return om__brow_shade_at(f->warp, &f->brow, c, r);
}
