/*
 * Expression model files (core/model.h): 59 TSV rows in index order, then
 * optionally rows of the extra standard points (core/layout.h), in order.
 *
 * Columns, in this order:
 *   index name a b c                     standard neutral parameters
 *   E_da E_db E_dc for E = anger disgust fear happiness sadness surprise
 *                                        standard parameter change
 * optionally followed by the standard-deviation block, across subjects:
 *   sd_a sd_b sd_c                       of the trial-averaged neutral
 *   E_sd_da E_sd_db E_sd_dc for each E   of the per-subject change
 * The block is recognised by its first column, sd_a, and must then be
 * complete; any other trailing columns are ignored, so tools may add their
 * own. Numbers are written with the fewest digits that read back exactly.
 */
#include "config.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/file.h"
#include "core/model.h"
#include "base/tsv.h"

#define NCOLS_REQUIRED (5 + 3 * OM_EXPR_COUNT)
#define NCOLS_SD (3 + 3 * OM_EXPR_COUNT)
#define NCOLS (NCOLS_REQUIRED + NCOLS_SD)

/* All column names, required then sd, e.g. "anger_db", "anger_sd_db". */
static void
column_names(char names[NCOLS][24])
{
	static const char *const abc = "abc";
	int k = 0;

	snprintf(names[k++], 24, "index");
	snprintf(names[k++], 24, "name");
	for (int j = 0; j < 3; j++)
		snprintf(names[k++], 24, "%c", abc[j]);
	for (int e = 0; e < OM_EXPR_COUNT; e++)
		for (int j = 0; j < 3; j++)
			snprintf(names[k++], 24, "%s_d%c", om_expr_name(e),
				 abc[j]);
	for (int j = 0; j < 3; j++)
		snprintf(names[k++], 24, "sd_%c", abc[j]);
	for (int e = 0; e < OM_EXPR_COUNT; e++)
		for (int j = 0; j < 3; j++)
			snprintf(names[k++], 24, "%s_sd_d%c", om_expr_name(e),
				 abc[j]);
}

/* Where column k (>= 2) of a row lives in the model. */
static double *
slot(struct om_model *m, int id, int k)
{
	int j;

	if (k < 5)
		return &m->neutral[id][k - 2];
	if (k < NCOLS_REQUIRED) {
		j = k - 5;
		return &m->change[j / 3][id][j % 3];
	}
	if (k < NCOLS_REQUIRED + 3)
		return &m->sd_neutral[id][k - NCOLS_REQUIRED];
	j = k - NCOLS_REQUIRED - 3;
	return &m->sd_change[j / 3][id][j % 3];
}

/* Checks the header row; sets *has_sd. */
static int
check_header(const struct tsv *t, char names[NCOLS][24], bool *has_sd)
{
	int n = NCOLS_REQUIRED;

	*has_sd = t->nfields > NCOLS_REQUIRED &&
		  !strcmp(t->field[NCOLS_REQUIRED], names[NCOLS_REQUIRED]);
	if (*has_sd)
		n = NCOLS;
	for (int k = 0; k < n; k++) {
		if (k >= t->nfields) {
			om_tsv_error(t, "header", "column %d: missing, "
				     "expected '%s'", k + 1, names[k]);
			return -EINVAL;
		}
		if (strcmp(t->field[k], names[k])) {
			om_tsv_error(t, "header", "column %d: '%s', expected "
				     "'%s'", k + 1, t->field[k], names[k]);
			return -EINVAL;
		}
	}
	return 0;
}

/* A parameter within what a head can be (core/model.h). */
static int
check_bound(const struct tsv *t, const char *col, double v, double max)
{
	if (v >= -max && v <= max)
		return 0;
	om_tsv_error(t, col, "%.3g is outside -%g .. %g (head-frame units; "
		     "a face's points and their changes are far smaller)", v,
		     max, max);
	return -EINVAL;
}

static int
parse_row(const struct tsv *t, int id, char names[NCOLS][24], bool has_sd,
	  struct om_model *m)
{
	const struct om_landmark_info *info = om_landmark_info(id);
	long index;
	int ret;

	ret = om_tsv_int(t, 0, "index", 1, OM_POINT_MAX, &index);
	if (ret < 0)
		return ret;
	if (index != info->index) {
		om_tsv_error(t, "index", "%ld, expected %d (rows are in index "
			     "order, one per point)", index, info->index);
		return -EINVAL;
	}
	if (t->nfields < 2 || strcmp(t->field[1], info->name)) {
		om_tsv_error(t, "name", "'%s' is not point %d's name '%s'",
			     t->nfields < 2 ? "" : t->field[1], info->index,
			     info->name);
		return -EINVAL;
	}
	for (int k = 2; k < (has_sd ? NCOLS : NCOLS_REQUIRED); k++) {
		double *v = slot(m, id, k);

		ret = om_tsv_number(t, k, names[k], v);
		if (ret < 0)
			return ret;
		if (k >= NCOLS_REQUIRED && *v < 0) {
			om_tsv_error(t, names[k], "%g: a standard deviation "
				     "cannot be negative", *v);
			return -EINVAL;
		}
		ret = check_bound(t, names[k], *v, k < 5 || (k >= NCOLS_REQUIRED
				  && k < NCOLS_REQUIRED + 3) ?
				  OM_MODEL_MAX_NEUTRAL : OM_MODEL_MAX_CHANGE);
		if (ret < 0)
			return ret;
	}
	return 0;
}

int
om_model_parse(const char *text, size_t len, const char *source,
	       struct om_model *out, const struct om_log *log)
{
	char names[NCOLS][24];
	struct om_model *m;
	struct tsv *t;
	int id = 0, ret;

	m = calloc(1, sizeof(*m));
	t = malloc(sizeof(*t));
	if (!m || !t) {
		ret = -ENOMEM;
		goto out;
	}
	column_names(names);
	om_tsv_init(t, text, len, source, log);
	ret = om_tsv_next(t);
	if (ret <= 0) {
		if (ret == 0)
			om_tsv_error(t, "header", "missing (expected a row "
				     "'index name a b c anger_da ...')");
		ret = -EINVAL;
		goto out;
	}
	ret = check_header(t, names, &m->has_sd);
	if (ret < 0)
		goto out;
	while ((ret = om_tsv_next(t)) > 0) {
		if (id == OM_POINT_MAX) {
			om_tsv_error(t, "line", "a row after point %d, the "
				     "last there can be", OM_POINT_MAX);
			ret = -EINVAL;
			goto out;
		}
		ret = parse_row(t, id, names, m->has_sd, m);
		if (ret < 0)
			goto out;
		id++;
	}
	if (ret < 0)
		goto out;
	if (id < OM_LANDMARK_COUNT) {
		om_tsv_error(t, "rows", "%d of %d points; point %d (%s) and "
			     "later are missing", id, OM_LANDMARK_COUNT,
			     id + 1, om_landmark_info(id)->name);
		ret = -EINVAL;
		goto out;
	}
	m->points = id;
	*out = *m;
out:
	free(m);
	free(t);
	return ret;
}

int
om_model_read_file(const char *path, struct om_model *out,
		   const struct om_log *log)
{
	char *text = NULL;
	size_t len = 0;
	int ret;

	ret = om_file_read(path, SIZE_MAX, &text, &len, log);
	if (ret < 0)
		return ret;
	ret = om_model_parse(text, len, path, out, log);
	free(text);
	return ret;
}

static void
put_model(FILE *f, const void *data)
{
	const struct om_model *model = data;
	int ncols = model->has_sd ? NCOLS : NCOLS_REQUIRED;
	char names[NCOLS][24];

	column_names(names);
	for (int k = 0; k < ncols; k++)
		fprintf(f, "%s%c", names[k], k + 1 < ncols ? '\t' : '\n');
	for (int id = 0; id < om_model_points(model); id++) {
		const struct om_landmark_info *info = om_landmark_info(id);

		fprintf(f, "%d\t%s", info->index, info->name);
		for (int k = 2; k < ncols; k++) {
			fputc('\t', f);
			/* slot() only reads through the pointer here */
			om_tsv_put_number(f, *slot((struct om_model *)model,
						   id, k));
		}
		fputc('\n', f);
	}
}

int
om_model_format(const struct om_model *model, const char *comment,
		char **text, size_t *len)
{
	return om_tsv_format(comment, put_model, model, text, len);
}

int
om_model_write_file(const char *path, const struct om_model *model,
		    const char *comment, const struct om_log *log)
{
	return om_tsv_write_file(path, comment, put_model, model, log);
}
