/*
 * Encoding of every server -> client message. Byte fields are little-endian
 * (the machines we run on are, and we assert it), so arrays are handed to
 * protobuf-c without copies where they already have the wire layout.
 */
#include "config.h"

#include <assert.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/eyeball.h"
#include "core/crease.h"
#include "core/mem.h"
#include "core/warp.h"
#include "fcodec.h"

#include "codec.h"
#include "coeffs_wire.h"
#include "envelope.h"

_Static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
	       "wire arrays are little-endian");

struct srv_msg *
srv_msg_ref(struct srv_msg *m)
{
	m->refs++;
	return m;
}

void
srv_msg_unref(struct srv_msg *m)
{
	if (!m || --m->refs > 0)
		return;
	if (!m->cap)
		free(m->buf);
	free(m);
}

/* A message with room for cap payload bytes in its own block. */
static struct srv_msg *
msg_inline(size_t cap)
{
	struct srv_msg *m = malloc(sizeof(*m) + LWS_PRE + cap);

	if (!m)
		return NULL;
	m->refs = 1;
	m->len = 0;
	m->buf = (uint8_t *)(m + 1);
	m->cap = cap;
	return m;
}

struct srv_msg *
srv_codec_pack(const Omote__V1__Envelope *env)
{
	struct srv_msg *m = calloc(1, sizeof(*m));

	if (!m)
		return NULL;
	if (om_envelope_pack(env, LWS_PRE, &m->buf, &m->len) < 0) {
		free(m);
		return NULL;
	}
	m->refs = 1;
	return m;
}

struct srv_output *
srv_output_new(size_t alpha_cap)
{
	struct srv_output *o = calloc(1, sizeof(*o) +
				      alpha_cap * sizeof(*o->alpha));

	if (!o)
		abort();
	o->refs = 1;
	o->alpha_cap = alpha_cap;
	return o;
}

struct srv_output *
srv_output_ref(struct srv_output *o)
{
	o->refs++;
	return o;
}

float *
srv_output_alpha(struct srv_output *o, size_t alpha_len)
{
	assert(!o->alpha);
	return alpha_len <= o->alpha_cap ? (float *)(o + 1) :
		malloc(alpha_len * sizeof(*o->alpha));
}

/* Everything o holds but its block and o->spare. */
static void
output_drop(struct srv_output *o)
{
	if (o->alpha != (float *)(o + 1))
		free(o->alpha);
	OM_FREE_ALL(o->range, o->rgb, o->mesh);
	srv_msg_unref(o->coeffs);
	srv_msg_unref(o->frame_key);
	srv_msg_unref(o->mesh_key);
	srv_msg_unref(o->basis);
	srv_msg_unref(o->packed_key);
	srv_msg_unref(o->packed_delta);
	for (int i = 0; i < SRV_DELTA_CACHE; i++) {
		srv_msg_unref(o->delta[i].frame);
		srv_msg_unref(o->delta[i].mesh);
	}
}

void
srv_output_unref(struct srv_output *o)
{
	if (!o || --o->refs > 0)
		return;
	output_drop(o);
	srv_msg_unref(o->spare);
	free(o);
}

void
srv_output_reuse(struct srv_output *o)
{
	size_t cap = o->alpha_cap;
	struct srv_msg *spare = o->spare;

	assert(o->refs == 1);
	if (o->coeffs && o->coeffs->cap && o->coeffs->refs == 1) {
		srv_msg_unref(spare);
		spare = o->coeffs;
		o->coeffs = NULL;
	}
	output_drop(o);
	memset(o, 0, sizeof(*o));
	o->refs = 1;
	o->alpha_cap = cap;
	o->spare = spare;
}

struct srv_msg *
srv_codec_error(int code, bool fatal, const char *fmt, ...)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Error e = OMOTE__V1__ERROR__INIT;
	char text[512];
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(text, sizeof(text), fmt, ap);
	va_end(ap);
	e.code = (Omote__V1__ErrorCode)code;
	e.message = text;
	e.fatal = fatal;
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_ERROR;
	env.error = &e;
	return srv_codec_pack(&env);
}

struct srv_msg *
srv_codec_welcome(const struct srv_welcome *w)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Welcome m = OMOTE__V1__WELCOME__INIT;

	m.version = 1;
	m.avatar = (char *)w->avatar;
	m.role = (Omote__V1__Role)w->role;
	m.mode = (Omote__V1__Mode)w->mode;
	m.cols = (uint32_t)w->geo->cols;
	m.rows = (uint32_t)w->geo->rows;
	m.pitch_mm = w->geo->pitch_mm;
	m.top_y_mm = w->geo->top_y_mm;
	m.range_unit_mm = SRV_RANGE_UNIT_MM;
	m.mesh_unit_mm = SRV_MESH_UNIT_MM;
	m.fps = w->fps;
	m.last_seq = w->last_seq;
	m.server_id = (char *)w->server_id;
	m.vertex_count = (uint32_t)w->geo->vertex_count;
	m.domain = (char *)w->geo->domain;
	m.basis_exact = w->geo->basis_exact;
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_WELCOME;
	env.welcome = &m;
	return srv_codec_pack(&env);
}

static ProtobufCBinaryData
bytes(const void *p, size_t n)
{
	return (ProtobufCBinaryData){ .len = n, .data = (uint8_t *)p };
}

/* MeshInit.crease from core's (core/crease.h: folds_brow.c's samples and
 * figures); brow, brows and pts are its storage. */
static void
mesh_crease(const struct om_crease *c, Omote__V1__MeshCrease *m,
	    Omote__V1__MeshBrow brow[2], Omote__V1__MeshBrow *brows[2],
	    float pts[2][3][OM_CREASE_SAMPLES * 2])
{
	for (int k = 0; k < c->n_eyes; k++) {
		const struct om_crease_eye *e = &c->eye[k];
		const double (*src[3])[2] = { e->lid, e->crease, e->brow };

		omote__v1__mesh_brow__init(&brow[k]);
		brow[k].side = (uint32_t)e->side;
		brow[k].up_x = (float)e->up[0];
		brow[k].up_y = (float)e->up[1];
		for (int j = 0; j < 3; j++)
			for (int i = 0; i < e->n * 2; i++)
				pts[k][j][i] = (float)src[j][i / 2][i % 2];
		brow[k].n_lid = brow[k].n_crease = brow[k].n_brow =
			(size_t)e->n * 2;
		brow[k].lid = pts[k][0];
		brow[k].crease = pts[k][1];
		brow[k].brow = pts[k][2];
		brows[k] = &brow[k];
	}
	m->n_eyes = (size_t)c->n_eyes;
	m->eyes = brows;
	m->s_c = (float)c->s_c;
	m->s_r = (float)c->s_r;
	m->fall_onset_mm = (float)c->fall_onset_mm;
	m->fall_full_mm = (float)c->fall_full_mm;
	m->line_mm = (float)c->line_mm;
	m->shadow_mm = (float)c->shadow_mm;
	m->crease_dark = (float)c->crease_dark;
	m->shadow_dark = (float)c->shadow_dark;
	m->brow_shade = (float)c->brow_shade;
}

/* MeshInit of the engine's mesh, plus the six fields (BASIS) or Psi and
 * the domain's mapping (COEFFS). */
static struct srv_msg *
mesh_init(const struct srv_engine *e, bool basis, bool coeffs)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__MeshInit m = OMOTE__V1__MESH_INIT__INIT;
	ProtobufCBinaryData fields[OM_EXPR_COUNT];
	Omote__V1__MeshEye eye[2], *eyes[2];
	Omote__V1__MeshSlit slit = OMOTE__V1__MESH_SLIT__INIT;
	Omote__V1__MeshCrease crease = OMOTE__V1__MESH_CREASE__INIT;
	Omote__V1__MeshChin chin = OMOTE__V1__MESH_CHIN__INIT;
	Omote__V1__MeshBrow brow[2], *brows[2];
	float brow_pts[2][3][OM_CREASE_SAMPLES * 2];
	float iris[2][3];
	struct srv_mesh_view v;

	srv_engine_mesh(e, &v);
	for (int k = 0; !basis && k < v.n_eyes; k++) {
		const struct om_eye *o = &v.eyes[k];

		omote__v1__mesh_eye__init(&eye[k]);
		eye[k].side = (uint32_t)o->side;
		eye[k].inner_x = (float)o->a[0];
		eye[k].inner_y = (float)o->a[1];
		eye[k].u_x = (float)o->u[0];
		eye[k].u_y = (float)o->u[1];
		eye[k].up_x = (float)o->up[0];
		eye[k].up_y = (float)o->up[1];
		eye[k].length_mm = (float)o->len;
		eye[k].lid_bulge_mm = (float)o->kc;
		eye[k].neutral_gap_mm = (float)o->a0;
		eye[k].iris_t = (float)o->tc;
		eye[k].iris_radius_mm = (float)o->iris_r;
		eye[k].s_c = (float)o->s_c;
		eye[k].s_r = (float)o->s_r;
		eye[k].upper_point = (uint32_t)o->upper;
		eye[k].lower_point = (uint32_t)o->lower;
		memcpy(iris[k], o->iris_rgb, sizeof(iris[k]));
		eye[k].n_iris_rgb = 3;
		eye[k].iris_rgb = iris[k];
		if (coeffs)
			eye[k].lift_psi = bytes(v.eye_rows + (size_t)k *
						OM_EYE_LIFTS * v.points,
						OM_EYE_LIFTS * v.points *
						sizeof(float));
		eyes[k] = &eye[k];
		m.n_eyes = (size_t)k + 1;
		m.eyes = eyes;
	}
	if (v.slit_n > 0) {	/* raster_holes.c's figures (core/warp.h) */
		slit.first_column = (uint32_t)v.slit_c0;
		slit.n_rows = (size_t)v.slit_n;
		slit.rows = (float *)v.slit_row;
		slit.n_lip_rgb = (size_t)v.slit_n * 3;
		slit.lip_rgb = (float *)v.slit_rgb;
		slit.lip_shade = (float)OM_WARP_LIP_SHADE;
		slit.lip_shade_mm = (float)OM_WARP_LIP_SHADE_MM;
		slit.recess_mm = (float)OM_WARP_CAVITY_RECESS_MM;
		m.slit = &slit;
	}
	if (v.crease && v.crease->n_eyes > 0) {
		mesh_crease(v.crease, &crease, brow, brows, brow_pts);
		m.crease = &crease;
	}
	if (v.chin_px) {
		chin.column = v.chin_px[0];
		chin.row = v.chin_px[1];
		chin.n_drop_mm = OM_EXPR_COUNT;
		chin.drop_mm = (float *)v.chin_drop;
		m.chin = &chin;
	}
	m.vertex_count = (uint32_t)v.vertex_count;
	m.positions = bytes(v.position, v.vertex_count * 3 * sizeof(float));
	m.uvs = bytes(v.uv, v.vertex_count * 2 * sizeof(float));
	m.indices = bytes(v.index, v.triangle_count * 3 * sizeof(uint32_t));
	m.texture_width = (uint32_t)v.tex_w;
	m.texture_height = (uint32_t)v.tex_h;
	m.texture = bytes(v.texture, (size_t)v.tex_w * (size_t)v.tex_h * 3);
	m.mesh_unit_mm = SRV_MESH_UNIT_MM;
	if (basis) {
		for (int k = 0; k < OM_EXPR_COUNT; k++)
			fields[k] = bytes(v.basis + (size_t)k *
					  v.vertex_count * 3,
					  v.vertex_count * 3 * sizeof(float));
		m.n_basis = OM_EXPR_COUNT;
		m.basis = fields;
	}
	if (coeffs) {
		struct srv_geometry g;

		srv_engine_geometry(e, &g);
		m.psi = bytes(v.psi, v.vertex_count * v.points *
			      sizeof(*v.psi));
		m.point_count = (uint32_t)v.points;
		m.domain = (char *)g.domain;
		m.s_c = v.s_c;
		m.s_r = v.s_r;
		m.cols = (uint32_t)g.cols;
		m.rows = (uint32_t)g.rows;
		m.pitch_mm = g.pitch_mm;
		m.top_y_mm = g.top_y_mm;
		m.pixels = bytes(v.pixel, v.vertex_count * sizeof(*v.pixel));
	}
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_MESH_INIT;
	env.mesh_init = &m;
	return srv_codec_pack(&env);
}

struct srv_msg *
srv_codec_mesh_init(const struct srv_engine *e, bool basis)
{
	return mesh_init(e, basis, false);
}

struct srv_msg *
srv_codec_coeffs_init(const struct srv_engine *e)
{
	return mesh_init(e, false, true);
}

static struct om_fcodec_image
picture(const struct srv_output *o)
{
	struct om_fcodec_image p = { (uint32_t)o->cols, (uint32_t)o->rows,
				     o->range, o->rgb };

	return p;
}

/* The Frame of `o` against `base` (NULL: key) with these coded bytes. */
static struct srv_msg *
frame_msg(const struct srv_output *o, const struct srv_output *base,
	  const struct om_fcodec_rect *r, int codec, const void *range,
	  size_t range_len, const void *rgb, size_t rgb_len)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Frame f = OMOTE__V1__FRAME__INIT;
	float weights[OM_EXPR_COUNT];

	memcpy(weights, o->weights, sizeof(weights));
	f.seq = o->seq;
	f.client_time_us = o->client_time_us;
	f.frame_no = o->frame_no;
	f.key = !base;
	f.base_frame_no = base ? base->frame_no : 0;
	f.codec = (Omote__V1__FrameCodec)codec;
	f.x = r->x;
	f.y = r->y;
	f.width = r->w;
	f.height = r->h;
	f.range = bytes(range, range_len);
	f.rgb = bytes(rgb, rgb_len);
	f.n_weights = OM_EXPR_COUNT;
	f.weights = weights;
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_FRAME;
	env.frame = &f;
	return srv_codec_pack(&env);
}

struct srv_msg *
srv_codec_frame(const struct srv_output *o, const struct srv_output *base)
{
	struct om_fcodec_image cur = picture(o), prev;
	struct om_fcodec_rect r = { 0, 0, cur.cols, cur.rows };
	size_t cols = (size_t)o->cols, w, h;
	uint16_t *range;
	uint8_t *rgb;
	struct srv_msg *m;

	assert(o->range && (!base || base->range));
	if (base) {
		prev = picture(base);
		om_fcodec_rect(&cur, &prev, &r);
	}
	w = r.w;
	h = r.h;
	range = malloc(w * h * sizeof(*range) + 1);
	rgb = malloc(w * h * 3 + 1);
	if (!range || !rgb) {
		free(range);
		free(rgb);
		return NULL;
	}
	for (size_t y = 0; y < h; y++) {
		memcpy(&range[y * w], &o->range[(r.y + y) * cols + r.x],
		       w * sizeof(*range));
		memcpy(&rgb[3 * y * w], &o->rgb[3 * ((r.y + y) * cols + r.x)],
		       3 * w);
	}
	m = frame_msg(o, base, &r, OM_FCODEC_RAW, range, w * h * sizeof(*range),
		      rgb, w * h * 3);
	free(range);
	free(rgb);
	return m;
}

/* Range and colour of one rectangle, coded; colour NULL: code it here. */
static struct srv_msg *
packed(const struct srv_output *o, const struct srv_output *base,
       const struct om_fcodec_rect *r, uint8_t **rgb, size_t *rgb_len)
{
	struct om_fcodec_image cur = picture(o), prev;
	uint8_t *range = NULL;
	size_t range_len;
	struct srv_msg *m = NULL;

	if (base)
		prev = picture(base);
	if (om_fcodec_range_pack(&cur, base ? &prev : NULL, r,
				 OM_FCODEC_ZLIB_LEVEL, &range, &range_len,
				 NULL) < 0)
		return NULL;
	if (!*rgb && om_fcodec_rgb_pack(&cur, r, OM_FCODEC_JPEG_QUALITY, rgb,
					rgb_len, NULL) < 0)
		goto out;
	m = frame_msg(o, base, r, OM_FCODEC_PACKED, range, range_len, *rgb,
		      *rgb_len);
out:
	free(range);
	return m;
}

int
srv_codec_frames_packed(const struct srv_output *o,
			const struct srv_output *base, bool want_key,
			struct srv_msg **key, struct srv_msg **delta)
{
	struct om_fcodec_image cur = picture(o), prev;
	struct om_fcodec_rect kr = { 0 }, dr;
	uint8_t *rgb = NULL;
	size_t rgb_len = 0;
	struct srv_msg *k = NULL, *d = NULL;

	assert(o->range && (!base || base->range));
	want_key = want_key || !base;
	if (want_key) {
		om_fcodec_rect(&cur, NULL, &kr);
		k = packed(o, NULL, &kr, &rgb, &rgb_len);
	}
	if ((k || !want_key) && base) {
		prev = picture(base);
		om_fcodec_rect(&cur, &prev, &dr);
		/* In steady animation both are the head: one JPEG serves. */
		if (memcmp(&dr, &kr, sizeof(dr))) {
			free(rgb);
			rgb = NULL;
		}
		d = packed(o, base, &dr, &rgb, &rgb_len);
	}
	free(rgb);
	if ((want_key && !k) || (base && !d)) {
		srv_msg_unref(k);
		srv_msg_unref(d);
		return -ENOMEM;
	}
	*key = k;
	*delta = d;
	return 0;
}

struct srv_msg *
srv_codec_mesh_delta(const struct srv_output *o,
		     const struct srv_output *base)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__MeshDelta d = OMOTE__V1__MESH_DELTA__INIT;
	uint32_t *idx = malloc(o->nv * sizeof(*idx) + 1);
	int16_t *val = malloc(o->nv * 3 * sizeof(*val) + 1);
	float weights[OM_EXPR_COUNT];
	struct srv_msg *m = NULL;
	size_t n = 0;

	assert(o->mesh && (!base || base->mesh));
	if (!idx || !val)
		goto out;
	for (size_t v = 0; v < o->nv; v++) {
		const int16_t *q = &o->mesh[3 * v];
		const int16_t zero[3] = { 0, 0, 0 };
		const int16_t *b = base ? &base->mesh[3 * v] : zero;

		if (q[0] == b[0] && q[1] == b[1] && q[2] == b[2])
			continue;
		idx[n] = (uint32_t)v;
		memcpy(&val[3 * n], q, 3 * sizeof(*q));
		n++;
	}
	memcpy(weights, o->weights, sizeof(weights));
	d.seq = o->seq;
	d.client_time_us = o->client_time_us;
	d.frame_no = o->frame_no;
	d.base_frame_no = base ? base->frame_no : 0;
	d.key = !base;
	d.vertices = bytes(idx, n * sizeof(*idx));
	d.values = bytes(val, n * 3 * sizeof(*val));
	d.n_weights = OM_EXPR_COUNT;
	d.weights = weights;
	d.n_eye_lifts = (size_t)o->n_eye_lifts;
	d.eye_lifts = (float *)o->eye_lifts;
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_MESH_DELTA;
	env.mesh_delta = &d;
	m = srv_codec_pack(&env);
out:
	free(idx);
	free(val);
	return m;
}

struct srv_msg *
srv_codec_basis_weights(const struct srv_output *o)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__BasisWeights b = OMOTE__V1__BASIS_WEIGHTS__INIT;
	float weights[OM_EXPR_COUNT];

	memcpy(weights, o->weights, sizeof(weights));
	b.seq = o->seq;
	b.client_time_us = o->client_time_us;
	b.frame_no = o->frame_no;
	b.n_weights = OM_EXPR_COUNT;
	b.weights = weights;
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_BASIS_WEIGHTS;
	env.basis_weights = &b;
	return srv_codec_pack(&env);
}

struct srv_msg *
srv_codec_coeffs(struct srv_output *o)
{
	struct srv_coeffs_frame f = {
		.seq = o->seq,
		.client_time_us = o->client_time_us,
		.frame_no = o->frame_no,
		.weights = o->weights,
		.alpha = o->alpha,
		.n_alpha = o->alpha_len,
	};
	size_t max = srv_coeffs_wire_max(o->alpha_len);
	struct srv_msg *m = o->spare;

	o->spare = NULL;
	if (m && (m->refs != 1 || m->cap < max)) {
		srv_msg_unref(m);
		m = NULL;
	}
	if (!m && !(m = msg_inline(max)))
		return NULL;
	m->len = srv_coeffs_wire(&f, srv_msg_payload(m));
	return m;
}

struct srv_msg *
srv_codec_stats(const struct srv_stats *s)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Stats m = OMOTE__V1__STATS__INIT;

	m.frames_sent = s->frames_sent;
	m.frames_skipped = s->frames_skipped;
	m.bytes_sent = s->bytes_sent;
	m.emotions_received = s->emotions;
	m.viewers = s->viewers;
	m.synth_ms_p50 = s->p50_ms;
	m.synth_ms_p99 = s->p99_ms;
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_STATS;
	env.stats = &m;
	return srv_codec_pack(&env);
}

struct srv_msg *
srv_codec_enrolled(const char *avatar, const char *publish, const char *view,
		   uint64_t region, uint64_t psi_bytes, double ms)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Enrolled m = OMOTE__V1__ENROLLED__INIT;

	m.avatar = (char *)avatar;
	m.publish_token = (char *)publish;
	m.view_token = (char *)view;
	m.region_vertices = region;
	m.psi_bytes = psi_bytes;
	m.precompute_ms = ms;
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_ENROLLED;
	env.enrolled = &m;
	return srv_codec_pack(&env);
}

struct srv_msg *
srv_codec_deleted(const char *avatar)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Deleted m = OMOTE__V1__DELETED__INIT;

	m.avatar = (char *)avatar;
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_DELETED;
	env.deleted = &m;
	return srv_codec_pack(&env);
}

struct srv_msg *
srv_codec_progress(const char *stage, float fraction)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Progress m = OMOTE__V1__PROGRESS__INIT;

	m.stage = (char *)stage;
	m.fraction = fraction;
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_PROGRESS;
	env.progress = &m;
	return srv_codec_pack(&env);
}

int
srv_codec_weights(const float *in, size_t n, double out[OM_EXPR_COUNT],
		  char *why, size_t why_len)
{
	double w[OM_EXPR_COUNT];

	if (n != OM_EXPR_COUNT) {
		snprintf(why, why_len, "Emotion.weights: %zu values, "
			 "expected 6 (anger disgust fear happiness sadness "
			 "surprise)", n);
		return -EINVAL;
	}
	for (size_t k = 0; k < n; k++) {
		if (!isfinite(in[k]) || in[k] < OM_WEIGHT_MIN ||
		    in[k] > OM_WEIGHT_MAX) {
			snprintf(why, why_len, "Emotion.weights[%zu] (%s) = %g: "
				 "must be finite and within [%g, %g]", k,
				 om_expr_name((int)k), (double)in[k],
				 OM_WEIGHT_MIN, OM_WEIGHT_MAX);
			return -EINVAL;
		}
		w[k] = in[k];
	}
	memcpy(out, w, sizeof(w));
	return 0;
}
