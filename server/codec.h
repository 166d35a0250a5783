/*
 * omote.v1 messages <-> server and core types. The generated protobuf-c
 * types stop here: everything else passes srv_msg, a packed Envelope with
 * LWS_PRE headroom that can be written to any number of sessions.
 */
#ifndef SRV_CODEC_H
#define SRV_CODEC_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <libwebsockets.h>

#include "core/model.h"
#include "engine.h"

/*
 * A packed Envelope. Reference counted on the service thread (a worker may
 * create one and hand it over whole). buf holds LWS_PRE bytes of headroom,
 * then len bytes of payload.
 */
struct srv_msg {
	int refs;
	size_t len;
	uint8_t *buf;			/* malloc'd, or right after this
					 * struct in its block (cap > 0) */
	size_t cap;			/* payload bytes buf holds, inline;
					 * 0: its own allocation */
};

static inline uint8_t *
srv_msg_payload(const struct srv_msg *m)
{
	return m->buf + LWS_PRE;
}

struct srv_msg *srv_msg_ref(struct srv_msg *m);
void srv_msg_unref(struct srv_msg *m);

/*
 * One frame's quantised outputs (made by a worker, then read-only) and the
 * messages encoded from it, made on demand and shared by every viewer.
 */
#define SRV_DELTA_CACHE 4

struct srv_output {
	int refs;			/* service thread */
	uint64_t frame_no, seq, client_time_us;
	float weights[OM_EXPR_COUNT];
	int cols, rows;
	uint16_t *range;		/* cols x rows, or NULL: not computed */
	uint8_t *rgb;			/* cols x rows x 3 */
	size_t nv;
	int16_t *mesh;			/* nv x 3, or NULL */
	float *alpha;			/* alpha_len, or NULL (COEFFS) */
	/* MESH: the closed eyes' lifts (srv_synth_eye_lifts), or none */
	float eye_lifts[SRV_EYE_LIFTS_MAX];
	int n_eye_lifts;
	size_t alpha_len;		/* the model's points x 3 */
	size_t alpha_cap;		/* floats after the struct, for alpha */
	struct srv_msg *frame_key, *mesh_key, *basis, *coeffs;
	struct srv_msg *spare;		/* an earlier frame's Coeffs, nobody
					 * else's: its buffer takes the next */
	/* FRAME_PACKED, made by the worker with the output: the key frame
	 * (only when a viewer needs one, else NULL) and the delta against
	 * frame packed_base (0: none). */
	struct srv_msg *packed_key, *packed_delta;
	uint64_t packed_base;
	struct {
		uint64_t base;		/* 0: unused slot */
		struct srv_msg *frame, *mesh;
	} delta[SRV_DELTA_CACHE];
};

/* A new output (refs 1, the rest 0) with room for alpha_cap floats of
 * alpha in its own block (srv_output_alpha). Aborts on OOM (small). */
struct srv_output *srv_output_new(size_t alpha_cap);
struct srv_output *srv_output_ref(struct srv_output *o);
void srv_output_unref(struct srv_output *o);

/* The block's room for alpha_len floats (alpha_len <= alpha_cap), or a new
 * allocation owned by o (NULL on OOM). */
float *srv_output_alpha(struct srv_output *o, size_t alpha_len);

/*
 * o, whose one reference the caller holds, emptied as srv_output_new()
 * made it, for the next frame: an output a frame costs no malloc and free
 * of its block, its alpha and its Coeffs message (kept as o->spare when no
 * one else holds it). Its messages' other references are unaffected.
 */
void srv_output_reuse(struct srv_output *o);

/* Any Envelope, packed with LWS_PRE bytes of headroom. NULL on OOM. */
struct Omote__V1__Envelope;
struct srv_msg *srv_codec_pack(const struct Omote__V1__Envelope *env);

/* Error; the message is formatted printf-style. NULL only on OOM. */
struct srv_msg *srv_codec_error(int code, bool fatal, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

struct srv_welcome {
	const char *avatar, *server_id;
	int role, mode;
	const struct srv_geometry *geo;
	uint32_t fps;
	uint64_t last_seq;
};

struct srv_msg *srv_codec_welcome(const struct srv_welcome *w);

/* MeshInit of the engine's mesh; with basis, the six fields too. */
struct srv_msg *srv_codec_mesh_init(const struct srv_engine *e, bool basis);

/* MeshInit for COEFFS: the mesh, its Psi and the domain's mapping. */
struct srv_msg *srv_codec_coeffs_init(const struct srv_engine *e);

/*
 * Frame of `o` against `base` (NULL: a key frame). Both must hold frame
 * data. The rectangle is the bounding box of the pixels that differ.
 */
struct srv_msg *srv_codec_frame(const struct srv_output *o,
				const struct srv_output *base);

/*
 * FRAME_PACKED frames of `o`: with `want_key` (or without a base) the key
 * frame in *key, else *key = NULL; with `base` the delta against it in
 * *delta, else NULL. Key and delta share one JPEG when their rectangles
 * agree. Safe on a worker (touches nothing shared). Returns 0 or -ENOMEM.
 */
int srv_codec_frames_packed(const struct srv_output *o,
			    const struct srv_output *base, bool want_key,
			    struct srv_msg **key, struct srv_msg **delta);

/* MeshDelta of `o` against `base` (NULL: key, against neutral). */
struct srv_msg *srv_codec_mesh_delta(const struct srv_output *o,
				     const struct srv_output *base);

struct srv_msg *srv_codec_basis_weights(const struct srv_output *o);

/* Coeffs of `o`, which holds alpha (coeffs_wire.h: written by hand, in
 * o->spare's buffer when there is one). */
struct srv_msg *srv_codec_coeffs(struct srv_output *o);

struct srv_stats {
	uint64_t frames_sent, frames_skipped, bytes_sent, emotions;
	uint32_t viewers;
	double p50_ms, p99_ms;
};

struct srv_msg *srv_codec_stats(const struct srv_stats *s);

struct srv_msg *srv_codec_enrolled(const char *avatar, const char *publish,
				   const char *view, uint64_t region,
				   uint64_t psi_bytes, double ms);

struct srv_msg *srv_codec_deleted(const char *avatar);

struct srv_msg *srv_codec_progress(const char *stage, float fraction);

/*
 * Six weights from the wire: exactly six, each finite and in
 * [OM_WEIGHT_MIN, OM_WEIGHT_MAX]. Returns 0 or -EINVAL with a message.
 */
int srv_codec_weights(const float *in, size_t n, double out[OM_EXPR_COUNT],
		      char *why, size_t why_len);

#endif
