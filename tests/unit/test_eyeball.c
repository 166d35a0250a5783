/*
 * The closed eyes for viewers that draw them (core/eyeball.h, the wire's
 * MeshEye): on the demo avatar both eyes are closed and open in surprise;
 * the lift rows a COEFFS viewer dots with alpha give the lifts FRAME
 * paints with (the rise from the lid points' targets, the lash line from
 * the field); a subset warp (the server's view mesh) has the same eyes and
 * lifts; om_eye_shade shows the dark iris and pupil at the iris's centre
 * and lighter sclera beside it, nothing at neutral, and the cartesian
 * domain has no eyes.
 */
#include "config.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/exr.h"
#include "core/eyeball.h"
#include "core/landmarks.h"
#include "core/model.h"
#include "core/scan.h"
#include "core/warp.h"
#include "test.h"

static struct om_scan *scan;
static struct om_landmarks lm;
static struct om_model model;

/* The demo's warp in domain, over pixels px (NULL: all of them). */
static struct om_warp *
make(enum om_domain domain, const uint32_t *px, size_t n)
{
	struct om_warp_params params;
	struct om_warp *w = NULL;

	om_warp_params_default(&params);
	params.domain = domain, params.pixels = px, params.pixel_count = n;
	return om_warp_create(scan, &lm, &model, &params, &w, NULL) < 0 ?
		NULL : w;
}

/* lift_j from the rows and alpha (column-major n x 3, om_synth_alpha) in
 * float, as a viewer does with the wire's float alpha. */
static double
row_lift(const float *rows, int n, int j, const struct om_eye *e,
	 const double *alpha)
{
	double s = 0;

	for (int i = 0; i < n; i++)
		s += (double)rows[j * n + i] *
		     (double)(float)(e->up[0] * (float)alpha[i] +
				     e->up[1] * (float)alpha[i + n]);
	return s;
}

static double
luma(const float rgb[3])
{
	return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
}

static void
demo_eyes(void)
{
	double w[OM_EXPR_COUNT] = { 0 }, lift[OM_EYE_LIFTS];
	double sub_lift[OM_EYE_LIFTS];
	struct om_eye eyes[2], sub_eyes[2];
	struct om_warp *full = make(OM_DOMAIN_IMAGE, NULL, 0), *sub, *cart;
	struct om_synth *fs = NULL, *ss = NULL;
	size_t npx = (size_t)scan->cols * scan->rows, n = 0;
	uint32_t *px = malloc(npx * sizeof(*px));
	int np;

	for (size_t p = 0; p < npx; p += 5)
		px[n++] = (uint32_t)p;
	sub = make(OM_DOMAIN_IMAGE, px, n);
	CHECK(full && sub);
	if (!full || !sub)
		goto out;
	np = om_warp_point_count(full);
	CHECK_INT_EQ(om_warp_closed_eyes(full, eyes), 2);
	CHECK_INT_EQ(om_warp_closed_eyes(sub, sub_eyes), 2);
	CHECK(memcmp(eyes, sub_eyes, sizeof(eyes)) == 0);
	CHECK_INT_EQ(eyes[0].side, 0);
	CHECK_INT_EQ(eyes[1].side, 1);
	CHECK_INT_EQ(om_synth_create(full, &fs), 0);
	CHECK_INT_EQ(om_synth_create(sub, &ss), 0);
	w[OM_EXPR_SURPRISE] = 1;
	CHECK_INT_EQ(om_synth_run(fs, w, NULL), 0);
	CHECK_INT_EQ(om_synth_run(ss, w, NULL), 0);
	for (int k = 0; k < 2; k++) {
		const struct om_eye *e = &eyes[k];
		float *rows = calloc((size_t)OM_EYE_LIFTS * np, sizeof(*rows));
		float rgb[3] = { 0.3f, 0.2f, 0.15f }, skin[3];
		double open, cy, ix, iy, t, h;

		CHECK(e->len > 20 && e->len < 40);
		CHECK(e->a0 > 5 && e->a0 < 15);	/* the model's open eye */
		CHECK(e->upper == (k ? OM_LM_LID_UPPER_L : OM_LM_LID_UPPER_R));
		CHECK(e->lower == (k ? OM_LM_LID_LOWER_L : OM_LM_LID_LOWER_R));
		CHECK(om_synth_eye_lifts(fs, e, lift));
		CHECK(om_synth_eye_lifts(ss, e, sub_lift));
		CHECK(lift[0] > 1.5 && lift[0] < 4);	/* surprise: AU5 */
		CHECK_INT_EQ(om_eye_lift_rows(full, e, rows), 0);
		for (int j = 0; j < OM_EYE_LIFTS; j++) {
			CHECK_NEAR(sub_lift[j], lift[j], 1e-9);
			CHECK_NEAR(row_lift(rows, np, j, e, om_synth_alpha(fs)),
				   lift[j], 2e-3);
		}
		open = om_eye_open(e, lift[0]);
		/* past the ramp */
		CHECK_NEAR(open, lift[0] + e->a0, 1e-9);
		CHECK(om_eye_open(e, 0.0) == 0);
		/* the iris's centre: dark; sclera a fifth of the way from
		 * the inner corner, halfway up the opening: light */
		cy = e->kc / 4 + e->iris_r - 0.5;
		t = e->tc;
		h = cy;
		ix = e->a[0] + t * e->len * e->u[0] + h * e->up[0];
		iy = e->a[1] + t * e->len * e->u[1] + h * e->up[1];
		memcpy(skin, rgb, sizeof(skin));
		CHECK(om_eye_shade(e, lift, ix, iy, 1.5, skin) > 0.99);
		CHECK(luma(skin) < 0.02);
		t = 0.2;
		h = e->kc * t * (1 - t) + lift[2] + open * 2 * t * (1 - t);
		ix = e->a[0] + t * e->len * e->u[0] + h * e->up[0];
		iy = e->a[1] + t * e->len * e->u[1] + h * e->up[1];
		memcpy(skin, rgb, sizeof(skin));
		CHECK(om_eye_shade(e, lift, ix, iy, 1.5, skin) > 0.99);
		CHECK(luma(skin) > 0.15);
		/* neutral: nothing */
		memset(lift, 0, sizeof(lift));
		memcpy(skin, rgb, sizeof(skin));
		CHECK(om_eye_shade(e, lift, ix, iy, 1.5, skin) == 0);
		CHECK(memcmp(skin, rgb, sizeof(skin)) == 0);
		free(rows);
	}
	cart = make(OM_DOMAIN_CARTESIAN, px, n);
	CHECK(cart && om_warp_closed_eyes(cart, eyes) == 0);
	om_warp_destroy(cart);
out:
	free(px);
	om_synth_destroy(fs);
	om_synth_destroy(ss);
	om_warp_destroy(full);
	om_warp_destroy(sub);
}

int
main(void)
{
	CHECK_INT_EQ(om_exr_read_file(OMOTE_SRC_DATADIR "/demo/scan.exr",
				      &scan, NULL), 0);
	CHECK_INT_EQ(om_landmarks_read_file(OMOTE_SRC_DATADIR
					    "/demo/landmarks.tsv",
					    OM_NEED_ENROLLED, &lm, NULL), 0);
	CHECK_INT_EQ(om_model_read_file(OMOTE_SRC_DATADIR "/"
					OM_MODEL_DEFAULT_FILE, &model, NULL), 0);
	if (scan)
		RUN(demo_eyes);
	om_scan_destroy(scan);
	return test_done();
}
