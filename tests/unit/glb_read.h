/*
 * A small reader of binary glTF for tests: the GLB container, the JSON
 * (jansson) and float / index accessors resolved to dense arrays, sparse
 * ones included. Independent of core/gltf.c, so the tests read the file the
 * way a viewer would.
 */
#ifndef OM_TEST_GLB_READ_H
#define OM_TEST_GLB_READ_H

#include <jansson.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

struct glb_file {
	json_t *json;
	const uint8_t *bin;
	size_t bin_len;
};

static uint32_t
glb_u32(const uint8_t *p)
{
	return p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 |
	       (uint32_t)p[3] << 24;
}

/* 0 on success; -1 on a malformed container (glb->json then NULL). */
static int
glb_open(const void *buf, size_t len, struct glb_file *glb)
{
	const uint8_t *p = buf;
	uint32_t jn, bn;
	json_error_t err;

	memset(glb, 0, sizeof(*glb));
	if (len < 20 || glb_u32(p) != 0x46546c67u || glb_u32(p + 4) != 2 ||
	    glb_u32(p + 8) != len)
		return -1;
	jn = glb_u32(p + 12);
	if (glb_u32(p + 16) != 0x4e4f534au || 20 + (size_t)jn > len || jn % 4)
		return -1;
	glb->json = json_loadb((const char *)p + 20, jn, 0, &err);
	if (!glb->json)
		return -1;
	if (20 + (size_t)jn + 8 <= len) {
		const uint8_t *c = p + 20 + jn;

		bn = glb_u32(c);
		if (glb_u32(c + 4) != 0x004e4942u || 28 + (size_t)jn + bn > len)
			return -1;
		glb->bin = c + 8;
		glb->bin_len = bn;
	}
	return 0;
}

static void
glb_close(struct glb_file *glb)
{
	json_decref(glb->json);
}

static json_t *
glb_get(const struct glb_file *glb, const char *array, size_t i)
{
	return json_array_get(json_object_get(glb->json, array), i);
}

/* Bytes of buffer view `view`, or NULL when out of the chunk. */
static const uint8_t *
glb_view(const struct glb_file *glb, long view, size_t *bytes)
{
	json_t *v = glb_get(glb, "bufferViews", (size_t)view);
	size_t off = (size_t)json_integer_value(json_object_get(v, "byteOffset"));
	size_t n = (size_t)json_integer_value(json_object_get(v, "byteLength"));

	if (!v || off + n > glb->bin_len)
		return NULL;
	*bytes = n;
	return glb->bin + off;
}

static size_t
glb_ncomp(const char *type)
{
	return !strcmp(type, "SCALAR") ? 1 : !strcmp(type, "VEC2") ? 2 :
	       !strcmp(type, "VEC3") ? 3 : !strcmp(type, "VEC4") ? 4 : 0;
}

static double
glb_elem(const uint8_t *p, long ctype, size_t i)
{
	float f;

	switch (ctype) {
	case 5126:
		memcpy(&f, p + i * 4, 4);
		return f;
	case 5125:
		return glb_u32(p + i * 4);
	case 5123:
		return p[i * 2] | p[i * 2 + 1] << 8;
	default:
		return p[i];
	}
}

static size_t
glb_csize(long ctype)
{
	return ctype == 5126 || ctype == 5125 ? 4 : ctype == 5123 ? 2 : 1;
}

/*
 * Accessor `a` as count x ncomp doubles (malloc'd), tightly packed views
 * only (what omote writes). NULL on anything malformed.
 */
static double *
glb_accessor(const struct glb_file *glb, long a, size_t *count, size_t *ncomp)
{
	json_t *acc = glb_get(glb, "accessors", (size_t)a);
	json_t *view = json_object_get(acc, "bufferView");
	json_t *sparse = json_object_get(acc, "sparse");
	long ctype = (long)json_integer_value(json_object_get(acc, "componentType"));
	size_t n = (size_t)json_integer_value(json_object_get(acc, "count"));
	size_t k = glb_ncomp(json_string_value(json_object_get(acc, "type")) ?: "");
	double *out;

	if (!acc || !k)
		return NULL;
	out = calloc(n * k + 1, sizeof(*out));
	if (!out)
		return NULL;
	if (view) {
		size_t bytes;
		const uint8_t *p = glb_view(glb, (long)json_integer_value(view),
					    &bytes);

		if (!p || bytes < n * k * glb_csize(ctype))
			goto bad;
		for (size_t i = 0; i < n * k; i++)
			out[i] = glb_elem(p, ctype, i);
	}
	if (sparse) {
		json_t *ind = json_object_get(sparse, "indices");
		json_t *val = json_object_get(sparse, "values");
		size_t m = (size_t)json_integer_value(json_object_get(sparse, "count"));
		long itype = (long)json_integer_value(json_object_get(ind, "componentType"));
		size_t bi, bv;
		const uint8_t *pi = glb_view(glb, (long)json_integer_value(
					json_object_get(ind, "bufferView")), &bi);
		const uint8_t *pv = glb_view(glb, (long)json_integer_value(
					json_object_get(val, "bufferView")), &bv);

		if (!pi || !pv || bi < m * glb_csize(itype) ||
		    bv < m * k * glb_csize(ctype))
			goto bad;
		for (size_t j = 0; j < m; j++) {
			size_t e = (size_t)glb_elem(pi, itype, j);

			if (e >= n)
				goto bad;
			for (size_t c = 0; c < k; c++)
				out[e * k + c] = glb_elem(pv, ctype, j * k + c);
		}
	}
	*count = n;
	*ncomp = k;
	return out;
bad:
	free(out);
	return NULL;
}

#endif
