/*
 * Envelope{Coeffs} by hand (see coeffs_wire.h). The layout, from
 * proto/omote.proto: Envelope field 17 (length-delimited) holding Coeffs'
 * fields in number order, as protobuf-c writes them: 1 seq, 2
 * client_time_us, 3 frame_no (varints, absent when 0), 4 weights (packed
 * floats, absent when none), 5 alpha (bytes, absent when empty).
 */
#include "config.h"

#include <string.h>

#include "coeffs_wire.h"

_Static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
	       "protobuf floats are little-endian, copied as they are");

#define VARINT_MAX 10

static size_t
varint_len(uint64_t v)
{
	size_t n = 1;

	while (v >= 0x80) {
		v >>= 7;
		n++;
	}
	return n;
}

static uint8_t *
put_varint(uint8_t *p, uint64_t v)
{
	while (v >= 0x80) {
		*p++ = (uint8_t)(v | 0x80);
		v >>= 7;
	}
	*p++ = (uint8_t)v;
	return p;
}

/* A varint field (wire type 0), left out when 0 (proto3). */
static uint8_t *
put_u64(uint8_t *p, unsigned field, uint64_t v)
{
	if (!v)
		return p;
	*p++ = (uint8_t)(field << 3);
	return put_varint(p, v);
}

static uint8_t *
put_bytes(uint8_t *p, unsigned field, const void *b, size_t n)
{
	if (!n)
		return p;
	*p++ = (uint8_t)(field << 3 | 2);
	p = put_varint(p, n);
	memcpy(p, b, n);
	return p + n;
}

/* Coeffs' own bytes (without the Envelope's tag and length). */
static size_t
body_len(const struct srv_coeffs_frame *f)
{
	size_t w = OM_EXPR_COUNT * sizeof(float), a = f->n_alpha * 4;

	return (f->seq ? 1 + varint_len(f->seq) : 0) +
		(f->client_time_us ? 1 + varint_len(f->client_time_us) : 0) +
		(f->frame_no ? 1 + varint_len(f->frame_no) : 0) +
		1 + varint_len(w) + w + (a ? 1 + varint_len(a) + a : 0);
}

size_t
srv_coeffs_wire_max(size_t n_alpha)
{
	size_t a = n_alpha * 4;

	/* the Envelope's tag (2 bytes) and length, the three varints, the
	 * weights, alpha's tag and length */
	return 2 + VARINT_MAX + 3 * (1 + VARINT_MAX) +
		2 + OM_EXPR_COUNT * sizeof(float) + 1 + VARINT_MAX + a;
}

size_t
srv_coeffs_wire(const struct srv_coeffs_frame *f, uint8_t *p)
{
	uint8_t *p0 = p;

	p = put_varint(p, 17 << 3 | 2);	/* two bytes */
	p = put_varint(p, body_len(f));
	p = put_u64(p, 1, f->seq);
	p = put_u64(p, 2, f->client_time_us);
	p = put_u64(p, 3, f->frame_no);
	p = put_bytes(p, 4, f->weights, OM_EXPR_COUNT * sizeof(float));
	p = put_bytes(p, 5, f->alpha, f->n_alpha * sizeof(float));
	return (size_t)(p - p0);
}
