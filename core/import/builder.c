/*
 * The mesh under construction (builder.h) that the parsers fill, and
 * the mesh's destructor: the one owner of struct om_import_mesh's memory.
 */
#include "config.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "core/import.h"
#include "core/mem.h"
#include "builder.h"

int
om__import_builder_init(struct import_builder *b, int with_uv)
{
	memset(b, 0, sizeof(*b));
	b->with_uv = with_uv;
	b->mesh = calloc(1, sizeof(*b->mesh));
	return b->mesh ? 0 : -ENOMEM;
}

struct om_import_mesh *
om__import_builder_take(struct import_builder *b)
{
	struct om_import_mesh *m = b->mesh;

	b->mesh = NULL;
	return m;
}

void
om__import_builder_fini(struct import_builder *b)
{
	om_import_mesh_destroy(b->mesh);
	b->mesh = NULL;
}

int
om__import_builder_vertex(struct import_builder *b, double x, double y,
			  double z)
{
	struct om_import_mesh *m = b->mesh;
	double *p;

	if (m->vertex_count >= OM_IMPORT_MAX_VERTICES)
		return -EINVAL;
	if (om_grow(&m->position, &b->vertex_cap, m->vertex_count + 1,
		    3 * sizeof(double), 256) < 0)
		return -ENOMEM;
	p = m->position + 3 * m->vertex_count++;
	p[0] = x;
	p[1] = y;
	p[2] = z;
	return 0;
}

int
om__import_builder_uv(struct import_builder *b, double u, double v)
{
	struct om_import_mesh *m = b->mesh;

	if (m->uv_count >= OM_IMPORT_MAX_VERTICES)
		return -EINVAL;
	if (om_grow(&m->uv, &b->uv_cap, m->uv_count + 1, 2 * sizeof(double),
		    256) < 0)
		return -ENOMEM;
	m->uv[2 * m->uv_count] = u;
	m->uv[2 * m->uv_count + 1] = v;
	m->uv_count++;
	return 0;
}

int
om__import_builder_triangle(struct import_builder *b, const uint32_t v[3],
			    const uint32_t uv[3])
{
	struct om_import_mesh *m = b->mesh;

	if (m->triangle_count >= OM_IMPORT_MAX_TRIANGLES)
		return -EINVAL;
	if (om_grow(&m->index, &b->triangle_cap, m->triangle_count + 1,
		    3 * sizeof(uint32_t), 256) < 0)
		return -ENOMEM;
	if (b->with_uv) {
		if (om_grow(&m->uv_index, &b->uv_index_cap,
			    m->triangle_count + 1, 3 * sizeof(uint32_t), 256) < 0)
			return -ENOMEM;
		for (int k = 0; k < 3; k++)
			m->uv_index[3 * m->triangle_count + k] =
				uv ? uv[k] : OM_IMPORT_NO_UV;
	}
	memcpy(m->index + 3 * m->triangle_count, v, 3 * sizeof(uint32_t));
	m->triangle_count++;
	return 0;
}

void
om_import_mesh_destroy(struct om_import_mesh *mesh)
{
	if (!mesh)
		return;
	OM_FREE_ALL(mesh->position, mesh->uv, mesh->index, mesh->uv_index,
		    mesh->color, mesh);
}

int
om__import_text_copy(const char *buf, size_t len, const char *source,
		     const char *what, char **out, const struct om_log *log)
{
	char *text;

	if (memchr(buf, '\0', len)) {
		om_log_error(log, "%s: NUL byte: not %s", source, what);
		return -EINVAL;
	}
	text = malloc(len + 1);
	if (!text)
		return -ENOMEM;
	memcpy(text, buf, len);
	text[len] = '\0';
	*out = text;
	return 0;
}
