/*
 * Benchmark of the warp on a 512 x 450 synthetic head, one core: precompute,
 * region and Psi size, per-frame displacement and full frame (medians),
 * the naive per-pixel evaluation of eq. 4, and the memory read bandwidth
 * that bounds Psi alpha. Prints figures; asserts nothing about time.
 */
#include "config.h"

#include <immintrin.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "core/warp.h"
#include "unit/head_fixture.h"

/* CPU time of this thread: the machine is shared, and time spent waiting
 * for a core is not the warp's. OPENBLAS_NUM_THREADS=1 keeps BLAS here. */
static double
now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
	return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static int
cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

static double
median(double *t, int n)
{
	qsort(t, n, sizeof(*t), cmp);
	return t[n / 2];
}

__attribute__((target("avx2"))) static float
stream_sum_avx2(const float *buf, size_t n)
{
	__m256 a = _mm256_setzero_ps(), b = a, c = a, d = a;

	for (size_t i = 0; i + 32 <= n; i += 32) {
		a = _mm256_add_ps(a, _mm256_load_ps(buf + i));
		b = _mm256_add_ps(b, _mm256_load_ps(buf + i + 8));
		c = _mm256_add_ps(c, _mm256_load_ps(buf + i + 16));
		d = _mm256_add_ps(d, _mm256_load_ps(buf + i + 24));
	}
	a = _mm256_add_ps(_mm256_add_ps(a, b), _mm256_add_ps(c, d));
	float t[8];

	_mm256_storeu_ps(t, a);
	return t[0] + t[1] + t[2] + t[3] + t[4] + t[5] + t[6] + t[7];
}

static float
stream_sum(const float *buf, size_t n)
{
	float s[8] = { 0 };

	if (__builtin_cpu_supports("avx2"))
		return stream_sum_avx2(buf, n);
	for (size_t i = 0; i + 8 <= n; i += 8)
		for (int k = 0; k < 8; k++)
			s[k] += buf[i + k];
	return s[0] + s[1] + s[2] + s[3] + s[4] + s[5] + s[6] + s[7];
}

/* Best of several streaming sums over 256 MB: bytes per second. */
static double
bandwidth(void)
{
	size_t n = (256u << 20) / sizeof(float);
	float *buf = aligned_alloc(64, n * sizeof(float)), sink = 0;
	double best = 0;

	if (!buf)
		return 0;
	for (size_t i = 0; i < n; i++)
		buf[i] = (float)(i & 7);
	for (int k = 0; k < 5; k++) {
		double t0 = now();

		sink += stream_sum(buf, n);
		double bw = n * sizeof(float) / (now() - t0);

		if (bw > best)
			best = bw;
	}
	free(buf);
	if (sink == 0.5f)	/* keep the sums */
		printf(" ");
	return best;
}

int
main(void)
{
	struct om_scan *scan = head_scan(512, 450), *out;
	struct om_landmarks lm;
	struct om_model model;
	struct om_warp_params params;
	struct om_warp *warp = NULL;
	struct om_synth *synth;
	double t[64], pre, disp_t, frame_t, direct_t, bw, bound;
	float *direct;
	enum { FRAMES = 101 };
	int rect[4];
	double tf[FRAMES], td[FRAMES];

	if (!scan || om_scan_create(512, 450, &out) < 0)
		return 1;
	head_landmarks(scan, &lm, false);
	head_model(scan, &model);
	om_warp_params_default(&params);
	for (int k = 0; k < 3; k++) {
		double t0 = now();

		if (warp)
			om_warp_destroy(warp);
		if (om_warp_create(scan, &lm, &model, &params, &warp, NULL) < 0)
			return 1;
		t[k] = now() - t0;
	}
	pre = median(t, 3);
	if (om_synth_create(warp, &synth) < 0)
		return 1;
	for (int f = 0; f < FRAMES; f++) {
		double w[OM_EXPR_COUNT] = { 0 }, t0;

		w[OM_EXPR_HAPPINESS] = 0.25 + 1.5 * f / FRAMES;
		w[OM_EXPR_SURPRISE] = 1.0 - 0.5 * f / FRAMES;
		t0 = now();
		om_synth_run(synth, w, NULL);
		td[f] = now() - t0;
		om_synth_frame(synth, out, rect);
		tf[f] = now() - t0;
	}
	struct om_synth_stats st;

	om_synth_stats(synth, &st);
	disp_t = median(td, FRAMES);
	frame_t = median(tf, FRAMES);

	direct = malloc((size_t)512 * 450 * 3 * sizeof(float));
	{
		double w[OM_EXPR_COUNT] = { 0, 0, 0, 1, 0, 0 };
		double t0 = now();

		om_synth_direct(synth, w, direct, NULL);
		direct_t = now() - t0;
	}
	bw = bandwidth();
	bound = om_warp_psi_bytes(warp) / bw;

	printf("scan                   512 x 450 synthetic head, domain %s, "
	       "threshold %.3g mm\n", om_domain_name(params.domain),
	       params.threshold_mm);
	printf("precompute             %.1f ms\n", pre * 1e3);
	printf("region                 %zu vertices\n", om_warp_region_size(warp));
	printf("Psi                    %.1f MB\n", om_warp_psi_bytes(warp) / 1e6);
	printf("displacement / frame   %.3f ms (median of %d)\n", disp_t * 1e3,
	       FRAMES);
	printf("full frame             %.3f ms (median of %d)\n", frame_t * 1e3,
	       FRAMES);
	printf("raster part            %.3f ms\n", (frame_t - disp_t) * 1e3);
	printf("last frame             %zu still, %zu resampled, %zu rasterised "
	       "vertices, %zu quads\n", st.still, st.resampled, st.rasterised,
	       st.quads);
	printf("direct eq. 4           %.1f ms (%.0f x the displacement, %.0f x "
	       "the full frame)\n", direct_t * 1e3, direct_t / disp_t,
	       direct_t / frame_t);
	printf("read bandwidth         %.2f GB/s (one core, streaming sum)\n",
	       bw / 1e9);
	printf("Psi / bandwidth        %.3f ms; displacement is %.2f x that\n",
	       bound * 1e3, disp_t / bound);
	free(direct);
	om_synth_destroy(synth);
	om_warp_destroy(warp);
	om_scan_destroy(out);
	om_scan_destroy(scan);
	return 0;
}
