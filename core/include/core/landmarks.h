/*
 * The 59 facial feature points (spec/landmarks.tsv; thesis figure 11), the
 * extra standard points after them (core/layout.h), and the landmark files
 * that carry them. Indices in files are 1-based as in the
 * thesis; arrays in memory are 0-based: point k of the file is p[k - 1], and
 * the OM_LM_* constants are 0-based.
 *
 * File format (TSV, '#' comment lines, then a header row):
 *   3-D files:    index name x y z     (mm)
 *   image files:  index name col row   (pixels, may be fractional)
 * Columns may follow the required ones and are ignored.
 */
#ifndef OM_LANDMARKS_H
#define OM_LANDMARKS_H

#include <stdbool.h>
#include <stddef.h>

#include "core/layout.h"
#include "core/log.h"

enum om_landmarks_kind {
	OM_LANDMARKS_3D,	/* x y z, mm */
	OM_LANDMARKS_IMAGE,	/* col row, pixels */
};

/* Which points a parse insists on. */
enum om_landmarks_need {
	OM_NEED_NONE,		/* any subset */
	OM_NEED_ENROLLED,	/* at least the 11 enrolled points */
	OM_NEED_ALL,		/* all 59 of the thesis (extras optional) */
};

struct om_landmarks {
	enum om_landmarks_kind kind;
	bool present[OM_POINT_MAX];
	double p[OM_POINT_MAX][3];	/* image: [0] col, [1] row, [2] 0 */
};

/*
 * Parses a landmark file from memory (need not be NUL-terminated). The kind
 * is taken from the header row. `source` names the input in messages (a path
 * or "<enroll>"). Unknown names, an index that does not match its name,
 * duplicates, missing required points, non-numbers and non-finite values,
 * 3-D coordinates beyond OM_SCAN_MAX_MM, image coordinates outside the
 * largest grid (OM_SCAN_MAX_COLS x _ROWS), and a point ..._l that is not
 * left of (larger x or column than) its partner ..._r are refused with
 * -EINVAL and a message "source:line: field: what". A UTF-8 byte order mark
 * at the start is skipped. *out is written only on success.
 */
int om_landmarks_parse(const char *text, size_t len, const char *source,
		       enum om_landmarks_need need, struct om_landmarks *out,
		       const struct om_log *log);

/*
 * Checks that every image point of `lm` lies on a cols x rows scan (0 ..
 * cols - 1, 0 .. rows - 1); 3-D landmarks pass. Returns 0 or -EINVAL with
 * "source: point N name: ... outside the scan's C x R pixels".
 */
int om_landmarks_check_grid(const struct om_landmarks *lm, int cols,
			    int rows, const char *source,
			    const struct om_log *log);

/* Reads and parses a file. Returns as om_landmarks_parse, or -errno. */
int om_landmarks_read_file(const char *path, enum om_landmarks_need need,
			   struct om_landmarks *out, const struct om_log *log);

/*
 * Formats the present points as a landmark file of the struct's kind, with
 * `comment` (may be NULL; may hold several lines) as '#' lines first.
 * *text is NUL-terminated, malloc'd, owned by the caller.
 * Returns 0 or -ENOMEM.
 */
int om_landmarks_format(const struct om_landmarks *lm, const char *comment,
			char **text, size_t *len);

int om_landmarks_write_file(const char *path, const struct om_landmarks *lm,
			    const char *comment, const struct om_log *log);

#endif
