/*
 * The expression basis (core/basis.h): a grid mesh subsampled by an integer
 * step with the full grid's slit rule, the six per-expression displacement
 * fields of a cartesian warp, and vertex normals for the morph targets.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "core/basis.h"

/*
 * Which grid lines of one axis (n of them) a coarse grid keeps: every
 * fine-th line from lo within [lo, hi], every coarse-th one (from 0)
 * outside it, line 0 always (the column that closes the cylinder), and
 * every line in [keep_lo, keep_hi] (the rows the mouth slit's bounding
 * box touches, so that the lips keep their full-grid edges and the closed
 * mouth shows a one-row gap, not a step-high one). Returns the count; out
 * (caller's, n entries) gets them ascending.
 */
struct axis {
	int fine, coarse, lo, hi;
	double keep_lo, keep_hi;
};

static int
kept_lines(int n, const struct axis *a, int *out)
{
	int k = 0;

	for (int x = 0; x < n; x++) {
		bool in = x >= a->lo && x <= a->hi;

		if (x == 0 || (x >= a->keep_lo && x <= a->keep_hi) ||
		    (in ? (x - a->lo) % a->fine == 0 : x % a->coarse == 0))
			out[k++] = x;
	}
	return k;
}

/* A grid's kept columns and rows (both axes as struct axis). */
struct grid {
	struct axis col, row;
};

/* The uniform grid of om_basis_mesh_create: every step-th line. */
static void
uniform_grid(const struct om_warp *warp, int step, struct grid *g)
{
	const struct om_scan *scan = om_warp_scan(warp);
	double box[4];

	g->col = (struct axis){ step, step, 0, scan->cols - 1, 1, 0 };
	g->row = (struct axis){ step, step, 0, scan->rows - 1, 1, 0 };
	if (om_warp_slit_box(warp, box)) {
		g->row.keep_lo = floor(box[1]);
		g->row.keep_hi = ceil(box[3]);
	}
}

/*
 * Triangles of the coarse grid as pixel-index triples in *tri (malloc'd),
 * with used[px] set for their corners. The rule is the warp's own
 * (core/warp/grid.c) on coarse quads: corners a = (c, r), b = (c2, r), d = (c, r2),
 * e = (c2, r2), r2 the next kept row, c2 the next kept column (column 0
 * after the last one; the slit test sees it unwrapped, as cols, since the
 * slit never reaches the back of the head).
 */
static int
coarse_triangles(const struct om_warp *warp, const struct grid *g,
		 uint8_t *used, uint32_t **tri, size_t *ntri)
{
	const struct om_scan *scan = om_warp_scan(warp);
	int cols = scan->cols, nrow, ncol;
	size_t n = 0;
	int *rowlist = malloc((size_t)scan->rows * sizeof(*rowlist));
	int *collist = malloc((size_t)cols * sizeof(*collist));
	uint32_t *t = NULL;

	if (!rowlist || !collist)
		goto oom;
	nrow = kept_lines(scan->rows, &g->row, rowlist);
	ncol = kept_lines(cols, &g->col, collist);
	t = malloc(((size_t)ncol * (size_t)nrow * 2 + 1) * 3 * sizeof(*t));
	if (!t)
		goto oom;
	for (int i = 0; i + 1 < nrow; i++)
		for (int ci = 0; ci < ncol; ci++) {
			int r = rowlist[i], r2 = rowlist[i + 1];
			int c = collist[ci];
			int cu = ci + 1 < ncol ? collist[ci + 1] : cols;
			int c2 = cu % cols;
			size_t pa = (size_t)r * cols + c, pb = (size_t)r * cols + c2;
			size_t pd = (size_t)r2 * cols + c;
			size_t pe = (size_t)r2 * cols + c2;
			bool a = om_range_valid(scan->range[pa]);
			bool b = om_range_valid(scan->range[pb]);
			bool d = om_range_valid(scan->range[pd]);
			bool e = om_range_valid(scan->range[pe]);
			double ia[2] = { c, r }, ib[2] = { cu, r };
			double id[2] = { c, r2 }, ie[2] = { cu, r2 };
			bool diag = om_warp_across(warp, ia, ie);

			if (c2 == c)
				continue;	/* a one-column scan has no quads */
			if (a && e && b && !diag && !om_warp_across(warp, ie, ib) &&
			    !om_warp_across(warp, ib, ia)) {
				t[n++] = (uint32_t)pa;
				t[n++] = (uint32_t)pe;
				t[n++] = (uint32_t)pb;
			}
			if (a && d && e && !diag && !om_warp_across(warp, ia, id) &&
			    !om_warp_across(warp, id, ie)) {
				t[n++] = (uint32_t)pa;
				t[n++] = (uint32_t)pd;
				t[n++] = (uint32_t)pe;
			}
		}
	for (size_t k = 0; k < n; k++)
		used[t[k]] = 1;
	free(rowlist);
	free(collist);
	*tri = t;
	*ntri = n / 3;
	return 0;
oom:
	free(rowlist);
	free(collist);
	return -ENOMEM;
}

/* The mesh of grid g (om_basis_mesh_create's rules). */
static int
grid_mesh(const struct om_warp *warp, const struct grid *g,
	  struct om_mesh **out, const struct om_log *log)
{
	const struct om_scan *scan = om_warp_scan(warp);
	size_t npx = (size_t)scan->cols * scan->rows, nt = 0;
	uint8_t *used = NULL;
	uint32_t *tri = NULL;
	struct om_mesh *mesh = NULL;
	int ret;

	ret = -ENOMEM;
	used = calloc(npx, 1);
	mesh = calloc(1, sizeof(*mesh));
	if (!used || !mesh)
		goto err;
	ret = coarse_triangles(warp, g, used, &tri, &nt);
	if (ret < 0)
		goto err;
	ret = om_mesh_set_vertices(mesh, scan, used);
	if (ret < 0)
		goto err;
	for (size_t k = 0; k < nt * 3; k++)
		tri[k] = (uint32_t)mesh->vertex_of[tri[k]];
	mesh->index = tri;
	mesh->triangle_count = nt;
	free(used);
	*out = mesh;
	return 0;
err:
	om_log_error(log, "mesh: out of memory");
	free(used);
	free(tri);
	om_mesh_destroy(mesh);
	return ret;
}

int
om_basis_mesh_create(const struct om_warp *warp, int step,
		     struct om_mesh **out, const struct om_log *log)
{
	struct grid g;

	if (step < 1 || step > OM_BASIS_MAX_STEP) {
		om_log_error(log, "mesh: grid step %d outside 1 .. %d", step,
			     OM_BASIS_MAX_STEP);
		return -EINVAL;
	}
	uniform_grid(warp, step, &g);
	return grid_mesh(warp, &g, out, log);
}

/*
 * The face box of the view mesh: the bounding box of the thesis's 59 points
 * (a denser model's extras lie within it) but the
 * two beside the ears (which would widen it to half the head), with a
 * margin of a quarter of its size on each side (forehead, cheeks, under
 * the chin), clamped to the grid.
 */
static void
face_box(const struct om_warp *warp, int box[4])
{
	const struct om_scan *scan = om_warp_scan(warp);
	double lo[2] = { 1e30, 1e30 }, hi[2] = { -1e30, -1e30 };
	double img[OM_POINT_MAX][2];
	int lim[2] = { scan->cols - 1, scan->rows - 1 };

	om_warp_source_pixels(warp, img);
	for (int i = 0; i < OM_LANDMARK_COUNT; i++)
		for (int k = 0; i != OM_LM_E_R && i != OM_LM_E_L && k < 2;
		     k++) {
			lo[k] = fmin(lo[k], img[i][k]);
			hi[k] = fmax(hi[k], img[i][k]);
		}
	for (int k = 0; k < 2; k++) {
		double m = 0.25 * (hi[k] - lo[k]);

		box[k] = (int)fmax(0, floor(lo[k] - m));
		box[k + 2] = (int)fmin(lim[k], ceil(hi[k] + m));
	}
}

int
om_basis_view_mesh_create(const struct om_warp *warp, size_t max_vertices,
			  struct om_mesh **out, const struct om_log *log)
{
	size_t last = 0;
	int box[4];
	/* Steps are counted on a 512 x 450 scan and scaled with a larger one,
	 * so the same budget is met at any scan size (the slit keeps about
	 * the same share of the columns, the face of the rows). */
	const struct om_scan *scan = om_warp_scan(warp);
	double sc = fmax(1.0, scan->cols / (double)OM_SCAN_DEFAULT_COLS);
	double sr = fmax(1.0, scan->rows / (double)OM_SCAN_DEFAULT_ROWS);

	face_box(warp, box);
	/* Finest face first; for each, the back of the head at 2, 3, 4
	 * times the face's step (at most 32 pixels of a 512 x 450 scan: a
	 * coarser back would cut through the silhouette's curve visibly). */
	for (int fine = 1; fine <= OM_BASIS_MAX_STEP; fine++)
		for (int m = 2; m <= 4; m++) {
			int fc = (int)lrint(fine * sc), fr = (int)lrint(fine * sr);
			struct grid g;
			struct om_mesh *mesh;
			int ret;

			if (fine * m > 32)
				continue;
			uniform_grid(warp, fine, &g);
			g.col.fine = fc;
			g.row.fine = fr;
			g.col.coarse = fc * m;
			g.row.coarse = fr * m;
			g.col.lo = box[0];
			g.col.hi = box[2];
			g.row.lo = box[1];
			g.row.hi = box[3];
			ret = grid_mesh(warp, &g, &mesh, log);
			if (ret < 0)
				return ret;
			last = mesh->vertex_count;
			if (last <= max_vertices || max_vertices == 0) {
				om_log_info(log, "view mesh: %zu vertices, "
					    "face step %d x %d in columns "
					    "%d..%d, rows %d..%d, back step "
					    "%d x %d", last, fc, fr, box[0],
					    box[2], box[1], box[3], fc * m,
					    fr * m);
				*out = mesh;
				return 0;
			}
			om_mesh_destroy(mesh);
		}
	om_log_error(log, "view mesh: a budget of %zu vertices is below the "
		     "coarsest view mesh (%zu vertices)", max_vertices, last);
	return -EINVAL;
}

int
om_basis_step_for_budget(const struct om_warp *warp, size_t max_vertices,
			 int *step, const struct om_log *log)
{
	size_t last = 0;

	if (max_vertices == 0) {
		*step = 1;
		return 0;
	}
	for (int s = 1; s <= OM_BASIS_MAX_STEP; s++) {
		struct om_mesh *mesh;
		int ret;

		ret = om_basis_mesh_create(warp, s, &mesh, log);
		if (ret < 0)
			return ret;
		last = mesh->vertex_count;
		om_mesh_destroy(mesh);
		if (last <= max_vertices) {
			*step = s;
			return 0;
		}
	}
	om_log_error(log, "decimate: a budget of %zu vertices is below what "
		     "grid step %d gives (%zu vertices)", max_vertices,
		     OM_BASIS_MAX_STEP, last);
	return -EINVAL;
}

int
om_basis_fields(const struct om_warp *warp, const struct om_mesh *mesh,
		float *out, const struct om_log *log)
{
	size_t nv = mesh ? mesh->vertex_count : om_warp_region_size(warp);
	struct om_synth *synth = NULL;
	int ret;

	if (om_warp_params(warp)->domain != OM_DOMAIN_CARTESIAN) {
		om_log_error(log, "basis: the %s domain is not linear in the "
			     "weights, so per-expression fields would not "
			     "blend; use the cartesian domain",
			     om_domain_name(om_warp_params(warp)->domain));
		return -EINVAL;
	}
	if (mesh &&
	    mesh->pixel_count != (size_t)om_warp_scan(warp)->cols *
				     om_warp_scan(warp)->rows) {
		om_log_error(log, "basis: the mesh is not of this warp's scan");
		return -EINVAL;
	}
	ret = om_synth_create(warp, &synth);
	if (ret < 0) {
		om_log_error(log, "basis: out of memory");
		return ret;
	}
	for (int k = 0; k < OM_EXPR_COUNT; k++) {
		double w[OM_EXPR_COUNT] = { 0 };
		const float *d;
		float *f = out + (size_t)k * nv * 3;

		w[k] = 1.0;
		ret = om_synth_run(synth, w, log);
		if (ret < 0)
			goto err;
		d = om_synth_displacement_xyz(synth);
		if (!mesh) {
			memcpy(f, d, nv * 3 * sizeof(*f));
			continue;
		}
		for (size_t v = 0; v < nv; v++) {
			long rv = om_warp_region_index(warp, mesh->pixel[v]);

			for (int j = 0; j < 3; j++)
				f[v * 3 + j] = rv < 0 ? 0.0f : d[rv * 3 + j];
		}
	}
err:
	om_synth_destroy(synth);
	return ret;
}

void
om_basis_normals(const struct om_mesh *mesh, const float *position,
		 float *normal)
{
	size_t nv = mesh->vertex_count;

	memset(normal, 0, nv * 3 * sizeof(*normal));
	for (size_t t = 0; t < mesh->triangle_count; t++) {
		const uint32_t *i = mesh->index + t * 3;
		const float *a = position + i[0] * 3, *b = position + i[1] * 3;
		const float *c = position + i[2] * 3;
		double u[3], w[3], n[3];

		for (int k = 0; k < 3; k++) {
			u[k] = (double)b[k] - a[k];
			w[k] = (double)c[k] - a[k];
		}
		/* |u x w| is twice the area: the sum is area-weighted */
		n[0] = u[1] * w[2] - u[2] * w[1];
		n[1] = u[2] * w[0] - u[0] * w[2];
		n[2] = u[0] * w[1] - u[1] * w[0];
		for (int v = 0; v < 3; v++)
			for (int k = 0; k < 3; k++)
				normal[i[v] * 3 + k] += (float)n[k];
	}
	for (size_t v = 0; v < nv; v++) {
		float *n = normal + v * 3;
		const float *p = position + v * 3;
		double len = sqrt((double)n[0] * n[0] + (double)n[1] * n[1] +
				  (double)n[2] * n[2]);

		if (!(len > 0)) {
			/* outward from the cylinder's axis */
			n[0] = p[0];
			n[1] = 0;
			n[2] = p[2];
			len = sqrt((double)n[0] * n[0] + (double)n[2] * n[2]);
			if (!(len > 0)) {
				n[2] = 1;
				len = 1;
			}
		}
		for (int k = 0; k < 3; k++)
			n[k] = (float)(n[k] / len);
	}
}
