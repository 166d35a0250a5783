/*
 * Clients' codec between the plain structs of wire.h and the protobuf-c
 * types generated from proto/omote.proto. Decoding checks every size the
 * protocol ties to a count, so callers can index the byte arrays freely.
 */
#include "config.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "omote.pb-c.h"
#include "wire.h"

static char *
str(const char *s)
{
	/* protobuf-c wants a string pointer even for the empty string */
	return (char *)(s ? s : "");
}

static ProtobufCBinaryData
bin(struct wire_bytes b)
{
	ProtobufCBinaryData d = { b.len, (uint8_t *)b.data };

	return d;
}

int
wire_encode(const struct wire_msg *msg, size_t pre, uint8_t **buf,
	    size_t *len)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Hello hello = OMOTE__V1__HELLO__INIT;
	Omote__V1__Welcome welcome = OMOTE__V1__WELCOME__INIT;
	Omote__V1__Emotion emotion = OMOTE__V1__EMOTION__INIT;
	Omote__V1__Frame frame = OMOTE__V1__FRAME__INIT;
	Omote__V1__MeshInit mesh_init = OMOTE__V1__MESH_INIT__INIT;
	Omote__V1__MeshDelta mesh_delta = OMOTE__V1__MESH_DELTA__INIT;
	Omote__V1__BasisWeights basis_weights = OMOTE__V1__BASIS_WEIGHTS__INIT;
	Omote__V1__KeyFrameRequest kfr = OMOTE__V1__KEY_FRAME_REQUEST__INIT;
	Omote__V1__Error error = OMOTE__V1__ERROR__INIT;
	Omote__V1__StatsRequest sreq = OMOTE__V1__STATS_REQUEST__INIT;
	Omote__V1__Enroll enroll = OMOTE__V1__ENROLL__INIT;
	Omote__V1__Enrolled enrolled = OMOTE__V1__ENROLLED__INIT;
	Omote__V1__Delete del = OMOTE__V1__DELETE__INIT;
	Omote__V1__Deleted deleted = OMOTE__V1__DELETED__INIT;
	Omote__V1__Progress progress = OMOTE__V1__PROGRESS__INIT;
	ProtobufCBinaryData basis[WIRE_WEIGHTS];
	float w[WIRE_WEIGHTS];
	size_t n;
	uint8_t *out;

	env.msg_case = (Omote__V1__Envelope__MsgCase)msg->type;
	switch (msg->type) {
	case WIRE_HELLO:
		hello.version = msg->u.hello.version;
		hello.role = (Omote__V1__Role)msg->u.hello.role;
		hello.token = str(msg->u.hello.token);
		hello.mode = (Omote__V1__Mode)msg->u.hello.mode;
		hello.max_fps = msg->u.hello.max_fps;
		hello.client = str(msg->u.hello.client);
		hello.frame_codec =
			(Omote__V1__FrameCodec)msg->u.hello.frame_codec;
		env.hello = &hello;
		break;
	case WIRE_WELCOME:
		welcome.version = msg->u.welcome.version;
		welcome.avatar = str(msg->u.welcome.avatar);
		welcome.role = (Omote__V1__Role)msg->u.welcome.role;
		welcome.mode = (Omote__V1__Mode)msg->u.welcome.mode;
		welcome.cols = msg->u.welcome.cols;
		welcome.rows = msg->u.welcome.rows;
		welcome.pitch_mm = msg->u.welcome.pitch_mm;
		welcome.top_y_mm = msg->u.welcome.top_y_mm;
		welcome.range_unit_mm = msg->u.welcome.range_unit_mm;
		welcome.mesh_unit_mm = msg->u.welcome.mesh_unit_mm;
		welcome.fps = msg->u.welcome.fps;
		welcome.last_seq = msg->u.welcome.last_seq;
		welcome.server_id = str(msg->u.welcome.server_id);
		env.welcome = &welcome;
		break;
	case WIRE_EMOTION:
		emotion.seq = msg->u.emotion.seq;
		emotion.client_time_us = msg->u.emotion.client_time_us;
		memcpy(w, msg->u.emotion.weights, sizeof(w));
		emotion.n_weights = WIRE_WEIGHTS;
		emotion.weights = w;
		emotion.transition_ms = msg->u.emotion.transition_ms;
		env.emotion = &emotion;
		break;
	case WIRE_FRAME:
		frame.seq = msg->u.frame.seq;
		frame.client_time_us = msg->u.frame.client_time_us;
		frame.frame_no = msg->u.frame.frame_no;
		frame.key = msg->u.frame.key;
		frame.base_frame_no = msg->u.frame.base_frame_no;
		frame.codec = (Omote__V1__FrameCodec)msg->u.frame.codec;
		frame.x = msg->u.frame.x;
		frame.y = msg->u.frame.y;
		frame.width = msg->u.frame.width;
		frame.height = msg->u.frame.height;
		frame.range = bin(msg->u.frame.range);
		frame.rgb = bin(msg->u.frame.rgb);
		memcpy(w, msg->u.frame.weights, sizeof(w));
		frame.n_weights = msg->u.frame.has_weights ? WIRE_WEIGHTS : 0;
		frame.weights = w;
		env.frame = &frame;
		break;
	case WIRE_MESH_INIT:
		mesh_init.vertex_count = msg->u.mesh_init.vertex_count;
		mesh_init.positions = bin(msg->u.mesh_init.positions);
		mesh_init.uvs = bin(msg->u.mesh_init.uvs);
		mesh_init.indices = bin(msg->u.mesh_init.indices);
		mesh_init.texture_width = msg->u.mesh_init.texture_width;
		mesh_init.texture_height = msg->u.mesh_init.texture_height;
		mesh_init.texture = bin(msg->u.mesh_init.texture);
		if (msg->u.mesh_init.n_basis > WIRE_WEIGHTS)
			return -EINVAL;
		for (size_t k = 0; k < msg->u.mesh_init.n_basis; k++)
			basis[k] = bin(msg->u.mesh_init.basis[k]);
		mesh_init.n_basis = msg->u.mesh_init.n_basis;
		mesh_init.basis = basis;
		mesh_init.mesh_unit_mm = msg->u.mesh_init.mesh_unit_mm;
		env.mesh_init = &mesh_init;
		break;
	case WIRE_MESH_DELTA:
		mesh_delta.seq = msg->u.mesh_delta.seq;
		mesh_delta.client_time_us = msg->u.mesh_delta.client_time_us;
		mesh_delta.frame_no = msg->u.mesh_delta.frame_no;
		mesh_delta.base_frame_no = msg->u.mesh_delta.base_frame_no;
		mesh_delta.key = msg->u.mesh_delta.key;
		mesh_delta.vertices = bin(msg->u.mesh_delta.vertices);
		mesh_delta.values = bin(msg->u.mesh_delta.values);
		memcpy(w, msg->u.mesh_delta.weights, sizeof(w));
		mesh_delta.n_weights =
			msg->u.mesh_delta.has_weights ? WIRE_WEIGHTS : 0;
		mesh_delta.weights = w;
		env.mesh_delta = &mesh_delta;
		break;
	case WIRE_BASIS_WEIGHTS:
		basis_weights.seq = msg->u.basis_weights.seq;
		basis_weights.client_time_us =
			msg->u.basis_weights.client_time_us;
		basis_weights.frame_no = msg->u.basis_weights.frame_no;
		memcpy(w, msg->u.basis_weights.weights, sizeof(w));
		basis_weights.n_weights = WIRE_WEIGHTS;
		basis_weights.weights = w;
		env.basis_weights = &basis_weights;
		break;
	case WIRE_KEY_FRAME_REQUEST:
		env.key_frame_request = &kfr;
		break;
	case WIRE_ERROR:
		error.code = (Omote__V1__ErrorCode)msg->u.error.code;
		error.message = str(msg->u.error.message);
		error.fatal = msg->u.error.fatal;
		env.error = &error;
		break;
	case WIRE_STATS_REQUEST:
		env.stats_request = &sreq;
		break;
	case WIRE_ENROLL:
		enroll.admin_token = str(msg->u.enroll.admin_token);
		enroll.avatar = str(msg->u.enroll.avatar);
		enroll.scan = bin(msg->u.enroll.scan);
		enroll.landmarks = str(msg->u.enroll.landmarks);
		enroll.domain = str(msg->u.enroll.domain);
		enroll.model = str(msg->u.enroll.model);
		env.enroll = &enroll;
		break;
	case WIRE_ENROLLED:
		enrolled.avatar = str(msg->u.enrolled.avatar);
		enrolled.publish_token = str(msg->u.enrolled.publish_token);
		enrolled.view_token = str(msg->u.enrolled.view_token);
		enrolled.region_vertices = msg->u.enrolled.region_vertices;
		enrolled.psi_bytes = msg->u.enrolled.psi_bytes;
		enrolled.precompute_ms = msg->u.enrolled.precompute_ms;
		env.enrolled = &enrolled;
		break;
	case WIRE_DELETE:
		del.admin_token = str(msg->delete_admin_token);
		del.avatar = str(msg->u.avatar);
		env.delete_ = &del;
		break;
	case WIRE_DELETED:
		deleted.avatar = str(msg->u.avatar);
		env.deleted = &deleted;
		break;
	case WIRE_PROGRESS:
		progress.stage = str(msg->u.progress.stage);
		progress.fraction = msg->u.progress.fraction;
		env.progress = &progress;
		break;
	default:
		return -EINVAL;
	}
	n = omote__v1__envelope__get_packed_size(&env);
	out = malloc(pre + n + 1);	/* + 1: never malloc(0) */
	if (!out)
		return -ENOMEM;
	omote__v1__envelope__pack(&env, out + pre);
	*buf = out;
	*len = n;
	return 0;
}

static int
bad(char *why, size_t why_len, const char *fmt, ...)
{
	va_list ap;

	if (why && why_len) {
		va_start(ap, fmt);
		vsnprintf(why, why_len, fmt, ap);
		va_end(ap);
	}
	return -EBADMSG;
}

/* Six weights or none: anything else is a malformed message. */
static int
weights(size_t n, const float *in, float out[WIRE_WEIGHTS], bool *has,
	char *why, size_t why_len)
{
	if (n != 0 && n != WIRE_WEIGHTS)
		return bad(why, why_len, "%zu weights, expected 6", n);
	if (n)
		memcpy(out, in, WIRE_WEIGHTS * sizeof(float));
	if (has)
		*has = n != 0;
	return 0;
}

static struct wire_bytes
bytes(ProtobufCBinaryData d)
{
	struct wire_bytes b = { d.data, d.len };

	return b;
}

static int
decode_frame(const Omote__V1__Frame *f, struct wire_frame *o, char *why,
	     size_t why_len)
{
	uint64_t px = (uint64_t)f->width * f->height;

	o->seq = f->seq;
	o->client_time_us = f->client_time_us;
	o->frame_no = f->frame_no;
	o->key = f->key;
	o->base_frame_no = f->base_frame_no;
	o->codec = (enum wire_frame_codec)f->codec;
	o->x = f->x;
	o->y = f->y;
	o->width = f->width;
	o->height = f->height;
	if (f->codec != OMOTE__V1__FRAME_CODEC__FRAME_RAW &&
	    f->codec != OMOTE__V1__FRAME_CODEC__FRAME_PACKED)
		return bad(why, why_len, "Frame.codec %d: expected FRAME_RAW "
			   "(0) or FRAME_PACKED (1)", (int)f->codec);
	if (f->codec == OMOTE__V1__FRAME_CODEC__FRAME_RAW &&
	    (f->range.len != px * 2 || f->rgb.len != px * 3))
		return bad(why, why_len,
			   "Frame %ux%u: range %zu bytes, rgb %zu bytes "
			   "(expected %llu and %llu)", f->width, f->height,
			   f->range.len, f->rgb.len,
			   (unsigned long long)(px * 2),
			   (unsigned long long)(px * 3));
	o->range = bytes(f->range);
	o->rgb = bytes(f->rgb);
	return weights(f->n_weights, f->weights, o->weights, &o->has_weights,
		       why, why_len);
}

static int
decode_mesh_init(const Omote__V1__MeshInit *m, struct wire_mesh_init *o,
		 char *why, size_t why_len)
{
	uint64_t vc = m->vertex_count;

	if (m->positions.len != vc * 12 || m->uvs.len != vc * 8)
		return bad(why, why_len,
			   "MeshInit: %llu vertices but %zu position and %zu "
			   "uv bytes", (unsigned long long)vc,
			   m->positions.len, m->uvs.len);
	if (m->indices.len % 12)
		return bad(why, why_len,
			   "MeshInit: %zu index bytes, not whole triangles",
			   m->indices.len);
	if (m->texture.len !=
	    (uint64_t)m->texture_width * m->texture_height * 3)
		return bad(why, why_len,
			   "MeshInit: texture %ux%u but %zu bytes",
			   m->texture_width, m->texture_height,
			   m->texture.len);
	if (m->n_basis != 0 && m->n_basis != WIRE_WEIGHTS)
		return bad(why, why_len, "MeshInit: %zu basis fields, "
			   "expected 0 or 6", m->n_basis);
	for (size_t k = 0; k < m->n_basis; k++) {
		if (m->basis[k].len != vc * 12)
			return bad(why, why_len,
				   "MeshInit: basis %zu has %zu bytes, "
				   "expected %llu", k, m->basis[k].len,
				   (unsigned long long)(vc * 12));
		o->basis[k] = bytes(m->basis[k]);
	}
	o->n_basis = m->n_basis;
	o->vertex_count = m->vertex_count;
	o->positions = bytes(m->positions);
	o->uvs = bytes(m->uvs);
	o->indices = bytes(m->indices);
	o->texture_width = m->texture_width;
	o->texture_height = m->texture_height;
	o->texture = bytes(m->texture);
	o->mesh_unit_mm = m->mesh_unit_mm;
	return 0;
}

static int
decode_mesh_delta(const Omote__V1__MeshDelta *d, struct wire_mesh_delta *o,
		  char *why, size_t why_len)
{
	size_t n = d->vertices.len / 4;

	if (d->vertices.len % 4 || d->values.len != n * 6)
		return bad(why, why_len,
			   "MeshDelta: %zu vertex bytes and %zu value bytes "
			   "do not make n uint32 and n*3 int16",
			   d->vertices.len, d->values.len);
	o->seq = d->seq;
	o->client_time_us = d->client_time_us;
	o->frame_no = d->frame_no;
	o->base_frame_no = d->base_frame_no;
	o->key = d->key;
	o->n = n;
	o->vertices = bytes(d->vertices);
	o->values = bytes(d->values);
	return weights(d->n_weights, d->weights, o->weights, &o->has_weights,
		       why, why_len);
}

int
wire_decode(const void *buf, size_t len, struct wire_msg *out, char *why,
	    size_t why_len)
{
	Omote__V1__Envelope *env;
	struct wire_msg m;
	int ret = 0;

	memset(&m, 0, sizeof(m));
	env = omote__v1__envelope__unpack(NULL, len, buf);
	if (!env)
		return bad(why, why_len, "not a protobuf Envelope (%zu bytes)",
			   len);
	m.owner = env;
	m.type = (enum wire_type)env->msg_case;
	switch (env->msg_case) {
	case OMOTE__V1__ENVELOPE__MSG_HELLO:
		m.u.hello.version = env->hello->version;
		m.u.hello.role = (enum wire_role)env->hello->role;
		m.u.hello.token = env->hello->token;
		m.u.hello.mode = (enum wire_mode)env->hello->mode;
		m.u.hello.max_fps = env->hello->max_fps;
		m.u.hello.client = env->hello->client;
		m.u.hello.frame_codec =
			(enum wire_frame_codec)env->hello->frame_codec;
		break;
	case OMOTE__V1__ENVELOPE__MSG_WELCOME: {
		const Omote__V1__Welcome *w = env->welcome;

		m.u.welcome.version = w->version;
		m.u.welcome.avatar = w->avatar;
		m.u.welcome.role = (enum wire_role)w->role;
		m.u.welcome.mode = (enum wire_mode)w->mode;
		m.u.welcome.cols = w->cols;
		m.u.welcome.rows = w->rows;
		m.u.welcome.pitch_mm = w->pitch_mm;
		m.u.welcome.top_y_mm = w->top_y_mm;
		m.u.welcome.range_unit_mm = w->range_unit_mm;
		m.u.welcome.mesh_unit_mm = w->mesh_unit_mm;
		m.u.welcome.fps = w->fps;
		m.u.welcome.last_seq = w->last_seq;
		m.u.welcome.server_id = w->server_id;
		break;
	}
	case OMOTE__V1__ENVELOPE__MSG_EMOTION:
		m.u.emotion.seq = env->emotion->seq;
		m.u.emotion.client_time_us = env->emotion->client_time_us;
		m.u.emotion.transition_ms = env->emotion->transition_ms;
		if (env->emotion->n_weights != WIRE_WEIGHTS)
			ret = bad(why, why_len, "Emotion: %zu weights, "
				  "expected 6", env->emotion->n_weights);
		else
			memcpy(m.u.emotion.weights, env->emotion->weights,
			       sizeof(m.u.emotion.weights));
		break;
	case OMOTE__V1__ENVELOPE__MSG_FRAME:
		ret = decode_frame(env->frame, &m.u.frame, why, why_len);
		break;
	case OMOTE__V1__ENVELOPE__MSG_MESH_INIT:
		ret = decode_mesh_init(env->mesh_init, &m.u.mesh_init, why,
				       why_len);
		break;
	case OMOTE__V1__ENVELOPE__MSG_MESH_DELTA:
		ret = decode_mesh_delta(env->mesh_delta, &m.u.mesh_delta, why,
					why_len);
		break;
	case OMOTE__V1__ENVELOPE__MSG_BASIS_WEIGHTS: {
		const Omote__V1__BasisWeights *b = env->basis_weights;

		m.u.basis_weights.seq = b->seq;
		m.u.basis_weights.client_time_us = b->client_time_us;
		m.u.basis_weights.frame_no = b->frame_no;
		if (b->n_weights != WIRE_WEIGHTS)
			ret = bad(why, why_len, "BasisWeights: %zu weights, "
				  "expected 6", b->n_weights);
		else
			memcpy(m.u.basis_weights.weights, b->weights,
			       sizeof(m.u.basis_weights.weights));
		break;
	}
	case OMOTE__V1__ENVELOPE__MSG_KEY_FRAME_REQUEST:
	case OMOTE__V1__ENVELOPE__MSG_STATS_REQUEST:
		break;
	case OMOTE__V1__ENVELOPE__MSG_ERROR:
		m.u.error.code = (int)env->error->code;
		m.u.error.message = env->error->message;
		m.u.error.fatal = env->error->fatal;
		break;
	case OMOTE__V1__ENVELOPE__MSG_STATS: {
		const Omote__V1__Stats *s = env->stats;

		m.u.stats.frames_sent = s->frames_sent;
		m.u.stats.frames_skipped = s->frames_skipped;
		m.u.stats.bytes_sent = s->bytes_sent;
		m.u.stats.emotions_received = s->emotions_received;
		m.u.stats.viewers = s->viewers;
		m.u.stats.synth_ms_p50 = s->synth_ms_p50;
		m.u.stats.synth_ms_p99 = s->synth_ms_p99;
		break;
	}
	case OMOTE__V1__ENVELOPE__MSG_ENROLL: {
		const Omote__V1__Enroll *e = env->enroll;

		m.u.enroll.admin_token = e->admin_token;
		m.u.enroll.avatar = e->avatar;
		m.u.enroll.scan = bytes(e->scan);
		m.u.enroll.landmarks = e->landmarks;
		m.u.enroll.domain = e->domain;
		m.u.enroll.model = e->model;
		break;
	}
	case OMOTE__V1__ENVELOPE__MSG_ENROLLED: {
		const Omote__V1__Enrolled *e = env->enrolled;

		m.u.enrolled.avatar = e->avatar;
		m.u.enrolled.publish_token = e->publish_token;
		m.u.enrolled.view_token = e->view_token;
		m.u.enrolled.region_vertices = e->region_vertices;
		m.u.enrolled.psi_bytes = e->psi_bytes;
		m.u.enrolled.precompute_ms = e->precompute_ms;
		break;
	}
	case OMOTE__V1__ENVELOPE__MSG_DELETE:
		m.delete_admin_token = env->delete_->admin_token;
		m.u.avatar = env->delete_->avatar;
		break;
	case OMOTE__V1__ENVELOPE__MSG_DELETED:
		m.u.avatar = env->deleted->avatar;
		break;
	case OMOTE__V1__ENVELOPE__MSG_PROGRESS:
		m.u.progress.stage = env->progress->stage;
		m.u.progress.fraction = env->progress->fraction;
		break;
	default:
		ret = bad(why, why_len, "Envelope carries no message");
		break;
	}
	if (ret < 0) {
		omote__v1__envelope__free_unpacked(env, NULL);
		return ret;
	}
	*out = m;
	return 0;
}

void
wire_msg_fini(struct wire_msg *msg)
{
	if (msg->owner)
		omote__v1__envelope__free_unpacked(msg->owner, NULL);
	msg->owner = NULL;
}

const char *
wire_error_name(int code)
{
	static const char *const names[] = {
		"ERROR_UNSPECIFIED", "BAD_MESSAGE", "UNEXPECTED_MESSAGE",
		"BAD_VERSION", "BAD_AVATAR_ID", "UNKNOWN_AVATAR", "BAD_TOKEN",
		"BAD_WEIGHTS", "TOO_LARGE", "RATE_LIMITED", "NOT_READY",
		"PUBLISHER_EXISTS", "TOO_MANY_VIEWERS", "TOO_MANY_CONNECTIONS",
		"BAD_SCAN", "BAD_LANDMARKS", "ENROLL_FAILED", "STORE_FAILED",
		"TAKEN_OVER", "SLOW_CONSUMER", "SHUTTING_DOWN", "INTERNAL",
		"BAD_MODE",
	};

	if (code < 0 || code > WIRE_ERROR_CODE_MAX)
		return "UNKNOWN_CODE";
	return names[code];
}

int
wire_mode_parse(const char *name, enum wire_mode *out)
{
	static const char *const names[] = { "frame", "mesh", "basis" };

	for (int i = 0; i < 3; i++)
		if (!strcmp(name, names[i])) {
			*out = (enum wire_mode)(i + 1);
			return 0;
		}
	return -EINVAL;
}

const char *
wire_mode_name(enum wire_mode mode)
{
	switch (mode) {
	case WIRE_FRAME_MODE:
		return "frame";
	case WIRE_MESH_MODE:
		return "mesh";
	case WIRE_BASIS_MODE:
		return "basis";
	default:
		return "unspecified";
	}
}
