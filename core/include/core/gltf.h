/*
 * Binary glTF 2.0 (.glb) export of an avatar: the scan's grid mesh (or a
 * subsampled one, core/basis.h), normals, UVs, the colour image as an
 * embedded PNG texture, and six morph targets (anger ... surprise, the
 * cartesian warp at intensity 1), so any glTF renderer blends expressions.
 *
 * Layout of the file (what tests and readers may rely on):
 * - units are metres (the scan's millimetres / 1000), +y up, the face looks
 *   toward +z, the origin on the cylinder's axis at height 0 of the scan;
 * - one scene; node 0 and mesh 0, "avatar", the face: one indexed
 *   triangle primitive, material 0 ("skin"); its first V vertices are the basis mesh's, in its order (pixel order);
 *   after them come copies of column-0 vertices with u + 1 for the
 *   triangles that close the cylinder at the back (the sampler repeats in
 *   u), so the texture does not run backwards across that seam; with a
 *   texture, then the vertices of the mouth cavity (a dark sheet 10 mm
 *   behind the lips that shows when the mouth opens; it does not move);
 * - morph target k holds POSITION and NORMAL deltas of expression k at
 *   intensity 1, float32, exact (no cut-off: the warp's far field is small
 *   but not zero); stored sparse (only the vertices that move) when that
 *   is smaller, which it is when fewer than 3/4 of the vertices move;
 *   mesh.weights are 0, mesh.extras.targetNames name them;
 * - then, when the warp has a mouth slit, the mouth's interior
 *   (core/teeth.h, as the frame output draws it; gltf_mouth.c), each a node
 *   and a mesh of its own, in material 1 ("mouth", the colour in COLOR_0,
 *   linear): "teeth_upper", fixed to the head, its incisal edge
 *   OM_TEETH_EDGE_MM under the neutral slit; "teeth_lower", the face's six
 *   targets (same names, POSITION only): the chin tip's fall in each
 *   expression; "lip_seal", a dark strip behind each lip's edge that moves
 *   with the lip (the face's targets there), so that a closed mouth shows
 *   no teeth through the split along the slit. Set the same six weights on
 *   every mesh that has targets. They stand 4-9.5 mm inside the skin, in
 *   front of the cavity sheet;
 * - asset.copyright and asset.extras.credit carry the scan's credit line,
 *   asset.extras.model the model's provenance.
 */
#ifndef OM_GLTF_H
#define OM_GLTF_H

#include <stddef.h>
#include <stdint.h>

#include "core/log.h"
#include "core/scan.h"
#include "core/warp.h"

struct om_gltf_params {
	int step;		/* grid step, 1 .. OM_BASIS_MAX_STEP (basis.h) */
	const void *png;	/* om_gltf_texture's image as PNG bytes, or
				   NULL: no texture, a plain skin-coloured
				   material, no mouth cavity */
	size_t png_len;
	const char *credit;	/* the scan's credit line, or NULL */
	const char *provenance;	/* the model's provenance, or NULL */
};

/* Step 1, no texture, no credit, no provenance. */
void om_gltf_params_default(struct om_gltf_params *params);

/* What an export holds, for reports. */
struct om_gltf_info {
	size_t vertex_count;	/* including the seam copies */
	size_t triangle_count;
	size_t moving[OM_EXPR_COUNT];	/* vertices with a POSITION delta, per target */
	size_t json_bytes, bin_bytes, glb_bytes;
	size_t mouth_vertex_count, mouth_triangle_count;	/* teeth, seal */
};

/*
 * Encodes the avatar of `warp` (cartesian domain: om_basis_fields) as a
 * .glb; *glb is malloc'd, owned by the caller. info may be NULL.
 * Returns 0, -EINVAL (image domain, bad step: with a message), -EDOM or
 * -ENOMEM. Outputs are written only on success.
 */
int om_gltf_encode(const struct om_warp *warp,
		   const struct om_gltf_params *params, void **glb, size_t *len,
		   struct om_gltf_info *info, const struct om_log *log);

/* om_gltf_encode, then an atomic write to path. */
int om_gltf_write_file(const char *path, const struct om_warp *warp,
		       const struct om_gltf_params *params,
		       struct om_gltf_info *info, const struct om_log *log);

/* Rows of the texture below the scan's image: the mouth cavity's sheet's
 * colours (om_gltf_texture). */
#define OM_GLTF_CAVITY_ROWS 4

/*
 * The texture: the scan's colour image as 8-bit sRGB (glTF's base colour
 * textures are sRGB; the scan holds linear RGB), row 0 at the top, then
 * OM_GLTF_CAVITY_ROWS rows for the cavity's sheet: two of the cavity's dark
 * red (below the neutral slit), then per column the raised upper lip's
 * colour as the frame output shows it above the slit (om_warp_lip_rgb):
 * shaded by 1 - OM_WARP_LIP_SHADE (on the slit), then unshaded (from 4 mm
 * above it). warp is the one encoded (its scan is `scan`), or NULL: all four
 * rows dark, as where the warp has no slit or a column no lip data. rgb8 is
 * the caller's, (rows + OM_GLTF_CAVITY_ROWS) x cols x 3, for the caller to
 * encode as PNG.
 */
void om_gltf_texture(const struct om_scan *scan, const struct om_warp *warp,
		     uint8_t *rgb8);

#endif
