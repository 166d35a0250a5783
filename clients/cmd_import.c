/*
 * omote import: a mesh (glb, OBJ, legacy VTK) and its texture become a
 * cylindrical range + colour scan (EXR), optionally carrying a 3-D landmark
 * file along as image landmarks of the new scan.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "commands.h"
#include "core/color.h"
#include "core/exr.h"
#include "core/file.h"
#include "core/holes.h"
#include "core/import.h"
#include "core/landmarks.h"
#include "core/scan.h"
#include "image_io.h"
#include "opts.h"
#include "png_io.h"
#include "preview.h"

#define MAX_MESH_BYTES ((size_t)1 << 30)

static void
usage(FILE *out)
{
	fprintf(out,
"usage: omote import MESH -o SCAN.exr [options]\n"
"\n"
"Casts MESH (.glb, .obj, .ply or legacy ASCII .vtk, told apart by content)\n"
"into a "
"cylindrical scan: for every column angle and row height the outermost\n"
"surface along the ray from the vertical (y) axis, as a Cyberware scanner\n"
"sees a head. The face (the most forward, +z, point near mid height) lands\n"
"on the centre column; the rows cover the mesh's whole height.\n"
"\n"
"options:\n"
"  -o, --output SCAN.exr     the scan to write (required)\n"
"  --texture IMG             JPEG or PNG colour map for the mesh's UVs\n"
"  --flip-v                  texture v runs down the image, against the\n"
"                            format's convention (LeePerrySmith.glb)\n"
"  --axis X,Z                the axis in mesh units (default: centre of the\n"
"                            upper half's x/z bounding box)\n"
"  --yaw DEG                 the way the face looks, degrees from +z to +x\n"
"                            (default: towards the most forward point)\n"
"  --cols N, --rows N        scan size (default 512 x 450)\n"
"  --units MM                millimetres per mesh unit (default 1)\n"
"  --credit TEXT             stored in the EXR as omoteCredit\n"
"  --landmarks-in L3D.tsv    3-D landmarks in the MESH's own coordinates\n"
"  --landmarks-out LIMG.tsv  ... written as image landmarks of the scan\n"
"  --preview PNG             the colour image (sRGB), landmarks marked\n"
"  --holes MM                fill holes up to MM across (default 40; 0 keeps\n"
"                            them): eye sockets, a lip gap, nostrils; a\n"
"                            larger hole in the face is refused\n"
"  --holes-mask PNG          the filled pixels, white on black\n"
"  -h, --help                this text\n");
}

/* The filled pixels as a grey PNG, white where filled. */
static int
write_mask(const char *path, const struct om_scan *scan, const uint8_t *mask)
{
	struct cli_image img = { scan->cols, scan->rows, NULL };
	size_t n = (size_t)scan->cols * scan->rows;
	int ret;

	img.rgb = malloc(3 * n);
	if (!img.rgb)
		return -ENOMEM;
	for (size_t i = 0; i < n; i++)
		memset(img.rgb + 3 * i, mask[i] ? 255 : 0, 3);
	ret = png_write_rgb(path, img.width, img.height, img.rgb);
	free(img.rgb);
	return ret;
}

/* The holes found: the filled ones are marked in the output, listed here. */
static void
print_holes(const struct om_scan *scan, const struct om_holes *h)
{
	size_t shown = 0;

	printf("holes: %zu, %zu filled (%zu pixels)\n", h->count, h->filled,
	       h->filled_pixels);
	for (size_t i = 0; i < h->count && shown < 8; i++, shown++) {
		const struct om_hole *o = &h->hole[i];
		char where[160];

		om_holes_where(scan, fmod(o->centre_col, scan->cols),
			       o->centre_row, where, sizeof(where));
		printf("  %s %zu pixels, %.1f x %.1f mm, columns %d..%d, "
		       "rows %d..%d (%s)\n", o->filled ? "filled" : "open  ",
		       o->pixels, o->width_mm, o->height_mm,
		       o->col_lo % scan->cols, o->col_hi % scan->cols,
		       o->row_lo, o->row_hi, where);
	}
}

/* The 3-D points (mesh coordinates) as image points of the scan. */
static void
carry_landmarks(const struct om_landmarks *in, const struct om_scan *scan,
		const struct om_import_geometry *geo, struct om_landmarks *out)
{
	memset(out, 0, sizeof(*out));
	out->kind = OM_LANDMARKS_IMAGE;
	for (int id = 0; id < OM_POINT_MAX; id++) {
		double q[3], c, r, rho, have;

		if (!in->present[id])
			continue;
		om_import_to_scan(geo, in->p[id], q);
		om_scan_cylinder(scan, q, &c, &r, &rho);
		out->present[id] = true;
		out->p[id][0] = c;
		out->p[id][1] = r;
		if (om_scan_range_at(scan, c, r, &have) < 0)
			fprintf(stderr, "omote import: warning: landmark %s "
				"at (%.1f, %.1f) has no scan data there\n",
				om_landmark_info(id)->name, c, r);
		else if (fabs(have - rho) > 3.0)
			fprintf(stderr, "omote import: warning: landmark %s "
				"is %.1f mm off the scanned surface\n",
				om_landmark_info(id)->name, rho - have);
	}
}

int
cmd_import(int argc, char **argv)
{
	const char *output = NULL, *texture = NULL, *credit = NULL,
		   *lm_in = NULL, *lm_out = NULL, *preview = NULL;
	struct om_import_params params;
	struct om_import_geometry geo;
	struct om_import_texture tex;
	struct om_import_mesh *mesh = NULL;
	struct om_landmarks lm3, lmi;
	struct cli_image img = { 0, 0, NULL };
	struct om_scan *scan = NULL;
	struct timespec t0, t1;
	struct om_holes holes = { 0 };
	double holes_mm = OM_HOLES_MAX_MM;
	const char *mask_path = NULL;
	uint8_t *mask = NULL;
	char *buf = NULL, comment[1024];
	size_t len = 0;
	int status = 1;
	const struct opt opts[] = {
		OPT_OUTPUT(&output),
		OPT_STR("texture", &texture),
		OPT_AXIS(&params),
		OPT_YAW(&params),
		OPT_WHOLE("cols", OPT_INT, &params.cols, 3, OM_SCAN_MAX_COLS),
		OPT_WHOLE("rows", OPT_INT, &params.rows, 2, OM_SCAN_MAX_COLS),
		OPT_POSITIVE("units", &params.mm_per_unit, "must be positive"),
		OPT_STR("credit", &credit),
		OPT_STR("landmarks-in", &lm_in),
		OPT_STR("landmarks-out", &lm_out),
		OPT_STR("preview", &preview),
		OPT_YES("flip-v", &params.flip_v),
		OPT_NUM_IN("holes", &holes_mm, 0, INFINITY, 0,
			   "must be 0 or more"),
		OPT_STR("holes-mask", &mask_path),
	};

	om_import_params_init(&params);
	if (OPTS_PARSE(argc, argv, opts, usage, &status))
		return status;
	if (optind != argc - 1 || (!output && !preview)) {
		cli_error("need one MESH and -o SCAN.exr (see --help)");
		return 2;
	}
	if (!!lm_in != !!lm_out) {
		cli_error("--landmarks-in and --landmarks-out go together");
		return 2;
	}
	if (lm_in) {
		if (om_landmarks_read_file(lm_in, OM_NEED_NONE, &lm3,
					   &cli_log) < 0)
			goto out;
		if (lm3.kind != OM_LANDMARKS_3D) {
			cli_error("%s: needs 3-D landmarks (x y z)", lm_in);
			goto out;
		}
	}
	if (om_file_read(argv[optind], MAX_MESH_BYTES, &buf, &len,
			 &cli_log) < 0)
		goto out;
	if (om_import_parse(buf, len, argv[optind], OM_IMPORT_AUTO, &mesh,
			    &cli_log) < 0)
		goto out;
	if (texture && cli_texture_read(texture, &img, &tex, &params) < 0)
		goto out;
	clock_gettime(CLOCK_MONOTONIC, &t0);
	if (om_import_cast(mesh, &params, &scan, &geo, &cli_log) < 0)
		goto out;
	if (mask_path) {
		mask = calloc((size_t)scan->cols * scan->rows, 1);
		if (!mask)
			goto out;
	}
	if (holes_mm > 0 && om_holes_fill(scan, holes_mm, mask, &holes,
					  &cli_log) < 0)
		goto out;
	clock_gettime(CLOCK_MONOTONIC, &t1);
	printf("%s: %zu vertices, %zu triangles\n"
	       "axis x %.4f z %.4f, yaw %.2f deg, face at (%.4f, %.4f, %.4f), "
	       "%g mm per unit\n"
	       "%d x %d, row pitch %.4f mm, top row at %.3f mm\n"
	       "coverage %.1f%% of pixels; cast in %.0f ms\n",
	       argv[optind], mesh->vertex_count, mesh->triangle_count,
	       geo.axis[0], geo.axis[1], geo.yaw * 180 / M_PI, geo.face[0],
	       geo.face[1], geo.face[2], geo.mm_per_unit, scan->cols,
	       scan->rows, scan->pitch, scan->top_y, 100 * geo.coverage,
	       (t1.tv_sec - t0.tv_sec) * 1e3 + (t1.tv_nsec - t0.tv_nsec) / 1e6);
	print_holes(scan, &holes);
	if (lm_in)
		carry_landmarks(&lm3, scan, &geo, &lmi);
	if (output && om_exr_write_file(output, scan, credit, &cli_log) < 0)
		goto out;
	if (lm_out) {
		snprintf(comment, sizeof(comment),
			 "image landmarks of %s: %s carried through omote import"
			 "\naxis %.4f,%.4f yaw %.2f deg, %g mm per unit",
			 output ? output : "the scan", lm_in, geo.axis[0],
			 geo.axis[1], geo.yaw * 180 / M_PI, geo.mm_per_unit);
		if (om_landmarks_write_file(lm_out, &lmi, comment,
					    &cli_log) < 0)
			goto out;
	}
	if (mask_path && write_mask(mask_path, scan, mask) < 0)
		goto out;
	if (preview && cli_preview_landmarks(preview, scan, lm_in ? &lmi : NULL) < 0)
		goto out;
	status = 0;
out:
	free(buf);
	free(img.rgb);
	om_import_mesh_destroy(mesh);
	om_scan_destroy(scan);
	om_holes_fini(&holes);
	free(mask);
	return status;
}
