/*
 * proto/envelope.c: the size check comes before any decoding; undecodable
 * messages, messages of no known type and NULs in strings are refused with
 * a reason; unknown fields beside a known message are ignored; packing
 * leaves the requested headroom; the output's lengths are checked against
 * its counts; the avatar-id rule; error-code and mode names follow
 * omote.proto.
 */
#include "config.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "envelope.h"
#include "id.h"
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

/* proto3's rule (omote.proto): unknown fields inside or beside a known
 * message are ignored, a newer peer's additions. */
static void
unknown_fields_beside_a_message_ignored(void)
{
	/* Hello { version: 1, field 30: 5 } inside Envelope field 1. */
	static const uint8_t msg[] = { 0x0a, 0x05, 0x08, 0x01, 0xf0, 0x01,
				       0x05 };
	/* the same, then Envelope field 99 */
	static const uint8_t both[] = { 0x0a, 0x05, 0x08, 0x01, 0xf0, 0x01,
					0x05, 0x98, 0x06, 0x01 };
	Omote__V1__Envelope *env = NULL;
	char why[128];

	CHECK_INT_EQ(om_envelope_unpack(msg, sizeof(msg), 100, &env, why,
					sizeof(why)), 0);
	CHECK(env && env->msg_case == OMOTE__V1__ENVELOPE__MSG_HELLO &&
	      env->hello->version == 1);
	omote__v1__envelope__free_unpacked(env, NULL);
	env = NULL;
	CHECK_INT_EQ(om_envelope_unpack(both, sizeof(both), 100, &env, why,
					sizeof(why)), 0);
	CHECK(env && env->msg_case == OMOTE__V1__ENVELOPE__MSG_HELLO);
	omote__v1__envelope__free_unpacked(env, NULL);
}

/* protobuf-c would hand out "tok\0junk" as "tok": refused, named. */
static void
nul_in_a_string_refused(void)
{
	/* Envelope { hello { token: "ab\0c" } } */
	static const uint8_t msg[] = { 0x0a, 0x06, 0x1a, 0x04, 'a', 'b', 0,
				       'c' };
	/* Envelope { enroll { scan: "\0" } }: bytes may hold NUL */
	static const uint8_t bytes[] = { 0x62, 0x03, 0x1a, 0x01, 0 };
	Omote__V1__Envelope *env = NULL;
	char why[128];

	CHECK_INT_EQ(om_envelope_unpack(msg, sizeof(msg), 100, &env, why,
					sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "Hello.token holds a NUL byte (at byte 2 of "
			   "4)");
	CHECK(env == NULL);
	CHECK_INT_EQ(om_envelope_unpack(bytes, sizeof(bytes), 100, &env, why,
					sizeof(why)), 0);
	CHECK(env && env->enroll->scan.len == 1);
	omote__v1__envelope__free_unpacked(env, NULL);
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
	/* an ErrorCode added to omote.proto moves OM_ERROR_CODE_COUNT */
	CHECK_INT_EQ(om_error_code_count(), OM_ERROR_CODE_COUNT);
}

/* Packs env and unpacks it again, then checks the output's lengths. */
static int
check_output(const Omote__V1__Envelope *env, char *why, size_t why_len)
{
	Omote__V1__Envelope *out;
	uint8_t *buf;
	size_t len;
	int ret;

	CHECK_INT_EQ(om_envelope_pack(env, 0, &buf, &len), 0);
	ret = om_envelope_unpack(buf, len, len, &out, why, why_len);
	free(buf);
	if (ret < 0)
		return ret;
	ret = om_envelope_check_output(out, why, why_len);
	omote__v1__envelope__free_unpacked(out, NULL);
	return ret;
}

static void
frame_lengths_match_the_rectangle(void)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Frame f = OMOTE__V1__FRAME__INIT;
	uint8_t range[2 * 6] = { 0 }, rgb[3 * 6] = { 0 };
	float w[6] = { 1 };
	char why[200] = "";

	env.msg_case = OMOTE__V1__ENVELOPE__MSG_FRAME;
	env.frame = &f;
	f.width = 3;
	f.height = 2;
	f.range = (ProtobufCBinaryData){ sizeof(range), range };
	f.rgb = (ProtobufCBinaryData){ sizeof(rgb), rgb };
	f.n_weights = 6;
	f.weights = w;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), 0);
	f.n_weights = 0;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), 0);
	f.n_weights = 5;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "Frame: 5 weights");
	f.n_weights = 6;

	f.height = 3;	/* claims 9 pixels, carries 6 */
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "Frame 3x3: range 12 bytes");

	/* FRAME_PACKED lengths are the frame codec's to check */
	f.codec = OMOTE__V1__FRAME_CODEC__FRAME_PACKED;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), 0);
	f.codec = 5;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "Frame.codec 5: expected FRAME_RAW");
}

static void
mesh_lengths_match_the_counts(void)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__MeshInit mi = OMOTE__V1__MESH_INIT__INIT;
	Omote__V1__MeshDelta md = OMOTE__V1__MESH_DELTA__INIT;
	Omote__V1__BasisWeights bw = OMOTE__V1__BASIS_WEIGHTS__INIT;
	uint8_t pos[36] = { 0 }, uv[24] = { 0 }, idx[12] = { 0 };
	uint8_t tex[12] = { 0 }, verts[8] = { 0 }, vals[12] = { 0 };
	ProtobufCBinaryData basis[6];
	float w[6] = { 0 };
	char why[200] = "";

	env.msg_case = OMOTE__V1__ENVELOPE__MSG_MESH_INIT;
	env.mesh_init = &mi;
	mi.vertex_count = 3;
	mi.positions = (ProtobufCBinaryData){ 36, pos };
	mi.uvs = (ProtobufCBinaryData){ 24, uv };
	mi.indices = (ProtobufCBinaryData){ 12, idx };
	mi.texture_width = 2;
	mi.texture_height = 2;
	mi.texture = (ProtobufCBinaryData){ 12, tex };
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), 0);
	for (int k = 0; k < 6; k++)
		basis[k] = (ProtobufCBinaryData){ 36, pos };
	mi.n_basis = 6;
	mi.basis = basis;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), 0);
	basis[4].len = 24;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "basis 4 has 24 bytes");
	mi.n_basis = 0;
	mi.indices.len = 8;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "not whole triangles");
	mi.indices.len = 12;
	mi.texture_height = 3;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "texture 2x3 but 12 bytes");

	env.msg_case = OMOTE__V1__ENVELOPE__MSG_MESH_DELTA;
	env.mesh_delta = &md;
	md.vertices = (ProtobufCBinaryData){ 8, verts };
	md.values = (ProtobufCBinaryData){ 12, vals };
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), 0);
	md.values.len = 10;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "MeshDelta: 8 vertex bytes and 10 value");

	env.msg_case = OMOTE__V1__ENVELOPE__MSG_BASIS_WEIGHTS;
	env.basis_weights = &bw;
	bw.n_weights = 6;
	bw.weights = w;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), 0);
	bw.n_weights = 0;	/* BasisWeights always carries six */
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "BasisWeights: 0 weights, expected 6");
}

static void
avatar_ids(void)
{
	char id[OM_AVATAR_ID_MAX + 2];

	CHECK(om_avatar_id_valid("demo_1-x", 8));
	CHECK(!om_avatar_id_valid("", 0));
	CHECK(!om_avatar_id_valid("Demo", 4));
	CHECK(!om_avatar_id_valid("de/mo", 5));
	CHECK(!om_avatar_id_valid("de.mo", 5));
	memset(id, 'a', sizeof(id));
	CHECK(om_avatar_id_valid(id, OM_AVATAR_ID_MAX));
	CHECK(!om_avatar_id_valid(id, OM_AVATAR_ID_MAX + 1));
}

/* COEFFS: Psi and pixels tied to vertices and points, pixels on the grid,
 * the image domain's scales positive, alpha whole points. */
static void
coeffs_lengths_match_the_counts(void)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__MeshInit mi = OMOTE__V1__MESH_INIT__INIT;
	Omote__V1__Coeffs co = OMOTE__V1__COEFFS__INIT;
	uint8_t pos[24] = { 0 }, uv[16] = { 0 }, psi[8 * 59] = { 0 };
	uint32_t pix[2] = { 0, 5 };
	float alpha[59 * 3] = { 0 }, w[6] = { 0 };
	char why[200] = "";

	env.msg_case = OMOTE__V1__ENVELOPE__MSG_MESH_INIT;
	env.mesh_init = &mi;
	mi.vertex_count = 2;
	mi.positions = (ProtobufCBinaryData){ 24, pos };
	mi.uvs = (ProtobufCBinaryData){ 16, uv };
	mi.point_count = 59;
	mi.psi = (ProtobufCBinaryData){ sizeof(psi), psi };
	mi.pixels = (ProtobufCBinaryData){ 8, (uint8_t *)pix };
	mi.domain = "image";
	mi.s_c = 1.2;
	mi.s_r = 2;
	mi.cols = 3;
	mi.rows = 2;
	mi.pitch_mm = 2;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), 0);
	pix[1] = 6;	/* row 2 of 2 */
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "vertex 1 at pixel 6, outside the 3x2 grid");
	pix[1] = 5;
	mi.psi.len -= 4;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "59 points but 468 Psi");
	mi.psi.len += 4;
	mi.s_c = 0;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "domain 'image'");
	mi.domain = "cartesian";
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), 0);

	env.msg_case = OMOTE__V1__ENVELOPE__MSG_COEFFS;
	env.coeffs = &co;
	co.alpha = (ProtobufCBinaryData){ sizeof(alpha), (uint8_t *)alpha };
	co.n_weights = 6;
	co.weights = w;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), 0);
	co.alpha.len = 20;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "Coeffs: 20 alpha bytes");
	co.alpha.len = sizeof(alpha);
	co.n_weights = 5;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "Coeffs: 5 weights");
}

/* env is refused with a reason containing text. */
static void
refused_with(const Omote__V1__Envelope *env, const char *text)
{
	char why[200] = "";

	CHECK_INT_EQ(check_output(env, why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, text);
}

/* MeshInit.eyes: a side once, finite positive geometry, three iris
 * channels, lift_psi 6 rows of the points; MeshDelta.eye_lifts 6 an eye. */
static void
eyes_checked(void)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__MeshInit mi = OMOTE__V1__MESH_INIT__INIT;
	Omote__V1__MeshDelta md = OMOTE__V1__MESH_DELTA__INIT;
	Omote__V1__MeshEye e0 = OMOTE__V1__MESH_EYE__INIT, e1;
	Omote__V1__MeshEye *eyes[3] = { &e0, &e1, &e1 };
	float iris[3] = { 0.1f, 0.05f, 0.03f }, lifts[13] = { 0 };
	uint8_t rows[6 * 4 * 2] = { 0 };
	char why[200] = "";

	env.msg_case = OMOTE__V1__ENVELOPE__MSG_MESH_INIT;
	env.mesh_init = &mi;
	e0.length_mm = 30;
	e0.iris_radius_mm = 5.8f;
	e0.s_c = e0.s_r = 0.9f;
	e0.n_iris_rgb = 3;
	e0.iris_rgb = iris;
	e1 = e0;
	e1.side = 1;
	mi.n_eyes = 2;
	mi.eyes = eyes;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), 0);
	e1.side = 0;
	refused_with(&env, "MeshInit: eye 1 (side 0)");
	e1.side = 1;
	e1.inner_x = NAN;
	refused_with(&env, "MeshInit: eye 1");
	e1.inner_x = 0;
	mi.n_eyes = 3;
	refused_with(&env, "MeshInit: 3 eyes, at most 2");
	mi.n_eyes = 2;
	e0.lift_psi = (ProtobufCBinaryData){ sizeof(rows), rows };
	refused_with(&env, "eye 0 has 48 lift_psi bytes, expected 0");

	env.msg_case = OMOTE__V1__ENVELOPE__MSG_MESH_DELTA;
	env.mesh_delta = &md;
	md.eye_lifts = lifts;
	lifts[3] = INFINITY;
	md.n_eye_lifts = 7;
	refused_with(&env, "MeshDelta: 7 eye lifts");
	md.n_eye_lifts = 6;
	refused_with(&env, "eye lift 3 is not finite");
	lifts[3] = 1;
	md.n_eye_lifts = 12;	/* two eyes */
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), 0);
}

/* env refused with text while *at is bad; *at restored after. */
static void
refused_at(const Omote__V1__Envelope *env, float *at, float bad,
	   const char *text)
{
	float was = *at;

	*at = bad;
	refused_with(env, text);
	*at = was;
}

/* env holds mi, a MeshInit of no vertices with an 8 x 400 texture. */
static void
mesh_init_8x400(Omote__V1__Envelope *env, Omote__V1__MeshInit *mi)
{
	static uint8_t tex[8 * 400 * 3];

	mi->texture = (ProtobufCBinaryData){ sizeof(tex), tex };
	mi->texture_width = 8;
	mi->texture_height = 400;
	env->mesh_init = mi;
	env->msg_case = OMOTE__V1__ENVELOPE__MSG_MESH_INIT;
}

/* MeshInit.slit: columns inside the texture, rows inside it, 3 lip
 * channels a column in [0, 1] or -1 -1 -1, the shade and depth in range. */
static void
slit_checked(void)
{
	float rows[3] = { 300.5f, 301.0f, 300.25f };
	float rgb[9] = { 0.3f, 0.1f, 0.1f, -1, -1, -1, 0.3f, 0.1f, 0.1f };
	Omote__V1__MeshSlit sl = {
		.base = PROTOBUF_C_MESSAGE_INIT(&omote__v1__mesh_slit__descriptor),
		.first_column = 5, .n_rows = 3, .rows = rows, .n_lip_rgb = 9,
		.lip_rgb = rgb, .lip_shade = 0.35f, .lip_shade_mm = 4,
		.recess_mm = 6 };
	Omote__V1__MeshInit mi = OMOTE__V1__MESH_INIT__INIT;
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	char why[200] = "";

	mesh_init_8x400(&env, &mi);
	mi.slit = &sl;
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), 0);
	sl.first_column = 6;
	refused_with(&env, "MeshInit.slit: 3 columns from column 6, expected 2 "
			   "or more inside the 8 texture columns");
	sl.first_column = UINT32_MAX;	/* no wrap past the texture */
	refused_with(&env, "MeshInit.slit: 3 columns from column 4294967295");
	sl.first_column = 0;
	sl.n_rows = 1;
	refused_with(&env, "MeshInit.slit: 1 columns");
	sl.n_rows = 3;
	sl.n_lip_rgb = 8;
	refused_with(&env, "MeshInit.slit: 8 lip_rgb values for 3 columns");
	sl.n_lip_rgb = 9;
	refused_at(&env, &rows[1], NAN, "MeshInit.slit: row nan at column 1");
	refused_at(&env, &rows[1], 400, "MeshInit.slit: row 400 at column 1, "
		   "outside the 400 texture rows");
	refused_at(&env, &rgb[7], 1.5f, "MeshInit.slit: lip_rgb 1.5 at column 2");
	/* -1 0 -1: not "none" */
	refused_at(&env, &rgb[4], 0, "MeshInit.slit: lip_rgb -1 at column 1");
	refused_at(&env, &sl.lip_shade_mm, 0,
		   "MeshInit.slit: lip_shade 0.35, lip_shade_mm 0");
	refused_at(&env, &sl.recess_mm, INFINITY, "recess_mm inf");
	CHECK_INT_EQ(check_output(&env, why, sizeof(why)), 0);
}

/* MeshInit.crease: one or two eyes, a side each, a unit up, 2 .. 17
 * samples inside the texture, scales, widths and falls in range. */
/* env passes the checks. */
static void
accepted(const Omote__V1__Envelope *env)
{
	char why[200] = "";

	CHECK_INT_EQ(check_output(env, why, sizeof(why)), 0);
	CHECK(why[0] == 0);
}

static void
crease_checked(void)
{
	Omote__V1__MeshInit mi = OMOTE__V1__MESH_INIT__INIT;
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	float lid[4] = { 1, 300, 6, 301 }, cr[4] = { 1, 296, 6, 297 };
	float br[4] = { 1, 290, 6, 291 };
	Omote__V1__MeshBrow b = {
		.base = PROTOBUF_C_MESSAGE_INIT(&omote__v1__mesh_brow__descriptor),
		.side = 1, .up_x = 0, .up_y = -1, .n_lid = 4, .lid = lid,
		.n_crease = 4, .crease = cr, .n_brow = 4, .brow = br };
	Omote__V1__MeshBrow *eyes[3] = { &b, &b, &b };
	Omote__V1__MeshCrease c = {
		.base = PROTOBUF_C_MESSAGE_INIT(&omote__v1__mesh_crease__descriptor),
		.n_eyes = 1, .eyes = eyes, .s_c = 0.5f, .s_r = 0.5f,
		.fall_onset_mm = 2.5f, .fall_full_mm = 4.5f, .line_mm = 0.7f,
		.shadow_mm = 2.2f, .crease_dark = 0.7f, .shadow_dark = 0.18f,
		.brow_shade = 0.25f };

	mesh_init_8x400(&env, &mi);
	mi.crease = &c;
	accepted(&env);
	c.n_eyes = 2;	/* the same side twice */
	refused_with(&env, "MeshInit.crease: eye 1 has side 1, expected 0 or "
			   "1, once each");
	c.n_eyes = 3;
	refused_with(&env, "MeshInit.crease: 3 eyes, expected 1 or 2");
	c.n_eyes = 1;
	refused_at(&env, &b.up_y, -0.5f, "MeshInit.crease: eye 0's up (0, "
		   "-0.5) is not a unit");
	b.side = 2;
	refused_with(&env, "MeshInit.crease: eye 0 has side 2");
	b.side = 0;
	b.n_brow = 2;
	refused_with(&env, "MeshInit.crease: eye 0 has 4 lid, 4 crease and 2 "
			   "brow values, expected the same even 4 .. 34");
	b.n_brow = 4;
	refused_at(&env, &br[2], 8, "MeshInit.crease: eye 0 sample 1: 8 "
		   "outside the 8x400 texture");
	refused_at(&env, &cr[1], NAN, "MeshInit.crease: eye 0 sample 0: nan");
	refused_at(&env, &c.fall_full_mm, 2.5f, "MeshInit.crease: s_c 0.5, "
		   "s_r 0.5, line_mm 0.7, shadow_mm 2.2, falls 2.5 .. 2.5");
	refused_at(&env, &c.line_mm, INFINITY, "line_mm inf");
	refused_at(&env, &c.crease_dark, 1.5f, "MeshInit.crease: crease_dark "
		   "1.5");
	accepted(&env);
}

/* MeshInit.chin: the pixel inside the texture, six finite drops within
 * 100 mm. */
static void
chin_checked(void)
{
	float drop[7] = { 0.5f, -0.2f, 3.9f, 0, 0, 13.1f, 0 };
	Omote__V1__MeshChin c = {
		.base = PROTOBUF_C_MESSAGE_INIT(&omote__v1__mesh_chin__descriptor),
		.column = 2.25f, .row = 302.5f, .n_drop_mm = 6, .drop_mm = drop };
	Omote__V1__MeshInit mi = OMOTE__V1__MESH_INIT__INIT;
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;

	mesh_init_8x400(&env, &mi);
	mi.chin = &c;
	accepted(&env);
	refused_at(&env, &c.row, 400, "MeshInit.chin: pixel (2.25, 400) "
		   "outside the 8x400 texture");
	refused_at(&env, &c.column, -1, "MeshInit.chin: pixel (-1, 302.5)");
	refused_at(&env, &c.column, NAN, "MeshInit.chin: pixel (nan, 302.5)");
	c.n_drop_mm = 7;
	refused_with(&env, "MeshInit.chin: 7 drops, expected 6");
	c.n_drop_mm = 5;
	refused_with(&env, "MeshInit.chin: 5 drops, expected 6");
	c.n_drop_mm = 6;
	refused_at(&env, &drop[2], NAN, "MeshInit.chin: drop 2 is nan mm");
	refused_at(&env, &drop[5], -150, "MeshInit.chin: drop 5 is -150 mm, "
		   "expected within 100");
	refused_at(&env, &drop[0], INFINITY, "MeshInit.chin: drop 0 is inf");
	accepted(&env);
}

static void
mode_names(void)
{
	Omote__V1__Mode m = OMOTE__V1__MODE__MODE_UNSPECIFIED;

	CHECK_INT_EQ(om_mode_parse("basis", &m), 0);
	CHECK_INT_EQ(m, OMOTE__V1__MODE__BASIS);
	CHECK_INT_EQ(om_mode_parse("frame", &m), 0);
	CHECK_INT_EQ(m, OMOTE__V1__MODE__FRAME);
	CHECK_INT_EQ(om_mode_parse("MESH", &m), -EINVAL);
	CHECK_INT_EQ(om_mode_parse("unspecified", &m), -EINVAL);
	CHECK_INT_EQ(m, OMOTE__V1__MODE__FRAME);	/* untouched */
	CHECK(!strcmp(om_mode_name(OMOTE__V1__MODE__MESH), "mesh"));
	CHECK(!strcmp(om_mode_name(9), "unspecified"));
	CHECK_INT_EQ(om_mode_parse("coeffs", &m), 0);
	CHECK_INT_EQ(m, OMOTE__V1__MODE__COEFFS);
	/* a Mode added to omote.proto needs its name here */
	CHECK_INT_EQ(omote__v1__mode__descriptor.n_values, 5);
}

int
main(void)
{
	RUN(round_trip_with_headroom);
	RUN(size_checked_first);
	RUN(garbage_refused);
	RUN(unknown_fields_beside_a_message_ignored);
	RUN(nul_in_a_string_refused);
	RUN(error_names);
	RUN(frame_lengths_match_the_rectangle);
	RUN(mesh_lengths_match_the_counts);
	RUN(coeffs_lengths_match_the_counts);
	RUN(eyes_checked);
	RUN(slit_checked);
	RUN(crease_checked);
	RUN(chin_checked);
	RUN(avatar_ids);
	RUN(mode_names);
	return test_done();
}
