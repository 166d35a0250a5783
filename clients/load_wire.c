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

bool
load_check_output(const uint8_t *buf, size_t len, int msg, uint64_t seq,
		  uint64_t client_time_us)
{
	Omote__V1__Envelope *m;
	char why[160];
	uint64_t s, t;
	bool ok;

	if (net_unpack(buf, len, &m, why, sizeof(why)) < 0)
		return false;
	switch (m->msg_case) {
	case OMOTE__V1__ENVELOPE__MSG_COEFFS:
		s = m->coeffs->seq;
		t = m->coeffs->client_time_us;
		/* six weights, alpha 3 float32 per point */
		ok = m->coeffs->n_weights == 6 && m->coeffs->alpha.len &&
		     m->coeffs->alpha.len % 12 == 0;
		break;
	case OMOTE__V1__ENVELOPE__MSG_BASIS_WEIGHTS:
		s = m->basis_weights->seq;
		t = m->basis_weights->client_time_us;
		ok = true;
		break;
	case OMOTE__V1__ENVELOPE__MSG_MESH_DELTA:
		s = m->mesh_delta->seq;
		t = m->mesh_delta->client_time_us;
		ok = true;
		break;
	default:
		s = t = 0;
		ok = false;
		break;
	}
	ok = ok && (int)m->msg_case == msg && s == seq && t == client_time_us;
	omote__v1__envelope__free_unpacked(m, NULL);
	return ok;
}
