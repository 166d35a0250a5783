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
 * fine-th line from lo within [lo, hi], every band_step-th from band_lo[j]
 * within each of the nband bands [band_lo[j], band_hi[j]], every
 * coarse-th one (from 0)
 * outside them, line 0 always (the column that closes the cylinder), and
 * every line in [keep_lo, keep_hi] (the rows the mouth slit's bounding
 * box touches, so that the lips keep their full-grid edges and the closed
 * mouth shows a one-row gap, not a step-high one). Returns the count; out
 * (caller's, n entries) gets them ascending.
 */
struct axis {
	int fine, coarse, lo, hi;
	double keep_lo, keep_hi;
	int nband, band_step, band_lo[2], band_hi[2];
};

static int
kept_lines(int n, const struct axis *a, int *out)
{
	int k = 0;

	for (int x = 0; x < n; x++) {
		int from = -1, step = a->fine;

		if (x >= a->lo && x <= a->hi)
			from = a->lo;
		for (int j = 0; j < a->nband; j++)
			if (x >= a->band_lo[j] && x <= a->band_hi[j]) {
				from = a->band_lo[j];
				step = a->band_step;
			}
		if (x == 0 || (x >= a->keep_lo && x <= a->keep_hi) ||
		    (from >= 0 ? (x - from) % step == 0 :
				 x % a->coarse == 0))
			out[k++] = x;
	}
	return k;
}

/* A grid's kept rows and, per row, its kept columns: those of `col`, or
 * of `ear_col` in the rows [ear_lo, ear_hi] (finer around the ears). */
struct grid {
	struct axis col, row, ear_col;
	int ear_lo, ear_hi;
};

/* The uniform grid of om_basis_mesh_create: every step-th line. */
static void
uniform_grid(const struct om_warp *warp, int step, struct grid *g)
{
	const struct om_scan *scan = om_warp_scan(warp);
	double box[4];

	g->col = (struct axis){ step, step, 0, scan->cols - 1, 1, 0, 0, 0,
				{ 0 }, { 0 } };
	g->row = (struct axis){ step, step, 0, scan->rows - 1, 1, 0, 0, 0,
				{ 0 }, { 0 } };
	g->ear_col = g->col;
	g->ear_lo = 1;
	g->ear_hi = 0;
	if (om_warp_slit_box(warp, box)) {
		g->row.keep_lo = floor(box[1]);
		g->row.keep_hi = ceil(box[3]);
	}
}

/* One triangle of pixels (unwrapped columns c[k], rows r[k]) if all
 * three have data and no edge crosses the mouth slit: the rule of the
 * full grid (core/warp/grid.c). */
static size_t
triangle(const struct om_warp *warp, const int c[3], const int r[3],
	 uint32_t *t, size_t n)
{
	const struct om_scan *scan = om_warp_scan(warp);
	int cols = scan->cols;
	size_t px[3];

	for (int k = 0; k < 3; k++) {
		px[k] = (size_t)r[k] * cols + c[k] % cols;
		if (!om_range_valid(scan->range[px[k]]))
			return n;
	}
	for (int k = 0; k < 3; k++) {
		double p[2] = { c[k], r[k] };
		double q[2] = { c[(k + 1) % 3], r[(k + 1) % 3] };

		if (om_warp_across(warp, p, q))
			return n;
	}
	for (int k = 0; k < 3; k++)
		t[n++] = (uint32_t)px[k];
	return n;
}

/*
 * Triangles between kept rows r (columns ca, na of them) and r2 (cb, nb),
 * both from column 0 and closed around the cylinder (the slit test sees
 * the closing columns unwrapped, as cols, since the slit never reaches the
 * back of the head): a zip along both rows, each triangle advancing the
 * row whose next column comes first. Where both rows have the next column
 * the two make a quad, split a = (c, r), e = (c2, r2) into (a, e, b) and
 * (a, d, e) as on a uniform grid.
 */
static size_t
zip_rows(const struct om_warp *warp, int r, const int *ca, int na, int r2,
	 const int *cb, int nb, uint32_t *t, size_t n)
{
	int cols = om_warp_scan(warp)->cols, i = 0, j = 0;

	if (cols < 2)
		return n;	/* a one-column scan has no quads */
	while (i < na || j < nb) {
		int a = i < na ? ca[i] : cols, na1 = i + 1 < na ? ca[i + 1] : cols;
		int d = j < nb ? cb[j] : cols, nb1 = j + 1 < nb ? cb[j + 1] : cols;

		if (i < na && j < nb && na1 == nb1) {
			n = triangle(warp, (int[3]){ a, nb1, na1 },
				     (int[3]){ r, r2, r }, t, n);
			n = triangle(warp, (int[3]){ a, d, nb1 },
				     (int[3]){ r, r2, r2 }, t, n);
			i++;
			j++;
		} else if (j < nb && (i == na || nb1 < na1)) {
			n = triangle(warp, (int[3]){ a, d, nb1 },
				     (int[3]){ r, r2, r2 }, t, n);
			j++;
		} else {
			n = triangle(warp, (int[3]){ a, d, na1 },
				     (int[3]){ r, r2, r }, t, n);
			i++;
		}
	}
	return n;
}

/*
 * Triangles of the coarse grid as pixel-index triples in *tri (malloc'd),
 * with used[px] set for their corners: zip_rows between each kept row and
 * the next.
 */
static int
coarse_triangles(const struct om_warp *warp, const struct grid *g,
		 uint8_t *used, uint32_t **tri, size_t *ntri)
{
	const struct om_scan *scan = om_warp_scan(warp);
	int cols = scan->cols, nrow, ncol, near;
	size_t n = 0;
	int *rowlist = malloc((size_t)scan->rows * sizeof(*rowlist));
	int *collist = malloc((size_t)cols * sizeof(*collist));
	int *earlist = malloc((size_t)cols * sizeof(*earlist));
	uint32_t *t = NULL;

	if (!rowlist || !collist || !earlist)
		goto oom;
	nrow = kept_lines(scan->rows, &g->row, rowlist);
	ncol = kept_lines(cols, &g->col, collist);
	near = kept_lines(cols, &g->ear_col, earlist);
	/* at most two triangles per column of either row of a strip */
	t = malloc(((size_t)(ncol > near ? ncol : near) * 2 * (size_t)nrow *
			    2 + 1) * 3 * sizeof(*t));
	if (!t)
		goto oom;
	for (int i = 0; i + 1 < nrow; i++) {
		int r = rowlist[i], r2 = rowlist[i + 1];
		bool ea = r >= g->ear_lo && r <= g->ear_hi;
		bool eb = r2 >= g->ear_lo && r2 <= g->ear_hi;

		n = zip_rows(warp, r, ea ? earlist : collist, ea ? near : ncol,
			     r2, eb ? earlist : collist, eb ? near : ncol, t,
			     n);
	}
	for (size_t k = 0; k < n; k++)
		used[t[k]] = 1;
	free(rowlist);
	free(collist);
	free(earlist);
	*tri = t;
	*ntri = n / 3;
	return 0;
oom:
	free(rowlist);
	free(collist);
	free(earlist);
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

/*
 * The view mesh's ear bands: the columns within EAR_BAND of a 512-column
 * scan's width (scaled) either side of the points beside the ears, E_r and
 * E_l. Seen from the front the outline of the head, the ears, the neck and
 * the shoulders lies there (a quarter turn from the face): sampled at the
 * back's coarse step it is a staircase, so the bands keep the face's step.
 * In the rows within EAR_ROWS of those points (a 450-row scan's, scaled)
 * the bands are sampled every EAR_STEP columns (or the face's step, if
 * finer): the ear's rim turns within
 * a few columns, and a coarser step misses where it is outermost row by
 * row (saw-teeth along the ear's outline). Level 2 is all of it, 1 the
 * bands only, 0 none (what a tight budget falls back to).
 */
#define EAR_BAND 20
#define EAR_ROWS 40
#define EAR_STEP 2

static void
ear_bands(const struct om_warp *warp, double sc, double sr, int level,
	  struct grid *g)
{
	const struct om_scan *scan = om_warp_scan(warp);
	double img[OM_POINT_MAX][2];
	int w = (int)lrint(EAR_BAND * sc), h = (int)lrint(EAR_ROWS * sr);
	double lo = 1e30, hi = -1e30;

	if (level == 0)
		return;
	om_warp_source_pixels(warp, img);
	g->col.nband = 2;
	g->col.band_step = g->col.fine;
	for (int j = 0; j < 2; j++) {
		const double *e = img[j ? OM_LM_E_L : OM_LM_E_R];
		int c = (int)lrint(e[0]);

		g->col.band_lo[j] = c - w < 0 ? 0 : c - w;
		g->col.band_hi[j] = c + w > scan->cols - 1 ? scan->cols - 1 :
							     c + w;
		lo = fmin(lo, e[1]);
		hi = fmax(hi, e[1]);
	}
	g->ear_col = g->col;
	if (level < 2)
		return;
	/* never coarser than the face's own step (a small scan's finest mesh
	 * has step 1, and its bands may cover most of the head) */
	g->ear_col.band_step = (int)fmax(1, fmin(g->col.fine,
						 lrint(EAR_STEP * sc)));
	g->ear_lo = (int)floor(lo) - h;
	g->ear_hi = (int)ceil(hi) + h;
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
	/* The ears' outline first (ear_bands' levels 2, 1, 0: the saw-teeth
	 * are what a viewer sees first); for each level the finest face, and
	 * for each the back of the head at 2, 3, 4 times the face's step (at
	 * most 32 pixels of a 512 x 450 scan: a coarser back would cut
	 * through the silhouette's curve visibly). */
	for (int ears = 2; ears >= 0; ears--)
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
			ear_bands(warp, sc, sr, ears, &g);
			ret = grid_mesh(warp, &g, &mesh, log);
			if (ret < 0)
				return ret;
			last = mesh->vertex_count;
			if (last <= max_vertices || max_vertices == 0) {
				om_log_info(log, "view mesh: %zu vertices, "
					    "face step %d x %d in columns "
					    "%d..%d, rows %d..%d, back step "
					    "%d x %d, ears %s", last, fc, fr,
					    box[0], box[2], box[1], box[3],
					    fc * m, fr * m, ears == 2 ?
					    "and their rows" : ears ?
					    "columns only" : "at the back's step");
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
