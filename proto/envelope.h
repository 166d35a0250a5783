/*
 * Envelope helpers shared by omote-server and the clients: the size check
 * that must precede every unpack (protobuf-c allocates whatever a message
 * claims), packing into a buffer with headroom for the WebSocket framing
 * (LWS_PRE), and the names of error codes for messages and metrics.
 */
#ifndef OM_ENVELOPE_H
#define OM_ENVELOPE_H

#include <stddef.h>
#include <stdint.h>

#include "omote.pb-c.h"

/* Protocol version carried in Hello.version and Welcome.version. */
#define OM_PROTO_VERSION 1
/* WebSocket subprotocol name. */
#define OM_PROTO_NAME "omote.v1"

/*
 * Unpacks one Envelope from `len` bytes. Refuses, without decoding, more than
 * `max` bytes (-EMSGSIZE). A buffer that is not an Envelope, an Envelope with
 * no message set, or one carrying fields this version does not know (at the
 * top level or in the message itself) is -EBADMSG; `why` (may be NULL,
 * `why_len` bytes) then receives a one-line reason. On success the caller
 * owns *out and frees it with omote__v1__envelope__free_unpacked(*out, NULL).
 */
int om_envelope_unpack(const void *buf, size_t len, size_t max,
		       Omote__V1__Envelope **out, char *why, size_t why_len);

/*
 * Packs `env` into a new malloc'd buffer of headroom + n bytes: the message
 * starts at (*buf + headroom), n bytes long, in *len. Pass LWS_PRE as
 * headroom for lws_write(). Returns 0 or -ENOMEM. Caller owns *buf.
 */
int om_envelope_pack(const Omote__V1__Envelope *env, size_t headroom,
		     uint8_t **buf, size_t *len);

/* "BAD_MESSAGE", ... for an ErrorCode; "UNKNOWN" for other values. */
const char *om_error_code_name(int code);

/* Number of ErrorCode values (codes are 0 .. count - 1). */
int om_error_code_count(void);

/* Name of the Envelope's message case, "hello", ..., or "none". */
const char *om_envelope_case_name(const Omote__V1__Envelope *env);

#endif
