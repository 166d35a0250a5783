/*
 * Envelope helpers shared by omote-server and the clients: the size check
 * that must precede every unpack (protobuf-c allocates whatever a message
 * claims), packing into a buffer with headroom for the WebSocket framing
 * (LWS_PRE), the lengths a server's output ties to its counts, and the
 * names of error codes and modes for messages and metrics (avatar ids:
 * id.h).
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
 * no message this version knows, or one with a NUL byte in any string field
 * (a C string would end there) is -EBADMSG; fields this version does not
 * know beside or inside a known message are ignored (proto3's rule); `why` (may be NULL,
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

/*
 * Checks what protobuf-c cannot in an unpacked server -> client message: the
 * byte lengths omote.proto ties to a count, so that a reader may index them
 * freely. Frame: codec FRAME_RAW or FRAME_PACKED, a FRAME_RAW one with
 * width*height*2 range and *3 rgb bytes (FRAME_PACKED bytes are
 * om_fcodec_apply's to check); MeshInit: positions vertex_count*12, uvs *8,
 * whole triangles of indices, texture width*height*3, basis none or six
 * fields of vertex_count*12; MeshDelta: n uint32 vertices and n*6 value
 * bytes; weights: six (Frame and MeshDelta: or none); MeshInit of COEFFS:
 * psi vertex_count*point_count*4 bytes, pixels vertex_count*4, each in the
 * cols x rows grid, domain "cartesian" or "image" with positive s_c and
 * s_r; MeshInit.eyes: at most one per side, finite with positive length,
 * scales and iris radius, three iris channels, lift_psi point_count*24
 * bytes; MeshInit.slit: 2 .. texture_width columns inside the texture,
 * rows inside it, 3 lip_rgb a column in [0, 1] or -1 -1 -1, lip_shade in
 * [0, 1], lip_shade_mm positive, recess_mm not negative;
 * MeshInit.crease: 1 or 2 eyes, a side each, a unit up, 2 .. 17 samples of
 * lid, crease and brow points inside the texture, positive scales, widths
 * and falls (onset under full), depths in [0, 1];
 * MeshInit.chin: the pixel inside the texture, six drops, each finite
 * and within OM_PROTO_CHIN_DROP_MM;
 * MeshDelta.eye_lifts: 6 per eye, at most 12, finite; Coeffs: alpha
 * of 1 .. OM_PROTO_POINTS_MAX points x 12 bytes and six weights. Other
 * messages pass.
 * Returns 0, or -EBADMSG with a one-line reason in `why` (may be NULL).
 */
int om_envelope_check_output(const Omote__V1__Envelope *env, char *why,
			     size_t why_len);

/* MeshInit.chin's largest drop a weight (mm): a jaw opens some 20 mm. */
#define OM_PROTO_CHIN_DROP_MM 100.0f

/* Most RBF points a COEFFS stream may have (59 in the thesis's set). */
#define OM_PROTO_POINTS_MAX 4096

/* The six weights of Emotion, Frame, MeshDelta and BasisWeights. */
#define OM_PROTO_WEIGHTS 6

/* Number of ErrorCode values (codes are 0 .. OM_ERROR_CODE_COUNT - 1);
 * test_envelope checks it against omote.proto. */
#define OM_ERROR_CODE_COUNT (OMOTE__V1__ERROR_CODE__BAD_MODE + 1)

/* "BAD_MESSAGE", ... for an ErrorCode; "UNKNOWN" for other values. */
const char *om_error_code_name(int code);

/* Number of ErrorCode values (codes are 0 .. count - 1). */
int om_error_code_count(void);

/* "frame", "mesh", "basis", "coeffs" (Mode's names in lower case) -> *out; other
 * names -EINVAL. */
int om_mode_parse(const char *name, Omote__V1__Mode *out);

/* The same the other way; "unspecified" for other values. */
const char *om_mode_name(Omote__V1__Mode mode);

/* Name of the Envelope's message case, "hello", ..., or "none". */
const char *om_envelope_case_name(const Omote__V1__Envelope *env);

#endif
