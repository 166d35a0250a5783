/*
 * The scan's grid as a triangle mesh (core/mesh.h): a vertex per pixel with
 * data and the usable triangles of each grid quad, as decided once by the
 * warp (corners with data, no edge across the mouth slit).
 */
#include "config.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "core/mem.h"
#include "core/mesh.h"
#include "state.h"

int
om_mesh_set_vertices(struct om_mesh *mesh, const struct om_scan *scan,
		     const uint8_t *keep)
{
	int cols = scan->cols, rows = scan->rows;
	size_t npx = (size_t)cols * rows, nv = 0;

	for (size_t px = 0; px < npx; px++)
		nv += keep ? keep[px] != 0 : om_range_valid(scan->range[px]);
	mesh->pixel_count = npx;
	mesh->vertex_count = 0;
	mesh->vertex_of = malloc(npx * sizeof(*mesh->vertex_of));
	mesh->pixel = malloc((nv ? nv : 1) * sizeof(*mesh->pixel));
	mesh->position = malloc((nv ? nv : 1) * 3 * sizeof(*mesh->position));
	mesh->uv = malloc((nv ? nv : 1) * 2 * sizeof(*mesh->uv));
	if (!mesh->vertex_of || !mesh->pixel || !mesh->position || !mesh->uv)
		return -ENOMEM;
	for (size_t px = 0; px < npx; px++) {
		int c = (int)(px % cols), r = (int)(px / cols);
		double x[3];
		size_t v = mesh->vertex_count;

		mesh->vertex_of[px] = -1;
		if (keep ? !keep[px] : !om_range_valid(scan->range[px]))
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
	return 0;
}

int
om_mesh_create(const struct om_warp *warp, struct om_mesh **out,
	       const struct om_log *log)
{
	const struct om_scan *scan = warp->scan;
	int cols = scan->cols, rows = scan->rows;
	size_t npx = (size_t)cols * rows, nt = 0, t = 0;
	struct om_mesh *mesh = calloc(1, sizeof(*mesh));

	if (!mesh)
		goto err;
	for (size_t px = 0; px < npx; px++) {
		nt += (warp->quad[px] & QUAD_TRI1) != 0;
		nt += (warp->quad[px] & QUAD_TRI2) != 0;
	}
	mesh->index = malloc((nt ? nt : 1) * 3 * sizeof(*mesh->index));
	if (!mesh->index || om_mesh_set_vertices(mesh, scan, NULL) < 0)
		goto err;
	for (size_t px = 0; px < npx; px++) {
		int c = (int)(px % cols), r = (int)(px / cols), c1 = (c + 1) % cols;
		uint8_t f = warp->quad[px];
		uint32_t a, b, d, e;

		if (!f)
			continue;
		/* corners as in state.h; flags imply they have data */
		a = (uint32_t)mesh->vertex_of[px];
		b = (uint32_t)mesh->vertex_of[(size_t)r * cols + c1];
		d = (uint32_t)mesh->vertex_of[(size_t)(r + 1) * cols + c];
		e = (uint32_t)mesh->vertex_of[(size_t)(r + 1) * cols + c1];
		if (f & QUAD_TRI1) {
			mesh->index[t++] = a;
			mesh->index[t++] = e;
			mesh->index[t++] = b;
		}
		if (f & QUAD_TRI2) {
			mesh->index[t++] = a;
			mesh->index[t++] = d;
			mesh->index[t++] = e;
		}
	}
	mesh->triangle_count = t / 3;
	*out = mesh;
	return 0;
err:
	om_log_error(log, "mesh: out of memory");
	om_mesh_destroy(mesh);
	return -ENOMEM;
}

void
om_mesh_destroy(struct om_mesh *mesh)
{
	if (!mesh)
		return;
	OM_FREE_ALL(mesh->pixel, mesh->position, mesh->uv, mesh->index,
		    mesh->vertex_of, mesh);
}

long
om_mesh_vertex_of_pixel(const struct om_mesh *mesh, size_t pixel)
{
	return pixel < mesh->pixel_count ? mesh->vertex_of[pixel] : -1;
}

int
om_mesh_region_vertices(const struct om_mesh *mesh, const struct om_warp *warp,
			uint32_t *out)
{
	size_t n = warp->region_n;

	if (mesh->pixel_count != (size_t)warp->scan->cols * warp->scan->rows)
		return -EINVAL;
	for (size_t v = 0; v < n; v++)
		if (mesh->vertex_of[warp->region[v]] < 0)
			return -EINVAL;
	for (size_t v = 0; v < n; v++)
		out[v] = (uint32_t)mesh->vertex_of[warp->region[v]];
	return 0;
}
