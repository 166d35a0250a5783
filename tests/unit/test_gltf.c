/*
 * core/basis + core/gltf: the subsampled grid mesh keeps the mouth open,
 * the .glb holds what gltf.h promises (read back with an independent
 * reader), and in the cartesian domain base + sum_k w_k target_k equals the
 * synthesised displacement for random blends.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>

#include "core/basis.h"
#include "core/color.h"
#include "core/gltf.h"
#include "log_capture.h"
#include "test.h"
#include "unit/glb_read.h"
#include "unit/head_test.h"

#define COLS 192
#define ROWS 160

static struct om_scan *scan;
static struct om_landmarks lm;
static struct om_model model;
static struct om_warp *cart;	/* cartesian warp shared by the tests */

static struct om_warp *
make_warp(enum om_domain domain)
{
	struct om_warp_params params;
	struct om_warp *warp = NULL;

	om_warp_params_default(&params);
	params.domain = domain;
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &params, &warp, NULL), 0);
	return warp;
}

/* Encodes with `params` and opens the result; 0 or -1. */
static int
encode(struct om_warp *warp, const struct om_gltf_params *params, void **buf,
       struct glb_file *glb, struct om_gltf_info *info)
{
	size_t len = 0;

	CHECK_INT_EQ(om_gltf_encode(warp, params, buf, &len, info, NULL), 0);
	if (!*buf)
		return -1;
	CHECK_INT_EQ(info->glb_bytes, len);
	CHECK_INT_EQ(glb_open(*buf, len, glb), 0);
	return glb->json ? 0 : -1;
}

static long
attr(json_t *obj, const char *name)
{
	json_t *v = json_object_get(obj, name);

	return v ? (long)json_integer_value(v) : -1;
}

/* No triangle edge of the mesh crosses the fixture's slit: the horizontal
 * segment at row r_u + 0.5 between the mouth corners. */
static size_t
slit_crossings(const struct om_mesh *mesh)
{
	double cr[2], cl[2];
	int r_u = (int)floor(om_scan_row(scan, HEAD_MOUTH_Y));
	size_t bad = 0;

	head_pixel(scan, OM_LM_MOUTH_CORNER_R, cr);
	head_pixel(scan, OM_LM_MOUTH_CORNER_L, cl);
	for (size_t t = 0; t < mesh->triangle_count; t++)
		for (int k = 0; k < 3; k++) {
			uint32_t p = mesh->pixel[mesh->index[t * 3 + k]];
			uint32_t q = mesh->pixel[mesh->index[t * 3 + (k + 1) % 3]];
			double pc = p % COLS, pr = p / COLS, qc = q % COLS;
			double qr = q / COLS, y = r_u + 0.5, x;

			if ((pr - y) * (qr - y) >= 0 || fabs(pc - qc) > COLS / 2)
				continue;	/* not across row y, or at the back */
			x = pc + (qc - pc) * (y - pr) / (qr - pr);
			bad += x > cr[0] + 1e-9 && x < cl[0] - 1e-9;
		}
	return bad;
}

static void
coarse_meshes_keep_the_mouth_open(void)
{
	size_t full = 0;
	int r_u = (int)floor(om_scan_row(scan, HEAD_MOUTH_Y));

	for (int step = 1; step <= 4; step++) {
		struct om_mesh *mesh = NULL;
		size_t unused = 0;
		uint8_t *seen;

		CHECK_INT_EQ(om_basis_mesh_create(cart, step, &mesh, NULL), 0);
		if (!mesh)
			return;
		CHECK_INT_EQ(slit_crossings(mesh), 0);
		/* both lips keep their full-grid rows at the slit */
		for (int r = r_u; r <= r_u + 1; r++)
			CHECK(om_mesh_vertex_of_pixel(mesh, (size_t)r * COLS +
						      COLS / 2) >= 0);
		seen = calloc(mesh->vertex_count + 1, 1);
		for (size_t i = 0; i < mesh->triangle_count * 3; i++)
			seen[mesh->index[i]] = 1;
		for (size_t v = 0; v < mesh->vertex_count; v++) {
			uint32_t px = mesh->pixel[v];

			unused += !seen[v];
			unused += px % COLS % step != 0;
			unused += mesh->vertex_of[px] != (int32_t)v;
		}
		CHECK_INT_EQ(unused, 0);
		if (step == 1)
			full = mesh->vertex_count;
		else	/* about 1 / step^2 of the vertices */
			CHECK_NEAR((double)mesh->vertex_count * step * step / full,
				   1.0, 0.1);
		CHECK(mesh->triangle_count > mesh->vertex_count);
		free(seen);
		om_mesh_destroy(mesh);
	}
}

static void
budget_picks_the_finest_step(void)
{
	struct om_mesh *m2;
	int step = 0;
	LOG_CAPTURE(log);

	CHECK_INT_EQ(om_basis_mesh_create(cart, 2, &m2, NULL), 0);
	CHECK_INT_EQ(om_basis_step_for_budget(cart, m2->vertex_count, &step,
					      NULL), 0);
	CHECK_INT_EQ(step, 2);
	CHECK_INT_EQ(om_basis_step_for_budget(cart, m2->vertex_count - 1,
					      &step, NULL), 0);
	CHECK_INT_EQ(step, 3);
	CHECK_INT_EQ(om_basis_step_for_budget(cart, 0, &step, NULL), 0);
	CHECK_INT_EQ(step, 1);
	step = -7;
	CHECK_INT_EQ(om_basis_step_for_budget(cart, 10, &step, &log), -EINVAL);
	CHECK_INT_EQ(step, -7);
	CHECK_STR_CONTAINS(log_cap.last, "budget of 10 vertices is below");
	om_mesh_destroy(m2);
}

static void
bad_steps_are_refused(void)
{
	struct om_gltf_params params;
	struct om_mesh *mesh = NULL;
	void *buf = NULL;
	size_t len = 0;
	LOG_CAPTURE(log);

	CHECK_INT_EQ(om_basis_mesh_create(cart, 0, &mesh, &log), -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "grid step 0 outside 1 .. 8");
	om_gltf_params_default(&params);
	params.step = 9;
	CHECK_INT_EQ(om_gltf_encode(cart, &params, &buf, &len, NULL, &log),
		     -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "grid step 9 outside");
	CHECK(buf == NULL && len == 0 && mesh == NULL);
}

static void
image_domain_is_refused(void)
{
	struct om_warp *warp = make_warp(OM_DOMAIN_IMAGE);
	struct om_gltf_params params;
	struct om_mesh *mesh;
	void *buf = NULL;
	size_t len = 0;
	float one[3 * OM_EXPR_COUNT];
	LOG_CAPTURE(log);

	if (!warp)
		return;
	om_gltf_params_default(&params);
	CHECK_INT_EQ(om_gltf_encode(warp, &params, &buf, &len, NULL, &log),
		     -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "morph targets need the cartesian");
	CHECK_STR_CONTAINS(log_cap.last, "image-domain warp is not linear");
	CHECK(buf == NULL);
	CHECK_INT_EQ(om_basis_mesh_create(warp, 1, &mesh, NULL), 0);
	CHECK_INT_EQ(om_basis_fields(warp, mesh, one, &log), -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "image domain is not linear");
	om_mesh_destroy(mesh);
	om_warp_destroy(warp);
}

/* The file's layout as gltf.h states it. */
static void
file_holds_the_avatar(void)
{
	struct om_gltf_params params;
	struct om_gltf_info info;
	struct om_mesh *mesh;
	struct glb_file glb;
	void *buf = NULL;
	json_t *msh, *prim, *attrs, *targets, *names, *asset;
	double *pos, *nrm, *uv, *idx;
	size_t n, k, ni, bad = 0;
	uint8_t png[40] = { 0x89, 'P', 'N', 'G' };	/* bytes, not checked */

	om_gltf_params_default(&params);
	params.png = png;
	params.png_len = sizeof(png);
	params.credit = "A test head by code";
	params.provenance = "synthetic model, seed 1";
	if (encode(cart, &params, &buf, &glb, &info) < 0)
		return;
	CHECK_INT_EQ(om_basis_mesh_create(cart, 1, &mesh, NULL), 0);
	msh = glb_get(&glb, "meshes", 0);
	prim = json_array_get(json_object_get(msh, "primitives"), 0);
	attrs = json_object_get(prim, "attributes");
	targets = json_object_get(prim, "targets");
	names = json_object_get(json_object_get(msh, "extras"), "targetNames");
	asset = json_object_get(glb.json, "asset");
	CHECK_INT_EQ(json_array_size(targets), OM_EXPR_COUNT);
	CHECK_INT_EQ(json_array_size(names), OM_EXPR_COUNT);
	CHECK_INT_EQ(json_array_size(json_object_get(msh, "weights")),
		     OM_EXPR_COUNT);
	for (int e = 0; e < OM_EXPR_COUNT; e++) {
		CHECK(!strcmp(json_string_value(json_array_get(names, e)) ?: "",
			      om_expr_name(e)));
		CHECK(json_real_value(json_array_get(
			      json_object_get(msh, "weights"), e)) == 0.0);
	}
	CHECK(!strcmp(json_string_value(json_object_get(asset, "version")) ?: "",
		      "2.0"));
	CHECK(!strcmp(json_string_value(json_object_get(asset, "copyright")) ?: "",
		      params.credit));
	CHECK(!strcmp(json_string_value(json_object_get(
			      json_object_get(asset, "extras"), "model")) ?: "",
		      params.provenance));

	pos = glb_accessor(&glb, attr(attrs, "POSITION"), &n, &k);
	nrm = glb_accessor(&glb, attr(attrs, "NORMAL"), &ni, &k);
	uv = glb_accessor(&glb, attr(attrs, "TEXCOORD_0"), &ni, &k);
	idx = glb_accessor(&glb, attr(prim, "indices"), &ni, &k);
	CHECK(pos && nrm && uv && idx);
	if (!pos || !nrm || !uv || !idx)
		goto out;
	CHECK_INT_EQ(n, info.vertex_count);
	CHECK(n >= mesh->vertex_count && n < mesh->vertex_count * 11 / 10);
	CHECK(ni > mesh->triangle_count * 3);	/* + the cavity's */
	CHECK_INT_EQ(info.triangle_count, ni / 3);
	/* metres, the mesh's vertices first, in order */
	for (size_t v = 0; v < mesh->vertex_count; v++)
		for (int j = 0; j < 3; j++)
			bad += fabs(pos[v * 3 + j] -
				    mesh->position[v * 3 + j] / 1000.0) > 1e-8;
	for (size_t v = 0; v < n; v++) {
		double l = hypot(hypot(nrm[v * 3], nrm[v * 3 + 1]), nrm[v * 3 + 2]);

		bad += fabs(l - 1) > 1e-5;
	}
	/* every triangle's texture span is local: the seam is split */
	for (size_t t = 0; t < ni / 3; t++) {
		double lo = 9, hi = -9;

		for (int j = 0; j < 3; j++) {
			size_t v = (size_t)idx[t * 3 + j];

			bad += v >= n;
			if (v >= n)
				continue;
			lo = fmin(lo, uv[v * 2]);
			hi = fmax(hi, uv[v * 2]);
		}
		bad += hi - lo > 0.1;
	}
	CHECK_INT_EQ(bad, 0);
	CHECK(n > mesh->vertex_count);	/* the fixture's head closes at the back */
	/* the texture is the caller's bytes */
	{
		json_t *img = glb_get(&glb, "images", 0);
		size_t bytes = 0;
		const uint8_t *p = glb_view(&glb, attr(img, "bufferView"), &bytes);

		CHECK(p && bytes == sizeof(png) && !memcmp(p, png, bytes));
		CHECK(!strcmp(json_string_value(json_object_get(img, "mimeType")) ?: "",
			      "image/png"));
	}
	/* the mouth cavity: vertices sampling the texture's rows below the scan's, 10 mm
	 * inside the skin, around the mouth, not moving */
	{
		size_t ncav = 0, badc = 0, m;
		double vmin = (double)ROWS / (ROWS + OM_GLTF_CAVITY_ROWS), cr[2];
		double *dp = glb_accessor(&glb, attr(json_array_get(targets,
					OM_EXPR_SURPRISE), "POSITION"), &m, &k);

		head_pixel(scan, OM_LM_MOUTH_CORNER_R, cr);
		for (size_t v = 0; dp && v < n; v++) {
			double x[3], c, r, rho, skin;

			if (uv[v * 2 + 1] <= vmin) {
				badc += v >= mesh->vertex_count &&
					uv[v * 2] < 1.0;	/* not a seam copy */
				continue;
			}
			ncav++;
			for (int j = 0; j < 3; j++)
				x[j] = pos[v * 3 + j] * 1000.0;
			om_scan_cylinder(scan, x, &c, &r, &rho);
			/* (its rows follow the slit: the skin between rows) */
			badc += om_scan_range_at(scan, c, r, &skin) != 0 ||
				fabs(skin - rho - 10.0) > 0.01;
			badc += fabs(r - cr[1]) > 30.0 / scan->pitch;
			badc += dp[v * 3] != 0 || dp[v * 3 + 1] != 0 ||
				dp[v * 3 + 2] != 0;
		}
		CHECK(dp != NULL);
		CHECK(ncav > 50);
		CHECK_INT_EQ(badc, 0);
		free(dp);
	}
	/* NORMAL targets: neutral + delta is the normal of the expression's
	 * surface, unit length, facing out */
	{
		json_t *tg = json_object_get(json_array_get(targets,
					OM_EXPR_SURPRISE), "NORMAL");
		double *dn = glb_accessor(&glb, (long)json_integer_value(tg), &ni, &k);
		size_t turned = 0, badn = 0;

		CHECK(dn && ni == n);
		for (size_t v = 0; dn && v < n; v++) {
			double m[3], l;

			for (int j = 0; j < 3; j++)
				m[j] = nrm[v * 3 + j] + dn[v * 3 + j];
			l = sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
			badn += fabs(l - 1) > 1e-4;
			turned += fabs(dn[v * 3]) + fabs(dn[v * 3 + 1]) +
				  fabs(dn[v * 3 + 2]) > 0.05;
		}
		CHECK_INT_EQ(badn, 0);
		CHECK(turned > 50);	/* the opened mouth's lips and chin */
		free(dn);
	}
	/* vertices outside the warp's region do not move (on this small
	 * head nearly every vertex is in it) */
	CHECK(info.moving[OM_EXPR_HAPPINESS] > 100);
	CHECK(info.moving[OM_EXPR_HAPPINESS] <=
	      om_warp_region_size(cart) + (n - mesh->vertex_count));
out:
	free(pos);
	free(nrm);
	free(uv);
	free(idx);
	om_mesh_destroy(mesh);
	glb_close(&glb);
	free(buf);
}

/*
 * Random blends: base + sum_k w_k target_k from the file against
 * om_synth_run for the same weights (0 outside the warp's region), and
 * against the direct evaluation of eq. 4 at every pixel. Both sides are
 * float32 sums of Psi alpha; the file adds the rounding of metres to
 * float32 (4e-6 mm on a 100 mm head). Measured: 1.5e-5 mm.
 */
#define BLEND_TOL_MM 1e-4

/* Largest blend error of the file of `warp` at grid step `step`; against
 * the direct evaluation too, in the region, when `direct_tol` > 0. *sparse
 * counts the targets stored sparse. */
static double
blend_error(struct om_warp *warp, int step, double direct_tol, int *sparse)
{
	struct om_gltf_params params;
	struct om_gltf_info info;
	struct om_synth *synth;
	struct glb_file glb;
	void *buf = NULL;
	json_t *prim, *targets;
	double *base, *t[OM_EXPR_COUNT] = { 0 }, worst = 0, worst_direct = 0;
	double outside = 0;
	float *direct = malloc((size_t)COLS * ROWS * 3 * sizeof(float));
	size_t n, k;
	struct om_mesh *mesh;

	om_gltf_params_default(&params);
	params.step = step;
	*sparse = 0;
	if (encode(warp, &params, &buf, &glb, &info) < 0)
		return INFINITY;
	CHECK_INT_EQ(om_basis_mesh_create(warp, step, &mesh, NULL), 0);
	CHECK_INT_EQ(om_synth_create(warp, &synth), 0);
	prim = json_array_get(json_object_get(glb_get(&glb, "meshes", 0),
					      "primitives"), 0);
	targets = json_object_get(prim, "targets");
	base = glb_accessor(&glb, attr(json_object_get(prim, "attributes"),
				       "POSITION"), &n, &k);
	for (int e = 0; e < OM_EXPR_COUNT; e++) {
		size_t m;
		long a = attr(json_array_get(targets, e), "POSITION");

		t[e] = glb_accessor(&glb, a, &m, &k);
		CHECK(t[e] && m == n);
		*sparse += json_object_get(glb_get(&glb, "accessors", (size_t)a),
					   "sparse") != NULL;
	}
	srand(10);
	for (int trial = 0; trial < 3 && base && t[5] && direct; trial++) {
		double w[OM_EXPR_COUNT];
		const float *d;

		for (int e = 0; e < OM_EXPR_COUNT; e++)
			w[e] = trial == 0 ? (e == OM_EXPR_SURPRISE) :
					    1.5 * rand() / RAND_MAX;
		CHECK_INT_EQ(om_synth_run(synth, w, NULL), 0);
		d = om_synth_displacement_xyz(synth);
		if (direct_tol > 0)
			CHECK_INT_EQ(om_synth_direct(synth, w, direct, NULL), 0);
		for (size_t v = 0; v < mesh->vertex_count; v++) {
			uint32_t px = mesh->pixel[v];
			long r = om_warp_region_index(warp, px);

			for (int j = 0; j < 3; j++) {
				double b = base[v * 3 + j], p = mesh->position[v * 3 + j];

				for (int e = 0; e < OM_EXPR_COUNT; e++)
					b += w[e] * t[e][v * 3 + j];
				b *= 1000.0;
				worst = fmax(worst, fabs(b - p - (r < 0 ? 0 : d[r * 3 + j])));
				/* outside the region the warp's bound holds */
				if (direct_tol <= 0)
					continue;
				if (r >= 0)
					worst_direct = fmax(worst_direct,
							    fabs(b - p - direct[px * 3 + j]));
				else
					outside = fmax(outside, fabs(direct[px * 3 + j]));
			}
		}
	}
	printf("# step %d: max |file blend - om_synth_run| = %.3g mm, "
	       "- direct eq. 4 = %.3g mm; outside the region eq. 4 moves "
	       "%.3g mm\n", step, worst, worst_direct, outside);
	if (direct_tol > 0)
		CHECK(worst_direct <= direct_tol);
	CHECK(outside <= om_warp_params(warp)->threshold_mm);
	for (int e = 0; e < OM_EXPR_COUNT; e++)
		free(t[e]);
	free(base);
	free(direct);
	om_synth_destroy(synth);
	om_mesh_destroy(mesh);
	glb_close(&glb);
	free(buf);
	return worst;
}

static void
blends_equal_synthesis(void)
{
	struct om_warp_params params;
	struct om_warp *tight = NULL;
	int sparse;

	CHECK(blend_error(cart, 1, BLEND_TOL_MM, &sparse) <= BLEND_TOL_MM);
	CHECK_INT_EQ(sparse, 0);	/* nearly every vertex moves a little */
	CHECK(blend_error(cart, 3, 0, &sparse) <= BLEND_TOL_MM);
	/* a coarser region: fewer vertices move, the targets go sparse */
	om_warp_params_default(&params);
	params.domain = OM_DOMAIN_CARTESIAN;
	params.threshold_mm = 0.5;
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &params, &tight, NULL), 0);
	if (!tight)
		return;
	CHECK(blend_error(tight, 1, 0, &sparse) <= BLEND_TOL_MM);
	CHECK_INT_EQ(sparse, OM_EXPR_COUNT);
	om_warp_destroy(tight);
}

/* The region form: region order, and the mesh form is it scattered. */
static void
region_fields_are_the_mesh_fields(void)
{
	size_t nr = om_warp_region_size(cart), bad = 0;
	const uint32_t *region = om_warp_region(cart);
	struct om_mesh *mesh;
	float *fr = malloc(nr * 3 * OM_EXPR_COUNT * sizeof(*fr)), *fm;

	CHECK_INT_EQ(om_mesh_create(cart, &mesh, NULL), 0);
	fm = malloc(mesh->vertex_count * 3 * OM_EXPR_COUNT * sizeof(*fm));
	CHECK_INT_EQ(om_basis_fields(cart, NULL, fr, NULL), 0);
	CHECK_INT_EQ(om_basis_fields(cart, mesh, fm, NULL), 0);
	for (int k = 0; k < OM_EXPR_COUNT; k++)
		for (size_t r = 0; r < nr; r++) {
			long v = om_mesh_vertex_of_pixel(mesh, region[r]);

			for (int j = 0; j < 3; j++)
				bad += v < 0 ||
				       fr[(k * nr + r) * 3 + j] !=
					       fm[(k * mesh->vertex_count + v) * 3 + j];
		}
	CHECK_INT_EQ(bad, 0);
	{	/* surprise drops the jaw by some 8 mm in the fixture */
		float lo = 0;

		for (size_t r = 0; r < nr; r++)
			lo = fminf(lo, fr[(OM_EXPR_SURPRISE * nr + r) * 3 + 1]);
		CHECK(lo < -4.0f);
	}
	free(fr);
	free(fm);
	om_mesh_destroy(mesh);
}

/*
 * The cavity's sheet is split on the neutral slit as the frame output's
 * cavity (core/warp/raster_holes.c): above it, where a raised upper lip
 * opens a gap (disgust), its vertices sample om_gltf_texture's lip rows:
 * om_warp_lip_rgb's colour (mostly the lip's red: over 0.2 linear, twice
 * green; skin at the corners, as FRAME), not dark, its v blending them as
 * om_warp_lip_shade says; below it the dark rows.
 */
static void
cavity_sheet_splits_at_the_slit(void)
{
	struct om_gltf_params params;
	struct om_gltf_info info;
	struct glb_file glb;
	void *buf = NULL;
	uint8_t png[40] = { 0x89, 'P', 'N', 'G' };	/* bytes, not checked */
	uint8_t *tex = malloc((size_t)COLS * (ROWS + OM_GLTF_CAVITY_ROWS) * 3);
	double *pos, *uv, vmin = (double)ROWS / (ROWS + OM_GLTF_CAVITY_ROWS);
	size_t n, k, up = 0, down = 0, bad_up = 0, bad_down = 0, bad_shade = 0;
	size_t red = 0;
	json_t *attrs;

	om_gltf_params_default(&params);
	params.png = png;
	params.png_len = sizeof(png);
	CHECK(tex != NULL);
	if (!tex || encode(cart, &params, &buf, &glb, &info) < 0) {
		free(tex);
		return;
	}
	om_gltf_texture(scan, cart, tex);
	attrs = json_object_get(json_array_get(json_object_get(
			glb_get(&glb, "meshes", 0), "primitives"), 0), "attributes");
	pos = glb_accessor(&glb, attr(attrs, "POSITION"), &n, &k);
	uv = glb_accessor(&glb, attr(attrs, "TEXCOORD_0"), &n, &k);
	CHECK(pos && uv);
	for (size_t v = 0; pos && uv && v < n; v++) {
		double x[3], c, r, rho, s, t, f;
		const uint8_t *px;
		float lip[3];
		long row;

		if (uv[v * 2 + 1] <= vmin || uv[v * 2] >= 1.0)
			continue;	/* not the cavity's */
		for (int j = 0; j < 3; j++)
			x[j] = pos[v * 3 + j] * 1000.0;
		om_scan_cylinder(scan, x, &c, &r, &rho);
		s = om_warp_slit_row(cart, c);
		/* the texel (nearest) at the vertex's uv; v of the lip rows:
		 * t = 0 on the slit's, 1 the unshaded */
		row = (long)floor(uv[v * 2 + 1] * (ROWS + OM_GLTF_CAVITY_ROWS));
		row = row > ROWS + OM_GLTF_CAVITY_ROWS - 1 ?
			      ROWS + OM_GLTF_CAVITY_ROWS - 1 : row;
		px = tex + ((size_t)row * COLS + (size_t)floor(uv[v * 2] * COLS)) * 3;
		t = uv[v * 2 + 1] * (ROWS + OM_GLTF_CAVITY_ROWS) - ROWS - 2.5;
		if (r < s - 0.01) {
			up++;
			f = om_warp_lip_shade(cart, c, r);
			/* FRAME's colour: the lip's at the column, shaded
			 * in the slit's row; not the cavity's dark */
			bad_up += row < ROWS + 2 || px[0] <= 60 ||
				  !om_warp_lip_rgb(cart, floor(uv[v * 2] * COLS), lip);
			for (int d = 0; d < 3; d++)
				bad_up += abs(px[d] - om_srgb8(lip[d] * (row == ROWS + 2 ?
						1.0f - (float)OM_WARP_LIP_SHADE : 1.0f))) > 1;
			red += px[0] > om_srgb8(0.2f) && px[0] > 2 * px[1];
			bad_shade += fabs(1.0 - OM_WARP_LIP_SHADE +
					  OM_WARP_LIP_SHADE * t - f) > 1e-3;
		} else if (r > s + 0.01) {
			down++;
			bad_down += row >= ROWS + 2 || px[0] > 60 || px[1] > 30;
		}
	}
	CHECK(up > 20);
	CHECK(red > up / 2);	/* the lip's red (the corners: skin) */
	CHECK(down > 20);
	CHECK_INT_EQ(bad_up, 0);
	CHECK_INT_EQ(bad_shade, 0);
	CHECK_INT_EQ(bad_down, 0);
	printf("# cavity sheet: %zu vertices above the slit (lip colour, %zu "
	       "red), %zu below (dark)\n", up, red, down);
	free(pos);
	free(uv);
	glb_close(&glb);
	free(buf);
	free(tex);
}

static void
texture_is_srgb(void)
{
	struct om_scan *s;
	uint8_t rgb[6 * (1 + OM_GLTF_CAVITY_ROWS)];

	CHECK_INT_EQ(om_scan_create(2, 1, &s), 0);
	s->rgb[0] = 0.0f;
	s->rgb[1] = 1.0f;
	s->rgb[2] = 0.5f;	/* sRGB 0.7354 */
	s->rgb[3] = 0.002f;	/* the linear toe: 12.92 x */
	s->rgb[4] = -1.0f;
	s->rgb[5] = 7.0f;
	om_gltf_texture(s, NULL, rgb);
	CHECK_INT_EQ(rgb[0], 0);
	CHECK_INT_EQ(rgb[1], 255);
	CHECK_INT_EQ(rgb[2], 188);
	CHECK_INT_EQ(rgb[3], 7);
	CHECK_INT_EQ(rgb[4], 0);
	CHECK_INT_EQ(rgb[5], 255);
	for (int i = 6; i < 6 * (1 + OM_GLTF_CAVITY_ROWS); i += 3)
		CHECK(rgb[i] < 60 && rgb[i + 1] < 30 && rgb[i + 2] < 30);
	om_scan_destroy(s);
}

static void
cartesian_warp_is_made(void)
{
	cart = make_warp(OM_DOMAIN_CARTESIAN);
}

static void
tests(void)
{
	RUN(cartesian_warp_is_made);
	if (!cart)
		return;
	RUN(coarse_meshes_keep_the_mouth_open);
	RUN(budget_picks_the_finest_step);
	RUN(bad_steps_are_refused);
	RUN(image_domain_is_refused);
	RUN(file_holds_the_avatar);
	RUN(blends_equal_synthesis);
	RUN(region_fields_are_the_mesh_fields);
	RUN(cavity_sheet_splits_at_the_slit);
	RUN(texture_is_srgb);
	om_warp_destroy(cart);
}

int
main(void)
{
	return head_fixture_main(COLS, ROWS, &scan, &lm, &model, tests);
}
