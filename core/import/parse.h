/*
 * The per-format entry points that import.c dispatches to (om_import_parse):
 * each parses a whole buffer into a new mesh in *out, or logs what is wrong
 * where and returns -EINVAL (or -ENOMEM). Private to core/import/.
 */
#ifndef OM_IMPORT_PARSE_H
#define OM_IMPORT_PARSE_H

#include <stddef.h>

#include "core/import.h"
#include "core/log.h"

typedef int om__import_parse_fn(const void *buf, size_t len,
				const char *source,
				struct om_import_mesh **out,
				const struct om_log *log);

om__import_parse_fn om__import_parse_glb, om__import_parse_obj,
	om__import_parse_ply, om__import_parse_vtk;

#endif
