/*
 * Envelope helpers (see envelope.h): bounded unpack with a reason, pack with
 * headroom, the output's length checks, and ErrorCode and Mode
 * names taken from protobuf-c's own descriptors so that they can never
 * drift from omote.proto.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/log.h"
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

/* A base-128 varint at p[*i], len bytes in all; false when cut short. */
static bool
varint(const uint8_t *p, size_t len, size_t *i, uint64_t *v)
{
	*v = 0;
	for (int shift = 0; *i < len && shift < 64; shift += 7) {
		uint8_t b = p[(*i)++];

		*v |= (uint64_t)(b & 0x7f) << shift;
		if (!(b & 0x80))
			return true;
	}
	return false;
}

/*
 * protobuf-c keeps every byte of a string but hands it out as a C string,
 * so a NUL inside would cut it silently ("token\0junk" compared as
 * "token", "ok\0../x" as "ok"). The wire is walked again after a successful
 * unpack (so it is well formed) and a string field holding a NUL, in the
 * Envelope or any message inside it, is named in `why`. Depth is bounded
 * by omote.proto's nesting, and by 8 in any case.
 */
static bool
has_nul(const ProtobufCMessageDescriptor *d, const uint8_t *p, size_t len,
	int depth, char *why, size_t why_len)
{
	size_t i = 0;
	uint64_t tag, n;

	while (i < len && varint(p, len, &i, &tag)) {
		const ProtobufCFieldDescriptor *f;

		switch (tag & 7) {
		case 0:
			if (!varint(p, len, &i, &n))
				return false;
			continue;
		case 1:
			i += 8;
			continue;
		case 5:
			i += 4;
			continue;
		case 2:
			break;
		default:
			return false;	/* unpack refused these already */
		}
		if (!varint(p, len, &i, &n) || n > len - i)
			return false;
		f = protobuf_c_message_descriptor_get_field(d,
							    (unsigned)(tag >> 3));
		if (f && f->type == PROTOBUF_C_TYPE_STRING &&
		    memchr(p + i, '\0', (size_t)n)) {
			if (why)
				snprintf(why, why_len, "%s.%s holds a NUL byte "
					 "(at byte %zu of %llu); strings are "
					 "text", d->short_name, f->name,
					 (size_t)((const uint8_t *)memchr(
					 p + i, '\0', (size_t)n) - (p + i)),
					 (unsigned long long)n);
			return true;
		}
		if (f && f->type == PROTOBUF_C_TYPE_MESSAGE && depth < 8 &&
		    has_nul(f->descriptor, p + i, (size_t)n, depth + 1, why,
			    why_len))
			return true;
		i += (size_t)n;
	}
	return false;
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
	/* Unknown fields beside a known message, or inside it, are ignored as
	 * proto3 readers do (a newer peer's additions; omote.proto says so):
	 * only a message this version does not know at all is refused. */
	if (has_nul(&omote__v1__envelope__descriptor, buf, len, 0, why,
		    why_len))
		goto bad;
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

/* A malformed message: its reason into why, -EBADMSG. */
#define bad(why, why_len, ...) om_why(-EBADMSG, why, why_len, __VA_ARGS__)

/* Six weights; with `none_ok`, none too. */
static int
check_weights(const char *what, size_t n, bool none_ok, char *why,
	      size_t why_len)
{
	if (n == OM_PROTO_WEIGHTS || (none_ok && n == 0))
		return 0;
	return bad(why, why_len, "%s: %zu weights, expected %s6", what, n,
		   none_ok ? "0 or " : "");
}

static int
check_frame(const Omote__V1__Frame *f, char *why, size_t why_len)
{
	uint64_t px = (uint64_t)f->width * f->height;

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
	return check_weights("Frame", f->n_weights, true, why, why_len);
}

/* MeshInit.eyes: at most one of each side, finite geometry, three iris
 * channels, lift_psi 6 rows of the points (COEFFS) or none. */
static int
check_eyes(const Omote__V1__MeshInit *m, char *why, size_t why_len)
{
	unsigned seen = 0;

	if (m->n_eyes > 2)
		return bad(why, why_len, "MeshInit: %zu eyes, at most 2",
			   m->n_eyes);
	for (size_t k = 0; k < m->n_eyes; k++) {
		const Omote__V1__MeshEye *e = m->eyes[k];
		const float f[] = { e->inner_x, e->inner_y, e->u_x, e->u_y,
				    e->up_x, e->up_y, e->lid_bulge_mm,
				    e->neutral_gap_mm, e->iris_t };
		bool ok = e->side < 2 && !(seen & (1u << e->side)) &&
			  e->length_mm > 0 && e->iris_radius_mm > 0 &&
			  e->s_c > 0 && e->s_r > 0 && e->n_iris_rgb == 3 &&
			  isfinite(e->length_mm) && isfinite(e->s_c) &&
			  isfinite(e->s_r) && isfinite(e->iris_radius_mm);

		for (size_t j = 0; j < sizeof(f) / sizeof(f[0]); j++)
			ok = ok && isfinite(f[j]);
		for (size_t j = 0; ok && j < e->n_iris_rgb; j++)
			ok = isfinite(e->iris_rgb[j]);
		if (!ok)
			return bad(why, why_len, "MeshInit: eye %zu (side %u): "
				   "a side twice or not 0/1, a length, scale "
				   "or radius not positive, a value not "
				   "finite, or not 3 iris channels", k,
				   e->side);
		seen |= 1u << e->side;
		if (e->lift_psi.len != (uint64_t)m->point_count * 6 * 4)
			return bad(why, why_len, "MeshInit: eye %zu has %zu "
				   "lift_psi bytes, expected %llu (6 rows of "
				   "%u points)", k, e->lift_psi.len,
				   (unsigned long long)m->point_count * 24,
				   m->point_count);
	}
	return 0;
}

/* MeshInit.slit: 2 .. texture_width columns inside the texture, finite
 * rows inside it, three lip channels a column in [0, 1] or all -1, the
 * shade in [0, 1] over a positive height, a depth not negative. */
static int
check_slit(const Omote__V1__MeshInit *m, char *why, size_t why_len)
{
	const Omote__V1__MeshSlit *s = m->slit;

	if (!s)
		return 0;
	if (s->n_rows < 2 || s->n_rows > m->texture_width ||
	    s->first_column > m->texture_width - s->n_rows)
		return bad(why, why_len, "MeshInit.slit: %zu columns from "
			   "column %u, expected 2 or more inside the %u "
			   "texture columns", s->n_rows, s->first_column,
			   m->texture_width);
	if (s->n_lip_rgb != s->n_rows * 3)
		return bad(why, why_len, "MeshInit.slit: %zu lip_rgb values "
			   "for %zu columns, expected 3 a column",
			   s->n_lip_rgb, s->n_rows);
	for (size_t k = 0; k < s->n_rows; k++) {
		const float *c = s->lip_rgb + k * 3;
		bool none = c[0] == -1.0f && c[1] == -1.0f && c[2] == -1.0f;

		if (!(s->rows[k] >= 0 && s->rows[k] < m->texture_height))
			return bad(why, why_len, "MeshInit.slit: row %g at "
				   "column %zu, outside the %u texture rows",
				   (double)s->rows[k], s->first_column + k,
				   m->texture_height);
		for (int d = 0; !none && d < 3; d++)
			if (!(c[d] >= 0 && c[d] <= 1))
				return bad(why, why_len, "MeshInit.slit: "
					   "lip_rgb %g at column %zu, expected "
					   "0 .. 1 (or -1 -1 -1: none)",
					   (double)c[d], s->first_column + k);
	}
	if (!(s->lip_shade >= 0 && s->lip_shade <= 1) ||
	    !(s->lip_shade_mm > 0) || !isfinite(s->lip_shade_mm) ||
	    !(s->recess_mm >= 0) || !isfinite(s->recess_mm))
		return bad(why, why_len, "MeshInit.slit: lip_shade %g, "
			   "lip_shade_mm %g, recess_mm %g: expected 0 .. 1, "
			   "positive and not negative", (double)s->lip_shade,
			   (double)s->lip_shade_mm, (double)s->recess_mm);
	return 0;
}

/* MeshInit.crease: one or two eyes, at most one a side, a unit up, 2 ..
 * 17 samples of three points each inside the texture, positive scales and
 * widths, the onset under the full fall, the depths in [0, 1]. */
static int
check_crease(const Omote__V1__MeshInit *m, char *why, size_t why_len)
{
	const Omote__V1__MeshCrease *c = m->crease;
	unsigned sides = 0;

	if (!c)
		return 0;
	if (c->n_eyes < 1 || c->n_eyes > 2)
		return bad(why, why_len, "MeshInit.crease: %zu eyes, expected "
			   "1 or 2", c->n_eyes);
	for (size_t k = 0; k < c->n_eyes; k++) {
		const Omote__V1__MeshBrow *b = c->eyes[k];
		const float *pts[3] = { b->lid, b->crease, b->brow };
		double up = hypot(b->up_x, b->up_y);

		if (b->side > 1 || (sides & (1u << b->side)))
			return bad(why, why_len, "MeshInit.crease: eye %zu has "
				   "side %u, expected 0 or 1, once each", k,
				   b->side);
		sides |= 1u << b->side;
		if (!(fabs(up - 1) < 1e-3))
			return bad(why, why_len, "MeshInit.crease: eye %zu's "
				   "up (%g, %g) is not a unit", k,
				   (double)b->up_x, (double)b->up_y);
		if (b->n_lid < 4 || b->n_lid > 34 || b->n_lid % 2 ||
		    b->n_crease != b->n_lid || b->n_brow != b->n_lid)
			return bad(why, why_len, "MeshInit.crease: eye %zu has "
				   "%zu lid, %zu crease and %zu brow values, "
				   "expected the same even 4 .. 34", k,
				   b->n_lid, b->n_crease, b->n_brow);
		for (int j = 0; j < 3; j++)
			for (size_t i = 0; i < b->n_lid; i++) {
				double lim = i % 2 ? m->texture_height
						   : m->texture_width;

				if (!(pts[j][i] >= 0 && pts[j][i] < lim))
					return bad(why, why_len, "MeshInit."
						   "crease: eye %zu sample %zu: "
						   "%g outside the %ux%u "
						   "texture", k, i / 2,
						   (double)pts[j][i],
						   m->texture_width,
						   m->texture_height);
			}
	}
	if (!(c->s_c > 0 && c->s_r > 0 && c->line_mm > 0 &&
	      c->shadow_mm > 0 && c->fall_onset_mm > 0 &&
	      c->fall_full_mm > c->fall_onset_mm &&
	      isfinite(c->s_c) && isfinite(c->s_r) && isfinite(c->line_mm) &&
	      isfinite(c->shadow_mm) && isfinite(c->fall_full_mm)))
		return bad(why, why_len, "MeshInit.crease: s_c %g, s_r %g, "
			   "line_mm %g, shadow_mm %g, falls %g .. %g: expected "
			   "positive and finite, the onset under the full",
			   (double)c->s_c, (double)c->s_r, (double)c->line_mm,
			   (double)c->shadow_mm, (double)c->fall_onset_mm,
			   (double)c->fall_full_mm);
	if (!(c->crease_dark >= 0 && c->crease_dark <= 1 &&
	      c->shadow_dark >= 0 && c->shadow_dark <= 1 &&
	      c->brow_shade >= 0 && c->brow_shade <= 1))
		return bad(why, why_len, "MeshInit.crease: crease_dark %g, "
			   "shadow_dark %g, brow_shade %g: expected 0 .. 1",
			   (double)c->crease_dark, (double)c->shadow_dark,
			   (double)c->brow_shade);
	return 0;
}

/* MeshInit.chin `c` (when there is one): the pixel inside the texture,
 * six finite drops within OM_PROTO_CHIN_DROP_MM. */
static int
check_chin(const Omote__V1__MeshInit *m, const Omote__V1__MeshChin *c,
	   char *why, size_t why_len)
{
	if (!(c->column >= 0 && c->column < m->texture_width &&
	      c->row >= 0 && c->row < m->texture_height))
		return bad(why, why_len, "MeshInit.chin: pixel (%g, %g) "
			   "outside the %ux%u texture", (double)c->column,
			   (double)c->row, m->texture_width, m->texture_height);
	if (c->n_drop_mm != OM_PROTO_WEIGHTS)
		return bad(why, why_len, "MeshInit.chin: %zu drops, expected "
			   "6", c->n_drop_mm);
	for (size_t k = 0; k < c->n_drop_mm; k++)
		if (!(fabsf(c->drop_mm[k]) <= OM_PROTO_CHIN_DROP_MM))
			return bad(why, why_len, "MeshInit.chin: drop %zu is "
				   "%g mm, expected within %g", k,
				   (double)c->drop_mm[k],
				   (double)OM_PROTO_CHIN_DROP_MM);
	return 0;
}

static int
check_mesh_init(const Omote__V1__MeshInit *m, char *why, size_t why_len)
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
	if (m->n_basis != 0 && m->n_basis != OM_PROTO_WEIGHTS)
		return bad(why, why_len, "MeshInit: %zu basis fields, "
			   "expected 0 or 6", m->n_basis);
	for (size_t k = 0; k < m->n_basis; k++)
		if (m->basis[k].len != vc * 12)
			return bad(why, why_len,
				   "MeshInit: basis %zu has %zu bytes, "
				   "expected %llu", k, m->basis[k].len,
				   (unsigned long long)(vc * 12));
	if (check_eyes(m, why, why_len) < 0 || check_slit(m, why, why_len) < 0 ||
	    check_crease(m, why, why_len) < 0 ||
	    (m->chin && check_chin(m, m->chin, why, why_len) < 0))
		return -EBADMSG;
	/* COEFFS: Psi vertex_count x point_count floats, a pixel a vertex
	 * on the grid, and the image domain's scales */
	if (!m->psi.len && !m->point_count && !m->pixels.len)
		return 0;
	if (!m->point_count || m->point_count > OM_PROTO_POINTS_MAX ||
	    m->psi.len != vc * m->point_count * 4 || m->pixels.len != vc * 4)
		return bad(why, why_len, "MeshInit: %llu vertices, %u points "
			   "but %zu Psi and %zu pixel bytes",
			   (unsigned long long)vc, m->point_count, m->psi.len,
			   m->pixels.len);
	if (!m->cols || !m->rows || !(m->pitch_mm > 0) ||
	    !isfinite(m->top_y_mm))
		return bad(why, why_len, "MeshInit: cylinder %ux%u, pitch "
			   "%g mm, top %g mm", m->cols, m->rows,
			   (double)m->pitch_mm, (double)m->top_y_mm);
	if (strcmp(m->domain, "cartesian") &&
	    (strcmp(m->domain, "image") || !(m->s_c > 0) || !(m->s_r > 0) ||
	     !isfinite(m->s_c) || !isfinite(m->s_r)))
		return bad(why, why_len, "MeshInit: domain '%s', s_c %g, s_r "
			   "%g: expected cartesian, or image with positive "
			   "scales", m->domain, m->s_c, m->s_r);
	for (size_t v = 0; v < vc; v++) {
		uint32_t px;

		memcpy(&px, m->pixels.data + v * 4, 4);
		if (px / m->cols >= m->rows)
			return bad(why, why_len, "MeshInit: vertex %zu at "
				   "pixel %u, outside the %ux%u grid", v, px,
				   m->cols, m->rows);
	}
	return 0;
}

static int
check_coeffs(const Omote__V1__Coeffs *c, char *why, size_t why_len)
{
	if (!c->alpha.len || c->alpha.len % 12 ||
	    c->alpha.len > OM_PROTO_POINTS_MAX * 12)
		return bad(why, why_len, "Coeffs: %zu alpha bytes, not n x 3 "
			   "float32 (n 1 .. %d)", c->alpha.len,
			   OM_PROTO_POINTS_MAX);
	return check_weights("Coeffs", c->n_weights, false, why, why_len);
}

static int
check_mesh_delta(const Omote__V1__MeshDelta *d, char *why, size_t why_len)
{
	if (d->vertices.len % 4 || d->values.len != d->vertices.len / 4 * 6)
		return bad(why, why_len,
			   "MeshDelta: %zu vertex bytes and %zu value bytes "
			   "do not make n uint32 and n*3 int16",
			   d->vertices.len, d->values.len);
	if (d->n_eye_lifts % 6 || d->n_eye_lifts > 12)
		return bad(why, why_len, "MeshDelta: %zu eye lifts, not 6 "
			   "per eye for at most 2 eyes", d->n_eye_lifts);
	for (size_t k = 0; k < d->n_eye_lifts; k++)
		if (!isfinite(d->eye_lifts[k]))
			return bad(why, why_len, "MeshDelta: eye lift %zu is "
				   "not finite", k);
	return check_weights("MeshDelta", d->n_weights, true, why, why_len);
}

int
om_envelope_check_output(const Omote__V1__Envelope *env, char *why,
			 size_t why_len)
{
	switch (env->msg_case) {
	case OMOTE__V1__ENVELOPE__MSG_FRAME:
		return check_frame(env->frame, why, why_len);
	case OMOTE__V1__ENVELOPE__MSG_MESH_INIT:
		return check_mesh_init(env->mesh_init, why, why_len);
	case OMOTE__V1__ENVELOPE__MSG_MESH_DELTA:
		return check_mesh_delta(env->mesh_delta, why, why_len);
	case OMOTE__V1__ENVELOPE__MSG_BASIS_WEIGHTS:
		return check_weights("BasisWeights",
				     env->basis_weights->n_weights, false, why,
				     why_len);
	case OMOTE__V1__ENVELOPE__MSG_COEFFS:
		return check_coeffs(env->coeffs, why, why_len);
	default:
		return 0;
	}
}

/* Mode's values in omote.proto's order, named as on the command line. */
static const char *const mode_names[] = { "unspecified", "frame", "mesh",
					  "basis", "coeffs" };
_Static_assert(OMOTE__V1__MODE__COEFFS == 4,
	       "mode_names follows omote.proto");

int
om_mode_parse(const char *name, Omote__V1__Mode *out)
{
	for (size_t i = OMOTE__V1__MODE__FRAME;
	     i < sizeof(mode_names) / sizeof(*mode_names); i++)
		if (!strcmp(name, mode_names[i])) {
			*out = (Omote__V1__Mode)i;
			return 0;
		}
	return -EINVAL;
}

const char *
om_mode_name(Omote__V1__Mode mode)
{
	if ((unsigned)mode >= sizeof(mode_names) / sizeof(*mode_names))
		return mode_names[0];
	return mode_names[mode];
}
