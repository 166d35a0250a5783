/*
 * glTF 2.0 binary (.glb) meshes (core/import.h): the GLB container, its JSON
 * chunk parsed with jansson, and the POSITION / TEXCOORD_0 / indices
 * accessors of every triangle primitive of the first mesh read from the BIN
 * chunk. Every offset, stride and count is checked against the chunk before
 * a byte is read: the file is input, not trusted.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "core/import.h"
#include "builder.h"
#include "parse.h"

#define GLB_JSON 0x4E4F534Au
#define GLB_BIN 0x004E4942u

enum {
	CT_U8 = 5121,
	CT_U16 = 5123,
	CT_U32 = 5125,
	CT_F32 = 5126,
};

struct glb {
	const char *source;
	const struct om_log *log;
	json_t *root;
	const unsigned char *bin;	/* BIN chunk, or NULL */
	size_t bin_len;
};

static uint32_t
le32(const unsigned char *p)
{
	return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 |
	       (uint32_t)p[3] << 24;
}

/* A non-negative integer member (default `def` when absent, -1 = required). */
static int
member_size(struct glb *g, json_t *obj, const char *what, const char *key,
	    long long def, size_t *out)
{
	json_t *v = json_object_get(obj, key);

	if (!v) {
		if (def < 0) {
			om_log_error(g->log, "%s: %s: '%s' missing", g->source,
				     what, key);
			return -EINVAL;
		}
		*out = (size_t)def;
		return 0;
	}
	if (!json_is_integer(v) || json_integer_value(v) < 0 ||
	    json_integer_value(v) > (json_int_t)(SIZE_MAX / 8)) {
		om_log_error(g->log, "%s: %s: '%s' is not a non-negative "
			     "integer", g->source, what, key);
		return -EINVAL;
	}
	*out = (size_t)json_integer_value(v);
	return 0;
}

/* Checked view of one accessor: element k starts at base + k * stride. */
struct view {
	const unsigned char *base;
	size_t stride, count;
	int comp_type, ncomp;
	int normalized;
};

static size_t
comp_size(int ct)
{
	return ct == CT_U8 ? 1 : ct == CT_U16 ? 2 : 4;
}

static int
accessor(struct glb *g, json_t *id, const char *what, struct view *out)
{
	static const struct { const char *name; int n; } types[] = {
		{ "SCALAR", 1 }, { "VEC2", 2 }, { "VEC3", 3 }, { "VEC4", 4 },
	};
	json_t *acc, *bv, *buf, *t;
	size_t ai, vi, bi, acc_off, count, ct, view_off, view_len, stride;
	size_t elem, buf_len;
	int ncomp = 0;

	if (!json_is_integer(id) || json_integer_value(id) < 0 ||
	    !(acc = json_array_get(json_object_get(g->root, "accessors"),
				   (size_t)json_integer_value(id)))) {
		om_log_error(g->log, "%s: %s: no such accessor", g->source,
			     what);
		return -EINVAL;
	}
	ai = (size_t)json_integer_value(id);
	if (json_object_get(acc, "sparse")) {
		om_log_error(g->log, "%s: accessor %zu (%s): sparse accessors "
			     "are not supported", g->source, ai, what);
		return -EINVAL;
	}
	if (member_size(g, acc, what, "bufferView", -1, &vi) < 0 ||
	    member_size(g, acc, what, "byteOffset", 0, &acc_off) < 0 ||
	    member_size(g, acc, what, "count", -1, &count) < 0 ||
	    member_size(g, acc, what, "componentType", -1, &ct) < 0)
		return -EINVAL;
	t = json_object_get(acc, "type");
	for (size_t k = 0; k < 4 && json_is_string(t); k++)
		if (!strcmp(json_string_value(t), types[k].name))
			ncomp = types[k].n;
	if (!ncomp || (ct != CT_U8 && ct != CT_U16 && ct != CT_U32 &&
		       ct != CT_F32)) {
		om_log_error(g->log, "%s: accessor %zu (%s): unsupported type "
			     "or componentType %zu", g->source, ai, what, ct);
		return -EINVAL;
	}
	bv = json_array_get(json_object_get(g->root, "bufferViews"), vi);
	if (!bv) {
		om_log_error(g->log, "%s: accessor %zu (%s): no bufferView %zu",
			     g->source, ai, what, vi);
		return -EINVAL;
	}
	if (member_size(g, bv, "bufferView", "buffer", -1, &bi) < 0 ||
	    member_size(g, bv, "bufferView", "byteOffset", 0, &view_off) < 0 ||
	    member_size(g, bv, "bufferView", "byteLength", -1, &view_len) < 0)
		return -EINVAL;
	buf = json_array_get(json_object_get(g->root, "buffers"), bi);
	if (bi != 0 || !buf || json_object_get(buf, "uri") || !g->bin) {
		om_log_error(g->log, "%s: bufferView %zu: only the GLB's own "
			     "BIN chunk is supported as a buffer", g->source,
			     vi);
		return -EINVAL;
	}
	if (member_size(g, buf, "buffer", "byteLength", -1, &buf_len) < 0)
		return -EINVAL;
	elem = comp_size((int)ct) * (size_t)ncomp;
	if (member_size(g, bv, "bufferView", "byteStride", elem, &stride) < 0)
		return -EINVAL;
	/* All sizes are below SIZE_MAX / 8, so the sums cannot wrap. */
	if (buf_len > g->bin_len || view_off > buf_len ||
	    view_len > buf_len - view_off) {
		om_log_error(g->log, "%s: bufferView %zu: bytes %zu + %zu lie "
			     "outside the %zu-byte BIN chunk", g->source, vi,
			     view_off, view_len, g->bin_len);
		return -EINVAL;
	}
	if (stride < elem || stride > 252) {
		om_log_error(g->log, "%s: bufferView %zu: byteStride %zu does "
			     "not fit %zu-byte elements", g->source, vi, stride,
			     elem);
		return -EINVAL;
	}
	if (count && (acc_off > view_len || count - 1 > (view_len - acc_off) /
		      stride || (count - 1) * stride + elem >
		      view_len - acc_off)) {
		om_log_error(g->log, "%s: accessor %zu (%s): %zu elements at "
			     "offset %zu overrun bufferView %zu (%zu bytes)",
			     g->source, ai, what, count, acc_off, vi, view_len);
		return -EINVAL;
	}
	if ((view_off + acc_off) % comp_size((int)ct)) {
		om_log_error(g->log, "%s: accessor %zu (%s): misaligned",
			     g->source, ai, what);
		return -EINVAL;
	}
	out->base = g->bin + view_off + acc_off;
	out->stride = stride;
	out->count = count;
	out->comp_type = (int)ct;
	out->ncomp = ncomp;
	out->normalized = json_is_true(json_object_get(acc, "normalized"));
	return 0;
}

/* Component k of element i as a double (normalised integers scaled). */
static double
get(const struct view *v, size_t i, int k)
{
	const unsigned char *p = v->base + i * v->stride;
	uint32_t u;
	float f;

	switch (v->comp_type) {
	case CT_F32:
		u = le32(p + 4 * k);
		memcpy(&f, &u, sizeof(f));
		return f;
	case CT_U8:
		return v->normalized ? p[k] / 255.0 : p[k];
	case CT_U16:
		u = (uint32_t)p[2 * k] | (uint32_t)p[2 * k + 1] << 8;
		return v->normalized ? u / 65535.0 : u;
	default:
		return le32(p + 4 * k);
	}
}

static int
primitive(struct glb *g, json_t *prim, size_t pi, struct import_builder *b)
{
	json_t *attrs = json_object_get(prim, "attributes"), *mode;
	struct view pos, uv, idx;
	size_t base = b->mesh->vertex_count, n;
	int has_uv, has_idx, ret;

	mode = json_object_get(prim, "mode");
	if (mode && (!json_is_integer(mode) || json_integer_value(mode) != 4))
		return 0;	/* points, lines, strips: not a surface we cast */
	ret = accessor(g, json_object_get(attrs, "POSITION"), "POSITION", &pos);
	if (ret < 0)
		return ret;
	if (pos.comp_type != CT_F32 || pos.ncomp != 3) {
		om_log_error(g->log, "%s: primitive %zu: POSITION is not float "
			     "VEC3", g->source, pi);
		return -EINVAL;
	}
	has_uv = json_object_get(attrs, "TEXCOORD_0") != NULL;
	if (has_uv) {
		ret = accessor(g, json_object_get(attrs, "TEXCOORD_0"),
			       "TEXCOORD_0", &uv);
		if (ret < 0)
			return ret;
		if (uv.ncomp != 2 || uv.count != pos.count ||
		    (uv.comp_type != CT_F32 && !uv.normalized)) {
			om_log_error(g->log, "%s: primitive %zu: TEXCOORD_0 is "
				     "not a VEC2 per vertex", g->source, pi);
			return -EINVAL;
		}
	}
	has_idx = json_object_get(prim, "indices") != NULL;
	if (has_idx) {
		ret = accessor(g, json_object_get(prim, "indices"), "indices",
			       &idx);
		if (ret < 0)
			return ret;
		if (idx.ncomp != 1 || idx.comp_type == CT_F32 ||
		    idx.normalized) {
			om_log_error(g->log, "%s: primitive %zu: indices are "
				     "not unsigned integer scalars", g->source,
				     pi);
			return -EINVAL;
		}
		n = idx.count;
	} else {
		n = pos.count;
	}
	if (n % 3) {
		om_log_error(g->log, "%s: primitive %zu: %zu indices is not a "
			     "whole number of triangles", g->source, pi, n);
		return -EINVAL;
	}
	if (base + pos.count > OM_IMPORT_MAX_VERTICES) {
		om_log_error(g->log, "%s: too many vertices", g->source);
		return -EINVAL;
	}
	for (size_t i = 0; i < pos.count; i++) {
		double x = get(&pos, i, 0), y = get(&pos, i, 1),
		       z = get(&pos, i, 2);

		if (!isfinite(x) || !isfinite(y) || !isfinite(z)) {
			om_log_error(g->log, "%s: primitive %zu: vertex %zu is "
				     "not finite", g->source, pi, i);
			return -EINVAL;
		}
		ret = om__import_builder_vertex(b, x, y, z);
		if (ret == 0 && has_uv)
			ret = om__import_builder_uv(b, get(&uv, i, 0),
						    /* glTF's v runs down
						     * the image; ours up
						     * (OBJ). */
						    1.0 - get(&uv, i, 1));
		else if (ret == 0)
			ret = om__import_builder_uv(b, 0.0, 0.0);
		if (ret < 0)
			return ret;
	}
	for (size_t t = 0; t < n / 3; t++) {
		uint32_t tri[3];

		for (int k = 0; k < 3; k++) {
			size_t i = has_idx ? (size_t)get(&idx, 3 * t + k, 0) :
					     3 * t + k;

			if (i >= pos.count) {
				om_log_error(g->log, "%s: primitive %zu: index "
					     "%zu of triangle %zu out of range "
					     "(%zu vertices)", g->source, pi, i,
					     t, pos.count);
				return -EINVAL;
			}
			tri[k] = (uint32_t)(base + i);
		}
		ret = om__import_builder_triangle(b, tri, has_uv ? tri : NULL);
		if (ret == -EINVAL)
			om_log_error(g->log, "%s: too many triangles",
				     g->source);
		if (ret < 0)
			return ret;
	}
	return 0;
}

/* Splits the GLB container into its JSON and BIN chunks. */
static int
chunks(struct glb *g, const unsigned char *buf, size_t len)
{
	size_t off = 12, json_len;
	json_error_t jerr;
	uint32_t total;

	if (len < 12 || memcmp(buf, "glTF", 4)) {
		om_log_error(g->log, "%s: offset 0: not a glTF binary (no "
			     "'glTF' magic)", g->source);
		return -EINVAL;
	}
	if (le32(buf + 4) != 2) {
		om_log_error(g->log, "%s: offset 4: glTF version %u, only 2 is "
			     "supported", g->source, le32(buf + 4));
		return -EINVAL;
	}
	total = le32(buf + 8);
	if (total > len) {
		om_log_error(g->log, "%s: offset 8: truncated: header says %u "
			     "bytes, have %zu", g->source, total, len);
		return -EINVAL;
	}
	if (total < off + 8) {
		om_log_error(g->log, "%s: offset 8: length %u leaves no room for "
			     "a chunk", g->source, total);
		return -EINVAL;
	}
	len = total;
	if (le32(buf + off + 4) != GLB_JSON) {
		om_log_error(g->log, "%s: offset %zu: first chunk is not JSON",
			     g->source, off);
		return -EINVAL;
	}
	json_len = le32(buf + off);
	if (json_len > len - off - 8) {
		om_log_error(g->log, "%s: offset %zu: JSON chunk of %zu bytes "
			     "runs past the end (%zu)", g->source, off,
			     json_len, len);
		return -EINVAL;
	}
	g->root = json_loadb((const char *)buf + off + 8, json_len, 0, &jerr);
	if (!g->root || !json_is_object(g->root)) {
		om_log_error(g->log, "%s: offset %zu: JSON chunk: %s "
			     "(position %d)", g->source, off + 8,
			     g->root ? "not an object" : jerr.text,
			     g->root ? 0 : jerr.position);
		return -EINVAL;
	}
	off += 8 + json_len;
	off += (4 - off % 4) % 4;	/* chunks are 4-byte aligned */
	if (off + 8 <= len && le32(buf + off + 4) == GLB_BIN) {
		size_t bin_len = le32(buf + off);

		if (bin_len > len - off - 8) {
			om_log_error(g->log, "%s: offset %zu: BIN chunk of %zu "
				     "bytes runs past the end (%zu)", g->source,
				     off, bin_len, len);
			return -EINVAL;
		}
		g->bin = buf + off + 8;
		g->bin_len = bin_len;
	}
	return 0;
}

int
om__import_parse_glb(const void *data, size_t len, const char *source,
		     struct om_import_mesh **out, const struct om_log *log)
{
	const unsigned char *buf = data;
	struct glb g = { .source = source, .log = log };
	struct import_builder b = { 0 };
	json_t *prims;
	int ret;

	ret = chunks(&g, buf, len);
	if (ret < 0)
		goto err;
	prims = json_object_get(json_array_get(json_object_get(g.root,
							       "meshes"), 0),
				"primitives");
	if (!json_is_array(prims) || json_array_size(prims) == 0) {
		om_log_error(log, "%s: no mesh with primitives", source);
		ret = -EINVAL;
		goto err;
	}
	ret = om__import_builder_init(&b, 1);
	for (size_t i = 0; ret == 0 && i < json_array_size(prims); i++)
		ret = primitive(&g, json_array_get(prims, i), i, &b);
	if (ret < 0)
		goto err;
	json_decref(g.root);
	*out = om__import_builder_take(&b);
	return 0;
err:
	json_decref(g.root);
	om__import_builder_fini(&b);
	return ret;
}
