/* libFuzzer target: om_model_parse on any bytes. */
#include "config.h"

#include <stdint.h>

#include "core/model.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct om_model model;

	om_model_parse((const char *)data, size, "fuzz", &model, NULL);
	return 0;
}
