/*
 * Preview pictures of a scan (preview.h): its colour image with landmarks,
 * and with the six expressions warped from it.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/color.h"
#include "core/warp.h"
#include "image_io.h"
#include "png_io.h"
#include "preview.h"

/* The colour image into the first scan->rows rows of img (as wide as the
 * scan), each landmark a small cross (red, enrolled yellow). */
static void
draw_landmarks(struct cli_image *img, const struct om_scan *scan,
	       const struct om_landmarks *lm)
{
	size_t n = (size_t)scan->cols * (size_t)scan->rows;

	for (size_t i = 0; i < 3 * n; i++)
		img->rgb[i] = om_srgb8(scan->rgb[i]);
	for (int id = 0; lm && id < OM_POINT_MAX; id++) {
		int c = (int)lrint(lm->p[id][0]), r = (int)lrint(lm->p[id][1]);
		bool yes = om_landmark_is_enrolled(id);

		if (!lm->present[id])
			continue;
		for (int d = -3; d <= 3; d++) {
			int px[2][2] = { { c + d, r }, { c, r + d } };

			for (int k = 0; k < 2; k++) {
				int x = px[k][0], y = px[k][1];
				uint8_t *p;

				if (x < 0 || y < 0 || x >= scan->cols ||
				    y >= scan->rows)
					continue;
				p = img->rgb + 3 * ((size_t)y * scan->cols + x);
				p[0] = 255;
				p[1] = yes ? 255 : 0;
				p[2] = 0;
			}
		}
	}
}

int
cli_preview_landmarks(const char *path, const struct om_scan *scan,
		      const struct om_landmarks *lm)
{
	struct cli_image img = { scan->cols, scan->rows, NULL };
	int ret;

	img.rgb = malloc((size_t)scan->cols * scan->rows * 3);
	if (!img.rgb)
		return -ENOMEM;
	draw_landmarks(&img, scan, lm);
	ret = png_write_rgb(path, img.width, img.height, img.rgb);
	free(img.rgb);
	return ret;
}


/* Pastes the box [x0, x1) x [y0, y1) of `src` (cols x rows, linear RGB)
 * into `dst` at (dx, dy), scaled to w x h by box averaging. */
static void
paste(struct cli_image *dst, int dx, int dy, int w, int h, const float *src,
      int cols, int x0, int y0, int x1, int y1)
{
	for (int y = 0; y < h; y++)
		for (int x = 0; x < w; x++) {
			int sx0 = x0 + x * (x1 - x0) / w,
			    sx1 = x0 + (x + 1) * (x1 - x0) / w,
			    sy0 = y0 + y * (y1 - y0) / h,
			    sy1 = y0 + (y + 1) * (y1 - y0) / h;
			double acc[3] = { 0, 0, 0 };
			int n = 0;
			uint8_t *p;

			if (sx1 <= sx0)
				sx1 = sx0 + 1;
			if (sy1 <= sy0)
				sy1 = sy0 + 1;
			for (int sy = sy0; sy < sy1; sy++)
				for (int sx = sx0; sx < sx1; sx++, n++)
					for (int k = 0; k < 3; k++)
						acc[k] += src[3 * ((size_t)sy *
							cols + sx) + k];
			if (dx + x >= dst->width || dy + y >= dst->height)
				continue;
			p = dst->rgb + 3 * ((size_t)(dy + y) * dst->width +
					    dx + x);
			for (int k = 0; k < 3; k++)
				p[k] = om_srgb8((float)(acc[k] / n));
		}
}

int
cli_preview_enrolment(const char *path, const struct om_scan *scan,
		      const struct om_landmarks *lm,
		      const struct om_model *model, const struct om_log *log)
{
	struct om_warp_params params;
	struct om_warp *warp = NULL;
	struct om_synth *synth = NULL;
	struct om_scan *out = NULL;
	struct cli_image img = { 0, 0, NULL };
	double lo[2] = { 1e30, 1e30 }, hi[2] = { -1e30, -1e30 };
	int box[4], tw, th, ret = -ENOMEM;
	/* the face: the box of the enrolled points but the ears, widened */
	for (int id = 0; id < OM_LANDMARK_COUNT; id++)
		for (int k = 0; k < 2; k++)
			if (lm->present[id] && om_landmark_is_enrolled(id) &&
			    id != OM_LM_E_R && id != OM_LM_E_L) {
				lo[k] = fmin(lo[k], lm->p[id][k]);
				hi[k] = fmax(hi[k], lm->p[id][k]);
			}
	{
		double wc = hi[0] - lo[0], hr = hi[1] - lo[1];

		box[0] = (int)fmax(0, lo[0] - 0.9 * wc);
		box[2] = (int)fmin(scan->cols, hi[0] + 0.9 * wc);
		box[1] = (int)fmax(0, lo[1] - 1.1 * hr);
		box[3] = (int)fmin(scan->rows, hi[1] + 0.7 * hr);
	}
	tw = scan->cols / 3;
	th = (int)lrint((double)tw * (box[3] - box[1]) /
			(double)(box[2] - box[0] > 0 ? box[2] - box[0] : 1));
	img.width = scan->cols;
	img.height = scan->rows + 2 * th;
	img.rgb = calloc((size_t)img.width * img.height, 3);
	if (!img.rgb)
		goto out;
	draw_landmarks(&img, scan, lm);
	om_warp_params_default(&params);
	ret = om_warp_create(scan, lm, model, &params, &warp, log);
	if (ret < 0)
		goto out;
	ret = om_synth_create(warp, &synth);
	if (ret == 0)
		ret = om_scan_create(scan->cols, scan->rows, &out);
	if (ret < 0)
		goto out;
	for (int e = 0; e < OM_EXPR_COUNT; e++) {
		double w[OM_EXPR_COUNT] = { 0 };

		w[e] = 1.0;
		ret = om_synth_run(synth, w, log);
		if (ret == 0)
			ret = om_synth_frame(synth, out, NULL);
		if (ret < 0)
			goto out;
		paste(&img, (e % 3) * tw, scan->rows + (e / 3) * th, tw, th,
		      out->rgb, scan->cols, box[0], box[1], box[2], box[3]);
	}
	ret = png_write_rgb(path, img.width, img.height, img.rgb);
out:
	free(img.rgb);
	om_scan_destroy(out);
	om_synth_destroy(synth);
	om_warp_destroy(warp);
	return ret;
}
