/* libFuzzer target: om_import_parse (glb, OBJ, VTK by content) on any
 * bytes, and a small cast of whatever mesh it accepts. */
#include "config.h"

#include <stdint.h>

#include "core/import.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct om_import_mesh *mesh;
	struct om_import_params p;
	struct om_import_geometry geo;
	struct om_scan *scan;

	if (om_import_parse(data, size, "fuzz", OM_IMPORT_AUTO, &mesh, NULL))
		return 0;
	om_import_params_init(&p);
	p.cols = 32;
	p.rows = 16;
	if (om_import_cast(mesh, &p, &scan, &geo, NULL) == 0)
		om_scan_destroy(scan);
	om_import_mesh_destroy(mesh);
	return 0;
}
