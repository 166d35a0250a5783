/*
 * PLY polygon files (core/import.h), the format photogrammetry and phone
 * scanners export most: ASCII, binary_little_endian and binary_big_endian
 * 1.0. The header's elements are read in order; of "vertex" the properties
 * x y z, the colours red green blue (also r g b, diffuse_red ...; uchar
 * 0..255 or float 0..1, sRGB as displayed) and the texture coordinates
 * s t, u v or texture_u texture_v (texture_s texture_t); of "face" the list
 * vertex_indices (or vertex_index), fanned into triangles, and MeshLab's
 * per-corner list texcoord (2 per corner). Every other element and property
 * is read past. Refusals name the header line or the element and item.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/import.h"
#include "builder.h"
#include "parse.h"

#define MAX_ELEMENTS 16
#define MAX_PROPS 32
#define MAX_CORNERS 1024	/* a face's corners: more is not a mesh */

enum ply_type { T_NONE, T_I8, T_U8, T_I16, T_U16, T_I32, T_U32, T_F32,
		T_F64 };

enum role { R_NONE, R_X, R_Y, R_Z, R_R, R_G, R_B, R_U, R_V, R_INDICES,
	    R_TEXCOORD };

enum format { F_ASCII, F_LE, F_BE };

struct ply_prop {
	enum ply_type type;	/* of the value, or of a list's items */
	enum ply_type count;	/* T_NONE unless a list */
	enum role role;
};

struct ply_elem {
	char name[32];
	size_t n;
	int nprops;
	int is_vertex, is_face;
	struct ply_prop prop[MAX_PROPS];
};

struct ply {
	const unsigned char *buf;
	size_t len, pos, line;
	enum format format;
	const char *source;
	const struct om_log *log;
	int nelems;
	struct ply_elem elem[MAX_ELEMENTS];
	/* where we are in the body, for messages */
	const char *ename;
	size_t item;
};

static const struct {
	const char *name;
	enum ply_type type;
} types[] = {
	{ "char", T_I8 }, { "int8", T_I8 }, { "uchar", T_U8 },
	{ "uint8", T_U8 }, { "short", T_I16 }, { "int16", T_I16 },
	{ "ushort", T_U16 }, { "uint16", T_U16 }, { "int", T_I32 },
	{ "int32", T_I32 }, { "uint", T_U32 }, { "uint32", T_U32 },
	{ "float", T_F32 }, { "float32", T_F32 }, { "double", T_F64 },
	{ "float64", T_F64 },
};

static const size_t type_size[] = { 0, 1, 1, 2, 2, 4, 4, 4, 8 };

static const struct {
	const char *name;
	enum role role;
} vertex_roles[] = {
	{ "x", R_X }, { "y", R_Y }, { "z", R_Z },
	{ "red", R_R }, { "green", R_G }, { "blue", R_B },
	{ "r", R_R }, { "g", R_G }, { "b", R_B },
	{ "diffuse_red", R_R }, { "diffuse_green", R_G },
	{ "diffuse_blue", R_B },
	{ "s", R_U }, { "t", R_V }, { "u", R_U }, { "v", R_V },
	{ "texture_u", R_U }, { "texture_v", R_V },
	{ "texture_s", R_U }, { "texture_t", R_V },
};

static int
fail_header(struct ply *p, const char *what, const char *tok)
{
	om_log_error(p->log, "%s:%zu: PLY header: %s%s%s%s", p->source,
		     p->line, what, tok ? " '" : "", tok ? tok : "",
		     tok ? "'" : "");
	return -EINVAL;
}

static int
fail_body(struct ply *p, const char *what)
{
	if (p->format == F_ASCII)
		om_log_error(p->log, "%s:%zu: %s %zu: %s", p->source, p->line,
			     p->ename, p->item, what);
	else
		om_log_error(p->log, "%s: offset %zu: %s %zu: %s", p->source,
			     p->pos, p->ename, p->item, what);
	return -EINVAL;
}

static enum ply_type
type_of(const char *name)
{
	for (size_t i = 0; i < sizeof(types) / sizeof(types[0]); i++)
		if (!strcmp(types[i].name, name))
			return types[i].type;
	return T_NONE;
}

/* The next header line split into at most 8 words (NUL-terminated copies
 * in `store`). Returns the word count, or -EINVAL at the end of the
 * input. */
static int
header_line(struct ply *p, char store[256], char *word[8])
{
	size_t n = 0;
	int nw = 0;

	p->line++;
	while (p->pos < p->len && p->buf[p->pos] != '\n') {
		if (n < 255)
			store[n++] = (char)p->buf[p->pos];
		else
			return fail_header(p, "line longer than 255 bytes",
					   NULL);
		p->pos++;
	}
	if (p->pos >= p->len)
		return fail_header(p, "ends before end_header", NULL);
	p->pos++;
	if (n && store[n - 1] == '\r')
		n--;
	store[n] = '\0';
	for (char *s = store; *s && nw < 8;) {
		while (*s == ' ' || *s == '\t')
			*s++ = '\0';
		if (!*s)
			break;
		word[nw++] = s;
		while (*s && *s != ' ' && *s != '\t')
			s++;
	}
	return nw;
}

static enum role
role_of(const struct ply_elem *e, const char *name, int is_list)
{
	if (e->is_vertex && !is_list)
		for (size_t i = 0;
		     i < sizeof(vertex_roles) / sizeof(vertex_roles[0]); i++)
			if (!strcmp(vertex_roles[i].name, name))
				return vertex_roles[i].role;
	if (e->is_face && is_list && (!strcmp(name, "vertex_indices") ||
				      !strcmp(name, "vertex_index")))
		return R_INDICES;
	if (e->is_face && is_list && !strcmp(name, "texcoord"))
		return R_TEXCOORD;
	return R_NONE;
}

static int
parse_header(struct ply *p)
{
	char store[256], *w[8];
	int nw, have_format = 0;

	nw = header_line(p, store, w);
	if (nw != 1 || strcmp(w[0], "ply"))
		return fail_header(p, "first line is not 'ply'", NULL);
	for (;;) {
		struct ply_elem *e;

		nw = header_line(p, store, w);
		if (nw < 0)
			return nw;
		if (nw == 0 || !strcmp(w[0], "comment") ||
		    !strcmp(w[0], "obj_info"))
			continue;
		if (!strcmp(w[0], "end_header"))
			break;
		if (!strcmp(w[0], "format")) {
			if (nw != 3 || strcmp(w[2], "1.0"))
				return fail_header(p, "format line is not "
						   "'format TYPE 1.0'", NULL);
			if (!strcmp(w[1], "ascii"))
				p->format = F_ASCII;
			else if (!strcmp(w[1], "binary_little_endian"))
				p->format = F_LE;
			else if (!strcmp(w[1], "binary_big_endian"))
				p->format = F_BE;
			else
				return fail_header(p, "unknown format", w[1]);
			have_format = 1;
			continue;
		}
		if (!strcmp(w[0], "element")) {
			char *end;
			unsigned long long n;

			if (nw != 3)
				return fail_header(p, "element line is not "
						   "'element NAME COUNT'",
						   NULL);
			if (p->nelems == MAX_ELEMENTS)
				return fail_header(p, "more than 16 elements",
						   NULL);
			errno = 0;
			n = strtoull(w[2], &end, 10);
			if (*end || end == w[2] || errno || w[2][0] == '-' ||
			    n > OM_IMPORT_MAX_TRIANGLES)
				return fail_header(p, "element count is not a "
						   "number up to 2^25", w[2]);
			for (int i = 0; i < p->nelems; i++)
				if (!strcmp(p->elem[i].name, w[1]) &&
				    (!strcmp(w[1], "vertex") ||
				     !strcmp(w[1], "face")))
					return fail_header(p, "a second element",
							   w[1]);
			e = &p->elem[p->nelems++];
			memset(e, 0, sizeof(*e));
			snprintf(e->name, sizeof(e->name), "%s", w[1]);
			e->n = (size_t)n;
			e->is_vertex = !strcmp(w[1], "vertex");
			e->is_face = !strcmp(w[1], "face");
			if (e->is_vertex && n > OM_IMPORT_MAX_VERTICES)
				return fail_header(p, "more vertices than "
						   "2^24", w[2]);
			continue;
		}
		if (!strcmp(w[0], "property")) {
			struct ply_prop *q;
			int list = nw >= 2 && !strcmp(w[1], "list");

			if (!p->nelems)
				return fail_header(p, "property before any "
						   "element", NULL);
			e = &p->elem[p->nelems - 1];
			if (e->nprops == MAX_PROPS)
				return fail_header(p, "more than 32 "
						   "properties in element",
						   e->name);
			if (nw != (list ? 5 : 3))
				return fail_header(p, "property line is not "
						   "'property TYPE NAME' or "
						   "'property list CTYPE TYPE "
						   "NAME'", NULL);
			q = &e->prop[e->nprops++];
			q->count = list ? type_of(w[2]) : T_NONE;
			q->type = type_of(w[list ? 3 : 1]);
			if (q->type == T_NONE || (list && q->count == T_NONE))
				return fail_header(p, "unknown property type",
						   q->type == T_NONE ?
						   w[list ? 3 : 1] : w[2]);
			if (list && (q->count == T_F32 || q->count == T_F64))
				return fail_header(p, "a list's count must be "
						   "an integer type", w[2]);
			q->role = role_of(e, w[list ? 4 : 2], list);
			continue;
		}
		return fail_header(p, "unknown keyword", w[0]);
	}
	if (!have_format)
		return fail_header(p, "no format line", NULL);
	return 0;
}

/* One value of `type` as a double. */
static int
read_value(struct ply *p, enum ply_type type, double *out)
{
	if (p->format == F_ASCII) {
		char tok[64], *end;
		size_t n = 0;

		while (p->pos < p->len && (p->buf[p->pos] == ' ' ||
					   p->buf[p->pos] == '\t' ||
					   p->buf[p->pos] == '\r' ||
					   p->buf[p->pos] == '\n')) {
			if (p->buf[p->pos] == '\n')
				p->line++;
			p->pos++;
		}
		while (p->pos < p->len && p->buf[p->pos] != ' ' &&
		       p->buf[p->pos] != '\t' && p->buf[p->pos] != '\r' &&
		       p->buf[p->pos] != '\n') {
			if (n == sizeof(tok) - 1)
				return fail_body(p, "number longer than 63 "
						 "characters");
			tok[n++] = (char)p->buf[p->pos++];
		}
		if (!n)
			return fail_body(p, "file ends early");
		tok[n] = '\0';
		*out = strtod(tok, &end);
		if (*end)
			return fail_body(p, "not a number");
		if (type != T_F32 && type != T_F64 && *out != floor(*out))
			return fail_body(p, "not an integer");
		return 0;
	} else {
		size_t sz = type_size[type];
		unsigned char b[8];
		union { uint8_t u8; int8_t i8; uint16_t u16; int16_t i16;
			uint32_t u32; int32_t i32; float f; double d; } u;

		if (p->len - p->pos < sz)
			return fail_body(p, "file ends early");
		for (size_t i = 0; i < sz; i++)
			b[i] = p->buf[p->pos + (p->format == F_BE ?
						sz - 1 - i : i)];
		/* the host is little-endian (x86-64, aarch64) */
		memcpy(&u, b, sz);
		p->pos += sz;
		switch (type) {
		case T_I8: *out = u.i8; break;
		case T_U8: *out = u.u8; break;
		case T_I16: *out = u.i16; break;
		case T_U16: *out = u.u16; break;
		case T_I32: *out = u.i32; break;
		case T_U32: *out = u.u32; break;
		case T_F32: *out = u.f; break;
		default: *out = u.d; break;
		}
		return 0;
	}
}

/* A colour channel as displayed (uchar 0..255 or float 0..1) in linear
 * light. */
static float
linear(enum ply_type type, double v)
{
	double c = type == T_F32 || type == T_F64 ? v : v / 255.0;

	c = c < 0 ? 0 : c > 1 ? 1 : c;
	if (isnan(c))
		c = 0;
	return (float)(c <= 0.04045 ? c / 12.92 :
		       pow((c + 0.055) / 1.055, 2.4));
}

/* Builder calls: their -EINVAL is a limit, named here. */
static int
built(struct ply *p, int ret)
{
	if (ret == -EINVAL)
		return fail_body(p, "more vertices or triangles than the "
				 "importer accepts");
	return ret;
}

/* An item of an element we do not use. */
static int
skip_item(struct ply *p, const struct ply_elem *e)
{
	double v, n;
	int ret;

	for (int j = 0; j < e->nprops; j++) {
		const struct ply_prop *q = &e->prop[j];

		n = 1;
		if (q->count != T_NONE) {
			if ((ret = read_value(p, q->count, &n)) < 0)
				return ret;
			if (n < 0 || n > 2 * MAX_CORNERS)
				return fail_body(p, "list of a bad length");
		}
		for (long i = 0; i < (long)n; i++)
			if ((ret = read_value(p, q->type, &v)) < 0)
				return ret;
	}
	return 0;
}

static int
read_vertex(struct ply *p, const struct ply_elem *e,
	    struct import_builder *b, int with_uv, size_t k)
{
	double xyz[3] = { 0, 0, 0 }, uv[2] = { 0, 0 }, v;
	float *col = b->mesh->color;
	int ret;

	for (int j = 0; j < e->nprops; j++) {
		const struct ply_prop *q = &e->prop[j];

		if (q->count != T_NONE) {
			double n;

			ret = read_value(p, q->count, &n);
			if (ret < 0)
				return ret;
			if (n < 0 || n > MAX_CORNERS)
				return fail_body(p, "list of a bad length");
			for (long i = 0; i < (long)n; i++)
				if ((ret = read_value(p, q->type, &v)) < 0)
					return ret;
			continue;
		}
		ret = read_value(p, q->type, &v);
		if (ret < 0)
			return ret;
		switch (q->role) {
		case R_X: case R_Y: case R_Z:
			if (!isfinite(v))
				return fail_body(p, "coordinate is not "
						 "finite");
			xyz[q->role - R_X] = v;
			break;
		case R_R: case R_G: case R_B:
			if (col)
				col[3 * k + (q->role - R_R)] =
					linear(q->type, v);
			break;
		case R_U: case R_V:
			if (!isfinite(v))
				return fail_body(p, "texture coordinate is "
						 "not finite");
			uv[q->role - R_U] = v;
			break;
		default:
			break;
		}
	}
	ret = om__import_builder_vertex(b, xyz[0], xyz[1], xyz[2]);
	if (ret == 0 && with_uv)
		ret = om__import_builder_uv(b, uv[0], uv[1]);
	return built(p, ret);
}

static int
read_face(struct ply *p, const struct ply_elem *e, struct import_builder *b,
	  int with_uv, size_t nverts, uint32_t *corner, double *tc)
{
	long ncorner = -1, ntc = -1;
	double v, n;
	int ret;

	for (int j = 0; j < e->nprops; j++) {
		const struct ply_prop *q = &e->prop[j];

		if (q->count == T_NONE) {
			if ((ret = read_value(p, q->type, &v)) < 0)
				return ret;
			continue;
		}
		if ((ret = read_value(p, q->count, &n)) < 0)
			return ret;
		if (n < 0 || n > 2 * MAX_CORNERS)
			return fail_body(p, "list of a bad length");
		if (q->role == R_INDICES && n > MAX_CORNERS)
			return fail_body(p, "more than 1024 corners");
		for (long i = 0; i < (long)n; i++) {
			if ((ret = read_value(p, q->type, &v)) < 0)
				return ret;
			if (q->role == R_INDICES) {
				if (!(v >= 0 && v < (double)nverts))
					return fail_body(p, "vertex index out "
							 "of range");
				corner[i] = (uint32_t)v;
			} else if (q->role == R_TEXCOORD) {
				if (!isfinite(v))
					return fail_body(p, "texture "
							 "coordinate is not "
							 "finite");
				tc[i] = v;
			}
		}
		if (q->role == R_INDICES)
			ncorner = (long)n;
		else if (q->role == R_TEXCOORD)
			ntc = (long)n;
	}
	if (ncorner < 0)
		return fail_body(p, "no vertex_indices");
	if (ntc >= 0 && ntc != 2 * ncorner)
		return fail_body(p, "texcoord is not 2 per corner");
	/* per-corner texture coordinates go in as their own uv entries */
	for (long i = 1; i + 1 < ncorner; i++) {
		uint32_t t[3] = { corner[0], corner[i], corner[i + 1] };
		uint32_t u[3];
		long at[3] = { 0, i, i + 1 };

		if (ntc >= 0) {
			for (int k = 0; k < 3; k++) {
				ret = om__import_builder_uv(b, tc[2 * at[k]],
							    tc[2 * at[k] + 1]);
				if (ret < 0)
					return built(p, ret);
				u[k] = (uint32_t)(b->mesh->uv_count - 1);
			}
		}
		ret = om__import_builder_triangle(b, t, ntc >= 0 ? u :
						  with_uv ? t : NULL);
		if (ret < 0)
			return built(p, ret);
	}
	return 0;
}

int
om__import_parse_ply(const void *data, size_t len, const char *source,
		     struct om_import_mesh **out, const struct om_log *log)
{
	const unsigned char *buf = data;
	struct ply *p = calloc(1, sizeof(*p));
	struct import_builder b = { 0 };
	const struct ply_elem *ve = NULL;
	int vertex_uv = 0, face_tc = 0, has_col = 0, ret;
	uint32_t *corner = NULL;
	double *tc = NULL;

	if (!p)
		return -ENOMEM;
	p->buf = buf;
	p->len = len;
	p->source = source;
	p->log = log;
	ret = parse_header(p);
	if (ret < 0)
		goto out;
	for (int i = 0; i < p->nelems; i++) {
		const struct ply_elem *e = &p->elem[i];
		int roles = 0;

		for (int j = 0; j < e->nprops; j++) {
			roles |= 1 << e->prop[j].role;
			if (e->is_face && e->prop[j].role == R_TEXCOORD)
				face_tc = 1;
		}
		if (e->is_vertex) {
			if ((roles & 0xe) != 0xe) {
				om_log_error(log, "%s: PLY: element vertex has "
					     "no x, y and z", source);
				ret = -EINVAL;
				goto out;
			}
			ve = e;
			vertex_uv = (roles & (3 << R_U)) == (3 << R_U);
			has_col = (roles & (7 << R_R)) == (7 << R_R);
		}
		if (e->is_face && !ve) {
			om_log_error(log, "%s: PLY: element face comes before "
				     "element vertex", source);
			ret = -EINVAL;
			goto out;
		}
	}
	if (!ve) {
		om_log_error(log, "%s: PLY: no element vertex", source);
		ret = -EINVAL;
		goto out;
	}
	ret = om__import_builder_init(&b, vertex_uv || face_tc);
	corner = malloc(MAX_CORNERS * sizeof(*corner));
	tc = malloc(2 * MAX_CORNERS * sizeof(*tc));
	if (ret < 0 || !corner || !tc) {
		ret = -ENOMEM;
		goto out;
	}
	if (has_col) {
		b.mesh->color = calloc(ve->n ? 3 * ve->n : 1, sizeof(float));
		if (!b.mesh->color) {
			ret = -ENOMEM;
			goto out;
		}
	}
	if (p->format == F_ASCII)
		p->line++;	/* the body's first line */
	for (int i = 0; i < p->nelems; i++) {
		const struct ply_elem *e = &p->elem[i];

		p->ename = e->name;
		for (p->item = 0; p->item < e->n; p->item++) {
			if (e->is_vertex)
				ret = read_vertex(p, e, &b, vertex_uv,
						  p->item);
			else if (e->is_face)
				ret = read_face(p, e, &b, vertex_uv,
						ve->n, corner, tc);
			else
				ret = skip_item(p, e);
			if (ret < 0)
				goto out;
		}
	}
	*out = om__import_builder_take(&b);
	ret = 0;
out:
	om__import_builder_fini(&b);
	free(corner);
	free(tc);
	free(p);
	return ret;
}
