/*
 * core/mesh: the scan's grid mesh. A vertex per pixel with data at the
 * scan's own 3-D point, UVs inside the image, triangles facing outwards,
 * none joining the lips across the mouth slit, and the region -> vertex map.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>

#include "core/mesh.h"
#include "test.h"
#include "unit/head_test.h"

#define COLS 160
#define ROWS 128

static struct om_scan *scan;
static struct om_landmarks lm;
static struct om_model model;

static struct om_warp *
make_warp(bool slit)
{
	struct om_warp_params params;
	struct om_warp *warp = NULL;

	om_warp_params_default(&params);
	params.slit = slit;
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &params, &warp, NULL), 0);
	return warp;
}

static void
vertices_are_the_scan(void)
{
	struct om_warp *warp = make_warp(true);
	struct om_mesh *mesh;
	size_t npx = (size_t)COLS * ROWS, ndata = 0, bad = 0;

	if (!warp)
		return;
	CHECK_INT_EQ(om_mesh_create(warp, &mesh, NULL), 0);
	for (size_t px = 0; px < npx; px++) {
		long v = om_mesh_vertex_of_pixel(mesh, px);

		if (!om_range_valid(scan->range[px])) {
			bad += v != -1;
			continue;
		}
		ndata++;
		if (v < 0) {
			bad++;
			continue;
		}
		double x[3];

		om_scan_point(scan, px % COLS, px / COLS, scan->range[px], x);
		bad += mesh->pixel[v] != px;
		for (int k = 0; k < 3; k++)
			bad += fabs(mesh->position[v * 3 + k] - x[k]) > 1e-4;
		bad += !(mesh->uv[v * 2] > 0 && mesh->uv[v * 2] < 1 &&
			 mesh->uv[v * 2 + 1] > 0 && mesh->uv[v * 2 + 1] < 1);
	}
	CHECK_INT_EQ(mesh->vertex_count, ndata);
	CHECK_INT_EQ(bad, 0);
	CHECK_INT_EQ(om_mesh_vertex_of_pixel(mesh, npx), -1);
	om_mesh_destroy(mesh);
	om_warp_destroy(warp);
}

/* Counter-clockwise seen from outside: the normal points away from the
 * axis (a cylindrical range image is a graph over the cylinder). */
static void
triangles_face_outwards(void)
{
	struct om_warp *warp = make_warp(true);
	struct om_mesh *mesh;
	size_t inward = 0;

	if (!warp)
		return;
	CHECK_INT_EQ(om_mesh_create(warp, &mesh, NULL), 0);
	CHECK(mesh->triangle_count > mesh->vertex_count);
	for (size_t t = 0; t < mesh->triangle_count; t++) {
		const float *p[3];
		double u[3], v[3], n[3], m[3] = { 0, 0, 0 };

		for (int k = 0; k < 3; k++) {
			uint32_t i = mesh->index[t * 3 + k];

			CHECK(i < mesh->vertex_count);
			p[k] = mesh->position + (size_t)i * 3;
			for (int d = 0; d < 3; d++)
				m[d] += p[k][d] / 3;
		}
		for (int d = 0; d < 3; d++) {
			u[d] = p[1][d] - p[0][d];
			v[d] = p[2][d] - p[0][d];
		}
		n[0] = u[1] * v[2] - u[2] * v[1];
		n[1] = u[2] * v[0] - u[0] * v[2];
		n[2] = u[0] * v[1] - u[1] * v[0];
		inward += n[0] * m[0] + n[2] * m[2] <= 0;
	}
	CHECK_INT_EQ(inward, 0);
	om_mesh_destroy(mesh);
	om_warp_destroy(warp);
}

/* Triangles joining the row of 45 ... 51 to the row below, between the
 * mouth corners: none with the slit, some without. */
static size_t
lip_bridges(bool slit)
{
	struct om_warp *warp = make_warp(slit);
	struct om_mesh *mesh;
	double img[OM_POINT_MAX][2];
	int ru, c0, c1;
	size_t n = 0;

	if (!warp)
		return 0;
	CHECK_INT_EQ(om_mesh_create(warp, &mesh, NULL), 0);
	om_warp_source_pixels(warp, img);
	ru = (int)img[OM_LM_SLIT_UPPER_20][1];
	c0 = (int)ceil(img[OM_LM_SLIT_UPPER_20][0]);
	c1 = (int)floor(img[OM_LM_SLIT_UPPER_80][0]);
	for (size_t t = 0; t < mesh->triangle_count; t++) {
		int up = 0, down = 0;

		for (int k = 0; k < 3; k++) {
			uint32_t px = mesh->pixel[mesh->index[t * 3 + k]];
			int c = (int)(px % COLS), r = (int)(px / COLS);

			up += r == ru && c >= c0 && c <= c1;
			down += r == ru + 1 && c >= c0 && c <= c1;
		}
		n += up && down;
	}
	om_mesh_destroy(mesh);
	om_warp_destroy(warp);
	return n;
}

static void
slit_cuts_the_mesh(void)
{
	CHECK_INT_EQ(lip_bridges(true), 0);
	CHECK(lip_bridges(false) > 4);
}

static void
region_maps_to_vertices(void)
{
	struct om_warp *warp = make_warp(true);
	struct om_mesh *mesh;
	uint32_t *ids;
	size_t n, bad = 0;

	if (!warp)
		return;
	n = om_warp_region_size(warp);
	ids = malloc(n * sizeof(*ids));
	CHECK_INT_EQ(om_mesh_create(warp, &mesh, NULL), 0);
	CHECK_INT_EQ(om_mesh_region_vertices(mesh, warp, ids), 0);
	for (size_t v = 0; v < n; v++)
		bad += mesh->pixel[ids[v]] != om_warp_region(warp)[v];
	CHECK_INT_EQ(bad, 0);
	mesh->pixel_count--;	/* pretend it came from another scan */
	CHECK_INT_EQ(om_mesh_region_vertices(mesh, warp, ids), -EINVAL);
	mesh->pixel_count++;
	free(ids);
	om_mesh_destroy(mesh);
	om_warp_destroy(warp);
	om_mesh_destroy(NULL);
}

static void
tests(void)
{
	RUN(vertices_are_the_scan);
	RUN(triangles_face_outwards);
	RUN(slit_cuts_the_mesh);
	RUN(region_maps_to_vertices);
}

int
main(void)
{
	return head_fixture_main(COLS, ROWS, &scan, &lm, &model, tests);
}
