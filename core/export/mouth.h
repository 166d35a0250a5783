/*
 * The glTF export's teeth (gltf_mouth.c): two rows of teeth behind the
 * lips, placed from the avatar's neutral slit and chin as the frame output
 * places them (core/teeth.h). Private to core/export/.
 */
#ifndef OM_EXPORT_MOUTH_H
#define OM_EXPORT_MOUTH_H

#include <stddef.h>
#include <stdint.h>

#include "core/mesh.h"
#include "core/warp.h"

/* The cavity sheet's depth behind the skin (gltf.c): the teeth stand in
 * front of it. */
#define OM_GLTF_CAVITY_MM 10.0

/* One part of the mouth as a triangle list: n vertices, metres
 * (positions), unit normals, linear vertex colours (the gum above / below
 * the crowns included); its morph targets, per expression (target k: n x 3,
 * metres): the lower row's the chin's drop, the seal's its lips', NULL for
 * the upper row. */
struct om__teeth_row {
	size_t n, tri_n;
	float *pos, *nrm, *rgb;
	uint32_t *index;
	float *target[OM_EXPR_COUNT];
};

/* The parts of `warp`'s avatar's mouth: the upper teeth [0], the lower
 * teeth [1] and the lips' seal [2], behind the face `mesh` (its fields:
 * om_basis_fields, mm); a part has n 0 when the warp has no slit or the
 * scan no range at it. Returns 0 or -ENOMEM. */
#define OM__MOUTH_PARTS 3
int om__teeth_rows(const struct om_warp *warp, const struct om_mesh *mesh,
		   const float *field, struct om__teeth_row row[OM__MOUTH_PARTS]);
void om__teeth_rows_fini(struct om__teeth_row row[OM__MOUTH_PARTS]);

#endif
