/*
 * The server's hand-written Envelope{Coeffs} (server/coeffs_wire.c) is
 * byte for byte what protobuf-c packs from the same fields: zero and
 * largest varints, special floats, no alpha and the 59- and 100-point
 * models' lengths; within srv_coeffs_wire_max(); and srv_codec_coeffs()
 * through an output reused for the next frame (its spare buffer) writes the
 * same bytes again.
 */
#include "config.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"
#include "coeffs_wire.h"
#include "omote.pb-c.h"
#include "test.h"

#define N_MAX (100 * 3)

static uint64_t rng = 88172645463325252ull;

static uint64_t
next(void)
{
	rng ^= rng << 13;
	rng ^= rng >> 7;
	rng ^= rng << 17;
	return rng;
}

static float
any_float(void)
{
	uint32_t bits = (uint32_t)next();
	float f;

	memcpy(&f, &bits, sizeof(f));	/* NaNs and infinities too */
	return f;
}

/* What protobuf-c packs for f; *len its length. Caller frees. */
static uint8_t *
reference(const struct srv_coeffs_frame *f, size_t *len)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Coeffs c = OMOTE__V1__COEFFS__INIT;
	uint8_t *b;

	c.seq = f->seq;
	c.client_time_us = f->client_time_us;
	c.frame_no = f->frame_no;
	c.n_weights = OM_EXPR_COUNT;
	c.weights = (float *)f->weights;
	c.alpha.len = f->n_alpha * sizeof(float);
	c.alpha.data = (uint8_t *)f->alpha;
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_COEFFS;
	env.coeffs = &c;
	*len = omote__v1__envelope__get_packed_size(&env);
	b = malloc(*len + 1);
	omote__v1__envelope__pack(&env, b);
	return b;
}

static int
same_as_reference(const struct srv_coeffs_frame *f)
{
	size_t max = srv_coeffs_wire_max(f->n_alpha), n, ref_len;
	uint8_t *got = malloc(max + 1), *ref = reference(f, &ref_len);
	int ok;

	n = srv_coeffs_wire(f, got);
	ok = n == ref_len && n <= max && !memcmp(got, ref, n);
	if (!ok)
		printf("# seq %llu time %llu frame %llu n_alpha %zu: %zu bytes "
		       "against protobuf-c's %zu\n",
		       (unsigned long long)f->seq,
		       (unsigned long long)f->client_time_us,
		       (unsigned long long)f->frame_no, f->n_alpha, n,
		       ref_len);
	free(got);
	free(ref);
	return ok;
}

static void
equals_protobuf_c(void)
{
	static const uint64_t edge[] = { 0, 1, 127, 128, 16383, 16384,
					 (1ull << 32) - 1, 1ull << 56,
					 UINT64_MAX };
	static const size_t lens[] = { 0, 3, 59 * 3, N_MAX };
	float w[OM_EXPR_COUNT], alpha[N_MAX];
	struct srv_coeffs_frame f = { .weights = w, .alpha = alpha };
	int bad = 0;

	for (int k = 0; k < N_MAX; k++)
		alpha[k] = any_float();
	for (size_t e = 0; e < sizeof(edge) / sizeof(edge[0]); e++)
		for (size_t l = 0; l < sizeof(lens) / sizeof(lens[0]); l++) {
			for (int k = 0; k < OM_EXPR_COUNT; k++)
				w[k] = k == 2 ? -0.0f : (float)k / 7;
			f.seq = edge[e];
			f.client_time_us = edge[(e + 3) % 9];
			f.frame_no = edge[(e + 5) % 9];
			f.n_alpha = lens[l];
			bad += !same_as_reference(&f);
		}
	for (int i = 0; i < 2000; i++) {
		for (int k = 0; k < OM_EXPR_COUNT; k++)
			w[k] = any_float();
		f.seq = next() >> (next() % 64);
		f.client_time_us = next() % 3 ? next() >> (next() % 64) : 0;
		f.frame_no = next() % 3 ? next() >> (next() % 64) : 0;
		f.n_alpha = (size_t)(next() % (N_MAX + 1));
		bad += !same_as_reference(&f);
	}
	CHECK_INT_EQ(bad, 0);
}

/* A frame's output as room.c fills it. */
static void
fill(struct srv_output *o, uint64_t frame_no)
{
	o->frame_no = frame_no;
	o->seq = frame_no * 3;
	o->client_time_us = 1767225600000000ull + frame_no * 33333;
	for (int k = 0; k < OM_EXPR_COUNT; k++)
		o->weights[k] = (float)(frame_no % 5) / (float)(k + 1);
	o->alpha_len = N_MAX;
	o->alpha = srv_output_alpha(o, o->alpha_len);
	for (size_t k = 0; k < o->alpha_len; k++)
		o->alpha[k] = any_float();
}

static int
codec_matches(struct srv_output *o, struct srv_msg *m)
{
	struct srv_coeffs_frame f = {
		.seq = o->seq, .client_time_us = o->client_time_us,
		.frame_no = o->frame_no, .weights = o->weights,
		.alpha = o->alpha, .n_alpha = o->alpha_len,
	};
	size_t ref_len;
	uint8_t *ref = reference(&f, &ref_len);
	int ok = m && m->len == ref_len &&
		!memcmp(srv_msg_payload(m), ref, ref_len);

	free(ref);
	return ok;
}

static void
reused_output_same_bytes(void)
{
	struct srv_output *o = srv_output_new(N_MAX);
	struct srv_msg *first, *held;

	fill(o, 1);
	CHECK(o->alpha == (float *)(o + 1));	/* in the output's block */
	o->coeffs = srv_codec_coeffs(o);
	CHECK(codec_matches(o, o->coeffs));
	first = o->coeffs;

	srv_output_reuse(o);		/* its message is nobody else's */
	CHECK(!o->alpha && !o->coeffs && o->spare == first && o->refs == 1);
	fill(o, 2);
	o->coeffs = srv_codec_coeffs(o);
	CHECK(o->coeffs == first);	/* the spare's buffer */
	CHECK(codec_matches(o, o->coeffs));

	held = srv_msg_ref(o->coeffs);	/* e.g. a send in flight */
	srv_output_reuse(o);
	CHECK(!o->spare && held->refs == 1);
	fill(o, 300);
	o->coeffs = srv_codec_coeffs(o);
	CHECK(o->coeffs != held && codec_matches(o, o->coeffs));
	srv_msg_unref(held);
	srv_output_unref(o);

	o = srv_output_new(3);		/* more alpha than its block holds */
	fill(o, 4);
	CHECK(o->alpha != (float *)(o + 1));
	o->coeffs = srv_codec_coeffs(o);
	CHECK(codec_matches(o, o->coeffs));
	srv_output_unref(o);
}

int
main(void)
{
	RUN(equals_protobuf_c);
	RUN(reused_output_same_bytes);
	return test_done();
}
