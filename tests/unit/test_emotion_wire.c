/*
 * The hand-written Envelope{Emotion} reader (proto/emotion_wire.c) against
 * om_envelope_unpack() (protobuf-c) on the same bytes: what it takes,
 * protobuf-c takes with the same values (bit for bit: NaNs too); what it
 * refuses, protobuf-c refuses; and it takes every Emotion protobuf-c takes
 * that holds at most six weights and no other member of the Envelope. The
 * bytes: protobuf-c's own, each wire form by hand (unpacked and mixed
 * weights, repeated fields, long keys and varints, unknown fields of every
 * wire type at both levels, wrong wire types, groups), every cut of them,
 * and random mutations.
 */
#include "config.h"

#include <errno.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "emotion_wire.h"
#include "envelope.h"
#include "test.h"

/* splitmix64: the same bytes on every run */
static uint64_t
next(void)
{
	static uint64_t state = 0x2545f4914f6cdd1dull;
	uint64_t z = (state += 0x9e3779b97f4a7c15ull);

	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
	return z ^ (z >> 31);
}

static int taken, declined, refused;

/* Whether a well-formed Envelope holds a member of the oneof besides
 * emotion (which the reader leaves to protobuf-c). */
static bool
other_member(const uint8_t *p, size_t n)
{
	size_t i = 0;

	while (i < n) {
		uint64_t key = 0, v = 0;
		int s = 0;

		do
			key |= (uint64_t)(p[i] & 0x7f) << s, s += 7;
		while (p[i++] & 0x80);
		if (key >> 3 != 3 && protobuf_c_message_descriptor_get_field(
			    &omote__v1__envelope__descriptor,
			    (unsigned)(key >> 3)))
			return true;
		switch (key & 7) {
		case 0:
			while (p[i++] & 0x80)
				;
			break;
		case 1:
			i += 8;
			break;
		case 5:
			i += 4;
			break;
		default:
			s = 0;
			do
				v |= (uint64_t)(p[i] & 0x7f) << s, s += 7;
			while (p[i++] & 0x80);
			i += (size_t)v;
		}
	}
	return false;
}

/* Both readers on the same bytes: the properties above. */
static void
same(const uint8_t *p, size_t n, const char *what)
{
	struct om_emotion e;
	Omote__V1__Envelope *env = NULL;
	const Omote__V1__Emotion *r;
	int rc = om_emotion_unpack(p, n, &e);
	int ref = om_envelope_unpack(p, n, 1 << 20, &env, NULL, 0);
	bool emo = ref == 0 &&
		env->msg_case == OMOTE__V1__ENVELOPE__MSG_EMOTION;

	r = emo ? env->emotion : NULL;
	if (rc == 1) {
		taken++;
		CHECK(emo);
		if (emo && !(e.seq == r->seq &&
			     e.client_time_us == r->client_time_us &&
			     e.transition_ms == r->transition_ms &&
			     e.n_weights == r->n_weights &&
			     (!e.n_weights ||	/* protobuf-c: NULL then */
			      !memcmp(e.weights, r->weights,
				      e.n_weights * 4)))) {
			CHECK(!"the same values");
			printf("# %s (%zu bytes): seq %llu/%llu time %llu/%llu "
			       "transition %u/%u weights %zu/%zu\n", what, n,
			       (unsigned long long)e.seq,
			       (unsigned long long)r->seq,
			       (unsigned long long)e.client_time_us,
			       (unsigned long long)r->client_time_us,
			       e.transition_ms, r->transition_ms, e.n_weights,
			       r->n_weights);
		}
	} else if (rc == -EBADMSG) {
		refused++;
		if (ref != -EBADMSG)
			printf("# %s (%zu bytes): refused, protobuf-c takes "
			       "it\n", what, n);
		CHECK_INT_EQ(ref, -EBADMSG);
	} else {
		declined++;
		CHECK_INT_EQ(rc, 0);
		/* left to protobuf-c only when it is not the common case */
		if (emo && r->n_weights <= OM_PROTO_WEIGHTS &&
		    !other_member(p, n)) {
			printf("# %s (%zu bytes): a plain Emotion declined\n",
			       what, n);
			CHECK(!"taken");
		}
	}
	if (ref == 0)
		omote__v1__envelope__free_unpacked(env, NULL);
}

/* A byte builder. */
struct buf {
	uint8_t b[512];
	size_t n;
};

static void
put(struct buf *b, uint8_t c)
{
	if (b->n < sizeof(b->b))
		b->b[b->n++] = c;
}

/* v as a varint of at least `min` bytes (longer forms: 0x80 pads). */
static void
put_varint(struct buf *b, uint64_t v, int min)
{
	for (int k = 1; v >= 0x80 || k < min; k++) {
		put(b, (uint8_t)(v | 0x80));
		v >>= 7;
	}
	put(b, (uint8_t)v);
}

static void
put_key(struct buf *b, unsigned field, unsigned wt, int min)
{
	put_varint(b, (uint64_t)field << 3 | wt, min);
}

static void
put_bytes(struct buf *b, const void *p, size_t n)
{
	for (size_t i = 0; i < n; i++)
		put(b, ((const uint8_t *)p)[i]);
}

/* Envelope{emotion = inner}, the key `min` bytes long. */
static void
wrap(struct buf *out, const struct buf *inner, int min)
{
	out->n = 0;
	put_key(out, 3, 2, min);
	put_varint(out, inner->n, 1);
	put_bytes(out, inner->b, inner->n);
}

/* Every cut of b (each shorter prefix) too. */
static void
same_and_cuts(const struct buf *b, const char *what)
{
	for (size_t n = 0; n <= b->n; n++)
		same(b->b, n, what);
}

static float
any_float(void)
{
	uint32_t bits = (uint32_t)next();
	float f;

	memcpy(&f, &bits, sizeof(f));
	return f;
}

/* protobuf-c's bytes for a random Emotion of n weights into *b. */
static void
packed(struct buf *b, size_t n)
{
	static const uint64_t edges[] = { 0, 1, 127, 128, UINT32_MAX,
					  (uint64_t)UINT32_MAX + 1,
					  UINT64_MAX };
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Emotion e = OMOTE__V1__EMOTION__INIT;
	float w[8];

	for (size_t k = 0; k < n; k++)
		w[k] = next() % 4 ? (float)(next() % 250) / 100 - 0.5f :
			any_float();
	e.seq = next() % 3 ? next() >> (next() % 64) : edges[next() % 7];
	e.client_time_us = next() % 3 ? next() >> (next() % 64) :
		edges[next() % 7];
	e.transition_ms = next() % 2 ? 0 : (uint32_t)next() >> (next() % 32);
	e.n_weights = n;
	e.weights = w;
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_EMOTION;
	env.emotion = &e;
	b->n = omote__v1__envelope__get_packed_size(&env);
	omote__v1__envelope__pack(&env, b->b);
}

static void
descriptors_are_the_readers(void)
{
	const ProtobufCMessageDescriptor *d = &omote__v1__emotion__descriptor;
	const ProtobufCFieldDescriptor *f;
	static const struct {
		unsigned id;
		ProtobufCType type;
		ProtobufCLabel label;
	} want[] = {
		{ 1, PROTOBUF_C_TYPE_UINT64, PROTOBUF_C_LABEL_NONE },
		{ 2, PROTOBUF_C_TYPE_UINT64, PROTOBUF_C_LABEL_NONE },
		{ 3, PROTOBUF_C_TYPE_FLOAT, PROTOBUF_C_LABEL_REPEATED },
		{ 4, PROTOBUF_C_TYPE_UINT32, PROTOBUF_C_LABEL_NONE },
	};

	/* emotion_wire.c reads these four and asks the descriptor of any
	 * other number; so a field added to Emotion is protobuf-c's */
	CHECK_INT_EQ(d->n_fields, 4);
	for (size_t k = 0; k < sizeof(want) / sizeof(want[0]); k++) {
		f = protobuf_c_message_descriptor_get_field(d, want[k].id);
		CHECK(f && f->type == want[k].type &&
		      f->label == want[k].label);
	}
	f = protobuf_c_message_descriptor_get_field(
		&omote__v1__envelope__descriptor, 3);
	CHECK(f && f->type == PROTOBUF_C_TYPE_MESSAGE && f->descriptor == d &&
	      (f->flags & PROTOBUF_C_FIELD_FLAG_ONEOF));
}

static void
protobuf_c_bytes_and_their_cuts(void)
{
	struct buf b;

	taken = declined = refused = 0;
	for (int i = 0; i < 3000; i++) {
		packed(&b, i % 9);
		same_and_cuts(&b, "protobuf-c's");
	}
	/* whole ones taken (seven weights or more declined: protobuf-c
	 * names the count), the cuts refused */
	printf("# %d taken, %d declined, %d refused\n", taken, declined,
	       refused);
	CHECK(taken > 2000 && declined > 0 && refused > 0);
}

/* Six plausible weights, as floats. */
static void
six(float w[6])
{
	for (int k = 0; k < 6; k++)
		w[k] = (float)k / 4;
}

static void
weights_in_every_wire_form(void)
{
	struct buf in, out;
	float w[6];

	six(w);
	/* unpacked: one 32-bit field each */
	in.n = 0;
	for (int k = 0; k < 6; k++) {
		put_key(&in, 3, 5, 1);
		put_bytes(&in, &w[k], 4);
	}
	wrap(&out, &in, 1);
	same_and_cuts(&out, "unpacked");
	CHECK_INT_EQ(om_emotion_unpack(out.b, out.n,
				       &(struct om_emotion){ 0 }), 1);
	/* mixed, and packed in pieces, empty ones too */
	in.n = 0;
	put_key(&in, 3, 2, 1);
	put_varint(&in, 8, 1);
	put_bytes(&in, w, 8);
	put_key(&in, 3, 5, 1);
	put_bytes(&in, &w[2], 4);
	put_key(&in, 3, 2, 1);
	put_varint(&in, 0, 1);
	put_key(&in, 1, 0, 1);
	put_varint(&in, 77, 1);
	put_key(&in, 3, 2, 1);
	put_varint(&in, 12, 1);
	put_bytes(&in, &w[3], 12);
	wrap(&out, &in, 1);
	same_and_cuts(&out, "mixed");
	/* a packed length not a multiple of 4; varint and 64-bit weights */
	for (unsigned wt = 0; wt < 8; wt++)
		for (size_t len = 0; len < 10; len++) {
			in.n = 0;
			put_key(&in, 3, wt, 1);
			if (wt == 0)
				put_varint(&in, len, 1);
			else if (wt == 2)
				put_varint(&in, len, 1);
			put_bytes(&in, "\x01\x02\x03\x04\x05\x06\x07\x08\x09",
				  wt == 0 ? 0 : len);
			wrap(&out, &in, 1);
			same_and_cuts(&out, "weights' wire types");
		}
}

static void
repeated_scalars_long_forms_and_wrong_types(void)
{
	struct buf in, out;
	float w[6];

	six(w);
	/* the last of each scalar wins; keys and varints in longer forms
	 * (up to five and ten bytes), and one byte too long */
	for (int min = 1; min <= 11; min++) {
		in.n = 0;
		for (unsigned f = 1; f <= 4; f++) {
			if (f == 3) {
				put_key(&in, 3, 2, min > 5 ? 6 - min % 2 : min);
				put_varint(&in, 24, min > 5 ? 5 : min);
				put_bytes(&in, w, 24);
				continue;
			}
			put_key(&in, f, 0, min > 5 ? 5 : min);
			put_varint(&in, next(), 1);
			put_key(&in, f, 0, 1);
			put_varint(&in, next() >> (min * 5), min);
		}
		wrap(&out, &in, min > 5 ? 5 : min);
		same_and_cuts(&out, "long forms");
	}
	/* each known field in each wire type */
	for (unsigned f = 1; f <= 4; f++)
		for (unsigned wt = 0; wt < 8; wt++) {
			in.n = 0;
			put_key(&in, f, wt, 1);
			put_bytes(&in, "\x04\x81\x82\x83\x04\x05\x06\x07\x08",
				  9);
			put_key(&in, 3, 2, 1);
			put_varint(&in, 24, 1);
			put_bytes(&in, w, 24);
			wrap(&out, &in, 1);
			same_and_cuts(&out, "a known field's wire types");
		}
	/* the Envelope's emotion in each wire type */
	for (unsigned wt = 0; wt < 8; wt++) {
		out.n = 0;
		put_key(&out, 3, wt, 1);
		put_bytes(&out, "\x02\x08\x01\x03\x04\x05\x06\x07\x08", 9);
		same_and_cuts(&out, "emotion's wire types");
	}
}

/* An unknown field's value of each wire type (groups: one byte). */
static void
put_unknown(struct buf *b, unsigned field, unsigned wt, int min)
{
	static const struct {
		uint8_t v[8];
		size_t n;
	} values[8] = {
		{ { 0x81, 0x01 }, 2 }, { { 1, 2, 3, 4, 5, 6, 7, 8 }, 8 },
		{ { 3, 'a', 0, 'b' }, 4 }, { { 0 }, 1 }, { { 0 }, 1 },
		{ { 1, 2, 3, 4 }, 4 }, { { 0 }, 1 }, { { 0 }, 1 },
	};

	put_key(b, field, wt, min);
	put_bytes(b, values[wt].v, values[wt].n);
}

static void
unknown_fields_and_other_members(void)
{
	struct buf in, out, emo;
	float w[6];

	six(w);
	emo.n = 0;
	put_key(&emo, 1, 0, 1);
	put_varint(&emo, 5, 1);
	put_key(&emo, 3, 2, 1);
	put_varint(&emo, 24, 1);
	put_bytes(&emo, w, 24);
	/* unknown numbers (and field 0 in a longer key) of every wire type,
	 * inside Emotion before and after its fields, and beside it before
	 * and after */
	for (unsigned num = 0; num < 40; num++)
		for (unsigned wt = 0; wt < 8; wt++) {
			unsigned field = num < 20 ? num : 20 +
				(unsigned)(next() >> 35);
			unsigned inner = field && field < 5 ? field + 4 : field;

			in.n = 0;
			put_unknown(&in, inner, wt, num == 0 ? 2 : 1);
			put_bytes(&in, emo.b, emo.n);
			wrap(&out, &in, 1);
			same_and_cuts(&out, "unknown, first in Emotion");
			in = emo;
			put_unknown(&in, inner, wt, 1);
			wrap(&out, &in, 1);
			same_and_cuts(&out, "unknown, last in Emotion");
			if (field && field < 20)
				field += 20;	/* 1 .. 19: Envelope's own */
			out.n = 0;
			put_unknown(&out, field, wt, num == 0 ? 2 : 1);
			wrap(&in, &emo, 1);
			put_bytes(&out, in.b, in.n);
			same_and_cuts(&out, "unknown, before Emotion");
			put_unknown(&in, field, wt, 1);
			same_and_cuts(&in, "unknown, after Emotion");
		}
	/* two emotions: the second whole; another member before or after */
	for (unsigned other = 1; other <= 19; other++)
		for (int order = 0; order < 3; order++) {
			wrap(&out, &emo, 1);
			in = out;
			if (order == 2) {
				put_bytes(&out, in.b, in.n);
				out.b[out.n - 1] ^= 0x40;
			} else {
				put_key(&out, other, 2, 1);
				put_varint(&out, 2, 1);
				put_bytes(&out, "\x08\x01", 2);
				if (order == 1)
					put_bytes(&out, in.b, in.n);
			}
			same_and_cuts(&out, "other members");
		}
	/* lengths past the end, and past INT_MAX */
	out.n = 0;
	put_key(&out, 3, 2, 1);
	put_varint(&out, (uint64_t)1 << 31, 1);
	put_bytes(&out, emo.b, emo.n);
	same_and_cuts(&out, "a length past INT_MAX");
	out.n = 0;
	put_key(&out, 3, 2, 1);
	put_varint(&out, emo.n + 1, 1);
	put_bytes(&out, emo.b, emo.n);
	same_and_cuts(&out, "a length past the end");
}

static void
random_mutations(void)
{
	struct buf b, m;

	taken = declined = refused = 0;
	for (int i = 0; i < 200000; i++) {
		packed(&b, 6 + (next() % 8 == 0));
		m = b;
		for (int k = 0, edits = 1 + (int)(next() % 4); k < edits; k++) {
			size_t at = m.n ? next() % m.n : 0;

			switch (next() % 4) {
			case 0:	/* a byte changed */
				if (m.n)
					m.b[at] = (uint8_t)next();
				break;
			case 1:	/* a bit flipped */
				if (m.n)
					m.b[at] ^= (uint8_t)(1u << next() % 8);
				break;
			case 2:	/* a byte inserted */
				if (m.n < sizeof(m.b)) {
					memmove(m.b + at + 1, m.b + at,
						m.n - at);
					m.b[at] = (uint8_t)next();
					m.n++;
				}
				break;
			default:	/* a byte dropped */
				if (m.n) {
					memmove(m.b + at, m.b + at + 1,
						m.n - at - 1);
					m.n--;
				}
			}
		}
		same(m.b, m.n, "mutated");
	}
	printf("# %d taken, %d declined, %d refused\n", taken, declined,
	       refused);
	CHECK(taken > 1000 && refused > 1000);
}

int
main(void)
{
	RUN(descriptors_are_the_readers);
	RUN(protobuf_c_bytes_and_their_cuts);
	RUN(weights_in_every_wire_form);
	RUN(repeated_scalars_long_forms_and_wrong_types);
	RUN(unknown_fields_and_other_members);
	RUN(random_mutations);
	return test_done();
}
