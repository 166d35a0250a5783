/*
 * Wavefront OBJ (core/import.h): v, vt and f records; polygons are fanned
 * into triangles; corners may be v, v/vt, v//vn or v/vt/vn with 1-based or
 * negative (relative) indices. Everything else (vn, g, o, s, usemtl, ...)
 * is skipped. Indices are resolved when the face is read, as OBJ requires.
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

struct obj_reader {
	const char *source;
	const struct om_log *log;
	size_t line;
	struct import_builder b;
};

static int
fail(struct obj_reader *r, const char *what, const char *tok)
{
	om_log_error(r->log, "%s:%zu: %s%s%s%s", r->source, r->line, what,
		     tok ? " '" : "", tok ? tok : "", tok ? "'" : "");
	return -EINVAL;
}

static int
numbers(struct obj_reader *r, char **save, const char *what, int min, int max,
	double *v)
{
	int n = 0;
	char *tok, *end, msg[64];

	while ((tok = strtok_r(NULL, " \t\r", save))) {
		if (n == max) {
			snprintf(msg, sizeof(msg), "%s has too many numbers",
				 what);
			return fail(r, msg, NULL);
		}
		v[n] = strtod(tok, &end);
		if (end == tok || *end || !isfinite(v[n]))
			return fail(r, "not a finite number:", tok);
		n++;
	}
	if (n < min) {
		snprintf(msg, sizeof(msg), "%s has too few numbers", what);
		return fail(r, msg, NULL);
	}
	return n;
}

/* Resolves one OBJ index (1-based or negative) against `count` items. */
static int
resolve(struct obj_reader *r, const char *text, size_t count, const char *kind,
	uint32_t *out)
{
	char *end, msg[96];
	long long i;

	errno = 0;
	i = strtoll(text, &end, 10);
	if (end == text || errno) {
		snprintf(msg, sizeof(msg), "bad %s index in face corner", kind);
		return fail(r, msg, text);
	}
	if (i < 0)
		i += (long long)count + 1;
	if (i < 1 || (unsigned long long)i > count) {
		snprintf(msg, sizeof(msg), "%s index out of range (have %zu):",
			 kind, count);
		return fail(r, msg, text);
	}
	*out = (uint32_t)(i - 1);
	return 0;
}

/* One corner "v", "v/vt", "v//vn" or "v/vt/vn"; *vt = NO_UV when absent. */
static int
corner(struct obj_reader *r, char *tok, uint32_t *v, uint32_t *vt)
{
	struct om_import_mesh *m = r->b.mesh;
	char *s1 = strchr(tok, '/'), *s2;
	int ret;

	*vt = OM_IMPORT_NO_UV;
	if (s1)
		*s1 = '\0';
	ret = resolve(r, tok, m->vertex_count, "vertex", v);
	if (ret < 0 || !s1)
		return ret;
	s2 = strchr(s1 + 1, '/');
	if (s2)
		*s2 = '\0';
	if (s1[1] == '\0')
		return s2 ? 0 : fail(r, "empty texture index in face corner",
				     NULL);
	return resolve(r, s1 + 1, m->uv_count, "texture", vt);
}

static int
face(struct obj_reader *r, char **save)
{
	uint32_t v[3], vt[3], first_v = 0, first_t = 0, prev_v = 0, prev_t = 0;
	char *tok;
	int n = 0, ret;

	while ((tok = strtok_r(NULL, " \t\r", save))) {
		uint32_t cv, ct;

		ret = corner(r, tok, &cv, &ct);
		if (ret < 0)
			return ret;
		if (n == 0) {
			first_v = cv;
			first_t = ct;
		} else if (n >= 2) {
			v[0] = first_v, v[1] = prev_v, v[2] = cv;
			vt[0] = first_t, vt[1] = prev_t, vt[2] = ct;
			ret = om__import_builder_triangle(&r->b, v, vt);
			if (ret == -EINVAL)
				return fail(r, "too many triangles", NULL);
			if (ret < 0)
				return ret;
		}
		prev_v = cv;
		prev_t = ct;
		n++;
	}
	if (n < 3)
		return fail(r, "face with fewer than 3 corners", NULL);
	return 0;
}

static int
record(struct obj_reader *r, char *line)
{
	char *save = NULL, *key = strtok_r(line, " \t\r", &save);
	double v[4];
	int ret;

	if (!key || key[0] == '#')
		return 0;
	if (!strcmp(key, "v")) {
		ret = numbers(r, &save, "vertex", 3, 4, v);
		if (ret < 0)
			return ret;
		ret = om__import_builder_vertex(&r->b, v[0], v[1], v[2]);
		return ret == -EINVAL ? fail(r, "too many vertices", NULL) :
					ret;
	}
	if (!strcmp(key, "vt")) {
		v[1] = 0.0;
		ret = numbers(r, &save, "texture coordinate", 1, 3, v);
		if (ret < 0)
			return ret;
		ret = om__import_builder_uv(&r->b, v[0], v[1]);
		return ret == -EINVAL ?
			fail(r, "too many texture coordinates", NULL) : ret;
	}
	if (!strcmp(key, "f"))
		return face(r, &save);
	return 0;	/* vn, g, o, s, usemtl, mtllib, l, p: not needed */
}

int
om__import_parse_obj(const void *data, size_t len, const char *source,
		     struct om_import_mesh **out, const struct om_log *log)
{
	const char *buf = data;
	struct obj_reader r = { .source = source, .log = log };
	char *text, *p, *end;
	int ret;

	ret = om__import_text_copy(buf, len, source, "an OBJ text file", &text,
				   log);
	if (ret < 0)
		return ret;
	ret = om__import_builder_init(&r.b, 1);
	for (p = text; ret == 0 && p < text + len; p = end + 1) {
		end = strchr(p, '\n');
		if (!end)
			end = text + len;
		*end = '\0';
		r.line++;
		ret = record(&r, p);
	}
	free(text);
	if (ret == 0 && r.b.mesh->uv_count == 0) {
		free(r.b.mesh->uv_index);	/* no vt at all: no UVs */
		r.b.mesh->uv_index = NULL;
	}
	if (ret < 0) {
		om__import_builder_fini(&r.b);
		return ret;
	}
	*out = om__import_builder_take(&r.b);
	return 0;
}
