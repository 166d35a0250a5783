/*
 * Legacy ASCII VTK polydata (core/import.h), as VTK's fran_cut.vtk: the
 * four header lines, then POINTS, POLYGONS (fanned), TRIANGLE_STRIPS,
 * VERTICES/LINES (skipped) and POINT_DATA with TEXTURE_COORDINATES; other
 * point/cell attributes (NORMALS, SCALARS, ...) are read past.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "core/import.h"
#include "builder.h"
#include "parse.h"

struct vtk_reader {
	const char *source;
	const struct om_log *log;
	char *p;		/* next unread character */
	size_t line;		/* line of *p, 1-based */
	size_t tok_line;	/* line of the last token, for messages */
	struct import_builder b;
	double *tc;		/* texture coordinates, 2 per point */
};

static int
fail(struct vtk_reader *r, const char *what, const char *tok)
{
	om_log_error(r->log, "%s:%zu: %s%s%s%s", r->source, r->tok_line, what,
		     tok ? " '" : "", tok ? tok : "", tok ? "'" : "");
	return -EINVAL;
}

/* The next whitespace-separated token (NUL-terminated in place) or NULL. */
static char *
token(struct vtk_reader *r)
{
	char *t;

	while (*r->p == ' ' || *r->p == '\t' || *r->p == '\r' ||
	       *r->p == '\n') {
		if (*r->p == '\n')
			r->line++;
		r->p++;
	}
	r->tok_line = r->line;
	if (!*r->p)
		return NULL;
	t = r->p;
	while (*r->p && *r->p != ' ' && *r->p != '\t' && *r->p != '\r' &&
	       *r->p != '\n')
		r->p++;
	if (*r->p) {
		/* Keep a newline visible to the line counter. */
		if (*r->p == '\n')
			r->line++;
		*r->p++ = '\0';
	}
	return t;
}

/* The rest of the current line (for the title), NUL-terminated. */
static char *
rest_of_line(struct vtk_reader *r)
{
	char *t = r->p, *nl = strchr(r->p, '\n');

	if (!nl)
		return NULL;
	*nl = '\0';
	r->p = nl + 1;
	r->tok_line = r->line++;
	return t;
}

static int
number(struct vtk_reader *r, const char *what, double *v)
{
	char *t = token(r), *end, msg[96];

	if (!t) {
		snprintf(msg, sizeof(msg), "truncated: %s expected", what);
		return fail(r, msg, NULL);
	}
	*v = strtod(t, &end);
	if (end == t || *end || !isfinite(*v)) {
		snprintf(msg, sizeof(msg), "%s: not a finite number", what);
		return fail(r, msg, t);
	}
	return 0;
}

static int
count(struct vtk_reader *r, const char *what, size_t max, size_t *n)
{
	double v;
	int ret = number(r, what, &v);

	if (ret < 0)
		return ret;
	if (v < 0 || v > (double)max || v != floor(v))
		return fail(r, what, "is not a count within limits");
	*n = (size_t)v;
	return 0;
}

static int
points(struct vtk_reader *r)
{
	size_t n;
	double x[3];
	char *type;
	int ret = count(r, "POINTS count", OM_IMPORT_MAX_VERTICES, &n);

	if (ret < 0)
		return ret;
	if (r->b.mesh->vertex_count)
		return fail(r, "second POINTS section", NULL);
	type = token(r);
	if (!type)
		return fail(r, "truncated: POINTS type expected", NULL);
	if (strcmp(type, "float") && strcmp(type, "double"))
		return fail(r, "unsupported POINTS type", type);
	for (size_t i = 0; i < n; i++) {
		for (int k = 0; k < 3; k++) {
			ret = number(r, "point coordinate", &x[k]);
			if (ret < 0)
				return ret;
		}
		ret = om__import_builder_vertex(&r->b, x[0], x[1], x[2]);
		if (ret < 0)
			return ret;
	}
	return 0;
}

/*
 * A cell list: n cells, `size` numbers in all (each cell its length then its
 * point ids). Polygons are fanned, strips alternate their winding, other
 * kinds are read and dropped.
 */
static int
cells(struct vtk_reader *r, const char *kind)
{
	int strip = !strcmp(kind, "TRIANGLE_STRIPS");
	int keep = strip || !strcmp(kind, "POLYGONS");
	size_t n, size, used = 0, np = r->b.mesh->vertex_count;
	uint32_t *ids = NULL;
	int ret;

	ret = count(r, "cell count", OM_IMPORT_MAX_TRIANGLES, &n);
	if (ret == 0)
		ret = count(r, "cell list size", 4 * (size_t)OM_IMPORT_MAX_TRIANGLES,
			    &size);
	for (size_t c = 0; ret == 0 && c < n; c++) {
		size_t k;

		ret = count(r, "cell length", OM_IMPORT_MAX_VERTICES, &k);
		if (ret < 0)
			break;
		used += k + 1;
		if (used > size) {
			ret = fail(r, kind, "cells overrun the list size");
			break;
		}
		free(ids);
		ids = malloc((k ? k : 1) * sizeof(*ids));
		if (!ids) {
			ret = -ENOMEM;
			break;
		}
		for (size_t i = 0; ret == 0 && i < k; i++) {
			size_t id;

			ret = count(r, "point id", SIZE_MAX / 2, &id);
			if (ret == 0 && id >= np)
				ret = fail(r, "point id out of range", NULL);
			if (ret == 0)
				ids[i] = (uint32_t)id;
		}
		if (ret < 0 || !keep)
			continue;
		if (k < 3) {
			ret = fail(r, kind, "cell with fewer than 3 points");
			break;
		}
		for (size_t i = 2; ret == 0 && i < k; i++) {
			uint32_t t[3];

			if (strip) {
				/* Strip triangle i-2: odd ones flip to keep
				 * a consistent winding. */
				t[0] = ids[i - 2];
				t[1] = (i & 1) ? ids[i] : ids[i - 1];
				t[2] = (i & 1) ? ids[i - 1] : ids[i];
			} else {
				t[0] = ids[0], t[1] = ids[i - 1], t[2] = ids[i];
			}
			ret = om__import_builder_triangle(&r->b, t, t);
		}
	}
	free(ids);
	if (ret == 0 && used != size)
		ret = fail(r, kind, "list size does not match its cells");
	return ret;
}

/* Skips `n` numbers of an attribute we do not use. */
static int
skip_numbers(struct vtk_reader *r, size_t n, const char *what)
{
	double v;

	for (size_t i = 0; i < n; i++) {
		int ret = number(r, what, &v);

		if (ret < 0)
			return ret;
	}
	return 0;
}

/* One attribute of POINT_DATA / CELL_DATA with `n` tuples. */
static int
attribute(struct vtk_reader *r, const char *key, size_t n, int point_data)
{
	char *name = token(r), *t;
	size_t dim = 3;
	int ret;

	if (!name)
		return fail(r, "truncated: attribute name expected", key);
	if (!strcmp(key, "TEXTURE_COORDINATES")) {
		ret = count(r, "texture coordinate dimension", 3, &dim);
		if (ret < 0)
			return ret;
		if (dim < 1)
			return fail(r, "texture coordinate dimension 0", NULL);
		t = token(r);
		if (!t)
			return fail(r, "truncated: type expected", NULL);
		if (!point_data)
			return skip_numbers(r, n * dim, "texture coordinate");
		free(r->tc);
		r->tc = calloc(n ? 2 * n : 1, sizeof(double));
		if (!r->tc)
			return -ENOMEM;
		for (size_t i = 0; i < n; i++)
			for (size_t k = 0; k < dim; k++) {
				double v;

				ret = number(r, "texture coordinate", &v);
				if (ret < 0)
					return ret;
				if (k < 2)
					r->tc[2 * i + k] = v;
			}
		return 0;
	}
	if (!strcmp(key, "NORMALS") || !strcmp(key, "VECTORS")) {
		if (!token(r))
			return fail(r, "truncated: type expected", NULL);
		return skip_numbers(r, 3 * n, key);
	}
	if (!strcmp(key, "SCALARS")) {
		size_t comp = 1;

		if (!token(r))
			return fail(r, "truncated: type expected", NULL);
		/* Optional component count, then LOOKUP_TABLE name. */
		t = token(r);
		if (t && strcmp(t, "LOOKUP_TABLE")) {
			char *end;
			long c = strtol(t, &end, 10);

			if (*end || c < 1 || c > 4)
				return fail(r, "bad SCALARS component count", t);
			comp = (size_t)c;
			t = token(r);
		}
		if (!t || strcmp(t, "LOOKUP_TABLE") || !token(r))
			return fail(r, "SCALARS without LOOKUP_TABLE", NULL);
		return skip_numbers(r, comp * n, key);
	}
	return fail(r, "unsupported attribute", key);
}

static int
body(struct vtk_reader *r)
{
	char *key;
	size_t n = 0;
	int point_data = 0, ret = 0;

	while (ret == 0 && (key = token(r))) {
		if (!strcmp(key, "POINTS"))
			ret = points(r);
		else if (!strcmp(key, "POLYGONS") ||
			 !strcmp(key, "TRIANGLE_STRIPS") ||
			 !strcmp(key, "VERTICES") || !strcmp(key, "LINES"))
			ret = cells(r, key);
		else if (!strcmp(key, "POINT_DATA") ||
			 !strcmp(key, "CELL_DATA")) {
			point_data = key[0] == 'P';
			ret = count(r, key, OM_IMPORT_MAX_TRIANGLES, &n);
			if (ret == 0 && point_data &&
			    n != r->b.mesh->vertex_count)
				ret = fail(r, "POINT_DATA count differs from "
					   "POINTS", NULL);
		} else if (!n && !point_data)
			ret = fail(r, "unknown section", key);
		else
			ret = attribute(r, key, n, point_data);
	}
	return ret;
}

int
om__import_parse_vtk(const void *data, size_t len, const char *source,
		     struct om_import_mesh **out, const struct om_log *log)
{
	const char *buf = data;
	struct vtk_reader r = { .source = source, .log = log, .line = 1,
				  .tok_line = 1 };
	char *text, *t;
	int ret;

	ret = om__import_text_copy(buf, len, source,
				   "ASCII VTK (binary is not " "supported)",
				   &text, log);
	if (ret < 0)
		return ret;
	r.p = text;
	ret = om__import_builder_init(&r.b, 1);
	if (ret < 0)
		goto err;
	/* Header: version line, title line, ASCII, DATASET POLYDATA. */
	if (!rest_of_line(&r) || !rest_of_line(&r)) {
		ret = fail(&r, "truncated header", NULL);
		goto err;
	}
	t = token(&r);
	if (!t || strcasecmp(t, "ASCII")) {
		ret = fail(&r, "only ASCII VTK is supported, found", t ? t : "");
		goto err;
	}
	t = token(&r);
	if (!t || strcmp(t, "DATASET") || !(t = token(&r)) ||
	    strcmp(t, "POLYDATA")) {
		ret = fail(&r, "expected DATASET POLYDATA", NULL);
		goto err;
	}
	ret = body(&r);
	if (ret < 0)
		goto err;
	if (r.tc) {
		struct om_import_mesh *m = r.b.mesh;

		/* Per-point coordinates: corner uv index = point index. */
		m->uv = r.tc;
		m->uv_count = m->vertex_count;
		r.tc = NULL;
	} else {
		free(r.b.mesh->uv_index);
		r.b.mesh->uv_index = NULL;
	}
	free(text);
	*out = om__import_builder_take(&r.b);
	return 0;
err:
	free(r.tc);
	free(text);
	om__import_builder_fini(&r.b);
	return ret;
}
