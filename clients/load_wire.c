/*
 * omote load's fast path for the small outputs: the seq and client time
 * of a COEFFS, BASIS or MESH delta Envelope read straight from its bytes
 * (protobuf's wire format, omote.proto), without unpacking it. A load
 * generator that unpacks every 760-byte COEFFS message (a malloc'd tree,
 * the 708-byte alpha copied) measures itself, not the server: it shares
 * the cores with it.
 */
#include "config.h"

#include "load.h"

/* A varint at *p (below end), or false when it runs off the end. */
static bool
varint(const uint8_t **p, const uint8_t *end, uint64_t *v)
{
	uint64_t x = 0;

	for (int shift = 0; shift < 64 && *p < end; shift += 7) {
		uint8_t b = *(*p)++;

		x |= (uint64_t)(b & 0x7f) << shift;
		if (!(b & 0x80)) {
			*v = x;
			return true;
		}
	}
	return false;
}

bool
load_peek_output(const uint8_t *buf, size_t len, int *msg, uint64_t *seq,
		 uint64_t *client_time_us)
{
	const uint8_t *p = buf, *end = buf + len;
	uint64_t tag, n, v;

	/* the Envelope: one field, the oneof's message */
	if (!varint(&p, end, &tag) || (tag & 7) != 2 || !varint(&p, end, &n) ||
	    n != (uint64_t)(end - p))
		return false;
	*msg = (int)(tag >> 3);
	if (*msg != OMOTE__V1__ENVELOPE__MSG_COEFFS &&
	    *msg != OMOTE__V1__ENVELOPE__MSG_BASIS_WEIGHTS &&
	    *msg != OMOTE__V1__ENVELOPE__MSG_MESH_DELTA)
		return false;
	*seq = *client_time_us = 0;	/* proto3: absent is 0 */
	while (p < end) {
		if (!varint(&p, end, &tag))
			return false;
		switch (tag & 7) {
		case 0:
			if (!varint(&p, end, &v))
				return false;
			if (tag >> 3 == 1)
				*seq = v;
			else if (tag >> 3 == 2)
				*client_time_us = v;
			break;
		case 1:
			if (end - p < 8)
				return false;
			p += 8;
			break;
		case 2:
			if (!varint(&p, end, &n) || n > (uint64_t)(end - p))
				return false;
			p += n;
			break;
		case 5:
			if (end - p < 4)
				return false;
			p += 4;
			break;
		default:
			return false;
		}
	}
	return true;
}
