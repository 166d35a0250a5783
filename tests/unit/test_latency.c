/* Latency histogram of omote load (clients/latency.c): exact small values,
 * bounded relative error for large ones, nearest-rank quantiles. */
#include "config.h"

#include <stdlib.h>

#include "latency.h"
#include "test.h"

static struct latency l;

static void
empty(void)
{
	latency_init(&l);
	CHECK_NEAR(latency_quantile(&l, 0.5), 0, 0);
	CHECK_NEAR(latency_mean(&l), 0, 0);
}

static void
exact_below_1024(void)
{
	latency_init(&l);
	for (uint64_t v = 1; v <= 1000; v++)
		latency_add(&l, 1001 - v);	/* order must not matter */
	CHECK_INT_EQ(l.count, 1000);
	CHECK_NEAR(latency_quantile(&l, 0.5), 500, 0);
	CHECK_NEAR(latency_quantile(&l, 0.9), 900, 0);
	CHECK_NEAR(latency_quantile(&l, 0.99), 990, 0);
	CHECK_NEAR(latency_quantile(&l, 1.0), 1000, 0);
	CHECK_NEAR(latency_mean(&l), 500.5, 1e-9);
	CHECK_INT_EQ(l.min_us, 1);
	CHECK_INT_EQ(l.max_us, 1000);
}

static void
relative_precision(void)
{
	uint64_t vals[] = { 1500, 12345, 999999, 3000000, 123456789 };

	for (size_t i = 0; i < sizeof(vals) / sizeof(vals[0]); i++) {
		latency_init(&l);
		latency_add(&l, 1);
		latency_add(&l, vals[i]);
		latency_add(&l, vals[i] * 4);
		double q = latency_quantile(&l, 0.5);

		CHECK(q <= (double)vals[i]);
		CHECK(q >= (double)vals[i] * (1 - 1.0 / 512));
	}
}

static void
clamps_and_extremes(void)
{
	latency_init(&l);
	latency_add(&l, UINT64_C(1) << 50);	/* absurd, clamped */
	latency_add(&l, 7);
	CHECK_NEAR(latency_quantile(&l, 1.0), (double)(UINT64_C(1) << 50), 0);
	CHECK_NEAR(latency_quantile(&l, 0.5), 7, 0);
	CHECK_NEAR(latency_quantile(&l, 0), 7, 0);
}

static void
p99_of_skewed(void)
{
	latency_init(&l);
	for (int i = 0; i < 990; i++)
		latency_add(&l, 2000);
	for (int i = 0; i < 10; i++)
		latency_add(&l, 50000);
	CHECK_NEAR(latency_quantile(&l, 0.99), 2000, 2000.0 / 512);
	CHECK_NEAR(latency_quantile(&l, 0.995), 50000, 50000.0 / 512);
}

int
main(void)
{
	RUN(empty);
	RUN(exact_below_1024);
	RUN(relative_precision);
	RUN(clamps_and_extremes);
	RUN(p99_of_skewed);
	return test_done();
}
