/*
 * Subset warps (om_warp_params.pixels) and the view mesh
 * (om_basis_view_mesh_create): a subset warp's displacements are the full
 * warp's at the same pixels, bit for bit; bad subsets and om_synth_frame on
 * a subset are refused; the view mesh keeps its budget, is finer on the
 * face than on the back of the head.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/basis.h"
#include "log_capture.h"
#include "test.h"
#include "unit/head_test.h"

#define COLS 160
#define ROWS 128

static struct om_scan *scan;
static struct om_landmarks lm;
static struct om_model model;

static struct om_warp *
make_warp(enum om_domain domain, const uint32_t *pixels, size_t n,
	  const struct om_log *log)
{
	struct om_warp_params params;
	struct om_warp *warp = NULL;

	om_warp_params_default(&params);
	params.domain = domain;
	params.pixels = pixels;
	params.pixel_count = n;
	if (om_warp_create(scan, &lm, &model, &params, &warp, log) < 0)
		return NULL;
	return warp;
}

/* Every third pixel with data, and a few without: the subset's region is
 * the full region's within it, and Psi alpha is the same float for float
 * (the same kernel rows, summed in the same order per vertex). */
static void
subset_equals_full(enum om_domain domain)
{
	const double w[OM_EXPR_COUNT] = { 0.3, 0.1, 0.2, 0.9, 0.0, 0.6 };
	size_t npx = (size_t)COLS * ROWS, n = 0, bad = 0, missing = 0;
	uint32_t *px = malloc(npx * sizeof(*px));
	struct om_warp *full = make_warp(domain, NULL, 0, NULL), *sub;
	struct om_synth *fs = NULL, *ss = NULL;
	const float *fd, *sd, *fx, *sx;

	for (size_t p = 0; p < npx; p += 3)
		px[n++] = (uint32_t)p;
	sub = make_warp(domain, px, n, NULL);
	CHECK(full && sub);
	if (!full || !sub)
		goto out;
	CHECK(om_warp_is_subset(sub) && !om_warp_is_subset(full));
	CHECK_INT_EQ(om_synth_create(full, &fs), 0);
	CHECK_INT_EQ(om_synth_create(sub, &ss), 0);
	CHECK_INT_EQ(om_synth_run(fs, w, NULL), 0);
	CHECK_INT_EQ(om_synth_run(ss, w, NULL), 0);
	fd = om_synth_displacement(fs);
	sd = om_synth_displacement(ss);
	fx = om_synth_displacement_xyz(fs);
	sx = om_synth_displacement_xyz(ss);
	for (size_t v = 0; v < om_warp_region_size(sub); v++) {
		size_t p = om_warp_region(sub)[v];
		long f = om_warp_region_index(full, p);

		if (f < 0 || p % 3) {
			bad++;
			continue;
		}
		bad += memcmp(&fd[3 * f], &sd[3 * v], 3 * sizeof(float)) != 0;
		bad += memcmp(&fx[3 * f], &sx[3 * v], 3 * sizeof(float)) != 0;
	}
	for (size_t v = 0; v < om_warp_region_size(full); v++)
		missing += om_warp_region(full)[v] % 3 == 0 &&
			om_warp_region_index(sub, om_warp_region(full)[v]) < 0;
	CHECK_INT_EQ(bad, 0);
	CHECK_INT_EQ(missing, 0);
	CHECK(om_warp_region_size(sub) > 0);
	CHECK(om_warp_psi_bytes(sub) * 2 < om_warp_psi_bytes(full));
	CHECK_INT_EQ(om_warp_params(sub)->pixel_count, n);
	CHECK(om_warp_params(sub)->pixels == NULL);
out:
	om_synth_destroy(fs);
	om_synth_destroy(ss);
	om_warp_destroy(full);
	om_warp_destroy(sub);
	free(px);
}

static void
subset_image(void)
{
	subset_equals_full(OM_DOMAIN_IMAGE);
}

static void
subset_cartesian(void)
{
	subset_equals_full(OM_DOMAIN_CARTESIAN);
}

static void
bad_subsets_refused(void)
{
	LOG_CAPTURE(log);
	const uint32_t twice[] = { 5, 9, 9 }, beyond[] = { 1, COLS * ROWS };
	struct om_warp *w;

	w = make_warp(OM_DOMAIN_IMAGE, twice, 3, &log);
	CHECK(w == NULL);
	CHECK(strstr(log_cap.last, "subset pixel 2 (9) is not ascending"));
	w = make_warp(OM_DOMAIN_IMAGE, beyond, 2, &log);
	CHECK(w == NULL);
	CHECK(strstr(log_cap.last, "within the 160 x 128 grid"));
}

/* The raster needs every pixel's displacement: a subset cannot draw. */
static void
frame_refuses_subset(void)
{
	const double w[OM_EXPR_COUNT] = { 0, 0, 0, 1, 0, 0 };
	const uint32_t px[] = { 100, 2000, 9000 };
	struct om_warp *sub = make_warp(OM_DOMAIN_IMAGE, px, 3, NULL);
	struct om_synth *s = NULL;
	struct om_scan *out = NULL;

	CHECK(sub != NULL);
	if (!sub)
		return;
	CHECK_INT_EQ(om_synth_create(sub, &s), 0);
	CHECK_INT_EQ(om_scan_dup(scan, &out), 0);
	CHECK_INT_EQ(om_synth_run(s, w, NULL), 0);
	CHECK_INT_EQ(om_synth_frame(s, out, NULL), -EINVAL);
	om_scan_destroy(out);
	om_synth_destroy(s);
	om_warp_destroy(sub);
}

/* An empty subset has no region: the cheap warp a view mesh is built on. */
static void
empty_subset(void)
{
	static const uint32_t none[1];
	struct om_warp *w = make_warp(OM_DOMAIN_IMAGE, none, 0, NULL);

	CHECK(w != NULL);
	if (w)
		CHECK_INT_EQ(om_warp_region_size(w), 0);
	om_warp_destroy(w);
}

static int
cmp_u64(const void *a, const void *b)
{
	uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;

	return x < y ? -1 : x > y;
}

/* Mean column spacing of the mesh's vertices on row r inside [c0, c1]. */
static double
spacing(const struct om_mesh *m, int r, int c0, int c1)
{
	int first = -1, last = -1, n = 0;

	for (size_t v = 0; v < m->vertex_count; v++) {
		int c = (int)(m->pixel[v] % COLS);

		if ((int)(m->pixel[v] / COLS) != r || c < c0 || c > c1)
			continue;
		if (first < 0)
			first = c;
		last = c;
		n++;
	}
	return n > 1 ? (double)(last - first) / (n - 1) : 1e9;
}

static void
view_mesh_budget(void)
{
	LOG_CAPTURE(log);
	static const uint32_t none[1];
	struct om_warp *w = make_warp(OM_DOMAIN_IMAGE, none, 0, NULL);
	struct om_mesh *m = NULL, *fine = NULL;
	double img[OM_POINT_MAX][2];
	int face_r;

	if (!w)
		return;
	om_warp_source_pixels(w, img);
	face_r = (int)lround(img[OM_LM_N][1]);
	CHECK_INT_EQ(om_basis_view_mesh_create(w, 1500, &m, NULL), 0);
	CHECK_INT_EQ(om_basis_view_mesh_create(w, 0, &fine, NULL), 0);
	if (!m || !fine)
		goto out;
	CHECK(m->vertex_count <= 1500 && m->vertex_count > 500);
	CHECK(fine->vertex_count > m->vertex_count);
	/* The face (around the nose's column) is sampled finer than the back
	 * of the head (the first eighth of the columns). Pick a kept row of
	 * each (the back keeps rows of its own, every m-th of the face's). */
	{
		int n0 = (int)img[OM_LM_N][0], rf = -1, rb = -1;

		for (int r = face_r; r < ROWS && (rf < 0 || rb < 0); r++) {
			if (rf < 0 && spacing(m, r, n0 - 10, n0 + 10) < 1e9)
				rf = r;
			if (rb < 0 && spacing(m, r, 0, COLS / 8) < 1e9)
				rb = r;
		}
		CHECK(rf >= 0 && rb >= 0 &&
		      spacing(m, rf, n0 - 10, n0 + 10) <
			      spacing(m, rb, 0, COLS / 8));
	}
	/* Beside the ears (the front view's outline) every 2nd column in
	 * the ears' rows, finer even than the face (column cols / 2). */
	{
		int ec = (int)lround(img[OM_LM_E_R][0]);
		int er = (int)lround(img[OM_LM_E_R][1]);
		int r_ear = -1;

		for (int r = er; r < ROWS && r_ear < 0; r++)
			if (spacing(m, r, ec - 8, ec + 8) < 1e9)
				r_ear = r;
		CHECK(r_ear >= 0 && spacing(m, r_ear, ec - 8, ec + 8) <= 2.0 &&
		      spacing(m, r_ear, ec - 8, ec + 8) <
			      spacing(m, r_ear, COLS / 2 - 4, COLS / 2 + 4));

		/* ... but never coarser than the face's step: the finest mesh
		 * (step 1) keeps every column there too. */
		r_ear = -1;
		for (int r = er; r < ROWS && r_ear < 0; r++)
			if (spacing(fine, r, ec - 8, ec + 8) < 1e9)
				r_ear = r;
		CHECK(r_ear >= 0 && spacing(fine, r_ear, ec - 8, ec + 8) <= 1.0);
	}
	/* Rows of different columns zip without flipping a triangle: every
	 * directed edge at most once (each inner edge once each way). */
	{
		size_t ne = m->triangle_count * 3, dup = 0;
		uint64_t *e = malloc(ne * sizeof(*e));

		for (size_t t = 0; e && t < m->triangle_count; t++)
			for (int k = 0; k < 3; k++)
				e[t * 3 + k] = (uint64_t)m->index[t * 3 + k]
					       << 32 |
					       m->index[t * 3 + (k + 1) % 3];
		if (e)
			qsort(e, ne, sizeof(*e), cmp_u64);
		for (size_t i = 1; e && i < ne; i++)
			dup += e[i] == e[i - 1];
		CHECK(e != NULL);
		CHECK_INT_EQ(dup, 0);
		free(e);
	}
	CHECK_INT_EQ(om_basis_view_mesh_create(w, 10, &fine, &log), -EINVAL);
	CHECK(strstr(log_cap.last, "a budget of 10 vertices is below the "
		     "coarsest view mesh"));
	/* The coarsest count it names is a budget that works: the ears'
	 * finer columns are dropped before the budget is refused. */
	{
		const char *at = strstr(log_cap.last, "view mesh (");
		unsigned long coarsest = at ? strtoul(at + 11, NULL, 10) : 0;
		struct om_mesh *c = NULL;

		CHECK(coarsest > 10);
		CHECK_INT_EQ(om_basis_view_mesh_create(w, coarsest, &c, NULL),
			     0);
		CHECK(c && c->vertex_count == coarsest);
		om_mesh_destroy(c);
	}
out:
	om_mesh_destroy(m);
	om_mesh_destroy(fine);
	om_warp_destroy(w);
}

static void
tests(void)
{
	RUN(subset_image);
	RUN(subset_cartesian);
	RUN(bad_subsets_refused);
	RUN(frame_refuses_subset);
	RUN(empty_subset);
	RUN(view_mesh_budget);
}

int
main(void)
{
	return head_fixture_main(COLS, ROWS, &scan, &lm, &model, tests);
}
