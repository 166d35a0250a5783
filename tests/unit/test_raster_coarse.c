/*
 * The coarse lattice (om_warp_params.coarse, core/warp.c) against the exact
 * displacement: Psi holds a fraction of the region, lattice nodes are
 * exact bit for bit, every vertex is within the stated bound for blends
 * that open the mouth, both kernels agree, and the frames drawn from the
 * two differ by less than the frame's range quantum nearly everywhere. On
 * the synthetic head in both domains and on the demo avatar.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/exr.h"
#include "core/warp.h"
#include "test.h"
#include "unit/head_fixture.h"

/* The measured error (BENCHMARKS.md) with a margin: the bound's linear part
 * is OM_WARP_COARSE_TOL_MM, the image domain adds a remainder. */
#define COARSE_MAX_MM 0.03

static const double blends[][OM_EXPR_COUNT] = {
	{ 0, 0, 0, 0, 0, 1.0 },		/* surprise: mouth open 8 mm */
	{ 0.5, 0.25, 0.75, 1.0, 0.3, 1.25 },
	{ 0, 0, 0, 1.5, 0, 0 },
	{ -0.5, 0.5, 0, 1, 0, 2 },
};
#define NBLENDS (sizeof(blends) / sizeof(blends[0]))

/* Largest |coarse - exact| per region vertex (3-D, domain mm) over the
 * blends, in *mm, and in pixels of the column and row part in *px; nodes
 * that differ at all are counted in *node_diff. */
static void
compare(const struct om_scan *scan, const struct om_landmarks *lm,
	const struct om_model *model, struct om_warp_params params,
	double *mm, double *px, size_t *node_diff, size_t *frame_bad,
	size_t *simd_bad, double *bytes_ratio)
{
	struct om_warp *we = NULL, *wc = NULL;
	struct om_synth *se = NULL, *sc = NULL;
	struct om_scan *fe = NULL, *fc = NULL;
	size_t npx = (size_t)scan->cols * scan->rows;
	double s_c, s_r;

	*mm = *px = 0;
	*node_diff = *frame_bad = *simd_bad = 0;
	params.coarse = false;
	CHECK_INT_EQ(om_warp_create(scan, lm, model, &params, &we, NULL), 0);
	params.coarse = true;
	CHECK_INT_EQ(om_warp_create(scan, lm, model, &params, &wc, NULL), 0);
	if (!we || !wc)
		goto out;
	CHECK_INT_EQ(om_warp_region_size(wc), om_warp_region_size(we));
	*bytes_ratio = (double)om_warp_psi_bytes(wc) / om_warp_psi_bytes(we);
	/* the lists are memory too (server/engine.c counts them): at least
	 * a word per row of Psi for where its displacement goes (a float
	 * row is 59 words), and less than the region's own words */
	CHECK_INT_EQ(om_warp_lattice_bytes(we), 0);
	CHECK(om_warp_lattice_bytes(wc) >= om_warp_psi_bytes(wc) / OM_LANDMARK_COUNT);
	CHECK(om_warp_lattice_bytes(wc) < om_warp_region_size(wc) * 4);
	om_warp_scales(we, &s_c, &s_r);
	CHECK_INT_EQ(om_synth_create(we, &se), 0);
	CHECK_INT_EQ(om_synth_create(wc, &sc), 0);
	CHECK_INT_EQ(om_scan_create(scan->cols, scan->rows, &fe), 0);
	CHECK_INT_EQ(om_scan_create(scan->cols, scan->rows, &fc), 0);
	if (!se || !sc || !fe || !fc)
		goto out;
	for (size_t b = 0; b < NBLENDS; b++) {
		const uint32_t *reg = om_warp_region(we);
		const float *de, *dc;

		CHECK_INT_EQ(om_synth_run(se, blends[b], NULL), 0);
		CHECK_INT_EQ(om_synth_run(sc, blends[b], NULL), 0);
		de = om_synth_displacement(se);
		dc = om_synth_displacement(sc);
		for (size_t v = 0; v < om_warp_region_size(we); v++) {
			size_t c = reg[v] % scan->cols, r = reg[v] / scan->cols;
			double e[3];

			for (int d = 0; d < 3; d++)
				e[d] = (double)dc[v * 3 + d] - de[v * 3 + d];
			*mm = fmax(*mm, sqrt(e[0] * e[0] + e[1] * e[1] +
					     e[2] * e[2]));
			if (params.domain == OM_DOMAIN_IMAGE)
				*px = fmax(*px, hypot(e[0] / s_c, e[1] / s_r));
			if (c % 4 == 0 && r % 4 == 0)
				*node_diff += memcmp(dc + v * 3, de + v * 3,
						     3 * sizeof(float)) != 0;
		}
		/* the frames: pixels off by more than the 0.05 mm quantum */
		CHECK_INT_EQ(om_synth_frame(se, fe, NULL), 0);
		CHECK_INT_EQ(om_synth_frame(sc, fc, NULL), 0);
		for (size_t i = 0; i < npx; i++)
			*frame_bad += fabsf(fe->range[i] - fc->range[i]) >
				      0.05f;
		/* on a real avatar's far field too, the AVX2 rasteriser is
		 * the portable one bit for bit (test_raster: the head); one
		 * blend, the one that moves furthest, as the portable
		 * rasteriser is slow under valgrind */
		if (b == NBLENDS - 1 &&
		    om_synth_set_kernel(sc, OM_KERNEL_PORTABLE) == 0 &&
		    om_synth_frame(sc, fe, NULL) == 0)
			*simd_bad += memcmp(fe->range, fc->range,
					    npx * sizeof(float)) != 0 ||
				     memcmp(fe->rgb, fc->rgb,
					    npx * 3 * sizeof(float)) != 0;
		CHECK_INT_EQ(om_synth_set_kernel(sc, OM_KERNEL_AUTO), 0);
	}
out:
	om_scan_destroy(fe);
	om_scan_destroy(fc);
	om_synth_destroy(se);
	om_synth_destroy(sc);
	om_warp_destroy(we);
	om_warp_destroy(wc);
}

static void
check_avatar(const char *what, const struct om_scan *scan,
	     const struct om_landmarks *lm, const struct om_model *model,
	     const struct om_warp_params *params)
{
	size_t npx = (size_t)scan->cols * scan->rows, nodes, bad, simd_bad;
	double mm, px, ratio = 1;

	compare(scan, lm, model, *params, &mm, &px, &nodes, &bad, &simd_bad,
		&ratio);
	printf("# %s: Psi %.2f of exact, max error %.3g mm, %.3g px, "
	       "%zu node(s) differ, %zu of %zu frame pixels off > 0.05 mm "
	       "over %zu blends\n", what, ratio, mm, px, nodes, bad, npx,
	       NBLENDS);
	CHECK(ratio < 0.5);
	CHECK(mm > 0);	/* an approximation: something moved */
	CHECK(mm < COARSE_MAX_MM);
	CHECK(px < 0.05);
	CHECK_INT_EQ(nodes, 0);
	CHECK(bad * 10000 < npx * NBLENDS);	/* under 0.01 % */
	CHECK_INT_EQ(simd_bad, 0);
}

static void
head_both_domains(void)
{
	struct om_scan *scan = head_scan(256, 225);
	struct om_landmarks lm;
	struct om_model model;
	struct om_warp_params params;

	if (!scan)
		return;
	head_landmarks(scan, &lm, false);
	head_model(scan, &model);
	om_warp_params_default(&params);
	check_avatar("head, image domain", scan, &lm, &model, &params);
	params.domain = OM_DOMAIN_CARTESIAN;
	check_avatar("head, cartesian domain", scan, &lm, &model, &params);
	om_scan_destroy(scan);
}

/* An odd number of columns (the lattice cannot wrap around the cylinder)
 * and a subset warp (coarse is ignored: Psi and displacements as without
 * it). */
static void
odd_grid_and_subset(void)
{
	struct om_scan *scan = head_scan(255, 224);
	struct om_landmarks lm;
	struct om_model model;
	struct om_warp_params params;
	struct om_warp *wa = NULL, *wb = NULL;
	struct om_synth *sa = NULL, *sb = NULL;
	uint32_t *px;
	size_t n = 0, npx;

	if (!scan)
		return;
	npx = (size_t)scan->cols * scan->rows;
	head_landmarks(scan, &lm, false);
	head_model(scan, &model);
	om_warp_params_default(&params);
	check_avatar("head, 255 columns", scan, &lm, &model, &params);
	px = malloc(npx / 7 * sizeof(*px));
	if (!px)
		goto out;
	for (size_t i = 0; i < npx && n < npx / 7; i += 7)
		px[n++] = (uint32_t)i;
	params.pixels = px;
	params.pixel_count = n;
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &params, &wa, NULL), 0);
	params.coarse = true;
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &params, &wb, NULL), 0);
	if (!wa || !wb)
		goto out;
	CHECK_INT_EQ(om_warp_psi_bytes(wb), om_warp_psi_bytes(wa));
	CHECK_INT_EQ(om_synth_create(wa, &sa), 0);
	CHECK_INT_EQ(om_synth_create(wb, &sb), 0);
	CHECK_INT_EQ(om_synth_run(sa, blends[1], NULL), 0);
	CHECK_INT_EQ(om_synth_run(sb, blends[1], NULL), 0);
	CHECK(memcmp(om_synth_displacement(sa), om_synth_displacement(sb),
		     om_warp_region_size(wa) * 3 * sizeof(float)) == 0);
out:
	free(px);
	om_synth_destroy(sa);
	om_synth_destroy(sb);
	om_warp_destroy(wa);
	om_warp_destroy(wb);
	om_scan_destroy(scan);
}

/* The server's FRAME warp: half Psi (where F16C is) with the lattice. */
static void
demo_half(void)
{
	struct om_scan *scan = NULL;
	struct om_landmarks lm;
	static struct om_model model;
	struct om_warp_params params;
	struct om_warp *w = NULL;

	CHECK_INT_EQ(om_exr_read_file(OMOTE_SRC_DATADIR "/demo/scan.exr",
				      &scan, NULL), 0);
	CHECK_INT_EQ(om_landmarks_read_file(OMOTE_SRC_DATADIR
					    "/demo/landmarks.tsv",
					    OM_NEED_ENROLLED, &lm, NULL), 0);
	CHECK_INT_EQ(om_model_read_file(OMOTE_SRC_DATADIR "/" OM_MODEL_DEFAULT_FILE,
					&model, NULL), 0);
	if (!scan)
		return;
	om_warp_params_default(&params);
	params.half = true;
	if (om_warp_create(scan, &lm, &model, &params, &w, NULL) == -ENOTSUP)
		params.half = false;
	om_warp_destroy(w);
	check_avatar(params.half ? "demo, half Psi" : "demo, float Psi", scan,
		     &lm, &model, &params);
	om_scan_destroy(scan);
}

/* The lattice's per-frame step is the same C for both kernels: they agree
 * as the exact kernels do. */
static void
kernels_agree(void)
{
	struct om_scan *scan = head_scan(256, 225);
	struct om_landmarks lm;
	struct om_model model;
	struct om_warp_params params;
	struct om_warp *w = NULL;
	struct om_synth *a = NULL, *b = NULL;
	double e = 0;

	if (!scan)
		return;
	head_landmarks(scan, &lm, false);
	head_model(scan, &model);
	om_warp_params_default(&params);
	params.coarse = true;
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &params, &w, NULL), 0);
	CHECK_INT_EQ(om_synth_create(w, &a), 0);
	CHECK_INT_EQ(om_synth_create(w, &b), 0);
	if (!a || !b)
		goto out;
	if (om_synth_set_kernel(b, OM_KERNEL_AVX2) == -ENOTSUP) {
		printf("# skipped: no AVX2\n");
		goto out;
	}
	CHECK_INT_EQ(om_synth_set_kernel(a, OM_KERNEL_PORTABLE), 0);
	CHECK_INT_EQ(om_synth_run(a, blends[1], NULL), 0);
	CHECK_INT_EQ(om_synth_run(b, blends[1], NULL), 0);
	for (size_t i = 0; i < om_warp_region_size(w) * 3; i++)
		e = fmax(e, fabs(om_synth_displacement(a)[i] -
				 om_synth_displacement(b)[i]));
	printf("# portable against AVX2: %.3g mm\n", e);
	CHECK(e < 1e-4);
out:
	om_synth_destroy(a);
	om_synth_destroy(b);
	om_warp_destroy(w);
	om_scan_destroy(scan);
}

int
main(void)
{
	RUN(head_both_domains);
	RUN(kernels_agree);
	RUN(odd_grid_and_subset);
	RUN(demo_half);
	return test_done();
}
