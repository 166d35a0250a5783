/*
 * Test helper for the integration suite, linked with core only (never with
 * server code), so that it is an independent reference:
 *   omote_fixture head DIR COLS ROWS   writes the synthetic head of
 *       tests/unit/head_fixture.h as DIR/{scan.exr,landmarks.tsv,model.tsv}
 *   omote_fixture synth DIR DOMAIN W1..W6 OUT VIEW   synthesises those
 *       weights with core and writes OUT.range (float32 cols x rows, mm),
 *       OUT.rgb (float32 x 3, linear) and OUT.mesh (float32 x 3 per vertex
 *       of the view mesh of at most VIEW vertices, 3-D displacement in mm,
 *       in om_mesh vertex order). As the server does, the frame comes from
 *       a full warp with half-precision Psi when the CPU has F16C; the mesh
 *       from a full float warp at the view mesh's pixels (the server uses
 *       a subset warp there: the two agree exactly).
 */
#include "config.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/basis.h"
#include "core/exr.h"
#include "core/file.h"
#include "core/folds.h"
#include "core/landmarks.h"
#include "core/mesh.h"
#include "core/model.h"
#include "core/warp.h"
#include "log_stderr.h"
#include "unit/head_fixture.h"

LOG_STDERR(logger, "omote_fixture");

static int
write_raw(const char *prefix, const char *ext, const float *v, size_t n)
{
	char path[4096];

	snprintf(path, sizeof(path), "%s.%s", prefix, ext);
	return om_file_write(path, v, n * sizeof(float), &logger) < 0;
}

static int
head(const char *dir, int cols, int rows)
{
	struct om_scan *scan = head_scan(cols, rows);
	struct om_landmarks lm;
	struct om_model model;
	char path[4096];

	if (!scan)
		return 1;
	head_landmarks(scan, &lm, false);
	head_model(scan, &model);
	snprintf(path, sizeof(path), "%s/scan.exr", dir);
	if (om_exr_write_file(path, scan, "synthetic test head", &logger) < 0)
		return 1;
	snprintf(path, sizeof(path), "%s/landmarks.tsv", dir);
	if (om_landmarks_write_file(path, &lm, "synthetic test head",
				    &logger) < 0)
		return 1;
	snprintf(path, sizeof(path), "%s/model.tsv", dir);
	if (om_model_write_file(path, &model, "synthetic test model",
				&logger) < 0)
		return 1;
	om_scan_destroy(scan);
	return 0;
}

static int
synth(const char *dir, const char *domain, char **wv, const char *out,
      size_t view)
{
	struct om_scan *scan = NULL, *frame = NULL;
	struct om_landmarks lm;
	struct om_model model;
	struct om_warp_params params;
	struct om_warp *warp = NULL, *half = NULL;
	struct om_synth *sy = NULL, *hy = NULL;
	struct om_folds_params fp;
	struct om_folds *folds = NULL;
	struct om_mesh *mesh = NULL;
	double w[OM_EXPR_COUNT];
	char path[4096];
	float *md;
	int rc = 1;

	for (int k = 0; k < OM_EXPR_COUNT; k++)
		w[k] = strtod(wv[k], NULL);
	snprintf(path, sizeof(path), "%s/scan.exr", dir);
	if (om_exr_read_file(path, &scan, &logger) < 0)
		return 1;
	snprintf(path, sizeof(path), "%s/landmarks.tsv", dir);
	if (om_landmarks_read_file(path, OM_NEED_ENROLLED, &lm, &logger) < 0)
		goto out;
	snprintf(path, sizeof(path), "%s/model.tsv", dir);
	if (om_model_read_file(path, &model, &logger) < 0)
		goto out;
	om_warp_params_default(&params);
	if (om_domain_parse(domain, &params.domain) < 0 ||
	    om_warp_create(scan, &lm, &model, &params, &warp, &logger) < 0 ||
	    om_synth_create(warp, &sy) < 0 ||
	    om_basis_view_mesh_create(warp, view, &mesh, &logger) < 0 ||
	    om_synth_run(sy, w, &logger) < 0)
		goto out;
	params.half = true;
	params.coarse = true;	/* as srv_engine_full_build */
	if (om_warp_create(scan, &lm, &model, &params, &half, NULL) < 0) {
		params.half = false;	/* no F16C: the server uses float */
		if (om_warp_create(scan, &lm, &model, &params, &half,
				   &logger) < 0)
			goto out;
	}
	om_folds_params_default(&fp);	/* the server's default: folds on */
	if (om_synth_create(half, &hy) < 0 ||
	    om_folds_create(half, &fp, &folds, &logger) < 0 ||
	    om_synth_run(hy, w, &logger) < 0 ||
	    om_scan_dup(scan, &frame) < 0 ||
	    om_folds_apply(folds, hy, frame, NULL) < 0)
		goto out;
	md = calloc(mesh->vertex_count * 3 + 1, sizeof(float));
	if (!md)
		goto out;
	{
		const float *d = om_synth_displacement_xyz(sy);
		const uint32_t *reg = om_warp_region(warp);
		size_t n = om_warp_region_size(warp), j = 0;

		for (size_t i = 0; i < n; i++) {
			while (j < mesh->vertex_count && mesh->pixel[j] < reg[i])
				j++;
			if (j < mesh->vertex_count && mesh->pixel[j] == reg[i])
				memcpy(&md[3 * j], &d[3 * i], 3 * sizeof(float));
		}
	}
	rc = write_raw(out, "range", frame->range,
		       (size_t)frame->cols * (size_t)frame->rows) ||
		write_raw(out, "rgb", frame->rgb,
			  (size_t)frame->cols * (size_t)frame->rows * 3) ||
		write_raw(out, "mesh", md, mesh->vertex_count * 3);
	free(md);
out:
	om_mesh_destroy(mesh);
	om_synth_destroy(sy);
	om_synth_destroy(hy);
	om_folds_destroy(folds);
	om_warp_destroy(warp);
	om_warp_destroy(half);
	om_scan_destroy(frame);
	om_scan_destroy(scan);
	return rc;
}

int
main(int argc, char **argv)
{
	if (argc == 5 && !strcmp(argv[1], "head"))
		return head(argv[2], atoi(argv[3]), atoi(argv[4]));
	if (argc == 12 && !strcmp(argv[1], "synth"))
		return synth(argv[2], argv[3], &argv[4], argv[10],
			     strtoul(argv[11], NULL, 10));
	fprintf(stderr, "usage: omote_fixture head DIR COLS ROWS\n"
		"       omote_fixture synth DIR DOMAIN W1 .. W6 OUT VIEW\n");
	return 2;
}
