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
#include "warp_priv.h"

/*
 * The rows the coarse grid keeps: every step-th, plus every row the mouth
 * slit's bounding box touches, so that the lips keep their full-grid edges
 * and the closed mouth shows a one-row gap, not a step-high one. Returns
 * the count; rows (caller's, `rows` entries) gets them ascending.
 */
static int
kept_rows(const struct om_warp *warp, int step, int *out)
{
	int rows = warp->scan->rows, n = 0;
	double lo = warp->slit_on ? floor(warp->slit_box[1]) : 1.0;
	double hi = warp->slit_on ? ceil(warp->slit_box[3]) : 0.0;

	for (int r = 0; r < rows; r++)
		if (r % step == 0 || (r >= lo && r <= hi))
			out[n++] = r;
	return n;
}

/*
 * Triangles of the coarse grid as pixel-index triples in *tri (malloc'd),
 * with used[px] set for their corners. The rule is build_quads()'s in
 * warp.c on coarse quads: corners a = (c, r), b = (c2, r), d = (c, r2),
 * e = (c2, r2), r2 the next kept row, c2 the next kept column (column 0
 * after the last one; the slit test sees it unwrapped, as cols, since the
 * slit never reaches the back of the head).
 */
static int
coarse_triangles(const struct om_warp *warp, int step, uint8_t *used,
		 uint32_t **tri, size_t *ntri)
{
	const struct om_scan *scan = warp->scan;
	int cols = scan->cols, nrow;
	size_t ncol = (size_t)(cols + step - 1) / step, n = 0;
	int *rowlist = malloc((size_t)scan->rows * sizeof(*rowlist));
	uint32_t *t = NULL;

	if (!rowlist)
		return -ENOMEM;
	nrow = kept_rows(warp, step, rowlist);
	t = malloc((ncol * (size_t)nrow * 2 + 1) * 3 * sizeof(*t));
	if (!t) {
		free(rowlist);
		return -ENOMEM;
	}
	for (int i = 0; i + 1 < nrow; i++)
		for (int c = 0; c < cols; c += step) {
			int r = rowlist[i], r2 = rowlist[i + 1];
			int cu = c + step < cols ? c + step : cols;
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
	*tri = t;
	*ntri = n / 3;
	return 0;
}

int
om_basis_mesh_create(const struct om_warp *warp, int step,
		     struct om_mesh **out, const struct om_log *log)
{
	const struct om_scan *scan = warp->scan;
	int cols = scan->cols, rows = scan->rows;
	size_t npx = (size_t)cols * rows, nv = 0, nt = 0;
	uint8_t *used = NULL;
	uint32_t *tri = NULL;
	struct om_mesh *mesh = NULL;
	int ret;

	if (step < 1 || step > OM_BASIS_MAX_STEP) {
		om_log_error(log, "mesh: grid step %d outside 1 .. %d", step,
			     OM_BASIS_MAX_STEP);
		return -EINVAL;
	}
	ret = -ENOMEM;
	used = calloc(npx, 1);
	mesh = calloc(1, sizeof(*mesh));
	if (!used || !mesh)
		goto err;
	ret = coarse_triangles(warp, step, used, &tri, &nt);
	if (ret < 0)
		goto err;
	ret = -ENOMEM;
	for (size_t px = 0; px < npx; px++)
		nv += used[px];
	mesh->pixel_count = npx;
	mesh->vertex_of = malloc(npx * sizeof(*mesh->vertex_of));
	mesh->pixel = malloc((nv ? nv : 1) * sizeof(*mesh->pixel));
	mesh->position = malloc((nv ? nv : 1) * 3 * sizeof(*mesh->position));
	mesh->uv = malloc((nv ? nv : 1) * 2 * sizeof(*mesh->uv));
	if (!mesh->vertex_of || !mesh->pixel || !mesh->position || !mesh->uv)
		goto err;
	for (size_t px = 0; px < npx; px++) {
		int c = (int)(px % cols), r = (int)(px / cols);
		size_t v = mesh->vertex_count;
		double x[3];

		mesh->vertex_of[px] = -1;
		if (!used[px])
			continue;
		om_scan_point(scan, c, r, scan->range[px], x);
		mesh->vertex_of[px] = (int32_t)v;
		mesh->pixel[v] = (uint32_t)px;
		for (int k = 0; k < 3; k++)
			mesh->position[v * 3 + k] = (float)x[k];
		mesh->uv[v * 2] = (float)((c + 0.5) / cols);
		mesh->uv[v * 2 + 1] = (float)((r + 0.5) / rows);
		mesh->vertex_count++;
	}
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
	size_t nv = mesh ? mesh->vertex_count : warp->region_n;
	struct om_synth *synth = NULL;
	int ret;

	if (warp->params.domain != OM_DOMAIN_CARTESIAN) {
		om_log_error(log, "basis: the %s domain is not linear in the "
			     "weights, so per-expression fields would not "
			     "blend; use the cartesian domain",
			     om_domain_name(warp->params.domain));
		return -EINVAL;
	}
	if (mesh &&
	    mesh->pixel_count != (size_t)warp->scan->cols * warp->scan->rows) {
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
