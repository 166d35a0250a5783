/*
 * Folds (core/folds.h) on the demo avatar with a fixed model: the colour
 * darkens where the warp compresses the skin (the nasolabial region in
 * happiness, the forehead in surprise) and not on the cheek that happiness
 * lifts; the upper lid's crease and the brow's shadow where anger lowers
 * the brows, and none in the expressions whose brows do not come down;
 * nothing changes where nothing moves, and the range is never touched.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/exr.h"
#include "core/folds.h"
#include "core/landmarks.h"
#include "core/model.h"
#include "core/warp.h"
#include "golden_demo.h"
#include "test.h"


static struct om_scan *scan;
static struct om_landmarks lm;
static struct om_model model;
static struct om_warp *image;	/* the image domain's warp, made once */
static struct om_model dense;	/* the 100-point default's, fixed */

struct run {
	struct om_warp *warp;
	struct om_synth *synth;
	struct om_folds *folds;
	struct om_scan *plain, *shaded;
	int rect[4];
};

static void
run_fini(struct run *r)
{
	om_scan_destroy(r->plain);
	om_scan_destroy(r->shaded);
	om_folds_destroy(r->folds);
	om_synth_destroy(r->synth);
	if (r->warp != image)
		om_warp_destroy(r->warp);
	memset(r, 0, sizeof(*r));
}

/* The model of run_init's warps (NULL: the 59-point golden one, whose
 * image-domain warp is made once). */
static const struct om_model *run_model;

/* The frame of w without and with folds. */
static int
run_init(struct run *r, enum om_domain domain, const double w[OM_EXPR_COUNT])
{
	struct om_warp_params p;
	struct om_folds_params fp;

	memset(r, 0, sizeof(*r));
	om_warp_params_default(&p);
	p.domain = domain;
	om_folds_params_default(&fp);
	if (domain == OM_DOMAIN_IMAGE && image && !run_model)
		r->warp = image;
	if ((!r->warp &&
	     om_warp_create(scan, &lm, run_model ? run_model : &model, &p,
			    &r->warp, NULL) < 0) ||
	    om_synth_create(r->warp, &r->synth) < 0 ||
	    om_folds_create(r->warp, &fp, &r->folds, NULL) < 0 ||
	    om_scan_create(scan->cols, scan->rows, &r->plain) < 0 ||
	    om_scan_create(scan->cols, scan->rows, &r->shaded) < 0 ||
	    om_synth_run(r->synth, w, NULL) < 0 ||
	    om_synth_frame(r->synth, r->plain, NULL) < 0 ||
	    om_folds_apply(r->folds, r->synth, r->shaded, r->rect) < 0) {
		run_fini(r);
		return -1;
	}
	return 0;
}

/* Mean brightness with folds over without, in a disc of 5 pixels around
 * the neutral place of point `index` (1-based) and its mirror. */
static double
ratio_at(const struct run *r, int index, int mirror)
{
	double img[OM_POINT_MAX][2], a = 0, b = 0;

	om_warp_source_pixels(r->warp, img);
	for (int k = 0; k < 2; k++) {
		int i = (k ? mirror : index) - 1;
		int c0 = (int)(img[i][0] + 0.5), r0 = (int)(img[i][1] + 0.5);

		for (int dr = -5; dr <= 5; dr++)
			for (int dc = -5; dc <= 5; dc++) {
				size_t px = (size_t)(r0 + dr) * scan->cols +
					    (size_t)(c0 + dc);

				if (dc * dc + dr * dr > 25)
					continue;
				for (int ch = 0; ch < 3; ch++) {
					a += r->shaded->rgb[px * 3 + ch];
					b += r->plain->rgb[px * 3 + ch];
				}
			}
	}
	return a / b;
}

/* Pixels that cannot move keep the neutral's colour, every range is the
 * plain frame's, and the shaded pixels lie in the grown rectangle. */
static void
check_untouched(const struct run *r)
{
	size_t n = (size_t)scan->cols * scan->rows, off = 0, inside = 0;

	CHECK(!memcmp(r->plain->range, r->shaded->range, n * sizeof(float)));
	for (size_t px = 0; px < n; px++) {
		int c = (int)(px % scan->cols), row = (int)(px / scan->cols);
		bool same = !memcmp(r->plain->rgb + px * 3,
				    r->shaded->rgb + px * 3, 3 * sizeof(float));

		if (om_warp_region_index(r->warp, px) < 0 && !same)
			off++;
		if (!same && !(c >= r->rect[0] && c < r->rect[2] &&
			       row >= r->rect[1] && row < r->rect[3]))
			inside++;
	}
	CHECK_INT_EQ(off, 0);
	CHECK_INT_EQ(inside, 0);
}

static void
neutral_unchanged(void)
{
	static const double w[OM_EXPR_COUNT] = { 0 };
	size_t n = (size_t)scan->cols * scan->rows;
	struct run r;

	CHECK_INT_EQ(run_init(&r, OM_DOMAIN_IMAGE, w), 0);
	if (!r.warp)
		return;
	CHECK(!memcmp(r.plain->rgb, r.shaded->rgb, n * 3 * sizeof(float)));
	for (size_t px = 0; px < n; px++)
		if (om_folds_shade_at(r.folds, (double)(px % scan->cols),
				      (double)(px / scan->cols)) != 1.0f) {
			CHECK(!"the neutral's skin is shaded");
			break;
		}
	run_fini(&r);
}

static void
happiness_nasolabial(void)
{
	static const double w[OM_EXPR_COUNT] = { 0, 0, 0, 1, 0, 0 };
	struct om_folds_params fp;
	double lo = 1, hi = 1;
	struct run r;

	om_folds_params_default(&fp);
	for (int d = 0; d < 2; d++) {
		double fold, cheek;

		CHECK_INT_EQ(run_init(&r, d ? OM_DOMAIN_CARTESIAN :
				      OM_DOMAIN_IMAGE, w), 0);
		if (!r.warp)
			return;
		fold = ratio_at(&r, 27, 28);	/* nasolabial_r, _l */
		/* the apple of the cheek, which happiness lifts and bulges */
		cheek = ratio_at(&r, 16, 17);	/* infraorbital_r, _l */
		printf("# %s: nasolabial %.4f, cheek %.4f\n",
		       d ? "cartesian" : "image", fold, cheek);
		CHECK(fold < 0.97);
		CHECK(cheek >= 1.0);
		check_untouched(&r);
		for (size_t px = 0; px < (size_t)scan->cols * scan->rows;
		     px++) {
			double s = om_folds_shade_at(r.folds,
						     (double)(px % scan->cols),
						     (double)(px / scan->cols));

			lo = s < lo ? s : lo;
			hi = s > hi ? s : hi;
		}
		CHECK(lo >= 1 - fp.dark - 1e-6);
		CHECK(hi <= 1 + fp.light + 1e-6);
		run_fini(&r);
	}
}

static void
surprise_forehead(void)
{
	static const double w[OM_EXPR_COUNT] = { 0, 0, 0, 0, 0, 1 };
	struct run r;
	double fold;

	CHECK_INT_EQ(run_init(&r, OM_DOMAIN_IMAGE, w), 0);
	if (!r.warp)
		return;
	fold = ratio_at(&r, 7, 8);	/* forehead_r, _l */
	printf("# surprise: forehead %.4f\n", fold);
	CHECK(fold < 0.98);
	check_untouched(&r);
	run_fini(&r);
}

/* The crease's darkest factor over the frame, and where it is. */
static double
crease_min(const struct run *r, int *at_c, int *at_r)
{
	double lo = 1;

	for (int row = 0; row < scan->rows; row++)
		for (int c = 0; c < scan->cols; c++) {
			double f = om_folds_crease_at(r->folds, c, row);

			if (f < lo) {
				lo = f;
				*at_c = c;
				*at_r = row;
			}
		}
	return lo;
}

/* On the open-eyed ict avatar with the 100-point model, anger (which
 * lowers its brows by 5-6 mm) draws the crease
 * over each eye, between the lid and the brow, where the frame is darker
 * than without folds; happiness, surprise and sadness draw none,
 * disgust (brows 2-3 mm lower) at most a trace. */
static void
anger_crease(void)
{
	static const double w[5][OM_EXPR_COUNT] = {
		{ 1, 0, 0, 0, 0, 0 }, { 0, 1, 0, 0, 0, 0 },
		{ 0, 0, 0, 1, 0, 0 }, { 0, 0, 0, 0, 0, 1 },
		{ 0, 0, 0, 0, 1, 0 },
	};
	double img[OM_POINT_MAX][2];
	struct om_scan *demo = scan, *ict = NULL;
	struct om_landmarks demo_lm = lm;

	if (om_exr_read_file(OMOTE_SRC_DATADIR "/ict/scan.exr", &ict, NULL) < 0 ||
	    om_landmarks_read_file(OMOTE_SRC_DATADIR "/ict/landmarks.tsv",
				   OM_NEED_ENROLLED, &lm, NULL) < 0) {
		CHECK(!"cannot read the ict avatar");
		om_scan_destroy(ict);
		lm = demo_lm;
		return;
	}
	scan = ict;
	run_model = &dense;
	for (int k = 0; k < 5; k++) {
		struct run r;
		int c = -1, row = -1;
		double lo;

		CHECK_INT_EQ(run_init(&r, OM_DOMAIN_IMAGE, w[k]), 0);
		if (!r.warp)
			break;
		lo = crease_min(&r, &c, &row);
		om_warp_source_pixels(r.warp, img);
		printf("# weights %d: crease %.3f at (%d, %d)\n", k, lo, c, row);
		if (k == 0) {
			size_t px = (size_t)row * scan->cols + c;
			int side;

			CHECK(lo < 0.8);
			/* over an eye, between its lid and its brow (the
			 * scan's picked upper lid and mid-brow points: 11, 14
			 * and 2, 5) */
			side = c < (img[OM_LM_M_R][0] + img[OM_LM_M_L][0]) / 2;
			CHECK(row < lm.p[side ? OM_LM_LID_UPPER_R :
					 OM_LM_LID_UPPER_L][1]);
			CHECK(row > lm.p[side ? 1 : 4][1]);
			CHECK(fabs(c - lm.p[side ? OM_LM_LID_UPPER_R :
					    OM_LM_LID_UPPER_L][0]) < 20);
			CHECK(r.shaded->rgb[px * 3 + 1] <
			      0.9 * r.plain->rgb[px * 3 + 1]);
		} else if (k == 1) {
			/* disgust's brows fall 2-3 mm (the onset 2.5): at
			 * most a trace at the crease's inner end */
			CHECK(lo > 0.9);
		} else {
			CHECK(lo == 1.0);
		}
		check_untouched(&r);
		run_fini(&r);
	}
	run_model = NULL;
	scan = demo;
	lm = demo_lm;
	om_scan_destroy(ict);
}

/* The frame of w folded by f (its kernel set): rgb and the rectangle. */
static int
folded(struct run *r, struct om_folds *f, struct om_scan *out, int rect[4])
{
	return om_folds_apply(f, r->synth, out, rect);
}

/* Every strain kernel (folds_strain.h) shades the same bytes as the
 * portable one, in both domains, and a folds that shaded another frame
 * before shades this one as a fresh one does (its samples are the
 * frame's own). */
static void
kernels_same(void)
{
	static const double ws[3][OM_EXPR_COUNT] = {
		{ 0, 0, 0, 1, 0, 0 }, { 0.5, 0.25, 0.75, 1.0, 0.3, 1.25 },
		{ 2, 0, 1.5, -0.5, 0, 0.8 },
	};
	static const enum om_kernel kernels[] = {
		OM_KERNEL_AVX2, OM_KERNEL_AVX512, OM_KERNEL_AUTO,
	};
	size_t n = (size_t)scan->cols * scan->rows;

	/* every weight set in the image domain (its warp is made once),
	 * one in the cartesian (a warp of its own: slow under valgrind) */
	for (int d = 0; d < 2; d++)
		for (int k = d; k < (d ? 2 : 3); k++) {
			struct run r;
			struct om_folds_params fp;
			struct om_folds *f = NULL;
			struct om_scan *ref = NULL, *out = NULL;
			int ra[4], rb[4];

			om_folds_params_default(&fp);
			CHECK_INT_EQ(run_init(&r, d ? OM_DOMAIN_CARTESIAN :
					      OM_DOMAIN_IMAGE, ws[k]), 0);
			if (!r.warp)
				return;
			CHECK_INT_EQ(om_scan_create(scan->cols, scan->rows,
						    &ref), 0);
			CHECK_INT_EQ(om_scan_create(scan->cols, scan->rows,
						    &out), 0);
			CHECK_INT_EQ(om_folds_set_kernel(r.folds,
							 OM_KERNEL_PORTABLE), 0);
			CHECK_INT_EQ(folded(&r, r.folds, ref, ra), 0);
			for (size_t i = 0; i < sizeof(kernels) /
					       sizeof(kernels[0]); i++) {
				int ret;

				/* a folds made for another frame first */
				om_folds_destroy(f);
				f = NULL;
				CHECK_INT_EQ(om_folds_create(r.warp, &fp, &f,
							     NULL), 0);
				ret = om_folds_set_kernel(f, kernels[i]);
				if (ret == -ENOTSUP) {
					printf("# kernel %d: not on this CPU\n",
					       (int)kernels[i]);
					continue;
				}
				CHECK_INT_EQ(ret, 0);
				CHECK_INT_EQ(om_synth_run(r.synth, ws[(k + 1) % 3],
							  NULL), 0);
				CHECK_INT_EQ(folded(&r, f, out, rb), 0);
				CHECK_INT_EQ(om_synth_run(r.synth, ws[k], NULL),
					     0);
				CHECK_INT_EQ(folded(&r, f, out, rb), 0);
				CHECK(!memcmp(ref->rgb, out->rgb,
					      n * 3 * sizeof(float)));
				CHECK(!memcmp(ra, rb, sizeof(ra)));
			}
			/* the one that shaded before any other is the same */
			CHECK(!memcmp(ref->rgb, r.shaded->rgb,
				      n * 3 * sizeof(float)));
			om_folds_destroy(f);
			om_scan_destroy(ref);
			om_scan_destroy(out);
			run_fini(&r);
		}
}

static void
refuses(void)
{
	struct om_folds_params fp;
	struct om_warp_params p;
	struct om_warp *sub = NULL;
	struct om_folds *f = NULL;
	uint32_t px[2] = { 1000, 1001 };

	om_folds_params_default(&fp);
	fp.dark = 1.5;
	CHECK_INT_EQ(om_folds_params_check(&fp, NULL), -EINVAL);
	om_folds_params_default(&fp);
	fp.full = fp.onset;
	CHECK_INT_EQ(om_folds_params_check(&fp, NULL), -EINVAL);
	om_folds_params_default(&fp);
	CHECK_INT_EQ(om_folds_params_check(&fp, NULL), 0);
	om_warp_params_default(&p);
	p.pixels = px;
	p.pixel_count = 2;
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &p, &sub, NULL), 0);
	if (sub)
		CHECK_INT_EQ(om_folds_create(sub, &fp, &f, NULL), -EINVAL);
	CHECK(f == NULL);
	om_warp_destroy(sub);
	om_folds_destroy(NULL);
}

int
main(void)
{
	struct om_warp_params p;

	if (golden_demo_read(&scan, &lm, &model, &dense) < 0)
		return 1;
	om_warp_params_default(&p);
	if (om_warp_create(scan, &lm, &model, &p, &image, NULL) < 0) {
		printf("Bail out! cannot make the demo's warp\n");
		return 1;
	}
	RUN(neutral_unchanged);
	RUN(happiness_nasolabial);
	RUN(surprise_forehead);
	RUN(anger_crease);
	RUN(kernels_same);
	RUN(refuses);
	om_warp_destroy(image);
	om_scan_destroy(scan);
	return test_done();
}
