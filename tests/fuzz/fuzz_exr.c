/* libFuzzer target: om_exr_decode and om_exr_decode_credit on any bytes
 * (scans arrive from clients at enrollment). */
#include "config.h"

#include <stdint.h>
#include <stdlib.h>

#include "core/exr.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct om_scan *scan = NULL;
	char *credit = NULL;

	if (om_exr_decode(data, size, "fuzz", &scan, NULL) == 0)
		om_scan_destroy(scan);
	if (om_exr_decode_credit(data, size, "fuzz", &credit, NULL) == 0)
		free(credit);
	return 0;
}
