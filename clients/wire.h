/*
 * The clients' side of the wire (proto/omote.proto): plain C structs for the
 * messages the clients send and receive, packed to and unpacked from one
 * Envelope per WebSocket message. Generated protobuf-c types stop here.
 */
#ifndef OM_WIRE_H
#define OM_WIRE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* Envelope oneof field numbers, as in omote.proto. */
enum wire_type {
	WIRE_NONE = 0,
	WIRE_HELLO = 1,
	WIRE_WELCOME = 2,
	WIRE_EMOTION = 3,
	WIRE_FRAME = 4,
	WIRE_MESH_INIT = 5,
	WIRE_MESH_DELTA = 6,
	WIRE_BASIS_WEIGHTS = 7,
	WIRE_KEY_FRAME_REQUEST = 8,
	WIRE_ERROR = 9,
	WIRE_STATS_REQUEST = 10,
	WIRE_STATS = 11,
	WIRE_ENROLL = 12,
	WIRE_ENROLLED = 13,
	WIRE_DELETE = 14,
	WIRE_DELETED = 15,
	WIRE_PROGRESS = 16,
};

enum wire_role { WIRE_ROLE_UNSPECIFIED, WIRE_PUBLISHER, WIRE_VIEWER };
enum wire_mode { WIRE_MODE_UNSPECIFIED, WIRE_FRAME_MODE, WIRE_MESH_MODE,
		 WIRE_BASIS_MODE };

/* FrameCodec: how Frame.range and Frame.rgb are coded (core/fcodec.h). */
enum wire_frame_codec { WIRE_FRAME_RAW, WIRE_FRAME_PACKED };

#define WIRE_WEIGHTS 6
#define WIRE_ERROR_CODE_MAX 22	/* highest ErrorCode in omote.proto */

/* A byte string borrowed from the unpacked message (see wire_msg_fini). */
struct wire_bytes {
	const uint8_t *data;
	size_t len;
};

struct wire_hello {
	uint32_t version;
	enum wire_role role;
	const char *token;
	enum wire_mode mode;
	uint32_t max_fps;
	const char *client;
	enum wire_frame_codec frame_codec;	/* FRAME viewers: accepted */
};

struct wire_welcome {
	uint32_t version;
	const char *avatar;
	enum wire_role role;
	enum wire_mode mode;
	uint32_t cols, rows;
	float pitch_mm, top_y_mm, range_unit_mm, mesh_unit_mm;
	uint32_t fps;
	uint64_t last_seq;
	const char *server_id;
};

struct wire_emotion {
	uint64_t seq;
	uint64_t client_time_us;
	float weights[WIRE_WEIGHTS];
	uint32_t transition_ms;
};

/* FRAME_RAW sizes checked by wire_decode: range = width*height*2,
 * rgb = *3; FRAME_PACKED bytes are checked by om_fcodec_apply(). */
struct wire_frame {
	uint64_t seq, client_time_us, frame_no, base_frame_no;
	bool key;
	enum wire_frame_codec codec;
	uint32_t x, y, width, height;
	struct wire_bytes range;	/* RAW: uint16 LE, row-major */
	struct wire_bytes rgb;		/* RAW: sRGB 8-bit */
	bool has_weights;
	float weights[WIRE_WEIGHTS];
};

/* Sizes checked: positions vc*12, uvs vc*8, indices multiple of 12,
 * texture tw*th*3, basis 0 or 6 fields of vc*12. */
struct wire_mesh_init {
	uint32_t vertex_count;
	struct wire_bytes positions, uvs, indices;
	uint32_t texture_width, texture_height;
	struct wire_bytes texture;
	size_t n_basis;
	struct wire_bytes basis[WIRE_WEIGHTS];
	float mesh_unit_mm;
};

/* Sizes checked: vertices n*4, values n*6. */
struct wire_mesh_delta {
	uint64_t seq, client_time_us, frame_no, base_frame_no;
	bool key;
	size_t n;
	struct wire_bytes vertices;	/* uint32 LE, ascending */
	struct wire_bytes values;	/* 3 int16 LE per vertex */
	bool has_weights;
	float weights[WIRE_WEIGHTS];
};

struct wire_basis_weights {
	uint64_t seq, client_time_us, frame_no;
	float weights[WIRE_WEIGHTS];
};

struct wire_error {
	int code;	/* ErrorCode */
	const char *message;
	bool fatal;
};

struct wire_stats {
	uint64_t frames_sent, frames_skipped, bytes_sent, emotions_received;
	uint32_t viewers;
	double synth_ms_p50, synth_ms_p99;
};

struct wire_enroll {
	const char *admin_token;
	const char *avatar;
	struct wire_bytes scan;
	const char *landmarks;
	const char *domain;
	const char *model;
};

struct wire_enrolled {
	const char *avatar, *publish_token, *view_token;
	uint64_t region_vertices, psi_bytes;
	double precompute_ms;
};

struct wire_progress {
	const char *stage;
	float fraction;
};

struct wire_msg {
	enum wire_type type;
	union {
		struct wire_hello hello;
		struct wire_welcome welcome;
		struct wire_emotion emotion;
		struct wire_frame frame;
		struct wire_mesh_init mesh_init;
		struct wire_mesh_delta mesh_delta;
		struct wire_basis_weights basis_weights;
		struct wire_error error;
		struct wire_stats stats;
		struct wire_enroll enroll;
		struct wire_enrolled enrolled;
		struct wire_progress progress;
		const char *avatar;	/* WIRE_DELETE (admin_token below), WIRE_DELETED */
	} u;
	const char *delete_admin_token;	/* WIRE_DELETE */
	void *owner;	/* the unpacked protobuf message; wire_msg_fini frees it */
};

/*
 * Packs `msg` (types a client sends: HELLO, EMOTION, KEY_FRAME_REQUEST,
 * STATS_REQUEST, ENROLL, DELETE; the others too, for tests) into a new
 * buffer of `pre` + packed bytes, the message starting at (*buf + pre), so
 * that lws can use the first LWS_PRE bytes. Caller frees *buf.
 * Returns 0, -EINVAL (unknown type) or -ENOMEM.
 */
int wire_encode(const struct wire_msg *msg, size_t pre, uint8_t **buf,
		size_t *len);

/*
 * Unpacks one Envelope. Byte and string fields of *out point into memory
 * owned by out->owner, released by wire_msg_fini(). Not a protobuf, no
 * message set, or sizes that disagree with the counts (see the structs):
 * -EBADMSG, with a reason in `why` (may be NULL) of `why_len` bytes.
 */
int wire_decode(const void *buf, size_t len, struct wire_msg *out,
		char *why, size_t why_len);

/* Frees what wire_decode() allocated; a zeroed msg is fine. */
void wire_msg_fini(struct wire_msg *msg);

/* "BAD_TOKEN" etc. for an ErrorCode, "ERROR_<n>" style for unknown ones. */
const char *wire_error_name(int code);

/* "frame", "mesh", "basis" <-> mode; -EINVAL for other names. */
int wire_mode_parse(const char *name, enum wire_mode *out);
const char *wire_mode_name(enum wire_mode mode);

#endif
