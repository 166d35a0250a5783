/*
 * The 59 facial feature points (spec/landmarks.tsv; thesis figure 11) and the
 * landmark files that carry them. Indices in files are 1-based as in the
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

#include "core/log.h"

#define OM_LANDMARK_COUNT 59

enum om_landmark_id {
	OM_LM_MOUTH_CORNER_R = 42,	/* 43 */
	OM_LM_MOUTH_CORNER_L = 43,	/* 44 */
	OM_LM_SLIT_UPPER_20 = 44,	/* 45; lower partner 46 */
	OM_LM_SLIT_LOWER_20 = 45,
	OM_LM_SLIT_UPPER_40 = 46,
	OM_LM_SLIT_LOWER_40 = 47,
	OM_LM_SLIT_UPPER_60 = 48,
	OM_LM_SLIT_LOWER_60 = 49,
	OM_LM_SLIT_UPPER_80 = 50,
	OM_LM_SLIT_LOWER_80 = 51,
	OM_LM_N = 54,			/* 55 */
	OM_LM_M_R = 55,
	OM_LM_M_L = 56,
	OM_LM_E_R = 57,
	OM_LM_E_L = 58,
};

enum om_landmark_enroll {
	OM_ENROLL_STD,		/* placed from the standard neutral parameters */
	OM_ENROLL_YES,		/* picked on the neutral scan */
	OM_ENROLL_DERIVED,	/* one row below its upper-lip partner */
};

struct om_landmark_info {
	int index;		/* 1-based, as in files */
	const char *name;
	const char *group;	/* "brow", ..., "mouth-slit", "ref" */
	enum om_landmark_enroll enroll;
	const char *note;
};

/* Info for 0-based id 0 .. 58, or NULL. Static storage. */
const struct om_landmark_info *om_landmark_info(int id);

/* 0-based id of a point name, or -ENOENT. */
int om_landmark_find(const char *name);

/* The 11 points picked on a subject (5 reference + 43, 44, 45, 47, 49, 51). */
bool om_landmark_is_enrolled(int id);

enum om_landmarks_kind {
	OM_LANDMARKS_3D,	/* x y z, mm */
	OM_LANDMARKS_IMAGE,	/* col row, pixels */
};

/* Which points a parse insists on. */
enum om_landmarks_need {
	OM_NEED_NONE,		/* any subset */
	OM_NEED_ENROLLED,	/* at least the 11 enrolled points */
	OM_NEED_ALL,		/* all 59 */
};

struct om_landmarks {
	enum om_landmarks_kind kind;
	bool present[OM_LANDMARK_COUNT];
	double p[OM_LANDMARK_COUNT][3];	/* image: [0] col, [1] row, [2] 0 */
};

/*
 * Parses a landmark file from memory (need not be NUL-terminated). The kind
 * is taken from the header row. `source` names the input in messages (a path
 * or "<enroll>"). Unknown names, an index that does not match its name,
 * duplicates, missing required points, non-numbers and non-finite values are
 * refused with -EINVAL and a message "source:line: field: what". *out is
 * written only on success.
 */
int om_landmarks_parse(const char *text, size_t len, const char *source,
		       enum om_landmarks_need need, struct om_landmarks *out,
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
