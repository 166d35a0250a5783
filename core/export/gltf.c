/*
 * glTF 2.0 binary export (core/gltf.h): the basis mesh and its six morph
 * targets laid out as accessors over one buffer, the JSON built with
 * jansson, both wrapped in the GLB container (glTF 2.0 spec, section 4.4).
 */
#include "config.h"

#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "core/basis.h"
#include "core/color.h"
#include "core/file.h"
#include "core/gltf.h"
#include "core/mem.h"
#include "core/teeth.h"
#include "mouth.h"

/* glTF enumerations (spec, 5.1 and 5.26) */
#define GL_UNSIGNED_SHORT 5123
#define GL_UNSIGNED_INT 5125
#define GL_FLOAT 5126
#define GL_ARRAY_BUFFER 34962
#define GL_ELEMENT_ARRAY_BUFFER 34963
#define GL_LINEAR 9729
#define GL_LINEAR_MIPMAP_LINEAR 9987
#define GL_REPEAT 10497
#define GL_CLAMP_TO_EDGE 33071

#define GLB_MAGIC 0x46546c67u		/* "glTF" */
#define GLB_JSON 0x4e4f534au		/* "JSON" */
#define GLB_BIN 0x004e4942u		/* "BIN\0" */

/* mm (the scan's unit) -> m (glTF's, spec 3.4) */
#define MM 0.001

void
om_gltf_params_default(struct om_gltf_params *params)
{
	memset(params, 0, sizeof(*params));
	params->step = 1;
}

/* The JSON arrays that grow with the buffer, and the buffer. Any failed
 * allocation sets `bad`; the encoder checks it once at the end. */
struct glb {
	json_t *views, *accessors;
	uint8_t *bin;
	size_t len, cap;
	bool bad;
};

static void
set(struct glb *g, json_t *obj, const char *key, json_t *val)
{
	/* jansson takes val even on failure */
	if (json_object_set_new(obj, key, val) < 0)
		g->bad = true;
}

static void
append(struct glb *g, json_t *arr, json_t *val)
{
	if (json_array_append_new(arr, val) < 0)
		g->bad = true;
}

/* Appends bytes to the buffer at a 4-byte boundary (every accessor's
 * component size divides 4) as a new buffer view; returns its index. */
static int
view_add(struct glb *g, const void *data, size_t bytes, int target)
{
	size_t off = (g->len + 3) & ~(size_t)3;
	json_t *view;

	if (off + bytes > g->cap) {
		size_t cap = g->cap ? g->cap : 1 << 16;
		uint8_t *p;

		while (cap < off + bytes)
			cap *= 2;
		p = realloc(g->bin, cap);
		if (!p) {
			g->bad = true;
			return -1;
		}
		g->bin = p;
		g->cap = cap;
	}
	memset(g->bin + g->len, 0, off - g->len);
	memcpy(g->bin + off, data, bytes);
	g->len = off + bytes;
	view = json_pack("{s:i, s:I, s:I}", "buffer", 0, "byteOffset",
			 (json_int_t)off, "byteLength", (json_int_t)bytes);
	if (view && target)
		set(g, view, "target", json_integer(target));
	append(g, g->views, view);
	return (int)json_array_size(g->views) - 1;
}

/* Per-component min and max of count x n floats (spec: required for
 * POSITION, and they must be the stored values exactly). */
static void
minmax(struct glb *g, json_t *acc, const float *data, size_t count, int n)
{
	json_t *lo = json_array(), *hi = json_array();

	for (int k = 0; k < n; k++) {
		float a = count ? data[k] : 0, b = a;

		for (size_t i = 1; i < count; i++) {
			a = fminf(a, data[i * n + k]);
			b = fmaxf(b, data[i * n + k]);
		}
		append(g, lo, json_real(a));
		append(g, hi, json_real(b));
	}
	set(g, acc, "min", lo);
	set(g, acc, "max", hi);
}

static const char *
type_name(int n)
{
	return n == 1 ? "SCALAR" : n == 2 ? "VEC2" : "VEC3";
}

/* A dense float accessor of count x n over a new view. */
static int
dense_add(struct glb *g, const float *data, size_t count, int n, bool bounds)
{
	int view = view_add(g, data, count * n * sizeof(float), GL_ARRAY_BUFFER);
	json_t *acc = json_pack("{s:i, s:i, s:I, s:s}", "bufferView", view,
				"componentType", GL_FLOAT, "count",
				(json_int_t)count, "type", type_name(n));

	if (bounds)
		minmax(g, acc, data, count, 3);
	append(g, g->accessors, acc);
	return (int)json_array_size(g->accessors) - 1;
}

/*
 * A VEC3 float accessor of `count` elements for a morph target: sparse
 * (spec 3.6.2.3: only the elements with a non-zero component, as index +
 * value) when that is smaller than dense, which it is when fewer than 3/4
 * of the vertices move; an accessor without a buffer view is zeros, which
 * covers the case of none. Returns the accessor index; *stored gets the
 * number of non-zero elements.
 */
static int
target_add(struct glb *g, const float *data, size_t count, bool bounds,
	   size_t *stored)
{
	json_t *acc = json_pack("{s:i, s:I, s:s}", "componentType", GL_FLOAT,
				"count", (json_int_t)count, "type", "VEC3");
	uint32_t *idx = malloc((count ? count : 1) * sizeof(*idx));
	float *val = malloc((count ? count : 1) * 3 * sizeof(*val));
	size_t n = 0;

	if (!idx || !val) {
		g->bad = true;
		goto out;
	}
	for (size_t i = 0; i < count; i++) {
		const float *d = data + i * 3;

		if (d[0] == 0 && d[1] == 0 && d[2] == 0)
			continue;
		idx[n] = (uint32_t)i;
		memcpy(val + n * 3, d, 3 * sizeof(*d));
		n++;
	}
	if (n * (sizeof(*idx) + 3 * sizeof(*val)) >= count * 3 * sizeof(*val)) {
		set(g, acc, "bufferView",
		    json_integer(view_add(g, data, count * 3 * sizeof(*data),
					  GL_ARRAY_BUFFER)));
	} else if (n) {
		int iv = view_add(g, idx, n * sizeof(*idx), 0);
		int vv = view_add(g, val, n * 3 * sizeof(*val), 0);

		set(g, acc, "sparse",
		    json_pack("{s:I, s:{s:i, s:i}, s:{s:i}}", "count",
			      (json_int_t)n, "indices", "bufferView", iv,
			      "componentType", GL_UNSIGNED_INT, "values",
			      "bufferView", vv));
	}
	if (bounds)
		minmax(g, acc, data, count, 3);
out:
	free(idx);
	free(val);
	*stored = n;
	append(g, g->accessors, acc);
	return (int)json_array_size(g->accessors) - 1;
}

/* Indices as the smallest type that holds them. */
static int
indices_add(struct glb *g, const uint32_t *index, size_t n, size_t nv)
{
	int view, type = GL_UNSIGNED_INT;
	uint16_t *small = NULL;

	if (nv <= 65535 && (small = malloc((n ? n : 1) * sizeof(*small)))) {
		for (size_t i = 0; i < n; i++)
			small[i] = (uint16_t)index[i];
		view = view_add(g, small, n * sizeof(*small),
				GL_ELEMENT_ARRAY_BUFFER);
		type = GL_UNSIGNED_SHORT;
		free(small);
	} else {
		view = view_add(g, index, n * sizeof(*index),
				GL_ELEMENT_ARRAY_BUFFER);
	}
	append(g, g->accessors,
	       json_pack("{s:i, s:i, s:I, s:s}", "bufferView", view,
			 "componentType", type, "count", (json_int_t)n, "type",
			 "SCALAR"));
	return (int)json_array_size(g->accessors) - 1;
}

/*
 * Vertex arrays of the file: the basis mesh, the seam copies, then the
 * mouth cavity. The first `grid_n` take their data from mesh vertex
 * src[i]; the cavity's positions and normals are its own.
 */
struct verts {
	size_t n, grid_n, tri_n;
	uint32_t *src;		/* grid_n: file vertex -> mesh vertex */
	uint32_t *index;	/* tri_n x 3, file vertices */
	float *uv;		/* n x 2 */
	float *cav_pos;		/* (n - grid_n) x 3, metres */
	float *cav_nrm;		/* (n - grid_n) x 3 */
};

/*
 * Triangles that close the cylinder (corners on both sides of the back
 * seam, columns more than half the grid apart) get copies of their
 * low-column corners with u + 1, sampled through the repeating sampler.
 * v is scaled by vscale (the texture may hold rows below the scan's).
 */
static int
seam_split(const struct om_mesh *mesh, int cols, float vscale,
	   struct verts *out)
{
	size_t nv = mesh->vertex_count, nt = mesh->triangle_count, extra = 0;
	int32_t *dup = malloc((nv ? nv : 1) * sizeof(*dup));
	int ret = -ENOMEM;

	out->index = malloc((nt ? nt : 1) * 3 * sizeof(*out->index));
	out->src = malloc((nv ? nv : 1) * 2 * sizeof(*out->src));
	out->uv = malloc((nv ? nv : 1) * 4 * sizeof(*out->uv));
	if (!dup || !out->index || !out->src || !out->uv)
		goto err;
	memset(dup, 0xff, nv * sizeof(*dup));
	for (size_t v = 0; v < nv; v++) {
		out->src[v] = (uint32_t)v;
		out->uv[v * 2] = mesh->uv[v * 2];
		out->uv[v * 2 + 1] = mesh->uv[v * 2 + 1] * vscale;
	}
	for (size_t t = 0; t < nt; t++) {
		const uint32_t *i = mesh->index + t * 3;
		int c[3], lo = cols, hi = -1;

		for (int k = 0; k < 3; k++) {
			c[k] = (int)(mesh->pixel[i[k]] % (uint32_t)cols);
			lo = c[k] < lo ? c[k] : lo;
			hi = c[k] > hi ? c[k] : hi;
		}
		for (int k = 0; k < 3; k++) {
			uint32_t v = i[k];

			if (hi - lo > cols / 2 && c[k] < cols / 2) {
				if (dup[v] < 0) {
					size_t d = nv + extra++;

					dup[v] = (int32_t)d;
					out->src[d] = v;
					out->uv[d * 2] = out->uv[v * 2] + 1.0f;
					out->uv[d * 2 + 1] = out->uv[v * 2 + 1];
				}
				v = (uint32_t)dup[v];
			}
			out->index[t * 3 + k] = v;
		}
	}
	out->n = out->grid_n = nv + extra;
	out->tri_n = nt;
	ret = 0;
err:
	free(dup);
	return ret;
}

/*
 * The mouth cavity: a sheet CAVITY_MM behind the skin over the slit and the
 * lips around it (from CAVITY_ABOVE_MM above the neutral slit to
 * CAVITY_BELOW_MM below it, where the jaw drops to, and CAVITY_SIDE_MM
 * past its ends), so that the opened mouth shows its inside rather than the
 * back of the head's inner side (the material is double-sided: that showed
 * as a light strip where the sheet stopped short: on the demo disgust's
 * upper lip rises 10-13 mm, happiness moves the corners 6-7 mm out, and
 * the sheet reached 8 mm above and 4 columns, some 4 mm, past the ends).
 * Its rows follow the slit, split on it as the frame output's
 * (core/warp/raster_holes.c): below, the texture's dark rows (the cavity);
 * above, where a raised upper lip opens a gap (disgust, anger), the upper
 * lip's colour, om_warp_lip_rgb in the texture's lip rows, v placed so that
 * their blend is om_warp_lip_shade's (om_gltf_texture).
 * It is hidden behind the closed lips, does not move, and is sampled on the
 * mesh's grid step.
 */
#define CAVITY_MM OM_GLTF_CAVITY_MM
#define CAVITY_ABOVE_MM 16.0
#define CAVITY_BELOW_MM 25.0
#define CAVITY_SIDE_MM 12.0

/* Row and texture v of the sheet's node j of column c (j <= above: the
 * lip's side, j == above on the slit; then the cavity's, from the slit). */
static double
cavity_node(const struct om_warp *warp, int step, int above, int c, int j,
	    float *v)
{
	const struct om_scan *scan = om_warp_scan(warp);
	double s = om_warp_slit_row(warp, c), r, t;
	float all = (float)(scan->rows + OM_GLTF_CAVITY_ROWS);

	if (j > above) {
		*v = (scan->rows + 1.0f) / all;
		return s + (double)(j - above - 1) * step;
	}
	r = s - (double)(above - j) * step;
	t = (om_warp_lip_shade(warp, c, r) - (1.0 - OM_WARP_LIP_SHADE)) /
	    OM_WARP_LIP_SHADE;
	*v = (float)((scan->rows + 2.5 + t) / all);
	return r;
}

static int
cavity_add(const struct om_warp *warp, int step, struct verts *v)
{
	const struct om_scan *scan = om_warp_scan(warp);
	int cols = scan->cols;
	double box[4], s_c, s_r;
	int c0, c1, above, side, nc, nr;
	size_t cells, n = 0, t = 0;
	int32_t *id = NULL;
	int ret = -ENOMEM;
	void *p;

	if (!om_warp_slit_box(warp, box))
		return 0;
	om_warp_scales(warp, &s_c, &s_r);
	side = (int)ceil(CAVITY_SIDE_MM / s_c);
	c0 = (int)floor(box[0]) - side;
	c1 = (int)ceil(box[2]) + side;
	c0 = c0 < 0 ? 0 : c0;
	c1 = c1 > cols - 1 ? cols - 1 : c1;
	above = (int)ceil(CAVITY_ABOVE_MM / scan->pitch / step);
	nc = c1 >= c0 ? (c1 - c0) / step + 1 : 0;
	nr = above + 2 + (int)ceil(CAVITY_BELOW_MM / scan->pitch / step);
	cells = (size_t)nc * nr;
	if (!cells)
		return 0;
	/* id: -2 no data, -1 not used by a triangle yet, else file vertex */
	id = malloc(cells * sizeof(*id));
	p = realloc(v->index, (v->tri_n + cells * 2) * 3 * sizeof(uint32_t));
	if (!id || !p)
		goto err;
	v->index = p;
	for (int j = 0; j < nr; j++)
		for (int i = 0; i < nc; i++) {
			float vv;
			double r = cavity_node(warp, step, above,
					       c0 + i * step, j, &vv), rho;

			id[j * nc + i] = om_scan_range_at(scan, c0 + i * step, r,
							  &rho) == 0 &&
						 rho > CAVITY_MM + 1.0 ? -1 : -2;
		}
	for (int j = 0; j + 1 < nr; j++)
		for (int i = 0; i + 1 < nc; i++) {
			int32_t *q[4] = { &id[j * nc + i], &id[j * nc + i + 1],
					  &id[(j + 1) * nc + i],
					  &id[(j + 1) * nc + i + 1] };
			/* corners a b d e; triangles as the grid's:
			 * (a, e, b) and (a, d, e) */
			static const int order[6] = { 0, 3, 1, 0, 2, 3 };
			uint32_t *o = v->index + (v->tri_n + t) * 3;

			if (j == above || *q[0] == -2 || *q[1] == -2 ||
			    *q[2] == -2 || *q[3] == -2)
				continue;	/* (the split: no cell) */
			for (int k = 0; k < 4; k++)
				if (*q[k] == -1)
					*q[k] = (int32_t)(v->n + n++);
			for (int k = 0; k < 6; k++)
				o[k] = (uint32_t)*q[order[k]];
			t += 2;
		}
	v->cav_pos = malloc((n ? n : 1) * 3 * sizeof(float));
	v->cav_nrm = malloc((n ? n : 1) * 3 * sizeof(float));
	p = realloc(v->uv, (v->n + n) * 2 * sizeof(float));
	if (!v->cav_pos || !v->cav_nrm || !p)
		goto err;
	v->uv = p;
	for (int j = 0; j < nr; j++)
		for (int i = 0; i < nc; i++) {
			int c = c0 + i * step;
			int32_t f = id[j * nc + i];
			size_t k = (size_t)f - v->n;
			double x[3], len, r, rho = 0.0;
			float vv;

			if (f < 0)
				continue;
			r = cavity_node(warp, step, above, c, j, &vv);
			om_scan_range_at(scan, c, r, &rho);
			om_scan_point(scan, c, r, rho - CAVITY_MM, x);
			len = hypot(x[0], x[2]);
			for (int d = 0; d < 3; d++)
				v->cav_pos[k * 3 + d] = (float)(x[d] * MM);
			v->cav_nrm[k * 3] = (float)(x[0] / len);
			v->cav_nrm[k * 3 + 1] = 0.0f;
			v->cav_nrm[k * 3 + 2] = (float)(x[2] / len);
			v->uv[f * 2] = (float)((c + 0.5) / cols);
			v->uv[f * 2 + 1] = vv;
		}
	v->n += n;
	v->tri_n += t;
	ret = 0;
err:
	free(id);
	return ret;
}

static void
verts_fini(struct verts *v)
{
	OM_FREE_ALL(v->src, v->index, v->uv, v->cav_pos, v->cav_nrm);
}

/* Gathers n x 3 floats: the grid's from `from` (mesh vertices) through
 * v->src, scaled; the cavity's from `tail`, or zeros when it is NULL. */
static void
gather(const struct verts *v, const float *from, double scale,
       const float *tail, float *to)
{
	for (size_t i = 0; i < v->grid_n; i++)
		for (int k = 0; k < 3; k++)
			to[i * 3 + k] = (float)(from[v->src[i] * 3 + k] * scale);
	if (tail)
		memcpy(to + v->grid_n * 3, tail,
		       (v->n - v->grid_n) * 3 * sizeof(*to));
	else
		memset(to + v->grid_n * 3, 0,
		       (v->n - v->grid_n) * 3 * sizeof(*to));
}

static json_t *
asset_json(struct glb *g, const struct om_gltf_params *params)
{
	json_t *asset = json_pack("{s:s, s:s}", "version", "2.0", "generator",
				  "omote " OMOTE_VERSION);
	json_t *extras = json_pack(
		"{s:s, s:s, s:s}", "units", "metres (the scan's millimetres / 1000)",
		"domain", "cartesian",
		"morphTargets",
		"expression displacement at intensity 1.0; the warp is linear in "
		"the weights, so any blend of the six is exact");

	if (params->credit) {
		set(g, asset, "copyright", json_string(params->credit));
		set(g, extras, "credit", json_string(params->credit));
	}
	if (params->provenance)
		set(g, extras, "model", json_string(params->provenance));
	set(g, asset, "extras", extras);
	return asset;
}

static void
material_json(struct glb *g, json_t *root, const struct om_gltf_params *params)
{
	json_t *pbr = json_pack("{s:f, s:f}", "metallicFactor", 0.0,
				"roughnessFactor", 0.8);

	if (params->png) {
		int view = view_add(g, params->png, params->png_len, 0);

		set(g, root, "images",
		    json_pack("[{s:i, s:s}]", "bufferView", view, "mimeType",
			      "image/png"));
		/* u wraps around the cylinder, v stops at top and bottom */
		set(g, root, "samplers",
		    json_pack("[{s:i, s:i, s:i, s:i}]", "magFilter", GL_LINEAR,
			      "minFilter", GL_LINEAR_MIPMAP_LINEAR, "wrapS",
			      GL_REPEAT, "wrapT", GL_CLAMP_TO_EDGE));
		set(g, root, "textures",
		    json_pack("[{s:i, s:i}]", "sampler", 0, "source", 0));
		set(g, pbr, "baseColorTexture", json_pack("{s:i}", "index", 0));
	} else {
		set(g, pbr, "baseColorFactor",
		    json_pack("[f, f, f, f]", 0.62, 0.42, 0.32, 1.0));
	}
	/* the scan is an open surface: its inside shows through the mouth */
	set(g, root, "materials",
	    json_pack("[{s:s, s:o, s:b}]", "name", "skin",
		      "pbrMetallicRoughness", pbr, "doubleSided", 1));
}

/*
 * The teeth (gltf_mouth.c): a node and a mesh per row after the face's,
 * the lower row with the face's six targets (the same names and weights:
 * one weight vector drives all three meshes), in the material "mouth" that
 * takes its colour from the vertices. Their data follows the texture's in
 * the buffer, so the face's accessors and views stay as they were.
 */
static int
teeth_json(struct glb *g, json_t *root, const struct om_warp *warp,
	   const struct om_mesh *face, const float *field,
	   struct om_gltf_info *inf)
{
	static const char *const name[OM__MOUTH_PARTS] = {
		"teeth_upper", "teeth_lower", "lip_seal" };
	json_t *nodes = json_object_get(root, "nodes");
	json_t *meshes = json_object_get(root, "meshes");
	json_t *scene = json_object_get(json_array_get(json_object_get(root,
						"scenes"), 0), "nodes");
	struct om__teeth_row row[OM__MOUTH_PARTS];
	int ret = om__teeth_rows(warp, face, field, row);

	if (ret < 0)
		return ret;
	for (int k = 0; k < OM__MOUTH_PARTS; k++) {
		const struct om__teeth_row *t = &row[k];
		json_t *prim, *mesh, *targets, *names, *weights;

		if (!t->tri_n)
			continue;
		prim = json_pack("{s:{s:i, s:i, s:i}, s:i, s:i, s:i}",
				 "attributes", "POSITION",
				 dense_add(g, t->pos, t->n, 3, true), "NORMAL",
				 dense_add(g, t->nrm, t->n, 3, false), "COLOR_0",
				 dense_add(g, t->rgb, t->n, 3, false), "indices",
				 indices_add(g, t->index, t->tri_n * 3, t->n),
				 "material", 1, "mode", 4);
		mesh = json_pack("{s:s}", "name", name[k]);
		if (t->target[0]) {
			targets = json_array();
			names = json_array();
			weights = json_array();
			for (int e = 0; e < OM_EXPR_COUNT; e++) {
				size_t stored;

				append(g, targets, json_pack("{s:i}", "POSITION",
					target_add(g, t->target[e], t->n, true,
						   &stored)));
				append(g, names, json_string(om_expr_name(e)));
				append(g, weights, json_real(0.0));
			}
			set(g, prim, "targets", targets);
			set(g, mesh, "weights", weights);
			set(g, mesh, "extras",
			    json_pack("{s:o}", "targetNames", names));
		}
		set(g, mesh, "primitives", json_pack("[o]", prim));
		append(g, meshes, mesh);
		append(g, nodes, json_pack("{s:s, s:I}", "name", name[k], "mesh",
					   (json_int_t)json_array_size(meshes) - 1));
		append(g, scene, json_integer((json_int_t)json_array_size(nodes) - 1));
		inf->mouth_vertex_count += t->n;
		inf->mouth_triangle_count += t->tri_n;
	}
	if (inf->mouth_triangle_count)
		append(g, json_object_get(root, "materials"),
		       json_pack("{s:s, s:{s:[f, f, f, f], s:f, s:f}}", "name",
				 "mouth", "pbrMetallicRoughness",
				 "baseColorFactor", 1.0, 1.0, 1.0, 1.0,
				 "metallicFactor", 0.0, "roughnessFactor", 0.5));
	om__teeth_rows_fini(row);
	return 0;
}

static int
container(json_t *root, const struct glb *g, void **glb, size_t *len,
	  size_t *json_bytes)
{
	char *js = json_dumps(root, JSON_COMPACT);	/* reals round-trip */
	size_t jn, jpad, bpad, total;
	uint8_t *out, *p;

	if (!js)
		return -ENOMEM;
	jn = strlen(js);
	jpad = (4 - jn % 4) % 4;
	bpad = (4 - g->len % 4) % 4;
	total = 12 + 8 + jn + jpad + 8 + g->len + bpad;
	out = malloc(total);
	if (!out) {
		free(js);
		return -ENOMEM;
	}
	p = out;
#define PUT32(x)                                                        \
	do {                                                            \
		uint32_t v_ = (uint32_t)(x);                            \
		for (int b_ = 0; b_ < 4; b_++)                          \
			*p++ = (uint8_t)(v_ >> (8 * b_));               \
	} while (0)
	PUT32(GLB_MAGIC);
	PUT32(2);
	PUT32(total);
	PUT32(jn + jpad);
	PUT32(GLB_JSON);
	memcpy(p, js, jn);
	p += jn;
	memset(p, ' ', jpad);	/* the JSON chunk pads with spaces */
	p += jpad;
	PUT32(g->len + bpad);
	PUT32(GLB_BIN);
#undef PUT32
	memcpy(p, g->bin, g->len);
	memset(p + g->len, 0, bpad);
	free(js);
	*glb = out;
	*len = total;
	*json_bytes = jn + jpad;
	return 0;
}

int
om_gltf_encode(const struct om_warp *warp,
	       const struct om_gltf_params *params, void **glb, size_t *len,
	       struct om_gltf_info *info, const struct om_log *log)
{
	const struct om_scan *scan = om_warp_scan(warp);
	struct om_mesh *mesh = NULL;
	struct verts v = { 0 };
	struct glb g = { 0 };
	struct om_gltf_info inf = { 0 };
	float *field = NULL, *n0 = NULL, *nk = NULL, *moved = NULL;
	float *pos = NULL, *nrm = NULL, *dpos = NULL, *dnrm = NULL;
	json_t *root = NULL, *attrs, *targets, *names, *prim, *meshj;
	size_t nv, n;
	int ret;

	if (om_warp_params(warp)->domain != OM_DOMAIN_CARTESIAN) {
		om_log_error(log, "gltf: morph targets need the cartesian "
			     "domain (they blend linearly; the %s-domain warp "
			     "is not linear in the weights)",
			     om_domain_name(om_warp_params(warp)->domain));
		return -EINVAL;
	}
	if (params->png && params->png_len == 0) {
		om_log_error(log, "gltf: empty PNG texture");
		return -EINVAL;
	}
	ret = om_basis_mesh_create(warp, params->step, &mesh, log);
	if (ret < 0)
		return ret;
	nv = mesh->vertex_count;
	ret = -ENOMEM;
	field = malloc((nv ? nv : 1) * 3 * OM_EXPR_COUNT * sizeof(*field));
	n0 = malloc((nv ? nv : 1) * 3 * sizeof(*n0));
	nk = malloc((nv ? nv : 1) * 3 * sizeof(*nk));
	moved = malloc((nv ? nv : 1) * 3 * sizeof(*moved));
	if (!field || !n0 || !nk || !moved)
		goto err;
	/* with a texture, its dark rows below the scan's are the cavity's */
	if (seam_split(mesh, scan->cols, params->png ? (float)scan->rows /
			       (scan->rows + OM_GLTF_CAVITY_ROWS) : 1.0f, &v) < 0 ||
	    (params->png && cavity_add(warp, params->step, &v) < 0))
		goto err;
	n = v.n;
	pos = malloc(n * 3 * sizeof(*pos));
	nrm = malloc(n * 3 * sizeof(*nrm));
	dpos = malloc(n * 3 * sizeof(*dpos));
	dnrm = malloc(n * 3 * sizeof(*dnrm));
	g.views = json_array();
	g.accessors = json_array();
	root = json_object();
	if (!pos || !nrm || !dpos || !dnrm || !g.views || !g.accessors || !root)
		goto err;
	ret = om_basis_fields(warp, mesh, field, log);
	if (ret < 0)
		goto err;
	ret = -ENOMEM;

	om_basis_normals(mesh, mesh->position, n0);
	gather(&v, mesh->position, MM, v.cav_pos, pos);
	gather(&v, n0, 1.0, v.cav_nrm, nrm);
	attrs = json_pack("{s:i, s:i, s:i}", "POSITION",
			  dense_add(&g, pos, n, 3, true), "NORMAL",
			  dense_add(&g, nrm, n, 3, false), "TEXCOORD_0",
			  dense_add(&g, v.uv, n, 2, false));
	prim = json_pack("{s:o, s:i, s:i, s:i}", "attributes", attrs,
			 "indices", indices_add(&g, v.index, v.tri_n * 3, n),
			 "material", 0, "mode", 4);
	targets = json_array();
	names = json_array();
	for (int k = 0; k < OM_EXPR_COUNT; k++) {
		const float *f = field + (size_t)k * nv * 3;
		size_t stored;
		int ap, an;

		/* NORMAL delta: the normal of the expression's surface
		 * minus the neutral one */
		for (size_t i = 0; i < nv * 3; i++)
			moved[i] = mesh->position[i] + f[i];
		om_basis_normals(mesh, moved, nk);
		for (size_t i = 0; i < nv * 3; i++)
			nk[i] -= n0[i];
		gather(&v, f, MM, NULL, dpos);
		gather(&v, nk, 1.0, NULL, dnrm);
		ap = target_add(&g, dpos, n, true, &inf.moving[k]);
		an = target_add(&g, dnrm, n, false, &stored);
		append(&g, targets,
		       json_pack("{s:i, s:i}", "POSITION", ap, "NORMAL", an));
		append(&g, names, json_string(om_expr_name(k)));
	}
	set(&g, prim, "targets", targets);
	meshj = json_pack("{s:s, s:[o], s:[f, f, f, f, f, f], s:{s:o}}",
			  "name", "avatar", "primitives", prim, "weights", 0.0,
			  0.0, 0.0, 0.0, 0.0, 0.0, "extras", "targetNames",
			  names);
	set(&g, root, "asset", asset_json(&g, params));
	set(&g, root, "scene", json_integer(0));
	set(&g, root, "scenes", json_pack("[{s:[i]}]", "nodes", 0));
	set(&g, root, "nodes",
	    json_pack("[{s:s, s:i}]", "name", "avatar", "mesh", 0));
	set(&g, root, "meshes", json_pack("[o]", meshj));
	material_json(&g, root, params);
	if (teeth_json(&g, root, warp, mesh, field, &inf) < 0)
		goto err;
	g.len = (g.len + 3) & ~(size_t)3;	/* the buffer fills its chunk */
	set(&g, root, "buffers",
	    json_pack("[{s:I}]", "byteLength", (json_int_t)g.len));
	set(&g, root, "bufferViews", json_incref(g.views));
	set(&g, root, "accessors", json_incref(g.accessors));
	if (g.bad)
		goto err;
	ret = container(root, &g, glb, len, &inf.json_bytes);
	if (ret < 0)
		goto err;
	inf.vertex_count = n;
	inf.triangle_count = v.tri_n;
	inf.bin_bytes = g.len;
	inf.glb_bytes = *len;
	if (info)
		*info = inf;
err:
	if (ret == -ENOMEM)
		om_log_error(log, "gltf: out of memory");
	json_decref(root);
	json_decref(g.views);
	json_decref(g.accessors);
	free(g.bin);
	free(field);
	free(n0);
	free(nk);
	free(moved);
	free(pos);
	free(nrm);
	free(dpos);
	free(dnrm);
	verts_fini(&v);
	om_mesh_destroy(mesh);
	return ret;
}

int
om_gltf_write_file(const char *path, const struct om_warp *warp,
		   const struct om_gltf_params *params,
		   struct om_gltf_info *info, const struct om_log *log)
{
	void *buf;
	size_t len;
	int ret = om_gltf_encode(warp, params, &buf, &len, info, log);

	if (ret < 0)
		return ret;
	ret = om_file_write(path, buf, len, log);
	free(buf);
	return ret;
}

void
om_gltf_texture(const struct om_scan *scan, const struct om_warp *warp,
		uint8_t *rgb8)
{
	size_t n = (size_t)scan->cols * scan->rows * 3;
	double box[4];
	/* the inside of a mouth, the frame output's */
	static const float dark[3] = OM_TEETH_CAVITY_RGB;
	const uint8_t cavity[3] = { om_srgb8(dark[0]), om_srgb8(dark[1]),
				    om_srgb8(dark[2]) };

	for (size_t i = 0; i < n; i++)
		rgb8[i] = om_srgb8(scan->rgb[i]);
	for (int c = 0; c < scan->cols; c++) {
		uint8_t *px = rgb8 + n + (size_t)c * 3;
		size_t row = (size_t)scan->cols * 3;
		float lip[3];

		for (int k = 0; k < OM_GLTF_CAVITY_ROWS; k++)
			memcpy(px + k * row, cavity, 3);
		if (!warp || !om_warp_slit_box(warp, box) ||
		    !om_warp_lip_rgb(warp, c, lip))
			continue;
		/* the lip rows: on the slit (shaded), then 4 mm above it */
		for (int d = 0; d < 3; d++) {
			px[2 * row + d] = om_srgb8(lip[d] *
						   (float)(1.0 - OM_WARP_LIP_SHADE));
			px[3 * row + d] = om_srgb8(lip[d]);
		}
	}
}
