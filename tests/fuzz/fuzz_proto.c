/*
 * libFuzzer target for the first decoder every client byte meets:
 * om_envelope_unpack() with the server's 64 KiB limit, alone and fast (the
 * whole message handling behind it is fuzz_envelope).
 */
#include "config.h"

#include <stddef.h>
#include <stdint.h>

#include "envelope.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	Omote__V1__Envelope *env;
	char why[200];

	if (om_envelope_unpack(data, size, 65536, &env, why, sizeof(why)) == 0)
		omote__v1__envelope__free_unpacked(env, NULL);
	return 0;
}
