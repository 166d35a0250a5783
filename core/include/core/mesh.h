/*
 * The scan's grid as a triangle mesh: one vertex per pixel with data, UVs on
 * the cylinder image, two triangles per grid quad whose four corners have
 * data, minus the triangles that straddle the mouth slit (so the mouth can
 * open). Shared by the server's mesh/basis modes and the glTF export.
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
};

/* Builds the grid mesh of a warp's scan (slit as in the warp). */
int om_mesh_create(const struct om_warp *warp, struct om_mesh **out,
		   const struct om_log *log);

void om_mesh_destroy(struct om_mesh *mesh);

#endif
