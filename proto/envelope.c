/*
 * Envelope helpers (see envelope.h): bounded unpack with a reason, pack with
 * headroom, and ErrorCode names taken from protobuf-c's own descriptors so
 * that they can never drift from omote.proto.
 */
#include "config.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>

#include "envelope.h"

/* The message of the oneof, as a generic protobuf-c message, or NULL. */
static const ProtobufCMessage *
inner_message(const Omote__V1__Envelope *env)
{
	const ProtobufCFieldDescriptor *f;

	if (env->msg_case == OMOTE__V1__ENVELOPE__MSG__NOT_SET)
		return NULL;
	f = protobuf_c_message_descriptor_get_field(
		&omote__v1__envelope__descriptor, (unsigned)env->msg_case);
	if (!f)
		return NULL;
	/* Every member of the oneof is a message pointer at f->offset. */
	return *(const ProtobufCMessage *const *)((const char *)env + f->offset);
}

int
om_envelope_unpack(const void *buf, size_t len, size_t max,
		   Omote__V1__Envelope **out, char *why, size_t why_len)
{
	Omote__V1__Envelope *env;
	const ProtobufCMessage *m;

	if (!why_len)
		why = NULL;
	if (len > max) {
		if (why)
			snprintf(why, why_len, "message of %zu bytes exceeds "
				 "the limit of %zu", len, max);
		return -EMSGSIZE;
	}
	env = omote__v1__envelope__unpack(NULL, len, buf);
	if (!env) {
		if (why)
			snprintf(why, why_len, "%zu bytes do not decode as an "
				 "omote.v1.Envelope", len);
		return -EBADMSG;
	}
	m = inner_message(env);
	if (!m) {
		if (why) {
			if (env->base.n_unknown_fields)
				snprintf(why, why_len, "Envelope holds unknown "
					 "field %u and no known message",
					 env->base.unknown_fields[0].tag);
			else
				snprintf(why, why_len, "Envelope holds no "
					 "message");
		}
		goto bad;
	}
	if (env->base.n_unknown_fields || m->n_unknown_fields) {
		const ProtobufCMessage *u = env->base.n_unknown_fields ?
			&env->base : m;

		if (why)
			snprintf(why, why_len, "%s: unknown field %u",
				 u == m ? m->descriptor->short_name :
				 "Envelope", u->unknown_fields[0].tag);
		goto bad;
	}
	*out = env;
	return 0;
bad:
	omote__v1__envelope__free_unpacked(env, NULL);
	return -EBADMSG;
}

int
om_envelope_pack(const Omote__V1__Envelope *env, size_t headroom,
		 uint8_t **buf, size_t *len)
{
	size_t n = omote__v1__envelope__get_packed_size(env);
	uint8_t *b = malloc(headroom + n + 1);	/* +1: n may be 0 */

	if (!b)
		return -ENOMEM;
	omote__v1__envelope__pack(env, b + headroom);
	*buf = b;
	*len = n;
	return 0;
}

const char *
om_error_code_name(int code)
{
	const ProtobufCEnumValue *v = protobuf_c_enum_descriptor_get_value(
		&omote__v1__error_code__descriptor, code);

	return v ? v->name : "UNKNOWN";
}

int
om_error_code_count(void)
{
	return (int)omote__v1__error_code__descriptor.n_values;
}

const char *
om_envelope_case_name(const Omote__V1__Envelope *env)
{
	const ProtobufCFieldDescriptor *f;

	if (env->msg_case == OMOTE__V1__ENVELOPE__MSG__NOT_SET)
		return "none";
	f = protobuf_c_message_descriptor_get_field(
		&omote__v1__envelope__descriptor, (unsigned)env->msg_case);
	return f ? f->name : "none";
}
