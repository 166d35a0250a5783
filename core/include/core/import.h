/*
 * Mesh import: glTF 2.0 binary (.glb), Wavefront OBJ and legacy ASCII VTK
 * polydata parsed from memory into one triangle soup, then cast into a
 * cylindrical scan the way a Cyberware scanner sees a head: for every column
 * angle and row height the outermost surface along the ray from the axis.
 */
#ifndef OM_IMPORT_H
#define OM_IMPORT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "core/autolandmarks.h"
#include "core/holes.h"
#include "core/log.h"
#include "core/scan.h"

/* Bounds on what the parsers accept; bigger inputs are refused as absurd. */
#define OM_IMPORT_MAX_VERTICES (1u << 24)
#define OM_IMPORT_MAX_TRIANGLES (1u << 25)

/* "No texture coordinate" in uv_index. */
#define OM_IMPORT_NO_UV UINT32_MAX

enum om_import_format {
	OM_IMPORT_AUTO,		/* from the content: "glTF" magic, "# vtk",
				 * "ply", else OBJ */
	OM_IMPORT_GLB,
	OM_IMPORT_OBJ,
	OM_IMPORT_VTK,
	OM_IMPORT_PLY,
};

/*
 * A triangle mesh in the file's own coordinates and units. Texture
 * coordinates are indexed per triangle corner (OBJ keeps them apart from
 * positions); v points up the image, as in OBJ: image row = (1 - v) * height.
 */
struct om_import_mesh {
	size_t vertex_count;
	double *position;	/* vertex_count x 3 */
	size_t uv_count;
	double *uv;		/* uv_count x 2: u, v */
	size_t triangle_count;
	uint32_t *index;	/* triangle_count x 3, into position */
	uint32_t *uv_index;	/* triangle_count x 3, into uv or OM_IMPORT_NO_UV;
				 * NULL when the mesh has no texture coordinates */
	float *color;		/* vertex_count x 3, linear RGB in [0, 1]
				 * (PLY vertex colours), or NULL */
};

/*
 * Parses a mesh from `len` bytes (need not be NUL-terminated). `source`
 * names the input in messages. glb: positions, indices (u8/u16/u32) and
 * TEXCOORD_0 of every triangle primitive of the first mesh, in the mesh's
 * own coordinates (node transforms are not applied). OBJ: v, vt, f
 * (polygons fanned into triangles, negative indices, v, v/vt, v//vn and
 * v/vt/vn corners). VTK: ASCII POLYDATA with POINTS, POLYGONS,
 * TRIANGLE_STRIPS and TEXTURE_COORDINATES. PLY: ASCII and binary (either
 * byte order) with vertex x y z, colours (red green blue, uchar or float)
 * and texture coordinates (s t, u v or texture_u texture_v per vertex, or
 * a face's texcoord list), faces fanned (see core/import/ply.c). Truncated or malformed input,
 * indices out of range and meshes without triangles: -EINVAL with a message
 * "source:line: what" (glb: "source: offset N: what" for the container,
 * "source: accessor K (ATTRIBUTE): what" for the data). Caller owns *out.
 */
int om_import_parse(const void *buf, size_t len, const char *source,
		    enum om_import_format format, struct om_import_mesh **out,
		    const struct om_log *log);

void om_import_mesh_destroy(struct om_import_mesh *mesh);

/* An sRGB 8-bit RGB image, row 0 at the top, tightly packed. Borrowed. */
struct om_import_texture {
	int width, height;
	const uint8_t *rgb;	/* height x width x 3 */
};

struct om_import_params {
	int cols, rows;			/* scan size, e.g. 512 x 450 */
	double mm_per_unit;		/* > 0: millimetres per mesh unit */
	bool axis_given;
	double axis[2];			/* x, z of the vertical axis, mesh units */
	bool yaw_given;
	double yaw;			/* direction the face looks, radians from
					 * +z toward +x; else found (see .c) */
	const struct om_import_texture *texture;	/* may be NULL */
	bool flip_v;			/* sample at row v * height instead: for
					 * files whose v runs against their
					 * format's convention */
};

/* How the mesh was placed in the scan, to carry other points along. */
struct om_import_geometry {
	double axis[2];		/* x, z of the axis, mesh units */
	double yaw;		/* radians; this direction is the centre column */
	double mm_per_unit;
	double face[3];		/* the point put at the centre column, mesh units */
	double y_min, y_max;	/* the mesh's height range, mesh units */
	double coverage;	/* fraction of pixels with data, 0 .. 1 */
};

/* Sets cols 512, rows 450, 1 mm per unit, axis fitted, no texture. */
void om_import_params_init(struct om_import_params *params);

/*
 * Casts `mesh` into a new scan (see import_cast.c for the axis, the face
 * direction and the row placement). Colour is the texture, converted from
 * sRGB to linear, interpolated at each hit; else the mesh's vertex colours
 * interpolated; grey 0.5 without either. Bad
 * parameters, a mesh with no height, or one that no ray hits: -EINVAL with a
 * message. On success *out (owned by the caller) and *geo are written.
 */
int om_import_cast(const struct om_import_mesh *mesh,
		   const struct om_import_params *params,
		   struct om_scan **out, struct om_import_geometry *geo,
		   const struct om_log *log);

/* A point of the mesh's coordinates in the scan's 3-D frame (mm). */
void om_import_to_scan(const struct om_import_geometry *geo,
		       const double mesh_xyz[3], double scan_xyz[3]);

/* The inverse of om_import_to_scan. */
void om_import_from_scan(const struct om_import_geometry *geo,
			 const double scan_xyz[3], double mesh_xyz[3]);

/* A head made ready to enrol from a mesh (om_import_head). */
struct om_head {
	struct om_scan *scan;		/* the cast, small holes filled */
	struct om_import_geometry geo;
	struct om_holes holes;		/* what was filled */
	double mm_per_unit;		/* used: given, guessed or refitted */
	bool units_guessed;		/* params->mm_per_unit was <= 0 */
	bool proposed;			/* a face model was given */
	struct om_autolandmarks proposal;	/* when proposed */
};

/*
 * omote enroll --mesh in one call: casts `mesh` (om_import_cast with
 * `params`; mm_per_unit <= 0 is guessed from the head's width: mm, cm,
 * inch or m), fills the small holes (om_holes_fill, default size) and,
 * when `t` is given, proposes the landmarks (om_autolandmarks_propose).
 * When the unit was guessed and the fitted face is more than 10 % off the
 * model's size (a mesh without units), the mesh is cast again at the
 * unit the face gives and proposed again. Progress goes to `log` as info.
 * Refusals as those calls'; *out (om_head_fini) is written only on success.
 */
int om_import_head(const struct om_import_mesh *mesh,
		   const struct om_import_params *params,
		   const struct om_face_template *t, struct om_head *out,
		   const struct om_log *log);

void om_head_fini(struct om_head *h);

#endif
