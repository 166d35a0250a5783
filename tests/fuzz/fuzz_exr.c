/*
 * libFuzzer target for om_exr_decode, the loader of every enrolled scan: any
 * bytes give a scan or -EINVAL with a message. A decoded scan must survive
 * encode + decode unchanged, bit for bit.
 */
#include "config.h"

#include "core/exr.h"
#include "core/scan.h"
#include "fuzz.h"

/* Round trips only for small scans: they cost a ZIP encode each. */
#define ROUND_TRIP_MAX_PIXELS 65536

static void
round_trip(const struct om_scan *scan)
{
	size_t n = (size_t)scan->cols * (size_t)scan->rows;
	struct om_scan *back = NULL;
	void *buf = NULL;
	size_t len = 0;

	if (n > ROUND_TRIP_MAX_PIXELS)
		return;
	if (om_exr_encode(scan, NULL, &buf, &len, NULL) < 0)
		return;	/* only -ENOMEM can happen here */
	FUZZ_CHECK(om_exr_decode(buf, len, "<round trip>", &back, NULL) == 0);
	FUZZ_CHECK(back->cols == scan->cols && back->rows == scan->rows);
	FUZZ_CHECK(back->pitch == scan->pitch && back->top_y == scan->top_y);
	FUZZ_CHECK(!memcmp(back->range, scan->range, n * sizeof(float)));
	FUZZ_CHECK(!memcmp(back->rgb, scan->rgb, n * 3 * sizeof(float)));
	om_scan_destroy(back);
	free(buf);
}

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct om_scan *scan = NULL;
	FUZZ_LOG(log);
	int ret;

	ret = om_exr_decode(data, size, "<fuzz>", &scan, &log);
	FUZZ_CHECK_RESULT(ret, log);
	FUZZ_CHECK((ret == 0) == (scan != NULL));
	if (scan) {
		FUZZ_CHECK(scan->pitch > 0);
		round_trip(scan);
	}
	om_scan_destroy(scan);
	return 0;
}
