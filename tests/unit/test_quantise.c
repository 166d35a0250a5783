/*
 * The wire's quantisation of a FRAME picture (server/engine.c): the AVX2
 * path gives the portable path's bytes, for special values (NaN, +-inf,
 * zero, negatives, out of range), float bit patterns across the whole
 * line, and lengths that leave a tail to the scalar loop; and the portable
 * path itself at a few pinned points.
 */
#include "config.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine.h"
#include "test.h"

static void
both(const float *rho, const float *lin, size_t n, bool *same_range,
     bool *same_rgb)
{
	uint16_t *r0 = malloc(2 * n + 2), *r1 = malloc(2 * n + 2);
	uint8_t *c0 = malloc(3 * n + 1), *c1 = malloc(3 * n + 1);

	srv_engine_quantise(rho, lin, n, r0, c0, false);
	srv_engine_quantise(rho, lin, n, r1, c1, true);
	*same_range = !memcmp(r0, r1, 2 * n);
	*same_rgb = !memcmp(c0, c1, 3 * n);
	free(r0);
	free(r1);
	free(c0);
	free(c1);
}

static void
test_pinned(void)
{
	const float rho[] = { NAN, -1, 0, 0.01f, 0.05f, 10, 3276.7f, 1e9f,
			      INFINITY, 1e30f };
	const uint16_t want[] = { 0, 0, 0, 1, 1, 200, 65534, 65535, 0, 0 };
	/* sRGB(0.5) = 0.735; 0.0031308 ends the linear segment */
	float lin[30] = { NAN, -1, 0, 1, 2, INFINITY, 0.5f, 0.0031308f };
	const uint8_t want_rgb[] = { 0, 0, 0, 255, 255, 255, 188, 10 };
	uint16_t r[10];
	uint8_t c[30];

	srv_engine_quantise(rho, lin, 10, r, c, false);
	for (int i = 0; i < 10; i++)
		CHECK_INT_EQ(r[i], want[i]);
	for (int i = 0; i < 8; i++)
		CHECK_INT_EQ(c[i], want_rgb[i]);
}

static void
test_simd_matches_portable(void)
{
	size_t n = 1 << 16;
	float *rho = malloc(n * sizeof(*rho)), *lin = malloc(3 * n * 4);
	const float special[] = { NAN, -NAN, INFINITY, -INFINITY, 0, -0.0f,
				  1, 1e30f, 1e-30f, 3276.75f, 3276.725f,
				  0.99999994f, 1.0000001f, 0.025f };
	bool sr, sc;

	/* float bit patterns spread over all 2^32 */
	for (size_t i = 0; i < n; i++) {
		uint32_t u = (uint32_t)(i * 65537u + 12345u);

		memcpy(&rho[i], &u, 4);
		memcpy(&lin[3 * i], &u, 4);
		u ^= 0x3f000000u;
		memcpy(&lin[3 * i + 1], &u, 4);
		lin[3 * i + 2] = (float)i / (float)n;
	}
	for (size_t i = 0; i < sizeof(special) / sizeof(special[0]); i++) {
		rho[i * 7] = special[i] * 20;
		lin[i * 5] = special[i];
	}
	both(rho, lin, n, &sr, &sc);
	CHECK(sr);
	CHECK(sc);
	/* ranges in mm and colours in [0, 1]: the values that occur */
	for (size_t i = 0; i < n; i++) {
		rho[i] = (float)i * 0.0613f;
		lin[3 * i] = lin[3 * i + 1] = lin[3 * i + 2] =
			(float)i / (float)n;
	}
	both(rho, lin, n, &sr, &sc);
	CHECK(sr);
	CHECK(sc);
	/* tails: lengths that are not multiples of 16 values and 32 bytes */
	for (size_t len = 0; len < 70; len++) {
		both(rho + 3, lin + 5, len, &sr, &sc);
		CHECK(sr && sc);
	}
	if (!__builtin_cpu_supports("avx2"))
		printf("# no AVX2: the portable path twice\n");
	free(rho);
	free(lin);
}

int
main(void)
{
	RUN(test_pinned);
	RUN(test_simd_matches_portable);
	return test_done();
}
