/*
 * Landmark files (core/landmarks.h): TSV rows "index name x y z" (3-D, mm)
 * or "index name col row" (image pixels), the header row deciding which.
 * Every refusal names source, line and field, because these files are
 * typed or edited by people.
 */
#include "config.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/file.h"
#include "core/landmarks.h"
#include "core/scan.h"
#include "base/tsv.h"

static const char *const cols_3d[] = { "index", "name", "x", "y", "z" };
static const char *const cols_image[] = { "index", "name", "col", "row" };

static bool
required(enum om_landmarks_need need, int id)
{
	switch (need) {
	case OM_NEED_ALL:
		return id < OM_LANDMARK_COUNT;
	case OM_NEED_ENROLLED:
		return om_landmark_is_enrolled(id);
	default:
		return false;
	}
}

/* Names the required points that are absent, e.g. "55 N, 56 M_r". */
static int
check_required(const struct tsv *t, enum om_landmarks_need need,
	       const bool present[OM_POINT_MAX])
{
	char list[640];
	size_t used = 0;
	int missing = 0, listed = 0;

	list[0] = '\0';
	for (int id = 0; id < OM_POINT_MAX; id++) {
		const struct om_landmark_info *info = om_landmark_info(id);

		if (!required(need, id) || present[id])
			continue;
		missing++;
		if (listed < 12 && used < sizeof(list)) {
			used += (size_t)snprintf(list + used,
						 sizeof(list) - used,
						 "%s%d %s", listed ? ", " : "",
						 info->index, info->name);
			listed++;
		}
	}
	if (!missing)
		return 0;
	if (missing > listed)
		om_tsv_error(t, "points", "%d required points missing: %s and "
			     "%d more", missing, list, missing - listed);
	else
		om_tsv_error(t, "points", "%d required point%s missing: %s",
			     missing, missing == 1 ? "" : "s", list);
	return -EINVAL;
}

/*
 * Bounds on a coordinate, before anything else reads it: 3-D points within
 * OM_SCAN_MAX_MM of the origin, image points on the largest grid a scan can
 * have (om_landmarks_check_grid() then checks the scan's own).
 */
static int
check_bounds(const struct tsv *t, enum om_landmarks_kind kind,
	     const char *col, double v, int k)
{
	double lo = 0, hi;

	if (kind == OM_LANDMARKS_3D) {
		lo = -OM_SCAN_MAX_MM;
		hi = OM_SCAN_MAX_MM;
	} else {
		hi = k == 0 ? OM_SCAN_MAX_COLS : OM_SCAN_MAX_ROWS;
	}
	if (v >= lo && v <= hi)
		return 0;
	om_tsv_error(t, col, "%.3g is outside %g .. %g (%s)", v, lo, hi,
		     kind == OM_LANDMARKS_3D ? "mm from the origin: a head" :
		     "pixels of the largest scan grid");
	return -EINVAL;
}

/*
 * The subject's left is the larger column (core/scan.h): in an image file a
 * point named ..._l left of its partner ..._r means the two sides were
 * swapped (a mirrored pick, or columns counted from the other end). 3-D
 * files are in any head pose (analysis measures them in the head frame), so
 * their x says nothing about sides.
 */
static int
check_sides(const struct tsv *t, const struct om_landmarks *lm)
{
	for (int id = 0; lm->kind == OM_LANDMARKS_IMAGE &&
	     id < OM_POINT_MAX; id++) {
		const struct om_landmark_info *info = om_landmark_info(id);
		size_t n = strlen(info->name);
		char partner[64];
		int r;

		if (!lm->present[id] || n < 3 || n >= sizeof(partner) ||
		    strcmp(info->name + n - 2, "_l"))
			continue;
		memcpy(partner, info->name, n + 1);
		partner[n - 1] = 'r';
		r = om_landmark_find(partner);
		if (r < 0 || !lm->present[r] || lm->p[id][0] > lm->p[r][0])
			continue;
		om_tsv_error(t, "points", "%s (col %.6g) is not to the left "
			     "of %s (%.6g): the subject's left is the larger "
			     "column; are left and right swapped?",
			     info->name, lm->p[id][0], partner, lm->p[r][0]);
		return -EINVAL;
	}
	return 0;
}

int
om_landmarks_check_grid(const struct om_landmarks *lm, int cols, int rows,
			const char *source, const struct om_log *log)
{
	if (lm->kind != OM_LANDMARKS_IMAGE)
		return 0;
	for (int id = 0; id < OM_POINT_MAX; id++) {
		const double *p = lm->p[id];

		if (!lm->present[id] ||
		    (p[0] >= 0 && p[0] <= cols - 1 && p[1] >= 0 &&
		     p[1] <= rows - 1))
			continue;
		om_log_error(log, "%s: point %d %s: (col %.6g, row %.6g) is "
			     "outside the scan's %d x %d pixels",
			     source ? source : "<landmarks>",
			     om_landmark_info(id)->index,
			     om_landmark_info(id)->name, p[0], p[1], cols,
			     rows);
		return -EINVAL;
	}
	return 0;
}

int
om_landmarks_parse(const char *text, size_t len, const char *source,
		   enum om_landmarks_need need, struct om_landmarks *out,
		   const struct om_log *log)
{
	struct om_landmarks lm = { 0 };
	int first_line[OM_POINT_MAX] = { 0 };
	const char *const *cols;
	struct tsv *t;
	int ncols, ret;

	t = malloc(sizeof(*t));
	if (!t)
		return -ENOMEM;
	om_tsv_init(t, text, len, source, log);
	ret = om_tsv_next(t);
	if (ret <= 0) {
		if (ret == 0)
			om_tsv_error(t, "header", "missing (expected a row "
				     "'index name x y z' or "
				     "'index name col row')");
		ret = -EINVAL;
		goto out;
	}
	if (om_tsv_row_is(t, cols_3d, 5)) {
		lm.kind = OM_LANDMARKS_3D;
		cols = cols_3d;
		ncols = 5;
	} else if (om_tsv_row_is(t, cols_image, 4)) {
		lm.kind = OM_LANDMARKS_IMAGE;
		cols = cols_image;
		ncols = 4;
	} else {
		om_tsv_error(t, "header", "'%s%s%s...' is neither 'index name "
			     "x y z' nor 'index name col row'", t->field[0],
			     t->nfields > 1 ? "\t" : "",
			     t->nfields > 1 ? t->field[1] : "");
		ret = -EINVAL;
		goto out;
	}
	while ((ret = om_tsv_next(t)) > 0) {
		const struct om_landmark_info *info;
		double v[3] = { 0, 0, 0 };
		long index;
		int id;

		ret = om_tsv_int(t, 0, "index", 1, OM_POINT_MAX, &index);
		if (ret < 0)
			goto out;
		if (t->nfields < 2) {
			om_tsv_error(t, "name", "missing");
			ret = -EINVAL;
			goto out;
		}
		id = om_landmark_find(t->field[1]);
		if (id < 0) {
			om_tsv_error(t, "name", "unknown point '%s'",
				     t->field[1]);
			ret = -EINVAL;
			goto out;
		}
		info = om_landmark_info(id);
		if (info->index != index) {
			om_tsv_error(t, "index", "%ld does not match name '%s' "
				     "(point %d)", index, info->name,
				     info->index);
			ret = -EINVAL;
			goto out;
		}
		if (lm.present[id]) {
			om_tsv_error(t, "name", "%s: duplicate (first on line "
				     "%d)", info->name, first_line[id]);
			ret = -EINVAL;
			goto out;
		}
		for (int k = 2; k < ncols; k++) {
			ret = om_tsv_number(t, k, cols[k], &v[k - 2]);
			if (ret == 0)
				ret = check_bounds(t, lm.kind, cols[k],
						   v[k - 2], k - 2);
			if (ret < 0)
				goto out;
		}
		lm.present[id] = true;
		first_line[id] = t->line;
		memcpy(lm.p[id], v, sizeof(v));
	}
	if (ret < 0)
		goto out;
	ret = check_required(t, need, lm.present);
	if (ret == 0)
		ret = check_sides(t, &lm);
	if (ret < 0)
		goto out;
	*out = lm;
out:
	free(t);
	return ret;
}

int
om_landmarks_read_file(const char *path, enum om_landmarks_need need,
		       struct om_landmarks *out, const struct om_log *log)
{
	char *text = NULL;
	size_t len = 0;
	int ret;

	ret = om_file_read(path, SIZE_MAX, &text, &len, log);
	if (ret < 0)
		return ret;
	ret = om_landmarks_parse(text, len, path, need, out, log);
	free(text);
	return ret;
}

static void
put_landmarks(FILE *f, const void *data)
{
	const struct om_landmarks *lm = data;
	bool is3d = lm->kind == OM_LANDMARKS_3D;

	fputs(is3d ? "index\tname\tx\ty\tz\n" : "index\tname\tcol\trow\n", f);
	for (int id = 0; id < OM_POINT_MAX; id++) {
		const struct om_landmark_info *info = om_landmark_info(id);

		if (!lm->present[id])
			continue;
		fprintf(f, "%d\t%s", info->index, info->name);
		for (int k = 0; k < (is3d ? 3 : 2); k++) {
			fputc('\t', f);
			om_tsv_put_number(f, lm->p[id][k]);
		}
		fputc('\n', f);
	}
}

int
om_landmarks_format(const struct om_landmarks *lm, const char *comment,
		    char **text, size_t *len)
{
	return om_tsv_format(comment, put_landmarks, lm, text, len);
}

int
om_landmarks_write_file(const char *path, const struct om_landmarks *lm,
			const char *comment, const struct om_log *log)
{
	return om_tsv_write_file(path, comment, put_landmarks, lm, log);
}
