/*
 * The expression model (thesis 4.1): standard neutral parameters of the 59
 * points and the standard parameter change of each of the six expressions,
 * all in head-frame parameters (a, b, c), with their spread.
 *
 * File (TSV): '#' comment lines, a header row, then 59 rows in index order:
 *   index name a b c  anger_da anger_db anger_dc  disgust_da ... surprise_dc
 * and optionally rows of the extra standard points (core/layout.h) after
 * them, in index order from point 60 on: a model of n points has the
 * thesis's 59 and the first n - 59 extras (a 59-row file is the thesis's
 * model).
 * optionally followed by the standard deviations across subjects, a block
 * that starts with sd_a and must then be complete:
 *   sd_a sd_b sd_c  anger_sd_da anger_sd_db anger_sd_dc ... surprise_sd_dc
 * Other trailing columns are ignored.
 */
#ifndef OM_MODEL_H
#define OM_MODEL_H

#include <stdbool.h>
#include <stddef.h>

#include "core/expr.h"
#include "core/landmarks.h"
#include "core/log.h"

/*
 * What a head can be, in head-frame units (core/frame.h; the standard
 * model's neutral parameters lie within +-2.4, its changes within +-0.6):
 * a neutral parameter or its sd beyond OM_MODEL_MAX_NEUTRAL, or a change or
 * its sd beyond OM_MODEL_MAX_CHANGE, is refused.
 */
#define OM_MODEL_MAX_NEUTRAL 10.0
#define OM_MODEL_MAX_CHANGE 2.0

struct om_model {
	int points;		/* OM_LANDMARK_COUNT .. OM_POINT_MAX: the rows
				   below that hold points; 0 stands for
				   OM_LANDMARK_COUNT (a zeroed model filled
				   by hand is the thesis's) */
	double neutral[OM_POINT_MAX][3];		/* (a, b, c) */
	double change[OM_EXPR_COUNT][OM_POINT_MAX][3];	/* (da, db, dc) */
	bool has_sd;
	double sd_neutral[OM_POINT_MAX][3];		/* across subjects */
	double sd_change[OM_EXPR_COUNT][OM_POINT_MAX][3]; /* across subjects */
};

/* The model's point count (its `points`, 0 read as OM_LANDMARK_COUNT). */
static inline int
om_model_points(const struct om_model *model)
{
	return model->points > 0 ? model->points : OM_LANDMARK_COUNT;
}

/*
 * Parses a model file from memory (points = its rows). Wrong header, rows
 * out of order, names that do not match the index, fewer than 59 rows,
 * non-numbers, values beyond OM_MODEL_MAX_NEUTRAL / OM_MODEL_MAX_CHANGE:
 * -EINVAL with
 * "source:line: field: what". *out is written only on success.
 */
int om_model_parse(const char *text, size_t len, const char *source,
		   struct om_model *out, const struct om_log *log);

int om_model_read_file(const char *path, struct om_model *out,
		       const struct om_log *log);

/*
 * The data directory's file of the model the product uses when none is
 * given (the server, omote synth, enrol and export, the demo's tests and
 * benchmarks): the 100-point dense-model.tsv, the thesis's 59 and 41 extra
 * standard points (issue 20: held-out mean shape error 0.230 against the
 * 59's 0.318, tests/fidelity/README.md; its cost in
 * deploy/docs/BENCHMARKS.md, "Point count"). The thesis's own 59-point
 * model is default-model.tsv beside it (`--model`).
 */
#define OM_MODEL_DEFAULT_FILE "dense-model.tsv"

/*
 * Formats a model file; `comment` (may be NULL, may be several lines)
 * becomes '#' lines. *text is malloc'd and NUL-terminated.
 */
int om_model_format(const struct om_model *model, const char *comment,
		    char **text, size_t *len);

int om_model_write_file(const char *path, const struct om_model *model,
			const char *comment, const struct om_log *log);

#endif
