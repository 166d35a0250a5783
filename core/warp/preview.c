/*
 * The six expression previews of an enrolment (core/preview.h).
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/color.h"
#include "core/preview.h"
#include "core/warp.h"

/* The face: the box of the enrolled points but the ears, widened. */
static void
face_box(const struct om_scan *scan, const struct om_landmarks *lm,
	 int box[4])
{
	double lo[2] = { 1e30, 1e30 }, hi[2] = { -1e30, -1e30 }, wc, hr;

	for (int id = 0; id < OM_LANDMARK_COUNT; id++)
		for (int k = 0; k < 2; k++)
			if (lm->present[id] && om_landmark_is_enrolled(id) &&
			    id != OM_LM_E_R && id != OM_LM_E_L) {
				lo[k] = fmin(lo[k], lm->p[id][k]);
				hi[k] = fmax(hi[k], lm->p[id][k]);
			}
	wc = hi[0] - lo[0];
	hr = hi[1] - lo[1];
	box[0] = (int)fmax(0, lo[0] - 0.9 * wc);
	box[2] = (int)fmin(scan->cols, hi[0] + 0.9 * wc);
	box[1] = (int)fmax(0, lo[1] - 1.1 * hr);
	box[3] = (int)fmin(scan->rows, hi[1] + 0.7 * hr);
	if (box[2] <= box[0])
		box[2] = box[0] + 1;
	if (box[3] <= box[1])
		box[3] = box[1] + 1;
}

/* The box [x0, x1) x [y0, y1) of `src` (cols wide, linear RGB) scaled to
 * w x h by box averaging, into `dst` (sRGB). */
static void
shrink(uint8_t *dst, int w, int h, const float *src, int cols,
       const int box[4])
{
	int x0 = box[0], y0 = box[1], x1 = box[2], y1 = box[3];

	for (int y = 0; y < h; y++)
		for (int x = 0; x < w; x++) {
			int sx0 = x0 + x * (x1 - x0) / w,
			    sx1 = x0 + (x + 1) * (x1 - x0) / w,
			    sy0 = y0 + y * (y1 - y0) / h,
			    sy1 = y0 + (y + 1) * (y1 - y0) / h;
			double acc[3] = { 0, 0, 0 };
			int n = 0;

			if (sx1 <= sx0)
				sx1 = sx0 + 1;
			if (sy1 <= sy0)
				sy1 = sy0 + 1;
			for (int sy = sy0; sy < sy1; sy++)
				for (int sx = sx0; sx < sx1; sx++, n++)
					for (int k = 0; k < 3; k++)
						acc[k] += src[3 * ((size_t)sy *
							cols + sx) + k];
			for (int k = 0; k < 3; k++)
				dst[3 * ((size_t)y * w + x) + k] =
					om_srgb8(acc[k] / n);
		}
}

int
om_preview_expressions(const struct om_scan *scan,
		       const struct om_landmarks *lm,
		       const struct om_model *model, int width,
		       struct om_preview *out, const struct om_log *log)
{
	struct om_warp_params params;
	struct om_warp *warp = NULL;
	struct om_synth *synth = NULL;
	struct om_scan *frame = NULL;
	struct om_preview p;
	int box[4], ret;

	memset(&p, 0, sizeof(p));
	if (width < 1 || width > scan->cols) {
		om_log_error(log, "preview: width %d: expected 1 .. %d", width,
			     scan->cols);
		return -EINVAL;
	}
	face_box(scan, lm, box);
	p.width = width;
	p.height = (int)lrint((double)width * (box[3] - box[1]) /
			      (box[2] - box[0]));
	if (p.height < 1)
		p.height = 1;
	om_warp_params_default(&params);
	ret = om_warp_create(scan, lm, model, &params, &warp, log);
	if (ret == 0)
		ret = om_synth_create(warp, &synth);
	if (ret == 0)
		ret = om_scan_create(scan->cols, scan->rows, &frame);
	for (int e = 0; ret == 0 && e < OM_EXPR_COUNT; e++) {
		double w[OM_EXPR_COUNT] = { 0 };

		w[e] = 1.0;
		p.rgb[e] = malloc((size_t)p.width * p.height * 3);
		if (!p.rgb[e]) {
			ret = -ENOMEM;
			break;
		}
		ret = om_synth_run(synth, w, log);
		if (ret == 0)
			ret = om_synth_frame(synth, frame, NULL);
		if (ret == 0)
			shrink(p.rgb[e], p.width, p.height, frame->rgb,
			       scan->cols, box);
	}
	om_scan_destroy(frame);
	om_synth_destroy(synth);
	om_warp_destroy(warp);
	if (ret < 0) {
		om_preview_fini(&p);
		return ret;
	}
	*out = p;
	return 0;
}

void
om_preview_fini(struct om_preview *p)
{
	for (int e = 0; e < OM_EXPR_COUNT; e++)
		free(p->rgb[e]);
	memset(p, 0, sizeof(*p));
}
