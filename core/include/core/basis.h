/*
 * The avatar's expression basis: the scan's grid mesh, optionally subsampled
 * to a vertex budget, and the six per-expression displacement fields of a
 * cartesian warp at intensity 1. In the cartesian domain the warp is linear
 * in the weights, so any blend is base + sum_k w_k field_k. Shared by the
 * glTF export (core/gltf.h) and the server's basis mode.
 */
#ifndef OM_BASIS_H
#define OM_BASIS_H

#include <stddef.h>

#include "core/log.h"
#include "core/mesh.h"
#include "core/warp.h"

/* Coarsest grid step om_basis_mesh_create accepts: beyond it a coarse
 * triangle could swallow the end of the mouth slit without an edge crossing
 * it (the slit is some 40 columns wide on a 512-column scan). */
#define OM_BASIS_MAX_STEP 8

/*
 * The grid mesh of the warp's scan sampled every `step` columns and rows
 * (1 .. OM_BASIS_MAX_STEP; 1 is the full grid): pixels (c, r) with data,
 * c % step == 0, and r % step == 0 or r a row the mouth slit's bounding box
 * touches (so the closed mouth keeps the full grid's one-row gap) become
 * vertices, each coarse quad
 * up to two triangles by the rule of the full grid (every corner has data,
 * no edge crosses the mouth slit, so the mouth stays open), the last kept
 * column joined to column 0 around the cylinder. Vertices that no triangle
 * uses are dropped, so every vertex is drawn. Vertex order is pixel order.
 * `pixel`, `position` (mm) and `uv` are as in om_mesh_create; `vertex_of`
 * maps every pixel of the scan (-1 for those not kept).
 * Returns 0, -EINVAL (bad step, with a message) or -ENOMEM.
 */
int om_basis_mesh_create(const struct om_warp *warp, int step,
			 struct om_mesh **out, const struct om_log *log);

/*
 * A view mesh of at most max_vertices vertices (0: the finest, face step 1
 * and back step 2): om_basis_mesh_create's rules on a grid that is finer
 * on the face (every f-th column and row inside the box of the 59 points
 * but E_r and E_l, widened by a quarter on each side) than on the back of
 * the head (every 2f-th, 3f-th or 4f-th line there, at most 32), except in
 * the bands of columns around E_r and E_l, where the front view's outline
 * lies (every f-th column, every 2nd in the rows of the ears, so that
 * their outline has no saw-teeth; a tight budget drops the ears' rows,
 * then the bands). Rows with different columns are joined by triangles
 * that zip along both, so the mesh has no T-junctions. The
 * most of the ears' outline that fits the budget wins, then the finest f
 * (1 .. OM_BASIS_MAX_STEP), then the finest back step. The steps are those
 * of a 512 x 450 scan: on a larger one they scale by cols / 512 and
 * rows / 450 (rounded), so the same budget fits a scan of any size.
 * Returns 0, -ENOMEM, or -EINVAL with a
 * message giving the coarsest count.
 */
int om_basis_view_mesh_create(const struct om_warp *warp, size_t max_vertices,
			      struct om_mesh **out, const struct om_log *log);

/*
 * The smallest step whose mesh has at most `max_vertices` vertices (0: no
 * budget, step 1). Counts exactly, by building. Returns 0, -ENOMEM, or
 * -EINVAL with a message giving the smallest reachable count.
 */
int om_basis_step_for_budget(const struct om_warp *warp, size_t max_vertices,
			     int *step, const struct om_log *log);

/*
 * The six displacement fields at intensity 1: out (caller's,
 * OM_EXPR_COUNT x V x 3 floats, field k at out + k * V * 3) gets the 3-D
 * displacement (mm) of each vertex for weights e_k. With a mesh (built from
 * `warp` by om_mesh_create or om_basis_mesh_create), V = vertex_count and
 * vertices outside the warp's region get 0; with mesh NULL, V is
 * om_warp_region_size(warp), in region order (what moves, for a sender
 * that ships only those). Needs the cartesian domain: in the image domain
 * the displacement is not linear in the weights and the fields would not
 * blend; -EINVAL with a message then. Returns 0, -EINVAL, -EDOM or -ENOMEM.
 */
int om_basis_fields(const struct om_warp *warp, const struct om_mesh *mesh,
		    float *out, const struct om_log *log);

/*
 * Unit vertex normals (vertex_count x 3) of the mesh's triangles at
 * vertex positions `position` (vertex_count x 3, any unit): the
 * area-weighted sum of the faces around each vertex. A vertex whose faces
 * are all degenerate gets the outward radial direction of its position.
 */
void om_basis_normals(const struct om_mesh *mesh, const float *position,
		      float *normal);

#endif
