/*
 * omote export: the avatar as a binary glTF 2.0 file with six personal
 * morph targets (core/gltf.h), for any renderer that blends morph targets.
 * Reads the scan, landmarks and model (the demo avatar and the default
 * model unless told otherwise); encodes the texture as PNG with libpng.
 */
#include "config.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "core/basis.h"
#include "core/exr.h"
#include "core/file.h"
#include "core/gltf.h"
#include "core/landmarks.h"
#include "core/model.h"
#include "core/warp.h"
#include "opts.h"
#include "png_io.h"

static void
usage(FILE *f)
{
	fprintf(f,
"usage: omote export [--scan S.exr --landmarks L.tsv] [--model M.tsv]\n"
"                    -o AVATAR.glb [--decimate N] [--domain cartesian]\n"
"\n"
"Writes the avatar as binary glTF 2.0: the scan's grid mesh (vertices\n"
"without range data dropped, the mouth slit left open), normals, UVs, the\n"
"colour image as an embedded PNG, and six morph targets named anger\n"
"disgust fear happiness sadness surprise: the expression warp at\n"
"intensity 1.0 in the cartesian domain, where the warp is linear in the\n"
"weights, so setting a renderer's morph weights to w gives exactly what\n"
"`omote synth` computes for the blend w. Units are metres, +y up, the face\n"
"looking toward +z.\n"
"\n"
"  --scan FILE        neutral scan (EXR; default: the demo avatar)\n"
"  --landmarks FILE   its image landmarks (col row; at least the 11\n"
"                     enrolled points; default: the demo avatar's)\n"
"  --model FILE       expression model (default: the default model)\n"
"  --measured         the landmark file holds all the model's points: use\n"
"                     them instead of placing the others from the model\n"
"  -o, --output FILE  the .glb to write\n"
"  --decimate N       at most N vertices: the grid is sampled every k-th\n"
"                     column and row, k the smallest step (1 .. %d) that\n"
"                     fits, triangles across the mouth slit still left open\n"
"  --domain NAME      cartesian (the only one: the image-domain warp moves\n"
"                     pixels along the cylinder, not linear in the\n"
"                     weights, so its targets would not blend)\n"
"  -h, --help         this text\n", OM_BASIS_MAX_STEP);
}

/* The model's provenance: its file name and its '#' comment lines. */
static char *
model_provenance(const char *path)
{
	char *text, *out, *line, *save = NULL;
	const char *base = strrchr(path, '/') ? strrchr(path, '/') + 1 : path;
	size_t len, n;

	if (om_file_read(path, SIZE_MAX, &text, &len, &cli_log) < 0)
		return NULL;
	out = malloc(strlen(base) + len + 2);
	if (!out) {
		free(text);
		return NULL;
	}
	n = (size_t)sprintf(out, "%s", base);
	for (line = strtok_r(text, "\n", &save); line && line[0] == '#';
	     line = strtok_r(NULL, "\n", &save)) {
		line += strspn(line, "# ");
		if (*line)
			n += (size_t)sprintf(out + n, "%s%s",
					     n == strlen(base) ? ": " : "; ",
					     line);
	}
	free(text);
	return out;
}


int
cmd_export(int argc, char **argv)
{
	char *scan_path = NULL, *lm_path = NULL, *model_path = NULL;
	char *exr = NULL, *credit = NULL, *provenance = NULL;
	const char *output = NULL, *scan_arg = NULL, *lm_arg = NULL,
		   *model_arg = NULL;
	long budget = 0;
	bool measured = false;
	enum om_domain domain = OM_DOMAIN_CARTESIAN;
	struct om_scan *scan = NULL;
	struct om_landmarks lm;
	struct om_model model;
	struct om_warp_params wp;
	struct om_warp *warp = NULL;
	struct om_gltf_params gp;
	struct om_gltf_info info;
	uint8_t *rgb8 = NULL;
	void *png = NULL;
	size_t exr_len, png_len = 0;
	int step, status = 1;
	const struct opt opts[] = {
		OPT_AVATAR_FILES(&scan_arg, &lm_arg, &model_arg),
		OPT_YES("measured", &measured),
		OPT_OUTPUT(&output),
		OPT_WHOLE("decimate", OPT_LONG, &budget, 1, 1L << 31),
		OPT_FN("domain", opts_domain, &domain, "is not cartesian"),
	};

	if (OPTS_PARSE(argc, argv, opts, usage, &status))
		return status;
	if (optind < argc || !output) {
		if (optind < argc)
			cli_error("unexpected argument '%s'", argv[optind]);
		else
			cli_error("-o AVATAR.glb is required");
		status = 2;
		goto out;
	}
	if (domain != OM_DOMAIN_CARTESIAN) {
		cli_error("--domain image: refused. Morph targets blend "
			  "linearly (base + sum of w_k target_k), but the "
			  "image-domain warp moves pixels along the cylinder "
			  "and changes their range, which is not linear in the "
			  "weights: targets made at intensity 1 would give "
			  "wrong blends and intensities. Use --domain "
			  "cartesian");
		status = 2;
		goto out;
	}
	if (!scan_arg != !lm_arg) {
		cli_error("--scan and --landmarks go together (both omitted: "
			  "the demo avatar)");
		status = 2;
		goto out;
	}
	scan_path = strdup(scan_arg ? scan_arg :
			   cli_data_path("demo/scan.exr"));
	lm_path = strdup(lm_arg ? lm_arg : cli_data_path("demo/landmarks.tsv"));
	model_path = strdup(model_arg ? model_arg :
			    cli_data_path(OM_MODEL_DEFAULT_FILE));
	if (!scan_path || !lm_path || !model_path)
		goto oom;

	if (om_file_read(scan_path, SIZE_MAX, &exr, &exr_len, &cli_log) < 0 ||
	    om_exr_decode(exr, exr_len, scan_path, &scan, &cli_log) < 0 ||
	    om_exr_decode_credit(exr, exr_len, scan_path, &credit,
				 &cli_log) < 0)
		goto out;
	if (om_landmarks_read_file(lm_path, measured ? OM_NEED_ALL :
				   OM_NEED_ENROLLED, &lm, &cli_log) < 0 ||
	    om_model_read_file(model_path, &model, &cli_log) < 0)
		goto out;
	provenance = model_provenance(model_path);

	om_warp_params_default(&wp);
	wp.domain = OM_DOMAIN_CARTESIAN;
	wp.measured = measured;
	if (om_warp_create(scan, &lm, &model, &wp, &warp, &cli_log) < 0 ||
	    om_basis_step_for_budget(warp, (size_t)budget, &step, &cli_log) < 0)
		goto out;

	rgb8 = malloc((size_t)scan->cols * (scan->rows + OM_GLTF_CAVITY_ROWS) * 3);
	if (!rgb8)
		goto oom;
	om_gltf_texture(scan, warp, rgb8);
	if (png_encode_rgb(scan->cols, scan->rows + OM_GLTF_CAVITY_ROWS, rgb8,
			   &png, &png_len) < 0)
		goto out;
	om_gltf_params_default(&gp);
	gp.step = step;
	gp.png = png;
	gp.png_len = png_len;
	gp.credit = credit;
	gp.provenance = provenance;
	if (om_gltf_write_file(output, warp, &gp, &info, &cli_log) < 0)
		goto out;
	printf("%s: %zu vertices, %zu triangles (grid step %d), %zu bytes "
	       "(JSON %zu, binary %zu, texture %zu)\n", output,
	       info.vertex_count, info.triangle_count, step, info.glb_bytes,
	       info.json_bytes, info.bin_bytes, png_len);
	printf("the mouth's interior (teeth, lips' seal): %zu vertices, %zu "
	       "triangles\n", info.mouth_vertex_count, info.mouth_triangle_count);
	printf("moving vertices per target:");
	for (int k = 0; k < OM_EXPR_COUNT; k++)
		printf(" %s %zu", om_expr_name(k), info.moving[k]);
	printf("\n");
	status = 0;
	goto out;
oom:
	cli_error("out of memory");
out:
	om_warp_destroy(warp);
	om_scan_destroy(scan);
	free(scan_path);
	free(lm_path);
	free(model_path);
	free(exr);
	free(credit);
	free(provenance);
	free(rgb8);
	free(png);
	return status;
}
