/*
 * libFuzzer target for jsonl_parse (clients/jsonl.c), the emotion lines of
 * `omote stream --stdin` and `omote replay` files. Every line is a state,
 * blank, or refused with a reason; its values are within the documented
 * ranges, and it formats and parses back to itself to the digits written
 * (%.9g weights, %.6f seconds).
 */
#include "config.h"

#include <math.h>

#include "jsonl.h"
#include "fuzz.h"

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct jsonl_emotion e, back;
	char why[256] = "", line[1024];
	int ret, n;

	memset(&e, 0x5a, sizeof(e));
	ret = jsonl_parse((const char *)data, size, &e, why, sizeof(why));
	FUZZ_CHECK(ret == 0 || ret == 1 || ret == -EINVAL);
	if (ret == -EINVAL)
		FUZZ_CHECK(why[0] != '\0');
	if (ret != 0)
		return 0;
	for (int k = 0; k < OM_EXPR_COUNT; k++)
		FUZZ_CHECK(isfinite(e.weights[k]) &&
			   e.weights[k] >= OM_WEIGHT_MIN &&
			   e.weights[k] <= OM_WEIGHT_MAX);
	FUZZ_CHECK(!e.has_transition ||
		   e.transition_ms <= JSONL_TRANSITION_MAX_MS);
	FUZZ_CHECK(!e.has_t || (isfinite(e.t) && e.t >= 0 &&
				e.t <= JSONL_T_MAX_S));
	n = jsonl_format(&e, line, sizeof(line));
	FUZZ_CHECK(n > 0);
	FUZZ_CHECK(jsonl_parse(line, (size_t)n, &back, why, sizeof(why)) == 0);
	for (int k = 0; k < OM_EXPR_COUNT; k++)
		FUZZ_CHECK(fabs(back.weights[k] - e.weights[k]) <= 1e-8);
	FUZZ_CHECK(back.has_t == e.has_t &&
		   (!e.has_t || fabs(back.t - e.t) <= 1e-6));
	FUZZ_CHECK(back.transition_ms == e.transition_ms);
	return 0;
}
