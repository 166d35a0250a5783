/*
 * Latency statistics of `omote load`: a fixed-size log-linear histogram of
 * microsecond samples (exact below 1024 us, then 1/512 relative precision),
 * so that memory stays constant however many frames arrive.
 */
#ifndef OM_LATENCY_H
#define OM_LATENCY_H

#include <stdint.h>

#define LATENCY_SUB 512			/* buckets per power of two */
#define LATENCY_MAX_POW 40		/* up to 2^40 us (12 days) */
#define LATENCY_BUCKETS (2 * LATENCY_SUB + (LATENCY_MAX_POW - 10) * LATENCY_SUB)

struct latency {
	uint64_t count;
	uint64_t min_us, max_us;	/* exact */
	double sum_us;
	uint64_t bucket[LATENCY_BUCKETS];
};

/* Empties the histogram (caller's storage; about 130 KiB). */
void latency_init(struct latency *l);

/* Adds one sample; values above 2^40 us are clamped into the last bucket. */
void latency_add(struct latency *l, uint64_t us);

/*
 * The q-quantile (0 < q <= 1, nearest rank: the smallest recorded value v
 * with at least q * count samples <= v), in us; within 1/512 of the true
 * sample, never above max_us. 0 for an empty histogram.
 */
double latency_quantile(const struct latency *l, double q);

/* Mean in us; 0 when empty. */
double latency_mean(const struct latency *l);

#endif
