/*
 * The scan's grid as a triangle mesh: one vertex per pixel with data, UVs on
 * the cylinder image, up to two triangles per grid quad (each kept when its
 * three corners have data), minus the triangles that straddle the mouth slit
 * (so the mouth can open). Shared by the server's mesh/basis modes and the
 * glTF export.
 */
#ifndef OM_MESH_H
#define OM_MESH_H

#include <stddef.h>
#include <stdint.h>

#include "core/log.h"
#include "core/warp.h"

struct om_mesh {
	size_t vertex_count;
	uint32_t *pixel;	/* vertex -> pixel index r * cols + c */
	float *position;	/* vertex_count x 3, mm, neutral */
	float *uv;		/* vertex_count x 2: u = (c + .5)/cols, v = (r + .5)/rows */
	size_t triangle_count;
	uint32_t *index;	/* triangle_count x 3, counter-clockwise seen from outside */
	size_t pixel_count;	/* cols * rows of the scan */
	int32_t *vertex_of;	/* pixel -> vertex, or -1 (no data) */
};

/* Builds the grid mesh of a warp's scan (slit as in the warp). */
int om_mesh_create(const struct om_warp *warp, struct om_mesh **out,
		   const struct om_log *log);

void om_mesh_destroy(struct om_mesh *mesh);

/*
 * The vertices of a grid mesh: one per pixel where keep[px] (NULL: where the
 * scan has data), in pixel order, with their neutral positions, uv and both
 * index maps (vertex_of -1 elsewhere); allocates those four arrays. Returns
 * 0 or -ENOMEM (the mesh is then for om_mesh_destroy).
 */
int om_mesh_set_vertices(struct om_mesh *mesh, const struct om_scan *scan,
			 const uint8_t *keep);

/* Mesh vertex of a pixel index r * cols + c, or -1 when it has no data. */
long om_mesh_vertex_of_pixel(const struct om_mesh *mesh, size_t pixel);

/*
 * Mesh vertex of each region vertex of `warp` (the warp the mesh was built
 * from): out[v] for v < om_warp_region_size(warp). Every region vertex has
 * data, so every entry is a valid vertex id. Returns 0 or -EINVAL when the
 * mesh does not belong to the warp.
 */
int om_mesh_region_vertices(const struct om_mesh *mesh,
			    const struct om_warp *warp, uint32_t *out);

#endif
