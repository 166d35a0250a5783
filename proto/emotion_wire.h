/*
 * The publishers' Envelope{Emotion} read by hand: what om_envelope_unpack()
 * makes of the same bytes, without protobuf-c's two passes over them and
 * its allocations (the message, the Emotion, the weights, every unknown
 * field). It takes the common case only and says so when a message is not
 * one: the caller then unpacks it with om_envelope_unpack(), which decides
 * and names what is wrong. tests/unit/test_emotion_wire.c and the fuzz
 * target fuzz_proto check it against protobuf-c.
 */
#ifndef OM_EMOTION_WIRE_H
#define OM_EMOTION_WIRE_H

#include <stddef.h>
#include <stdint.h>

#include "envelope.h"

/* Emotion's fields (omote.proto). */
struct om_emotion {
	uint64_t seq, client_time_us;
	uint32_t transition_ms;
	size_t n_weights;		/* as many as the message holds */
	float weights[OM_PROTO_WEIGHTS];	/* the first of them, at
						 * most OM_PROTO_WEIGHTS */
};

/*
 * Reads the Envelope in `len` bytes (the caller has bounded len as
 * om_envelope_unpack's `max` would). Returns 1 when it holds an Emotion, as
 * protobuf-c decodes it (the last of several; unknown fields beside or in it
 * skipped, the weights packed or not, in any mix), into *out; 0 when it is
 * not a message this reader takes (another message, a field of Envelope
 * besides emotion, more than OM_PROTO_WEIGHTS weights, a field of Emotion
 * this reader does not know): *out is then undefined; -EBADMSG when
 * om_envelope_unpack() refuses it too. Allocates nothing.
 */
int om_emotion_unpack(const void *buf, size_t len, struct om_emotion *out);

#endif
