/*
 * The expression basis (core/basis.h): a grid mesh subsampled by an integer
 * step with the full grid's slit rule, the six per-expression displacement
 * fields of a cartesian warp, and vertex normals for the morph targets.
 */
#include "config.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "core/basis.h"
#include "grid.h"

int
om__kept_lines(int n, const struct axis *a, int *out)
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

/* A growing list of triangles (pixel-index triples). */
struct tris {
	uint32_t *t;
	size_t n, cap;	/* in indices */
	bool oom;
};

static void
push_triangle(struct tris *T, uint32_t a, uint32_t b, uint32_t c)
{
	if (T->n + 3 > T->cap) {
		size_t cap = T->cap ? T->cap * 2 : 3 * 4096;
		uint32_t *t = realloc(T->t, cap * sizeof(*t));

		if (!t) {
			T->oom = true;
			return;
		}
		T->t = t;
		T->cap = cap;
	}
	T->t[T->n++] = a;
	T->t[T->n++] = b;
	T->t[T->n++] = c;
}

/* The uniform grid of om_basis_mesh_create: every step-th line. */
void
om__uniform_grid(const struct om_warp *warp, int step, struct grid *g)
{
	const struct om_scan *scan = om_warp_scan(warp);
	double box[4];

	g->col = (struct axis){ step, step, 0, scan->cols - 1, 1, 0, 0, 0,
				{ 0 }, { 0 } };
	g->row = (struct axis){ step, step, 0, scan->rows - 1, 1, 0, 0, 0,
				{ 0 }, { 0 } };
	g->ear_col = g->slit_col = g->col;
	g->ear_lo = g->slit_lo = 1;
	g->ear_hi = g->slit_hi = 0;
	g->nseg = 0;
	if (om_warp_slit_box(warp, box)) {
		g->row.keep_lo = floor(box[1]);
		g->row.keep_hi = ceil(box[3]);
	}
}

/* One triangle of pixels (unwrapped columns c[k], rows r[k]) if all
 * three have data and no edge crosses the mouth slit: the rule of the
 * full grid (core/warp/grid.c). */
static void
triangle(const struct om_warp *warp, const int c[3], const int r[3],
	 struct tris *T)
{
	const struct om_scan *scan = om_warp_scan(warp);
	int cols = scan->cols;
	size_t px[3];

	for (int k = 0; k < 3; k++) {
		px[k] = (size_t)r[k] * cols + c[k] % cols;
		if (!om_range_valid(scan->range[px[k]]))
			return;
	}
	for (int k = 0; k < 3; k++) {
		double p[2] = { c[k], r[k] };
		double q[2] = { c[(k + 1) % 3], r[(k + 1) % 3] };

		if (om_warp_across(warp, p, q))
			return;
	}
	push_triangle(T, (uint32_t)px[0], (uint32_t)px[1], (uint32_t)px[2]);
}

/*
 * Triangles between kept rows r (columns ca, na of them) and r2 (cb, nb),
 * both lists from one column to one column (a segment's ends; cols for
 * column 0 again: the slit test sees the closing columns unwrapped, since
 * the slit never reaches the back of the head): a zip along both rows,
 * each triangle advancing the row whose next column comes first. Where
 * both rows have the next column the two make a quad, split a = (c, r),
 * e = (c2, r2) into (a, e, b) and (a, d, e) as on a uniform grid.
 */
static void
zip_rows(const struct om_warp *warp, int r, const int *ca, int na, int r2,
	 const int *cb, int nb, struct tris *T)
{
	int i = 0, j = 0;

	if (na < 1 || nb < 1)
		return;
	while (i + 1 < na || j + 1 < nb) {
		int a = ca[i], d = cb[j];
		int na1 = i + 1 < na ? ca[i + 1] : INT_MAX;
		int nb1 = j + 1 < nb ? cb[j + 1] : INT_MAX;

		if (na1 == nb1) {
			triangle(warp, (int[3]){ a, nb1, na1 },
				 (int[3]){ r, r2, r }, T);
			triangle(warp, (int[3]){ a, d, nb1 },
				 (int[3]){ r, r2, r2 }, T);
			i++;
			j++;
		} else if (nb1 < na1) {
			triangle(warp, (int[3]){ a, d, nb1 },
				 (int[3]){ r, r2, r2 }, T);
			j++;
		} else {
			triangle(warp, (int[3]){ a, d, na1 },
				 (int[3]){ r, r2, r }, T);
			i++;
		}
	}
}

/* Row r's columns (of `all`, n of them) within segment [lo, hi], both
 * ends included, into out; returns the count. */
static int
seg_columns(const int *all, int n, int lo, int hi, int *out)
{
	int k = 0;

	out[k++] = lo;
	for (int i = 0; i < n; i++)
		if (all[i] > lo && all[i] < hi)
			out[k++] = all[i];
	out[k++] = hi;
	return k;
}

/*
 * Where segments with rows of their own meet, a triangle's edge along a
 * boundary column may span rows that the other side keeps: a T-junction
 * (a crack when the surface bends there). Every vertical edge with used
 * pixels strictly between its ends is split at them, the triangle into a
 * fan from its third corner (orientation kept). Meshes without segments
 * have none.
 */
static void
split_t_junctions(int cols, const uint8_t *used, struct tris *T)
{
	size_t n = T->n;

	for (size_t k = 0; k < n && !T->oom; k += 3) {
		for (int e = 0; e < 3; e++) {
			uint32_t p = T->t[k + e], q = T->t[k + (e + 1) % 3];
			uint32_t x = T->t[k + (e + 2) % 3];
			long rp = p / cols, rq = q / cols, c = p % cols, step;
			bool any = false;

			if ((long)(q % cols) != c || labs(rq - rp) < 2)
				continue;
			step = rq > rp ? 1 : -1;
			for (long r = rp + step; r != rq && !any; r += step)
				any = used[r * cols + c];
			if (!any)
				continue;
			/* this triangle becomes the fan's first one */
			for (long r = rp + step, prev = p; ; r += step) {
				uint32_t m = (uint32_t)(r * cols + c);

				if (r != rq && !used[m])
					continue;
				if (prev == p) {
					T->t[k + e] = p;
					T->t[k + (e + 1) % 3] = m;
				} else {
					/* same winding as (p, q, x) */
					if (e == 0)
						push_triangle(T, (uint32_t)prev, m, x);
					else if (e == 1)
						push_triangle(T, x, (uint32_t)prev, m);
					else
						push_triangle(T, m, x, (uint32_t)prev);
				}
				prev = m;
				if (r == rq)
					break;
			}
			break;
		}
	}
}

/*
 * Triangles of the coarse grid as pixel-index triples in *tri (malloc'd),
 * with used[px] set for their corners: per segment, zip_rows between each
 * of its kept rows and the next; then the segments' T-junctions split.
 */
static int
coarse_triangles(const struct om_warp *warp, const struct grid *g,
		 uint8_t *used, uint32_t **tri, size_t *ntri)
{
	const struct om_scan *scan = om_warp_scan(warp);
	int cols = scan->cols, rows = scan->rows, nrow, ncol, near, nslit;
	int *rowlist = malloc((size_t)rows * sizeof(*rowlist));
	int *collist = malloc((size_t)cols * sizeof(*collist));
	int *earlist = malloc((size_t)cols * sizeof(*earlist));
	int *slitlist = malloc((size_t)cols * sizeof(*slitlist));
	int *sa = malloc(((size_t)cols + 2) * sizeof(*sa));
	int *sb = malloc(((size_t)cols + 2) * sizeof(*sb));
	uint8_t *rowmask = malloc((size_t)rows);
	struct tris T = { 0 };
	struct seg one = { 0, cols, rowmask, true, false };
	const struct seg *segs = g->nseg ? g->seg : &one;
	int nseg = g->nseg ? g->nseg : 1;
	int rc = -ENOMEM;

	if (!rowlist || !collist || !earlist || !slitlist || !sa || !sb ||
	    !rowmask)
		goto oom;
	if (cols < 2)
		goto done;	/* a one-column scan has no quads */
	nrow = om__kept_lines(rows, &g->row, rowlist);
	memset(rowmask, 0, (size_t)rows);
	for (int i = 0; i < nrow; i++)
		rowmask[rowlist[i]] = 1;
	ncol = om__kept_lines(cols, &g->col, collist);
	near = om__kept_lines(cols, &g->ear_col, earlist);
	nslit = om__kept_lines(cols, &g->slit_col, slitlist);
	for (int s = 0; s < nseg; s++) {
		const struct seg *sg = &segs[s];
		int prev = -1, np = 0;

		for (int r = 0; r < rows; r++) {
			const int *all = collist;
			int n = ncol, nr;

			if (!sg->rows[r])
				continue;
			if (sg->slit && r >= g->slit_lo && r <= g->slit_hi) {
				all = slitlist;
				n = nslit;
			} else if (r >= g->ear_lo && r <= g->ear_hi) {
				all = earlist;
				n = near;
			}
			nr = seg_columns(all, n, sg->lo, sg->hi, sb);
			if (prev >= 0)
				zip_rows(warp, prev, sa, np, r, sb, nr, &T);
			memcpy(sa, sb, (size_t)nr * sizeof(*sa));
			np = nr;
			prev = r;
		}
	}
	if (T.oom)
		goto oom;
	for (size_t k = 0; k < T.n; k++)
		used[T.t[k]] = 1;
	if (g->nseg)
		split_t_junctions(cols, used, &T);
	if (T.oom)
		goto oom;
done:
	if (!T.t)
		T.t = malloc(3 * sizeof(*T.t));
	if (T.t) {
		*tri = T.t;
		*ntri = T.n / 3;
		rc = 0;
	}
oom:
	free(rowlist);
	free(collist);
	free(earlist);
	free(slitlist);
	free(sa);
	free(sb);
	free(rowmask);
	if (rc < 0)
		free(T.t);
	return rc;
}

/* The mesh of grid g (om_basis_mesh_create's rules). */
int
om__grid_mesh(const struct om_warp *warp, const struct grid *g,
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
	om__uniform_grid(warp, step, &g);
	return om__grid_mesh(warp, &g, out, log);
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
