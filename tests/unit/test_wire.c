/* The clients' wire codec (clients/wire.c): round trips of every message a
 * client sends or receives, and refusal of sizes that disagree. */
#include "config.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "wire.h"
#include "test.h"

#define PRE 16

static int
round_trip(const struct wire_msg *in, struct wire_msg *out, char *why)
{
	uint8_t *buf;
	size_t len;
	int ret = wire_encode(in, PRE, &buf, &len);

	if (ret < 0)
		return ret;
	ret = wire_decode(buf + PRE, len, out, why, 200);
	free(buf);
	return ret;
}

static void
hello_and_emotion(void)
{
	struct wire_msg m = { .type = WIRE_HELLO }, o;
	char why[200];

	m.u.hello = (struct wire_hello){ 1, WIRE_VIEWER, "00ff", WIRE_BASIS_MODE,
					 30, "omote-cli/test",
					 WIRE_FRAME_PACKED };
	CHECK_INT_EQ(round_trip(&m, &o, why), 0);
	CHECK_INT_EQ(o.type, WIRE_HELLO);
	CHECK_INT_EQ(o.u.hello.frame_codec, WIRE_FRAME_PACKED);
	CHECK_INT_EQ(o.u.hello.role, WIRE_VIEWER);
	CHECK_INT_EQ(o.u.hello.mode, WIRE_BASIS_MODE);
	CHECK_INT_EQ(o.u.hello.max_fps, 30);
	CHECK(!strcmp(o.u.hello.token, "00ff"));
	wire_msg_fini(&o);

	m = (struct wire_msg){ .type = WIRE_EMOTION };
	m.u.emotion.seq = 42;
	m.u.emotion.client_time_us = UINT64_C(123456789012);
	m.u.emotion.weights[3] = 0.8f;
	m.u.emotion.weights[5] = -0.5f;
	m.u.emotion.transition_ms = 300;
	CHECK_INT_EQ(round_trip(&m, &o, why), 0);
	CHECK_INT_EQ(o.u.emotion.seq, 42);
	CHECK_INT_EQ(o.u.emotion.client_time_us, UINT64_C(123456789012));
	CHECK(!memcmp(o.u.emotion.weights, m.u.emotion.weights,
		      sizeof(m.u.emotion.weights)));
	CHECK_INT_EQ(o.u.emotion.transition_ms, 300);
	wire_msg_fini(&o);
}

static void
frame_sizes(void)
{
	uint8_t range[2 * 6], rgb[3 * 6];
	struct wire_msg m = { .type = WIRE_FRAME }, o;
	char why[200] = "";

	memset(range, 7, sizeof(range));
	memset(rgb, 9, sizeof(rgb));
	m.u.frame.seq = 5;
	m.u.frame.key = true;
	m.u.frame.x = 10;
	m.u.frame.width = 3;
	m.u.frame.height = 2;
	m.u.frame.range = (struct wire_bytes){ range, sizeof(range) };
	m.u.frame.rgb = (struct wire_bytes){ rgb, sizeof(rgb) };
	m.u.frame.has_weights = true;
	m.u.frame.weights[0] = 1;
	CHECK_INT_EQ(round_trip(&m, &o, why), 0);
	CHECK_INT_EQ(o.u.frame.width, 3);
	CHECK_INT_EQ(o.u.frame.x, 10);
	CHECK(o.u.frame.key);
	CHECK_INT_EQ(o.u.frame.range.len, 12);
	CHECK(o.u.frame.range.data[11] == 7 && o.u.frame.rgb.data[17] == 9);
	CHECK(o.u.frame.has_weights && o.u.frame.weights[0] == 1);
	wire_msg_fini(&o);

	m.u.frame.height = 3;	/* claims 9 pixels, carries 6 */
	CHECK_INT_EQ(round_trip(&m, &o, why), -EBADMSG);
	CHECK_STR_CONTAINS(why, "Frame 3x3: range 12 bytes");

	/* PACKED sizes are the codec's to check (core/fcodec.c) */
	m.u.frame.codec = WIRE_FRAME_PACKED;
	m.u.frame.base_frame_no = 4;
	CHECK_INT_EQ(round_trip(&m, &o, why), 0);
	CHECK_INT_EQ(o.u.frame.codec, WIRE_FRAME_PACKED);
	CHECK_INT_EQ(o.u.frame.base_frame_no, 4);
	wire_msg_fini(&o);
	m.u.frame.codec = 5;
	CHECK_INT_EQ(round_trip(&m, &o, why), -EBADMSG);
	CHECK_STR_CONTAINS(why, "Frame.codec 5: expected FRAME_RAW");
}

static void
mesh_init_and_delta(void)
{
	float pos[9] = { 1, 2, 3, 4, 5, 6, 7, 8, 9 }, uv[6] = { 0 };
	uint32_t idx[3] = { 0, 1, 2 };
	uint8_t tex[2 * 2 * 3] = { 0 };
	uint32_t verts[2] = { 0, 2 };
	int16_t vals[6] = { 1, -1, 2, 3, 4, -5 };
	struct wire_msg m = { .type = WIRE_MESH_INIT }, o;
	char why[200] = "";

	m.u.mesh_init.vertex_count = 3;
	m.u.mesh_init.positions = (struct wire_bytes){ (void *)pos, 36 };
	m.u.mesh_init.uvs = (struct wire_bytes){ (void *)uv, 24 };
	m.u.mesh_init.indices = (struct wire_bytes){ (void *)idx, 12 };
	m.u.mesh_init.texture_width = 2;
	m.u.mesh_init.texture_height = 2;
	m.u.mesh_init.texture = (struct wire_bytes){ tex, 12 };
	m.u.mesh_init.mesh_unit_mm = 0.01f;
	CHECK_INT_EQ(round_trip(&m, &o, why), 0);
	CHECK_INT_EQ(o.u.mesh_init.vertex_count, 3);
	CHECK(!memcmp(o.u.mesh_init.positions.data, pos, 36));
	CHECK_NEAR(o.u.mesh_init.mesh_unit_mm, 0.01, 1e-7);
	CHECK_INT_EQ(o.u.mesh_init.n_basis, 0);
	wire_msg_fini(&o);

	m.u.mesh_init.n_basis = 6;
	for (int k = 0; k < 6; k++)
		m.u.mesh_init.basis[k] = (struct wire_bytes){ (void *)pos, 36 };
	CHECK_INT_EQ(round_trip(&m, &o, why), 0);
	CHECK_INT_EQ(o.u.mesh_init.n_basis, 6);
	wire_msg_fini(&o);
	m.u.mesh_init.basis[4].len = 24;
	CHECK_INT_EQ(round_trip(&m, &o, why), -EBADMSG);
	CHECK_STR_CONTAINS(why, "basis 4 has 24 bytes");
	m.u.mesh_init.n_basis = 0;
	m.u.mesh_init.indices.len = 8;
	CHECK_INT_EQ(round_trip(&m, &o, why), -EBADMSG);
	CHECK_STR_CONTAINS(why, "not whole triangles");

	m = (struct wire_msg){ .type = WIRE_MESH_DELTA };
	m.u.mesh_delta.frame_no = 9;
	m.u.mesh_delta.base_frame_no = 8;
	m.u.mesh_delta.vertices = (struct wire_bytes){ (void *)verts, 8 };
	m.u.mesh_delta.values = (struct wire_bytes){ (void *)vals, 12 };
	CHECK_INT_EQ(round_trip(&m, &o, why), 0);
	CHECK_INT_EQ(o.u.mesh_delta.n, 2);
	CHECK_INT_EQ(o.u.mesh_delta.base_frame_no, 8);
	CHECK(!o.u.mesh_delta.has_weights);
	wire_msg_fini(&o);
	m.u.mesh_delta.values.len = 10;
	CHECK_INT_EQ(round_trip(&m, &o, why), -EBADMSG);
	CHECK_STR_CONTAINS(why, "MeshDelta");
}

static void
admin_messages(void)
{
	uint8_t scan[5] = { 'v', '/', '1', 1, 0 };
	struct wire_msg m = { .type = WIRE_ENROLL }, o;
	char why[200];

	m.u.enroll = (struct wire_enroll){ "tok", "demo",
					   { scan, sizeof(scan) }, "0\tN\t1\t2\n",
					   "cartesian", NULL };
	CHECK_INT_EQ(round_trip(&m, &o, why), 0);
	CHECK(!strcmp(o.u.enroll.avatar, "demo"));
	CHECK(!strcmp(o.u.enroll.domain, "cartesian"));
	CHECK(!strcmp(o.u.enroll.model, ""));
	CHECK_INT_EQ(o.u.enroll.scan.len, 5);
	wire_msg_fini(&o);

	m = (struct wire_msg){ .type = WIRE_ERROR };
	m.u.error = (struct wire_error){ 6, "wrong token", true };
	CHECK_INT_EQ(round_trip(&m, &o, why), 0);
	CHECK_INT_EQ(o.u.error.code, 6);
	CHECK(o.u.error.fatal);
	CHECK(!strcmp(wire_error_name(o.u.error.code), "BAD_TOKEN"));
	wire_msg_fini(&o);
	CHECK(!strcmp(wire_error_name(99), "UNKNOWN_CODE"));

	m = (struct wire_msg){ .type = WIRE_DELETE };
	m.delete_admin_token = "adm";
	m.u.avatar = "x";
	CHECK_INT_EQ(round_trip(&m, &o, why), 0);
	CHECK(!strcmp(o.delete_admin_token, "adm") && !strcmp(o.u.avatar, "x"));
	wire_msg_fini(&o);
}

static void
garbage(void)
{
	const uint8_t junk[] = { 0xff, 0xff, 0xff, 0xff, 0x0f };
	struct wire_msg o = { .type = WIRE_NONE };
	char why[200] = "";

	CHECK_INT_EQ(wire_decode(junk, sizeof(junk), &o, why, sizeof(why)),
		     -EBADMSG);
	CHECK_STR_CONTAINS(why, "not a protobuf Envelope");
	CHECK_INT_EQ(wire_decode("", 0, &o, why, sizeof(why)), -EBADMSG);
	CHECK_STR_CONTAINS(why, "Envelope carries no message");
	CHECK(o.owner == NULL);
	wire_msg_fini(&o);	/* a zeroed message is fine */
}

static void
modes(void)
{
	enum wire_mode m = WIRE_MODE_UNSPECIFIED;

	CHECK_INT_EQ(wire_mode_parse("basis", &m), 0);
	CHECK_INT_EQ(m, WIRE_BASIS_MODE);
	CHECK_INT_EQ(wire_mode_parse("Mesh", &m), -EINVAL);
	CHECK(!strcmp(wire_mode_name(WIRE_FRAME_MODE), "frame"));
}

int
main(void)
{
	RUN(hello_and_emotion);
	RUN(frame_sizes);
	RUN(mesh_init_and_delta);
	RUN(admin_messages);
	RUN(garbage);
	RUN(modes);
	return test_done();
}
