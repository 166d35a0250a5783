/*
 * Writes the synthetic head of tests/unit/head_fixture.h as the files
 * `omote export` reads: DIR/scan.exr, DIR/landmarks.tsv (the 11 enrolled
 * points) and DIR/model.tsv, so the glTF checks run without the demo data.
 *   gltf_fixture DIR [COLS ROWS]
 */
#include "config.h"

#include <stdio.h>
#include <stdlib.h>

#include "core/exr.h"
#include "core/landmarks.h"
#include "core/model.h"
#include "unit/head_fixture.h"

static void
print_log(void *user, enum om_log_level level, const char *msg)
{
	fprintf(stderr, "gltf_fixture: %s\n", msg);
}

int
main(int argc, char **argv)
{
	const struct om_log log = { print_log, NULL };
	int cols = argc > 3 ? atoi(argv[2]) : 256;
	int rows = argc > 3 ? atoi(argv[3]) : 225;
	struct om_scan *scan;
	struct om_landmarks lm;
	struct om_model model;
	char path[4096];
	int ret;

	if (argc != 2 && argc != 4) {
		fprintf(stderr, "usage: gltf_fixture DIR [COLS ROWS]\n");
		return 2;
	}
	scan = head_scan(cols, rows);
	if (!scan)
		return 1;
	head_landmarks(scan, &lm, false);
	head_model(scan, &model);
	snprintf(path, sizeof(path), "%s/scan.exr", argv[1]);
	ret = om_exr_write_file(path, scan, "synthetic head (omote tests)", &log);
	snprintf(path, sizeof(path), "%s/landmarks.tsv", argv[1]);
	if (ret == 0)
		ret = om_landmarks_write_file(path, &lm,
					      "synthetic head (omote tests)", &log);
	snprintf(path, sizeof(path), "%s/model.tsv", argv[1]);
	if (ret == 0)
		ret = om_model_write_file(path, &model,
					  "synthetic model of tests/unit/head_fixture.h\n"
					  "a few points per expression, in mm", &log);
	om_scan_destroy(scan);
	return ret < 0;
}
