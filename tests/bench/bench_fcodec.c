/*
 * FRAME bytes per frame, RAW against FRAME_PACKED, in steady animation on
 * the demo avatar (the weights omote load publishes at 30 Hz), with the
 * server's own synthesis and encoders (server/engine.c, server/codec.c):
 * encode CPU ms (key and delta, key alone, delta alone: a steady viewer's
 * cost, keys being coded only for viewers that need one), the decoded
 * colour's error, the alternative of coding colour losslessly (the
 * range's prediction per channel + zlib), and the delta residuals' deflate
 * alone: core's om_fcodec_rle_deflate against zlib's Z_RLE (level 1).
 *   bench_fcodec [--frames N] [--quality Q]
 */
#include "config.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <zlib.h>

#include "core/model.h"
#include "fcodec.h"
#include "codec.h"
#include "engine.h"
#include "omote.pb-c.h"
#include "bench/bench_util.h"

static void *
slurp(const char *path, size_t *len)
{
	FILE *f = fopen(path, "rb");
	char *buf = NULL;
	long n;

	if (!f)
		return NULL;
	if (fseek(f, 0, SEEK_END) == 0 && (n = ftell(f)) >= 0 &&
	    fseek(f, 0, SEEK_SET) == 0 && (buf = malloc((size_t)n + 1)) &&
	    fread(buf, 1, (size_t)n, f) == (size_t)n) {
		buf[n] = '\0';
		*len = (size_t)n;
	} else {
		free(buf);
		buf = NULL;
	}
	fclose(f);
	return buf;
}

/* Lossless colour, for comparison: per channel, the difference against
 * the base predicted from the left, mod 256, zlib level 1. Bytes. */
static size_t
lossless_rgb(const struct srv_output *o, const struct srv_output *base,
	     const struct om_fcodec_rect *r)
{
	size_t n = (size_t)r->w * r->h * 3, cols = (size_t)o->cols;
	uint8_t *res = malloc(n + 1), *z;
	uLongf cap = compressBound((uLong)n);

	z = malloc(cap);
	for (size_t y = 0; y < r->h; y++)
		for (size_t x = 0; x < r->w; x++)
			for (int k = 0; k < 3; k++) {
				size_t i = 3 * ((r->y + y) * cols + r->x + x) + k;
				int d = o->rgb[i] - (base ? base->rgb[i] : 0);
				int p = x ? o->rgb[i - 3] -
					(base ? base->rgb[i - 3] : 0) : 0;

				res[3 * (y * r->w + x) + k] = (uint8_t)(d - p);
			}
	compress2(z, &cap, res, (uLong)n, 1);
	free(res);
	free(z);
	return cap;
}

/* zlib's Z_RLE at level 1 on the n bytes `in` (what deltas used before
 * om_fcodec_rle_deflate): bytes out. */
static size_t
zlib_rle(const uint8_t *in, size_t n)
{
	z_stream zs = { 0 };
	uLong cap = deflateBound(&zs, (uLong)n) + 1024;
	uint8_t *z = malloc(cap);
	size_t len;

	deflateInit2(&zs, 1, Z_DEFLATED, 15, 8, Z_RLE);
	zs.next_in = (Bytef *)in;
	zs.avail_in = (uInt)n;
	zs.next_out = z;
	zs.avail_out = (uInt)cap;
	deflate(&zs, Z_FINISH);
	len = zs.total_out;
	deflateEnd(&zs);
	free(z);
	return len;
}

static int
cmp_size(const void *a, const void *b)
{
	size_t x = *(const size_t *)a, y = *(const size_t *)b;

	return (x > y) - (x < y);
}

static size_t
median_size(size_t *v, int n)
{
	qsort(v, (size_t)n, sizeof(*v), cmp_size);
	return v[n / 2];
}

/* Applies a packed Frame message to the viewer's picture. */
static int
apply(struct om_fcodec_image *img, const struct srv_msg *m)
{
	Omote__V1__Envelope *env = omote__v1__envelope__unpack(NULL, m->len,
		srv_msg_payload(m));
	const Omote__V1__Frame *f = env ? env->frame : NULL;
	struct om_fcodec_frame ff;
	int rc;

	if (!f)
		return -1;
	ff = (struct om_fcodec_frame){
		.codec = (enum om_fcodec)f->codec, .key = f->key,
		.rect = { f->x, f->y, f->width, f->height },
		.range = f->range.data, .range_len = f->range.len,
		.rgb = f->rgb.data, .rgb_len = f->rgb.len,
	};
	rc = om_fcodec_apply(img, &ff, NULL);
	omote__v1__envelope__free_unpacked(env, NULL);
	return rc;
}

int
main(int argc, char **argv)
{
	struct srv_profile p = { .domain = "image" };
	struct srv_engine *e = NULL;
	struct srv_synth *sy = NULL;
	struct srv_geometry geo;
	struct srv_output *prev = NULL;
	int frames = 31, code;
	char msg[256];
	size_t *raw, *pk, *pd, *ll, *llk, *rd, *jd, *zr, *rr;
	double *t_pack, *t_key, *t_delta, *t_range, *t_rgb, *t_dec, *t_ll;
	double *t_zr, *t_rr;
	double mean_sum = 0;
	long worst = 0;
	size_t npx;
	struct om_fcodec_image view;
	struct om_warp *full = NULL;

	for (int i = 1; i + 1 < argc; i += 2)
		if (!strcmp(argv[i], "--frames"))
			frames = atoi(argv[i + 1]) > 2 ? atoi(argv[i + 1]) : 3;
	p.scan = slurp(OMOTE_SRC_DATADIR "/demo/scan.exr", &p.scan_len);
	p.landmarks = slurp(OMOTE_SRC_DATADIR "/demo/landmarks.tsv",
			    &p.landmarks_len);
	p.model = slurp(OMOTE_SRC_DATADIR "/" OM_MODEL_DEFAULT_FILE, &p.model_len);
	if (!p.scan || !p.landmarks || !p.model ||
	    srv_engine_create(&p, NULL, 0, NULL, NULL, &e, &code, msg,
			      sizeof(msg)) < 0 ||
	    srv_engine_full_build(e, &full, msg, sizeof(msg)) < 0 ||
	    (srv_engine_full_set(e, full), srv_synth_create(e, &sy)) < 0) {
		fprintf(stderr, "bench_fcodec: cannot load the demo avatar\n");
		return 1;
	}
	srv_engine_geometry(e, &geo);
	npx = (size_t)geo.cols * geo.rows;
	view = (struct om_fcodec_image){ (uint32_t)geo.cols,
		(uint32_t)geo.rows, calloc(npx, 2), calloc(npx, 3) };
	raw = calloc((size_t)frames, sizeof(*raw));
	pk = calloc((size_t)frames, sizeof(*pk));
	pd = calloc((size_t)frames, sizeof(*pd));
	ll = calloc((size_t)frames, sizeof(*ll));
	llk = calloc((size_t)frames, sizeof(*llk));
	rd = calloc((size_t)frames, sizeof(*rd));
	jd = calloc((size_t)frames, sizeof(*jd));
	zr = calloc((size_t)frames, sizeof(*zr));
	rr = calloc((size_t)frames, sizeof(*rr));
	t_zr = calloc((size_t)frames, sizeof(double));
	t_rr = calloc((size_t)frames, sizeof(double));
	t_ll = calloc((size_t)frames, sizeof(double));
	t_pack = calloc((size_t)frames, sizeof(double));
	t_key = calloc((size_t)frames, sizeof(double));
	t_delta = calloc((size_t)frames, sizeof(double));
	t_range = calloc((size_t)frames, sizeof(double));
	t_rgb = calloc((size_t)frames, sizeof(double));
	t_dec = calloc((size_t)frames, sizeof(double));
	for (int f = 0; f < frames; f++) {
		double s = f / 30.0, w[OM_EXPR_COUNT] = { 0 }, t0;
		struct srv_output *o = calloc(1, sizeof(*o));
		struct srv_msg *rawm, *key = NULL, *delta = NULL, *k2, *d2;
		struct om_fcodec_image cur, base;
		struct om_fcodec_rect r;
		uint8_t *buf;
		size_t len;
		long sum = 0, cnt = 0;

		/* clients/cmd_load.c's publisher */
		w[3] = 0.6 + 0.6 * sin(2.1 * s);
		w[5] = 0.6 + 0.6 * cos(1.3 * s);
		w[4] = 0.2 + 0.2 * sin(0.7 * s);
		o->refs = 1;
		o->frame_no = (uint64_t)f + 1;
		o->cols = geo.cols;
		o->rows = geo.rows;
		o->range = malloc(npx * 2);
		o->rgb = malloc(npx * 3);
		if (srv_synth_run(sy, w, o->range, o->rgb, NULL) < 0)
			return 1;
		rawm = srv_codec_frame(o, prev);
		raw[f] = rawm->len;
		srv_msg_unref(rawm);
		t0 = bench_now();
		if (srv_codec_frames_packed(o, prev, true, &key, &delta) < 0)
			return 1;
		t_pack[f] = bench_now() - t0;
		t0 = bench_now();
		srv_codec_frames_packed(o, NULL, true, &k2, &d2);
		t_key[f] = bench_now() - t0;
		srv_msg_unref(k2);
		/* what a steady viewer costs: keys only when one is needed */
		t0 = bench_now();
		srv_codec_frames_packed(o, prev, false, &k2, &d2);
		t_delta[f] = bench_now() - t0;
		srv_msg_unref(d2);
		pk[f] = key->len;
		pd[f] = delta ? delta->len : key->len;
		/* the parts, on the delta's rectangle */
		cur = (struct om_fcodec_image){ (uint32_t)o->cols,
			(uint32_t)o->rows, o->range, o->rgb };
		if (prev)
			base = (struct om_fcodec_image){ (uint32_t)o->cols,
				(uint32_t)o->rows, prev->range, prev->rgb };
		om_fcodec_rect(&cur, prev ? &base : NULL, &r);
		t0 = bench_now();
		om_fcodec_range_pack(&cur, prev ? &base : NULL, &r,
				     OM_FCODEC_ZLIB_LEVEL, &buf, &len, NULL);
		t_range[f] = bench_now() - t0;
		rd[f] = len;
		if (prev) {	/* the residuals again, for deflate alone */
			uLongf n = 3 * (uLongf)r.w * r.h + 1;
			uint8_t *res = malloc(n), *z;
			size_t zl;

			if (uncompress(res, &n, buf, (uLong)len) != Z_OK)
				return 1;
			t0 = bench_now();
			zr[f] = zlib_rle(res, n);
			t_zr[f] = bench_now() - t0;
			t0 = bench_now();
			if (om_fcodec_rle_deflate(res, n, OM_KERNEL_AUTO, &z,
						  &zl) < 0)
				return 1;
			t_rr[f] = bench_now() - t0;
			rr[f] = zl;
			free(z);
			free(res);
		}
		free(buf);
		t0 = bench_now();
		om_fcodec_rgb_pack(&cur, &r, OM_FCODEC_JPEG_QUALITY, &buf, &len,
				   NULL);
		t_rgb[f] = bench_now() - t0;
		jd[f] = len;
		free(buf);
		t0 = bench_now();
		ll[f] = lossless_rgb(o, prev, &r);
		t_ll[f] = bench_now() - t0;
		om_fcodec_rect(&cur, NULL, &r);
		llk[f] = lossless_rgb(o, NULL, &r);
		/* a viewer decoding the deltas: range exact, colour error */
		t0 = bench_now();
		if (apply(&view, delta ? delta : key) < 0)
			return 1;
		t_dec[f] = bench_now() - t0;
		if (memcmp(view.range, o->range, npx * 2)) {
			fprintf(stderr, "bench_fcodec: range not exact\n");
			return 1;
		}
		for (size_t i = 0; i < npx; i++)
			for (int k = 0; o->range[i] && k < 3; k++) {
				long d = labs((long)view.rgb[3 * i + k] -
					      o->rgb[3 * i + k]);

				worst = d > worst ? d : worst;
				sum += d;
				cnt++;
			}
		mean_sum += (double)sum / (double)cnt;
		srv_msg_unref(key);
		srv_msg_unref(delta);
		srv_output_unref(prev);
		prev = o;
	}
	/* frame 0 is the first key: steady state is frames 1.. */
	printf("{\"avatar\": \"demo\", \"cols\": %d, \"rows\": %d, "
	       "\"frames\": %d, \"zlib_level\": %d, \"jpeg_quality\": %d,\n"
	       " \"raw_delta_bytes\": %zu, \"packed_delta_bytes\": %zu, "
	       "\"packed_key_bytes\": %zu, \"ratio\": %.2f,\n"
	       " \"range_delta_bytes\": %zu, \"jpeg_delta_bytes\": %zu, "
	       "\"lossless_rgb_delta_bytes\": %zu, "
	       "\"lossless_rgb_key_bytes\": %zu, \"lossless_rgb_ms\": %.2f,\n"
	       " \"encode_key_and_delta_ms\": %.2f, \"encode_key_ms\": %.2f, "
	       "\"encode_delta_ms\": %.2f, "
	       "\"range_ms\": %.2f, \"jpeg_ms\": %.2f, \"decode_ms\": %.2f,\n"
	       " \"rgb_max_error\": %ld, \"rgb_mean_error\": %.3f,\n"
	       " \"residual_deflate_ms\": %.2f, \"residual_deflate_bytes\": %zu, "
	       "\"residual_zlib_rle_ms\": %.2f, "
	       "\"residual_zlib_rle_bytes\": %zu}\n",
	       geo.cols, geo.rows, frames, OM_FCODEC_ZLIB_LEVEL,
	       OM_FCODEC_JPEG_QUALITY, median_size(raw + 1, frames - 1),
	       median_size(pd + 1, frames - 1), median_size(pk + 1, frames - 1),
	       (double)median_size(raw + 1, frames - 1) /
	       (double)median_size(pd + 1, frames - 1),
	       median_size(rd + 1, frames - 1), median_size(jd + 1, frames - 1),
	       median_size(ll + 1, frames - 1), median_size(llk, frames),
	       1e3 * bench_median(t_ll + 1, frames - 1),
	       1e3 * bench_median(t_pack + 1, frames - 1),
	       1e3 * bench_median(t_key, frames),
	       1e3 * bench_median(t_delta + 1, frames - 1),
	       1e3 * bench_median(t_range + 1, frames - 1),
	       1e3 * bench_median(t_rgb + 1, frames - 1),
	       1e3 * bench_median(t_dec + 1, frames - 1), worst,
	       mean_sum / frames, 1e3 * bench_median(t_rr + 1, frames - 1),
	       median_size(rr + 1, frames - 1),
	       1e3 * bench_median(t_zr + 1, frames - 1),
	       median_size(zr + 1, frames - 1));
	srv_output_unref(prev);
	srv_synth_destroy(sy);
	srv_engine_destroy(e);
	free(p.scan);
	free(p.landmarks);
	free(p.model);
	free(view.range);
	free(view.rgb);
	return 0;
}
