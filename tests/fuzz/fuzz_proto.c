/*
 * libFuzzer target for the first decoders every client byte meets:
 * om_envelope_unpack() with the server's 64 KiB limit, alone and fast (the
 * whole message handling behind it is fuzz_envelope), and the hand-written
 * Emotion reader beside it (emotion_wire.h): what it takes protobuf-c takes
 * with the same values, what it refuses protobuf-c refuses.
 */
#include "config.h"

#include <errno.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "emotion_wire.h"
#include "envelope.h"
#include "fuzz.h"

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	Omote__V1__Envelope *env = NULL;
	struct om_emotion e;
	char why[200];
	int rc = om_envelope_unpack(data, size, 65536, &env, why, sizeof(why));
	int fast = size <= 65536 ? om_emotion_unpack(data, size, &e) : 0;

	FUZZ_CHECK(fast == 1 || fast == 0 || fast == -EBADMSG);
	FUZZ_CHECK(fast != -EBADMSG || rc == -EBADMSG);
	if (fast == 1) {
		const Omote__V1__Emotion *m;

		FUZZ_CHECK(rc == 0 &&
			   env->msg_case == OMOTE__V1__ENVELOPE__MSG_EMOTION);
		m = env->emotion;
		FUZZ_CHECK(e.seq == m->seq &&
			   e.client_time_us == m->client_time_us &&
			   e.transition_ms == m->transition_ms &&
			   e.n_weights == m->n_weights &&
			   (!e.n_weights ||	/* protobuf-c: NULL then */
			    !memcmp(e.weights, m->weights, e.n_weights * 4)));
	}
	if (rc == 0)
		omote__v1__envelope__free_unpacked(env, NULL);
	return 0;
}
