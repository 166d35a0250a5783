/*
 * libFuzzer target for om_model_parse (the expression model, a file users
 * may rebuild and hand to the server). Whatever parses must format and parse
 * back to the same model, bit for bit.
 */
#include "config.h"

#include <math.h>

#include "core/model.h"
#include "fuzz.h"

static void
check_finite(const double *v, size_t n)
{
	for (size_t i = 0; i < n; i++)
		FUZZ_CHECK(isfinite(v[i]));
}

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct om_model m, back, untouched;	/* 20 kB each */
	char *text = NULL;
	size_t len = 0;
	FUZZ_LOG(log);
	int ret;

	memset(&m, 0xa5, sizeof(m));
	untouched = m;
	ret = om_model_parse((const char *)data, size, "<fuzz>", &m, &log);
	FUZZ_CHECK_RESULT(ret, log);
	if (ret < 0) {
		FUZZ_CHECK(!memcmp(&m, &untouched, sizeof(m)));
		return 0;
	}
	check_finite(&m.neutral[0][0], sizeof(m.neutral) / sizeof(double));
	check_finite(&m.change[0][0][0], sizeof(m.change) / sizeof(double));
	if (om_model_format(&m, "fuzz", &text, &len) < 0)
		return 0;
	FUZZ_CHECK(om_model_parse(text, len, "<round trip>", &back, NULL) == 0);
	FUZZ_CHECK(back.has_sd == m.has_sd);
	FUZZ_CHECK(!memcmp(back.neutral, m.neutral, sizeof(m.neutral)));
	FUZZ_CHECK(!memcmp(back.change, m.change, sizeof(m.change)));
	if (m.has_sd) {
		FUZZ_CHECK(!memcmp(back.sd_neutral, m.sd_neutral,
				   sizeof(m.sd_neutral)));
		FUZZ_CHECK(!memcmp(back.sd_change, m.sd_change,
				   sizeof(m.sd_change)));
	}
	free(text);
	return 0;
}
