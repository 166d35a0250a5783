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
#include "core/preview.h"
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


int
cli_preview_enrolment(const char *path, const struct om_scan *scan,
		      const struct om_landmarks *lm,
		      const struct om_model *model, const struct om_log *log)
{
	struct om_preview pv;
	struct cli_image img = { 0, 0, NULL };
	int ret;

	ret = om_preview_expressions(scan, lm, model, scan->cols / 3, &pv,
				     log);
	if (ret < 0)
		return ret;
	img.width = scan->cols;
	img.height = scan->rows + 2 * pv.height;
	img.rgb = calloc((size_t)img.width * img.height, 3);
	if (!img.rgb) {
		om_preview_fini(&pv);
		return -ENOMEM;
	}
	draw_landmarks(&img, scan, lm);
	/* two rows of three: anger, disgust, fear; happiness, sadness,
	 * surprise */
	for (int e = 0; e < OM_EXPR_COUNT; e++)
		for (int y = 0; y < pv.height; y++)
			memcpy(img.rgb + 3 * ((size_t)(scan->rows + (e / 3) *
				pv.height + y) * img.width + (e % 3) *
				pv.width), pv.rgb[e] + 3 * (size_t)y * pv.width,
			       3 * (size_t)pv.width);
	ret = png_write_rgb(path, img.width, img.height, img.rgb);
	free(img.rgb);
	om_preview_fini(&pv);
	return ret;
}
