/*
 * Helpers shared by the benchmarks: thread CPU time, medians and the
 * single-core read bandwidth that bounds Psi alpha. Header-only (static
 * functions), like tests/test.h.
 */
#ifndef OM_BENCH_UTIL_H
#define OM_BENCH_UTIL_H

#include <immintrin.h>
#include <stdlib.h>
#include <time.h>

#include "core/folds.h"
#include "core/warp.h"

/* CPU time of this thread: the machine is shared, and time spent waiting
 * for a core is not ours. OPENBLAS_NUM_THREADS=1 keeps BLAS here. */
static inline double
bench_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
	return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static inline int
bench_cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

/* Median of t[0..n) (sorts t). */
static inline double
bench_median(double *t, int n)
{
	qsort(t, n, sizeof(*t), bench_cmp);
	return t[n / 2];
}

/*
 * Frame f of the benchmarks' animation of `frames` (a blend changing every
 * frame, as in steady animation: happiness rising, surprise falling): the
 * per-frame solve, then the frame into out (drawn by folds when not NULL).
 * Returns the time it started, with the solve's seconds in *solve.
 */
static inline double
bench_animate(struct om_synth *synth, struct om_folds *folds,
	      struct om_scan *out, int rect[4], int f, int frames,
	      double *solve)
{
	double w[OM_EXPR_COUNT] = { 0 }, t0;

	w[OM_EXPR_HAPPINESS] = 0.25 + 1.5 * f / frames;
	w[OM_EXPR_SURPRISE] = 1.0 - 0.5 * f / frames;
	t0 = bench_now();
	om_synth_run(synth, w, NULL);
	*solve = bench_now() - t0;
	if (folds)
		om_folds_apply(folds, synth, out, rect);
	else
		om_synth_frame(synth, out, rect);
	return t0;
}

__attribute__((target("avx2"))) static inline float
bench_sum_avx2(const float *buf, size_t n)
{
	__m256 a = _mm256_setzero_ps(), b = a, c = a, d = a;
	float t[8];

	for (size_t i = 0; i + 32 <= n; i += 32) {
		/* as Psi alpha does (PSI_PREFETCH): the bound is then what one
		 * core reads at best, not what the hardware prefetcher gives */
		_mm_prefetch((const char *)(buf + i) + 8192, _MM_HINT_T0);
		_mm_prefetch((const char *)(buf + i) + 8192 + 64, _MM_HINT_T0);
		a = _mm256_add_ps(a, _mm256_load_ps(buf + i));
		b = _mm256_add_ps(b, _mm256_load_ps(buf + i + 8));
		c = _mm256_add_ps(c, _mm256_load_ps(buf + i + 16));
		d = _mm256_add_ps(d, _mm256_load_ps(buf + i + 24));
	}
	_mm256_storeu_ps(t, _mm256_add_ps(_mm256_add_ps(a, b),
					  _mm256_add_ps(c, d)));
	return t[0] + t[1] + t[2] + t[3] + t[4] + t[5] + t[6] + t[7];
}

static inline float
bench_sum(const float *buf, size_t n)
{
	float s[8] = { 0 };

	if (__builtin_cpu_supports("avx2"))
		return bench_sum_avx2(buf, n);
	for (size_t i = 0; i + 8 <= n; i += 8)
		for (int k = 0; k < 8; k++)
			s[k] += buf[i + k];
	return s[0] + s[1] + s[2] + s[3] + s[4] + s[5] + s[6] + s[7];
}

/* Median of 7 streaming sums over 256 MB (more than any cache): bytes per
 * second, or 0 when out of memory. */
static inline double
bench_bandwidth(void)
{
	size_t n = (256u << 20) / sizeof(float);
	float *buf = aligned_alloc(64, n * sizeof(float));
	double bw[7];
	volatile float sink = 0;

	if (!buf)
		return 0;
	for (size_t i = 0; i < n; i++)
		buf[i] = (float)(i & 7);
	for (int k = 0; k < 7; k++) {
		double t0 = bench_now();

		sink += bench_sum(buf, n);
		bw[k] = n * sizeof(float) / (bench_now() - t0);
	}
	(void)sink;
	free(buf);
	return bench_median(bw, 7);
}

#endif
