/*
 * proto/envelope.c: the size check comes before any decoding, undecodable
 * and unknown-field messages are refused with a reason, packing leaves the
 * requested headroom, and error-code names follow omote.proto.
 */
#include "config.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "envelope.h"
#include "test.h"

static void
pack_hello(uint8_t **buf, size_t *len, size_t headroom)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Hello h = OMOTE__V1__HELLO__INIT;

	h.version = 1;
	h.role = OMOTE__V1__ROLE__VIEWER;
	h.token = "0123456789abcdef0123456789abcdef";
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_HELLO;
	env.hello = &h;
	CHECK_INT_EQ(om_envelope_pack(&env, headroom, buf, len), 0);
}

static void
round_trip_with_headroom(void)
{
	Omote__V1__Envelope *env = NULL;
	uint8_t *buf;
	size_t len;

	pack_hello(&buf, &len, 16);
	CHECK(len > 32);
	CHECK_INT_EQ(om_envelope_unpack(buf + 16, len, len, &env, NULL, 0), 0);
	CHECK(env && env->msg_case == OMOTE__V1__ENVELOPE__MSG_HELLO);
	if (env) {
		CHECK_INT_EQ(env->hello->version, 1);
		CHECK(!strcmp(env->hello->token,
			      "0123456789abcdef0123456789abcdef"));
		CHECK(!strcmp(om_envelope_case_name(env), "hello"));
		omote__v1__envelope__free_unpacked(env, NULL);
	}
	free(buf);
}

static void
size_checked_first(void)
{
	Omote__V1__Envelope *env = NULL;
	char why[128];
	uint8_t *buf;
	size_t len;

	pack_hello(&buf, &len, 0);
	CHECK_INT_EQ(om_envelope_unpack(buf, len, len - 1, &env, why,
					sizeof(why)), -EMSGSIZE);
	CHECK(env == NULL);
	CHECK_STR_CONTAINS(why, "exceeds the limit");
	free(buf);
}

static void
garbage_refused(void)
{
	static const uint8_t junk[] = { 0xff, 0xfe, 0x00, 0x07 };
	static const uint8_t unknown[] = { 0x98, 0x06, 0x01 };	/* field 99 */
	Omote__V1__Envelope *env = NULL;
	char why[128];

	CHECK_INT_EQ(om_envelope_unpack(junk, sizeof(junk), 100, &env, why,
					sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "do not decode");
	CHECK_INT_EQ(om_envelope_unpack(unknown, sizeof(unknown), 100, &env,
					why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "unknown field 99");
	CHECK_INT_EQ(om_envelope_unpack("", 0, 100, &env, why, sizeof(why)),
		     -EBADMSG);
	CHECK_STR_CONTAINS(why, "no message");
	CHECK(env == NULL);
}

static void
unknown_inner_field_refused(void)
{
	/* Hello { version: 1, field 30: 5 } inside Envelope field 1. */
	static const uint8_t msg[] = { 0x0a, 0x05, 0x08, 0x01, 0xf0, 0x01,
				       0x05 };
	Omote__V1__Envelope *env = NULL;
	char why[128];

	CHECK_INT_EQ(om_envelope_unpack(msg, sizeof(msg), 100, &env, why,
					sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "Hello: unknown field 30");
}

static void
error_names(void)
{
	CHECK(!strcmp(om_error_code_name(OMOTE__V1__ERROR_CODE__BAD_TOKEN),
		      "BAD_TOKEN"));
	CHECK(!strcmp(om_error_code_name(OMOTE__V1__ERROR_CODE__BAD_MODE),
		      "BAD_MODE"));
	CHECK(!strcmp(om_error_code_name(999), "UNKNOWN"));
	CHECK_INT_EQ(om_error_code_count(), OMOTE__V1__ERROR_CODE__BAD_MODE + 1);
}

int
main(void)
{
	RUN(round_trip_with_headroom);
	RUN(size_checked_first);
	RUN(garbage_refused);
	RUN(unknown_inner_field_refused);
	RUN(error_names);
	return test_done();
}
