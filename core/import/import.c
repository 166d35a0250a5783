/*
 * Mesh import (core/import.h): picks the parser for a buffer (parse.h). The
 * mesh the parsers fill is builder.c's; the casting into a scan is cast.c.
 */
#include "config.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "core/import.h"
#include "parse.h"

static enum om_import_format
sniff(const unsigned char *buf, size_t len)
{
	static const char vtk[] = "# vtk DataFile";
	static const char ply[] = "ply";

	if (len >= 4 && !memcmp(buf, "glTF", 4))
		return OM_IMPORT_GLB;
	if (len >= sizeof(vtk) - 1 && !memcmp(buf, vtk, sizeof(vtk) - 1))
		return OM_IMPORT_VTK;
	if (len >= 4 && !memcmp(buf, ply, 3) &&
	    (buf[3] == '\n' || buf[3] == '\r'))
		return OM_IMPORT_PLY;
	return OM_IMPORT_OBJ;
}

static om__import_parse_fn *const parsers[] = {
	[OM_IMPORT_GLB] = om__import_parse_glb,
	[OM_IMPORT_OBJ] = om__import_parse_obj,
	[OM_IMPORT_VTK] = om__import_parse_vtk,
	[OM_IMPORT_PLY] = om__import_parse_ply,
};

int
om_import_parse(const void *buf, size_t len, const char *source,
		enum om_import_format format, struct om_import_mesh **out,
		const struct om_log *log)
{
	struct om_import_mesh *mesh = NULL;
	int ret;

	if (!buf && len)
		return -EINVAL;
	if (format == OM_IMPORT_AUTO)
		format = sniff(buf, len);
	if ((size_t)format >= sizeof(parsers) / sizeof(parsers[0]) ||
	    !parsers[format])
		return -EINVAL;
	ret = parsers[format](buf, len, source, &mesh, log);
	if (ret < 0)
		return ret;
	if (mesh->triangle_count == 0) {
		om_log_error(log, "%s: no triangles", source);
		om_import_mesh_destroy(mesh);
		return -EINVAL;
	}
	*out = mesh;
	return 0;
}
