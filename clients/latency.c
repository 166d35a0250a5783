/*
 * Log-linear latency histogram (clients/latency.h). Bucket i < 1024 holds
 * exactly the value i; above, each power of two [2^b, 2^(b+1)) is cut into
 * 512 equal buckets, so a bucket's width is at most 1/512 of its values.
 */
#include "config.h"

#include <math.h>
#include <string.h>

#include "latency.h"

void
latency_init(struct latency *l)
{
	memset(l, 0, sizeof(*l));
}

static unsigned
bucket_of(uint64_t v)
{
	unsigned b, shift;

	if (v < 2 * LATENCY_SUB)
		return (unsigned)v;
	b = 63u - (unsigned)__builtin_clzll(v);		/* b >= 10 */
	if (b >= LATENCY_MAX_POW)
		return LATENCY_BUCKETS - 1;
	shift = b - 9;
	return 2 * LATENCY_SUB + (b - 10) * LATENCY_SUB +
	       (unsigned)((v >> shift) - LATENCY_SUB);
}

/* The lowest value of bucket i. */
static uint64_t
bucket_low(unsigned i)
{
	unsigned b, shift;

	if (i < 2 * LATENCY_SUB)
		return i;
	b = 10 + (i - 2 * LATENCY_SUB) / LATENCY_SUB;
	shift = b - 9;
	return (uint64_t)(LATENCY_SUB + (i - 2 * LATENCY_SUB) % LATENCY_SUB)
	       << shift;
}

void
latency_add(struct latency *l, uint64_t us)
{
	if (l->count == 0 || us < l->min_us)
		l->min_us = us;
	if (us > l->max_us)
		l->max_us = us;
	l->count++;
	l->sum_us += (double)us;
	l->bucket[bucket_of(us)]++;
}

double
latency_quantile(const struct latency *l, double q)
{
	uint64_t rank, seen = 0;

	if (l->count == 0)
		return 0;
	if (q <= 0)
		return (double)l->min_us;
	rank = (uint64_t)ceil(q * (double)l->count);
	if (rank < 1)
		rank = 1;
	for (unsigned i = 0; i < LATENCY_BUCKETS; i++) {
		seen += l->bucket[i];
		if (seen >= rank) {
			/* the bucket's low edge, but never outside the
			 * exactly known extremes */
			double v = (double)bucket_low(i);

			if (i == LATENCY_BUCKETS - 1)	/* clamped values */
				v = (double)l->max_us;

			if (v < (double)l->min_us)
				v = (double)l->min_us;
			if (v > (double)l->max_us)
				v = (double)l->max_us;
			return v;
		}
	}
	return (double)l->max_us;
}

double
latency_mean(const struct latency *l)
{
	return l->count ? l->sum_us / (double)l->count : 0;
}
