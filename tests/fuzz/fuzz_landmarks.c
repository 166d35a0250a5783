/* libFuzzer target: om_landmarks_parse on any bytes (landmark files arrive
 * from clients at enrollment), with each requirement level. */
#include "config.h"

#include <stdint.h>

#include "core/landmarks.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct om_landmarks lm;

	om_landmarks_parse((const char *)data, size, "fuzz", OM_NEED_NONE, &lm,
			   NULL);
	om_landmarks_parse((const char *)data, size, "fuzz", OM_NEED_ALL, &lm,
			   NULL);
	return 0;
}
