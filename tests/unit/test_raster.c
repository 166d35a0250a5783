/*
 * core/raster: the warped frame on the scan's grid. Weights 0 give the
 * neutral scan back exactly; pixels that cannot move stay neutral; an opened
 * mouth shows the teeth where the lips part off them and the dark recessed
 * cavity between the rows where the jaw dropped; the surface lands where the
 * warp sends the feature points; bad calls are refused.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/warp.h"
#include "test.h"
#include "log_capture.h"
#include "unit/head_fixture.h"

#define COLS 192
#define ROWS 160

static struct om_scan *scan, *out;
static struct om_warp *warp;
static struct om_synth *synth;

static int
frame(const double w[OM_EXPR_COUNT], int rect[4])
{
	int ret = om_synth_run(synth, w, NULL);

	return ret < 0 ? ret : om_synth_frame(synth, out, rect);
}

static void
zero_weights_give_neutral(void)
{
	const double w[OM_EXPR_COUNT] = { 0 };
	int rect[4] = { -1, -1, -1, -1 };
	size_t npx = (size_t)COLS * ROWS;
	double worst = 0;

	/* first dirty the output with another expression */
	const double smile[OM_EXPR_COUNT] = { 0, 0, 0, 1, 0, 0 };

	CHECK_INT_EQ(frame(smile, NULL), 0);
	CHECK_INT_EQ(frame(w, rect), 0);
	for (size_t px = 0; px < npx; px++)
		worst = fmax(worst, fabs(out->range[px] - scan->range[px]));
	CHECK(worst <= 1e-4);
	CHECK(memcmp(out->rgb, scan->rgb, npx * 3 * sizeof(float)) == 0);
	CHECK(rect[0] == rect[2]);
	CHECK_NEAR(out->pitch, scan->pitch, 0);
	CHECK_NEAR(out->top_y, scan->top_y, 0);
}

/* Pixels outside the changed rectangle, and outside the region, are the
 * neutral scan's; the rectangle holds the mouth. */
static void
outside_is_neutral(void)
{
	const double w[OM_EXPR_COUNT] = { 0.5, 0, 0, 1.0, 0, 1.0 };
	int rect[4];
	double img[OM_POINT_MAX][2];
	size_t bad = 0;

	CHECK_INT_EQ(frame(w, rect), 0);
	om_warp_source_pixels(warp, img);
	CHECK(rect[0] < rect[2] && rect[1] < rect[3]);
	CHECK(rect[0] <= img[OM_LM_MOUTH_CORNER_R][0] &&
	      rect[2] > img[OM_LM_MOUTH_CORNER_L][0]);
	CHECK(rect[1] <= img[OM_LM_SLIT_UPPER_40][1] &&
	      rect[3] > img[OM_LM_SLIT_LOWER_40][1]);
	for (int r = 0; r < ROWS; r++)
		for (int c = 0; c < COLS; c++) {
			size_t px = (size_t)r * COLS + c;
			bool in = c >= rect[0] && c < rect[2] && r >= rect[1] &&
				  r < rect[3];

			if (in && om_warp_region_index(warp, px) >= 0)
				continue;
			bad += out->range[px] != scan->range[px] ||
			       memcmp(out->rgb + px * 3, scan->rgb + px * 3,
				      3 * sizeof(float)) != 0;
		}
	CHECK_INT_EQ(bad, 0);
}

/* Surprise drops the lower lip by 8 mm: between the lips, the cavity. */
static void
opened_mouth_is_a_cavity(void)
{
	const double w[OM_EXPR_COUNT] = { 0, 0, 0, 0, 0, 1.0 };
	double img[OM_POINT_MAX][2];
	int c, r, dark = 0, total = 0;

	CHECK_INT_EQ(frame(w, NULL), 0);
	om_warp_source_pixels(warp, img);
	c = (int)round((img[OM_LM_SLIT_UPPER_40][0] +
			img[OM_LM_SLIT_UPPER_60][0]) / 2);
	/* rows 1 .. 12 mm below the upper lip's edge */
	for (r = (int)img[OM_LM_SLIT_LOWER_40][1];
	     r <= img[OM_LM_SLIT_LOWER_40][1] + 12.0 / scan->pitch; r++) {
		size_t px = (size_t)r * COLS + c;

		total++;
		if (out->rgb[px * 3] < 0.1f && out->rgb[px * 3 + 1] < 0.1f) {
			dark++;
			CHECK_NEAR(out->range[px], scan->range[px] - 6.0, 1e-4);
		}
	}
	printf("# %d of %d pixels below the upper lip are cavity\n", dark,
	       total);
	struct om_synth_stats st;

	om_synth_stats(synth, &st);
	printf("# still %zu, resampled %zu, rasterised %zu, %zu quads, "
	       "cavity %zu, uncovered %zu\n", st.still, st.resampled,
	       st.rasterised, st.quads, st.cavity, st.uncovered);
	CHECK(st.cavity >= (size_t)dark);
	CHECK(st.rasterised > 0 && st.resampled > 0);
	CHECK_INT_EQ(st.still + st.resampled + st.rasterised,
		     om_warp_region_size(warp));
	/* the surface tears only in the wedges at the mouth corners */
	CHECK(st.uncovered <= 16);
	CHECK(dark >= 2);
	CHECK(dark < total);	/* the lower lip is further down */
}

/* Lip moves of their own: disgust raises the upper lip 8 mm off the still
 * lower one (the corners half as much), surprise drops the lower lip and the
 * chin (the jaw) 8 mm under the still upper one, happiness lifts both lips
 * and the corners 3 mm together (the mouth moves but stays closed); nothing
 * else moves. */
static void
lip_move(int k, int id, double v[3])
{
	int i = id + 1;
	bool upper = i == 45 || i == 47 || i == 49 || i == 51;
	bool lower = i == 46 || i == 48 || i == 50 || i == 52;
	bool corner = i == 43 || i == 44;

	v[0] = v[1] = v[2] = 0;
	if (k == OM_EXPR_DISGUST)
		v[1] = upper ? 8 : corner ? 4 : 0;
	else if (k == OM_EXPR_SURPRISE)
		v[1] = lower || i == 29 ? -8 : corner ? -4 : 0;
	else if (k == OM_EXPR_HAPPINESS)
		v[1] = upper || lower || corner ? 3 : 0;
}

/* What the middle column between the lips' targets shows in the frame of
 * expression k at 1: how many pixels are the gap's (the cavity's range) and
 * of those how many dark (the cavity's colour), lip-red (red over 0.2,
 * twice green) and ivory (a tooth: red over 0.15, green and blue near it). */
struct gap {
	int gap, dark, red, ivory;
	struct om_synth_stats st;
};

static void
gap_pixels(struct om_synth *s, const struct om_warp *wp, int k,
	   struct gap *g)
{
	double w[OM_EXPR_COUNT] = { 0 }, src[OM_POINT_MAX][3],
	       dst[OM_POINT_MAX][3], s_c, s_r, top, bottom;
	int c;

	w[k] = 1.0;
	memset(g, 0, sizeof(*g));
	CHECK_INT_EQ(om_synth_run(s, w, NULL), 0);
	CHECK_INT_EQ(om_synth_frame(s, out, NULL), 0);
	om_synth_stats(s, &g->st);
	CHECK_INT_EQ(om_warp_points(wp, w, src, dst, NULL), 0);
	om_warp_scales(wp, &s_c, &s_r);
	c = (int)round((dst[OM_LM_SLIT_UPPER_40][0] +
			dst[OM_LM_SLIT_UPPER_60][0]) / 2 / s_c);
	top = fmin(dst[OM_LM_SLIT_UPPER_40][1], dst[OM_LM_SLIT_LOWER_40][1]);
	bottom = fmax(dst[OM_LM_SLIT_UPPER_40][1], dst[OM_LM_SLIT_LOWER_40][1]);
	for (int r = (int)floor(top / s_r); r <= (int)ceil(bottom / s_r); r++) {
		size_t px = (size_t)r * COLS + c;
		const float *rgb = out->rgb + px * 3;

		if (fabs(out->range[px] - (scan->range[px] - 6.0)) > 1e-4)
			continue;	/* a lip's own pixel */
		g->gap++;
		g->dark += rgb[0] < 0.1f && rgb[1] < 0.1f;
		g->red += rgb[0] > 0.2f && rgb[0] > 2 * rgb[1];
		g->ivory += rgb[0] > 0.15f && rgb[1] > 0.8f * rgb[0] &&
			    rgb[2] > 0.6f * rgb[0];
	}
	printf("# %s: %d gap pixels in the middle column, %d dark, %d "
	       "lip-red, %d ivory; frame: %zu lip, %zu cavity, %zu teeth\n",
	       om_expr_name(k), g->gap, g->dark, g->red, g->ivory, g->st.lip,
	       g->st.cavity, g->st.teeth);
}

/* Where the lips part the frame shows the teeth (issue 20: the ICT truth
 * of anger reads angry because its upper lip lifts off them): a raised
 * upper lip over a still jaw uncovers the upper teeth; a dropped jaw opens
 * the dark cavity between the rows; a mouth that moves but stays closed
 * shows none, and neither does the neutral. */
static void
teeth_where_lips_part(void)
{
	struct om_landmarks lm;
	struct om_model model;
	struct om_warp_params params;
	struct om_warp *wp;
	struct om_synth *s;
	struct gap g;

	head_landmarks(scan, &lm, false);
	head_model_with(scan, &model, lip_move);
	om_warp_params_default(&params);
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &params, &wp, NULL), 0);
	CHECK_INT_EQ(om_synth_create(wp, &s), 0);

	gap_pixels(s, wp, OM_EXPR_DISGUST, &g);	/* upper lip raised 8 mm */
	CHECK(g.gap >= 2);
	CHECK_INT_EQ(g.dark, 0);
	CHECK_INT_EQ(g.ivory, g.gap);
	CHECK(g.st.teeth > g.st.cavity + g.st.lip);

	gap_pixels(s, wp, OM_EXPR_SURPRISE, &g);	/* jaw dropped 8 mm */
	CHECK(g.gap >= 2);
	CHECK(g.dark >= 1);
	CHECK(g.ivory >= 1);	/* the upper teeth's edge under the lip */
	CHECK_INT_EQ(g.dark + g.ivory, g.gap);
	CHECK_INT_EQ(g.red, 0);
	CHECK(g.st.cavity > g.st.teeth && g.st.teeth > 0);

	gap_pixels(s, wp, OM_EXPR_HAPPINESS, &g);	/* moved, closed */
	CHECK_INT_EQ(g.st.teeth, 0);
	CHECK_INT_EQ(g.ivory, 0);
	gap_pixels(s, wp, OM_EXPR_SADNESS, &g);	/* nothing moves */
	CHECK_INT_EQ(g.st.teeth + g.st.cavity + g.st.lip, 0);
	om_synth_destroy(s);
	om_warp_destroy(wp);
}

/* The frame's surface passes near each moved feature point's target. */
static void
surface_follows_points(void)
{
	const double w[OM_EXPR_COUNT] = { 0, 0, 0, 1.0, 0, 0 };
	double src[OM_POINT_MAX][3], dst[OM_POINT_MAX][3];
	double s_c, s_r, worst = 0;

	CHECK_INT_EQ(frame(w, NULL), 0);
	CHECK_INT_EQ(om_warp_points(warp, w, src, dst, NULL), 0);
	om_warp_scales(warp, &s_c, &s_r);
	for (int i = 0; i < OM_LANDMARK_COUNT; i++) {
		double c = dst[i][0] / s_c, r = dst[i][1] / s_r, rho;

		/* the slit's points sit on the edge of the opening, where
		 * the bilinear sample mixes lip and cavity */
		if ((i >= OM_LM_MOUTH_CORNER_R && i <= OM_LM_SLIT_LOWER_80) ||
		    om_scan_range_at(out, c, r, &rho) < 0)
			continue;
		worst = fmax(worst, fabs(rho - dst[i][2]));
	}
	printf("# max |range of frame at q_i - q_i's range| = %.3g mm\n", worst);
	CHECK(worst < 0.5);
}

static void
xyz_displacements(void)
{
	const double w[OM_EXPR_COUNT] = { 0, 0, 0, 1.0, 0, 0.5 };
	const float *d, *x;
	double dmax = 0, xmax = 0;

	CHECK_INT_EQ(om_synth_run(synth, w, NULL), 0);
	d = om_synth_displacement(synth);
	x = om_synth_displacement_xyz(synth);
	for (size_t v = 0; v < om_warp_region_size(warp); v++) {
		const float *a = d + v * 3, *b = x + v * 3;

		dmax = fmax(dmax, sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]));
		xmax = fmax(xmax, sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]));
	}
	printf("# largest move %.3g mm (image domain), %.3g mm (3-D)\n", dmax,
	       xmax);
	CHECK(xmax > 0.7 * dmax && xmax < 1.3 * dmax);
	CHECK(om_synth_displacement_xyz(synth) == x);
}

/* The last run's frame with the portable rasteriser into ref and with
 * kernel k into o (its stats at *sb): how many of range, colour and
 * changed rectangle differ; the stats must not. */
static size_t
both_kernels(struct om_synth *s, enum om_kernel k, struct om_scan *ref,
	     struct om_scan *o, struct om_synth_stats *sb)
{
	size_t npx = (size_t)ref->cols * ref->rows, bad = 0;
	struct om_synth_stats sa;
	int ra[4], rb[4];

	CHECK_INT_EQ(om_synth_set_kernel(s, OM_KERNEL_PORTABLE), 0);
	CHECK_INT_EQ(om_synth_frame(s, ref, ra), 0);
	om_synth_stats(s, &sa);
	CHECK_INT_EQ(om_synth_set_kernel(s, k), 0);
	CHECK_INT_EQ(om_synth_frame(s, o, rb), 0);
	om_synth_stats(s, sb);
	bad += memcmp(ref->range, o->range, npx * sizeof(float)) != 0;
	bad += memcmp(ref->rgb, o->rgb, npx * 3 * sizeof(float)) != 0;
	bad += memcmp(ra, rb, sizeof(ra)) != 0;
	CHECK_INT_EQ(sa.resampled, sb->resampled);
	CHECK_INT_EQ(sa.near, sb->near);
	CHECK_INT_EQ(sa.rasterised, sb->rasterised);
	CHECK_INT_EQ(sa.quads, sb->quads);
	CHECK_INT_EQ(sa.cavity, sb->cavity);
	CHECK_INT_EQ(sa.uncovered, sb->uncovered);
	return bad;
}

/* The SIMD rasterisers (AVX2; AVX2 with the AVX-512 per-vertex pass)
 * give the portable one's frame bit for bit, over blends that open the
 * mouth and move most vertices by a fraction of a pixel to a few pixels;
 * all rasterise the same displacements, so this covers the per-vertex
 * pass and the triangles of the far field. */
static void
simd_matches_portable(enum om_kernel kernel, const char *name)
{
	const double ws[][OM_EXPR_COUNT] = {
		{ 0, 0, 0, 1.0, 0, 0 },
		{ 0.5, 0, 0, 1.0, 0, 1.0 },
		{ 0, 0, 0, 0, 0, 1.75 },
		{ 0.3, 0.6, 0.2, 0.1, 0.9, 0.4 },
	};
	size_t bad = 0, near = 0, quads = 0;
	struct om_scan *ref;
	struct om_synth_stats sb;

	if (om_synth_set_kernel(synth, kernel) == -ENOTSUP) {
		printf("# skipped: no %s\n", name);
		return;
	}
	CHECK_INT_EQ(om_scan_create(COLS, ROWS, &ref), 0);
	for (size_t k = 0; k < sizeof(ws) / sizeof(ws[0]); k++) {
		CHECK_INT_EQ(om_synth_run(synth, ws[k], NULL), 0);
		bad += both_kernels(synth, kernel, ref, out, &sb);
		near += sb.near;
		quads += sb.quads;
	}
	CHECK_INT_EQ(bad, 0);
	CHECK(near > 0);	/* the colour path ran */
	CHECK(quads > 1000);	/* and the triangles' (four quads at a time) */
	CHECK_INT_EQ(om_synth_set_kernel(synth, OM_KERNEL_AUTO), 0);
	om_scan_destroy(ref);
}

/*
 * The cylinder's seam: the head turned so that the face is near column 0.
 * Vertices of columns 0 and 1 move 2 px or more, so quad cols - 1, whose
 * right corners wrap, is drawn in the first pass; the AVX2 paths read a
 * copy of column 0 past the last one where the portable ones wrap, and
 * must give the same frame.
 */
static void
seam_simd_matches_portable(enum om_kernel kernel, const char *name)
{
	const double ws[][OM_EXPR_COUNT] = {
		{ 0.5, 0, 0, 1.0, 0, 1.0 },
		{ 0, 0, 0, 1.75, 0, 0.5 },
	};
	size_t bad = 0, at_seam = 0;
	struct om_scan *turned, *ref, *frame_out;
	struct om_warp *w;
	struct om_synth *s;
	struct om_landmarks lm;
	struct om_model model;
	struct om_warp_params params;
	struct om_synth_stats sb;
	/* columns move by -shift: the face's centre to column 12, a mouth corner
	 * at column 3 */
	int shift = (int)lround(om_scan_column(scan, 0.0)) - 12;
	double s_c, s_r;

	if (om_synth_set_kernel(synth, kernel) == -ENOTSUP) {
		printf("# skipped: no %s\n", name);
		return;
	}
	CHECK_INT_EQ(om_synth_set_kernel(synth, OM_KERNEL_AUTO), 0);
	CHECK_INT_EQ(om_scan_create(COLS, ROWS, &turned), 0);
	turned->pitch = scan->pitch;
	turned->top_y = scan->top_y;
	for (int r = 0; r < ROWS; r++)
		for (int c = 0; c < COLS; c++) {
			size_t to = (size_t)r * COLS + c;
			size_t from = (size_t)r * COLS + (c + shift) % COLS;

			turned->range[to] = scan->range[from];
			memcpy(turned->rgb + to * 3, scan->rgb + from * 3,
			       3 * sizeof(float));
		}
	head_landmarks(scan, &lm, false);
	for (int i = 0; i < OM_LANDMARK_COUNT; i++)
		if (lm.present[i])
			lm.p[i][0] = fmod(lm.p[i][0] - shift + COLS, COLS);
	head_model(scan, &model);
	om_warp_params_default(&params);
	CHECK_INT_EQ(om_warp_create(turned, &lm, &model, &params, &w, NULL), 0);
	CHECK_INT_EQ(om_synth_create(w, &s), 0);
	CHECK_INT_EQ(om_scan_create(COLS, ROWS, &ref), 0);
	CHECK_INT_EQ(om_scan_create(COLS, ROWS, &frame_out), 0);
	om_warp_scales(w, &s_c, &s_r);
	for (size_t k = 0; k < sizeof(ws) / sizeof(ws[0]); k++) {
		const float *d;

		CHECK_INT_EQ(om_synth_run(s, ws[k], NULL), 0);
		d = om_synth_displacement(s);
		for (size_t v = 0; v < om_warp_region_size(w); v++)
			at_seam += om_warp_region(w)[v] % COLS <= 1 &&
				   (fabs(d[v * 3] / s_c) >= 2 ||
				    fabs(d[v * 3 + 1] / s_r) >= 2);
		bad += both_kernels(s, kernel, ref, frame_out, &sb);
	}
	printf("# %zu far-moving vertices in columns 0 and 1\n", at_seam);
	CHECK(at_seam > 10);
	CHECK_INT_EQ(bad, 0);
	om_scan_destroy(frame_out);
	om_scan_destroy(ref);
	om_synth_destroy(s);
	om_warp_destroy(w);
	om_scan_destroy(turned);
}

/*
 * Holes: one pixel in about 23 has no data, so the region's runs along a
 * row end everywhere, and the SIMD paths' blocks come in every length,
 * short ones included; where a block wrongly spans a gap, the frames
 * differ.
 */
static void
holes_simd_matches_portable(enum om_kernel kernel, const char *name)
{
	const double ws[][OM_EXPR_COUNT] = {
		{ 0.5, 0, 0, 1.0, 0, 1.0 },
		{ 0.3, 0.6, 0.2, 0.1, 0.9, 0.4 },
	};
	size_t bad = 0, lengths = 0, holes = 0;
	struct om_scan *holed, *ref, *frame_out;
	struct om_warp *w = NULL;
	struct om_synth *s;
	struct om_landmarks lm, all;
	struct om_model model;
	struct om_warp_params params;
	struct om_synth_stats sb;
	const uint32_t *region;
	size_t n, run = 1;
	bool seen[16] = { false };
	LOG_CAPTURE(log);

	if (om_synth_set_kernel(synth, kernel) == -ENOTSUP) {
		printf("# skipped: no %s\n", name);
		return;
	}
	CHECK_INT_EQ(om_synth_set_kernel(synth, OM_KERNEL_AUTO), 0);
	CHECK_INT_EQ(om_scan_create(COLS, ROWS, &holed), 0);
	holed->pitch = scan->pitch;
	holed->top_y = scan->top_y;
	memcpy(holed->range, scan->range, (size_t)COLS * ROWS * sizeof(float));
	memcpy(holed->rgb, scan->rgb, (size_t)COLS * ROWS * 3 * sizeof(float));
	head_landmarks(scan, &all, true);
	for (size_t px = 0; px < (size_t)COLS * ROWS; px++) {
		bool by_point = false;	/* points need data around them */

		for (int i = 0; i < OM_LANDMARK_COUNT; i++)
			by_point |= fabs((double)(px % COLS) - all.p[i][0]) < 4 &&
				    fabs((double)(px / COLS) - all.p[i][1]) < 4;
		/* a multiplicative hash: holes without a period */
		if (!by_point && (px * 0x9e3779b97f4a7c15ull >> 40) % 23 == 0) {
			holed->range[px] = 0.0f;
			holes++;
		}
	}
	head_landmarks(scan, &lm, false);
	head_model(scan, &model);
	om_warp_params_default(&params);
	CHECK_INT_EQ(om_warp_create(holed, &lm, &model, &params, &w, &log), 0);
	if (!w) {
		printf("# %s\n", log_cap.last);
		goto out_scan;
	}
	CHECK_INT_EQ(om_synth_create(w, &s), 0);
	CHECK_INT_EQ(om_scan_create(COLS, ROWS, &ref), 0);
	CHECK_INT_EQ(om_scan_create(COLS, ROWS, &frame_out), 0);
	/* the lengths of the region's runs along a row, modulo 16 */
	region = om_warp_region(w);
	n = om_warp_region_size(w);
	for (size_t v = 1; v <= n; v++) {
		if (v < n && region[v] == region[v - 1] + 1 &&
		    region[v] % COLS != 0) {
			run++;
			continue;
		}
		seen[run % 16] = true;
		run = 1;
	}
	for (int k = 0; k < 16; k++)
		lengths += seen[k];
	printf("# %zu holes; %zu of 16 run lengths modulo 16\n", holes, lengths);
	CHECK_INT_EQ(lengths, 16);
	for (size_t k = 0; k < sizeof(ws) / sizeof(ws[0]); k++) {
		CHECK_INT_EQ(om_synth_run(s, ws[k], NULL), 0);
		bad += both_kernels(s, kernel, ref, frame_out, &sb);
	}
	CHECK(sb.near > 0);
	CHECK_INT_EQ(bad, 0);
	om_scan_destroy(frame_out);
	om_scan_destroy(ref);
	om_synth_destroy(s);
	om_warp_destroy(w);
out_scan:
	om_scan_destroy(holed);
}

static void
avx2_matches_portable(void)
{
	simd_matches_portable(OM_KERNEL_AVX2, "AVX2");
}

static void
avx512_matches_portable(void)
{
	simd_matches_portable(OM_KERNEL_AVX512, "AVX-512");
}

static void
seam_avx2_matches_portable(void)
{
	seam_simd_matches_portable(OM_KERNEL_AVX2, "AVX2");
}

static void
seam_avx512_matches_portable(void)
{
	seam_simd_matches_portable(OM_KERNEL_AVX512, "AVX-512");
}

static void
holes_avx2_matches_portable(void)
{
	holes_simd_matches_portable(OM_KERNEL_AVX2, "AVX2");
}

static void
holes_avx512_matches_portable(void)
{
	holes_simd_matches_portable(OM_KERNEL_AVX512, "AVX-512");
}

static void
bad_calls_refused(void)
{
	struct om_scan *small;
	struct om_synth *fresh;
	const double w[OM_EXPR_COUNT] = { 0 };

	CHECK_INT_EQ(om_synth_create(warp, &fresh), 0);
	CHECK_INT_EQ(om_synth_frame(fresh, out, NULL), -EINVAL); /* no run */
	CHECK_INT_EQ(om_synth_run(fresh, w, NULL), 0);
	CHECK_INT_EQ(om_scan_create(COLS, ROWS - 1, &small), 0);
	CHECK_INT_EQ(om_synth_frame(fresh, small, NULL), -EINVAL);
	om_scan_destroy(small);
	om_synth_destroy(fresh);
}

int
main(void)
{
	struct om_landmarks lm;
	struct om_model model;
	struct om_warp_params params;

	scan = head_scan(COLS, ROWS);
	if (!scan || om_scan_create(COLS, ROWS, &out) < 0)
		return 1;
	head_landmarks(scan, &lm, false);
	head_model(scan, &model);
	om_warp_params_default(&params);
	if (om_warp_create(scan, &lm, &model, &params, &warp, NULL) < 0 ||
	    om_synth_create(warp, &synth) < 0)
		return 1;
	RUN(zero_weights_give_neutral);
	RUN(outside_is_neutral);
	RUN(opened_mouth_is_a_cavity);
	RUN(teeth_where_lips_part);
	RUN(surface_follows_points);
	RUN(xyz_displacements);
	RUN(avx2_matches_portable);
	RUN(avx512_matches_portable);
	RUN(seam_avx2_matches_portable);
	RUN(seam_avx512_matches_portable);
	RUN(holes_avx2_matches_portable);
	RUN(holes_avx512_matches_portable);
	RUN(bad_calls_refused);
	om_synth_destroy(synth);
	om_warp_destroy(warp);
	om_scan_destroy(out);
	om_scan_destroy(scan);
	return test_done();
}
