/*
 * Envelope{Emotion} by hand (see emotion_wire.h). Every byte is judged as
 * protobuf-c 1.4's protobuf_c_message_unpack() judges it (its scan of keys
 * and lengths, then each field's wire type against its descriptor), so that
 * what this reader takes protobuf-c takes with the same values, and what it
 * refuses protobuf-c refuses; anything else it leaves to protobuf-c.
 */
#include "config.h"

#include <errno.h>
#include <limits.h>
#include <stdbool.h>
#include <string.h>

#include "emotion_wire.h"

_Static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
	       "protobuf floats are little-endian, copied as they are");

enum { WT_VARINT = 0, WT_64BIT = 1, WT_LEN = 2, WT_32BIT = 5 };

/* Emotion's field numbers in omote.proto (test_emotion_wire checks them
 * against protobuf-c's descriptor). */
enum { F_SEQ = 1, F_CLIENT_TIME_US = 2, F_WEIGHTS = 3, F_TRANSITION_MS = 4 };

/* One field as protobuf-c's scan finds it. */
struct field {
	uint32_t tag;
	unsigned wt;
	const uint8_t *data;	/* its value; WT_LEN: after the length */
	size_t len;		/* the value's bytes; WT_LEN: the length */
};

/*
 * The field at p[*at] of n bytes, read as protobuf-c reads it
 * (parse_tag_and_wiretype, scan_length_prefixed_data): a key of at most
 * five bytes whose first does not say field 0 (longer forms of small
 * numbers are taken, as protobuf-c takes them), a varint of at most ten
 * bytes, a length of at most five bytes and INT_MAX within what is left,
 * fixed widths within it, wire types 0, 1, 2 and 5 only (protobuf-c refuses
 * groups). False where protobuf-c refuses the bytes.
 */
static bool
next_field(const uint8_t *p, size_t n, size_t *at, struct field *f)
{
	size_t i = *at, key_max = n - i < 5 ? n - i : 5, rem, max, k;
	unsigned shift = 4;
	uint64_t v = 0;

	if (!(p[i] & 0xf8))
		return false;
	f->wt = p[i] & 7;
	f->tag = (p[i] & 0x7f) >> 3;
	for (k = 1; p[i + k - 1] & 0x80; k++) {
		if (k >= key_max)
			return false;
		f->tag |= (uint32_t)(p[i + k] & 0x7f) << shift;
		shift += 7;
	}
	i += k;
	rem = n - i;
	switch (f->wt) {
	case WT_VARINT:
		max = rem < 10 ? rem : 10;
		for (k = 0; k < max && (p[i + k] & 0x80); k++)
			;
		if (k == max)
			return false;
		f->len = k + 1;
		break;
	case WT_64BIT:
	case WT_32BIT:
		f->len = f->wt == WT_64BIT ? 8 : 4;
		if (rem < f->len)
			return false;
		break;
	case WT_LEN:
		max = rem < 5 ? rem : 5;
		for (k = 0; k < max; k++) {
			v |= (uint64_t)(p[i + k] & 0x7f) << (7 * k);
			if (!(p[i + k] & 0x80))
				break;
		}
		if (k == max)
			return false;
		i += k + 1;
		rem -= k + 1;
		if (v > INT_MAX || v > rem)
			return false;
		f->len = (size_t)v;
		break;
	default:
		return false;
	}
	f->data = p + i;
	*at = i + f->len;
	return true;
}

/* A varint's value, its bits above 64 dropped (protobuf-c's parse_uint64;
 * a uint32 field keeps the low 32 bits, as its parse_uint32 does). */
static uint64_t
varint_value(const uint8_t *p, size_t len)
{
	uint64_t v = 0;

	for (size_t k = 0; k < len; k++)
		v |= (uint64_t)(p[k] & 0x7f) << (7 * k);
	return v;
}

/* Emotion's n bytes into *e: 1, 0 (not for this reader) or -EBADMSG. */
static int
emotion(const uint8_t *p, size_t n, struct om_emotion *e)
{
	size_t at = 0, k;
	struct field f;
	uint64_t v;

	memset(e, 0, sizeof(*e));
	while (at < n) {
		if (!next_field(p, n, &at, &f))
			return -EBADMSG;
		switch (f.tag) {
		case F_SEQ:
		case F_CLIENT_TIME_US:
		case F_TRANSITION_MS:
			if (f.wt != WT_VARINT)
				return -EBADMSG;
			v = varint_value(f.data, f.len);
			if (f.tag == F_SEQ)
				e->seq = v;
			else if (f.tag == F_CLIENT_TIME_US)
				e->client_time_us = v;
			else
				e->transition_ms = (uint32_t)v;
			break;
		case F_WEIGHTS:
			/* packed, or one float a field; both add to the list */
			if (f.wt == WT_LEN && f.len % 4 == 0)
				k = f.len / 4;
			else if (f.wt == WT_32BIT)
				k = 1;
			else
				return -EBADMSG;
			if (k > OM_PROTO_WEIGHTS - e->n_weights)
				return 0;	/* protobuf-c names the count */
			memcpy(e->weights + e->n_weights, f.data, k * 4);
			e->n_weights += k;
			break;
		default:
			/* unknown: skipped as protobuf-c keeps it aside; a
			 * field omote.proto gained since is protobuf-c's */
			if (protobuf_c_message_descriptor_get_field(
				    &omote__v1__emotion__descriptor, f.tag))
				return 0;
		}
	}
	return 1;
}

int
om_emotion_unpack(const void *buf, size_t len, struct om_emotion *out)
{
	const uint8_t *p = buf;
	size_t at = 0;
	struct field f;
	bool have = false;
	int rc;

	while (at < len) {
		if (!next_field(p, len, &at, &f))
			return -EBADMSG;
		if (f.tag == OMOTE__V1__ENVELOPE__MSG_EMOTION) {
			/* a later member of the oneof replaces an earlier
			 * one whole (protobuf-c's parse_oneof_member) */
			if (f.wt != WT_LEN)
				return -EBADMSG;
			rc = emotion(f.data, f.len, out);
			if (rc <= 0)
				return rc;
			have = true;
		} else if (protobuf_c_message_descriptor_get_field(
				   &omote__v1__envelope__descriptor, f.tag)) {
			return 0;	/* another member of the oneof */
		}
	}
	/* only unknown fields: om_envelope_unpack's "holds no message" */
	return have ? 1 : -EBADMSG;
}
