/*
 * The tab-separated text shared by landmark and model files (internal to
 * core): rows split into fields, '#' comment and blank lines skipped, line
 * numbers kept for "source:line: field: what" messages, and numbers written
 * with the fewest digits that read back exactly.
 */
#ifndef OM_CORE_TSV_H
#define OM_CORE_TSV_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

#include "core/log.h"

#define TSV_MAX_FIELDS 128
#define TSV_MAX_LINE 16384

struct tsv {
	const char *text;	/* borrowed, need not be NUL-terminated */
	size_t len, pos;
	const char *source;
	const struct om_log *log;	/* where messages go; may be NULL */
	int line;		/* 1-based number of the current row */
	int nfields;
	char *field[TSV_MAX_FIELDS];	/* into buf, NUL-terminated */
	char buf[TSV_MAX_LINE];
};

/* A UTF-8 byte order mark at the start of `text` is skipped. */
void om_tsv_init(struct tsv *t, const char *text, size_t len,
		 const char *source, const struct om_log *log);

/*
 * Moves to the next row that is neither blank nor a '#' comment and splits
 * it at tabs (a trailing CR is dropped). Returns 1 for a row, 0 at the end,
 * -EINVAL (with a message) for a NUL byte, an overlong line or too many
 * fields.
 */
int om_tsv_next(struct tsv *t);

/* Logs "source:line: field: <fmt>" at error level. */
void om_tsv_error(const struct tsv *t, const char *field, const char *fmt,
		  ...) __attribute__((format(printf, 3, 4)));

/*
 * Field k of the current row as a finite number; `name` names the column
 * in messages. A missing field, a non-number or a non-finite value:
 * -EINVAL with a message. *out is written only on success.
 */
int om_tsv_number(const struct tsv *t, int k, const char *name,
		  double *out);

/* The same for a whole number within [min, max]. */
int om_tsv_int(const struct tsv *t, int k, const char *name, long min,
	       long max, long *out);

/* True when the current row's first n fields are exactly names[0 .. n-1]. */
bool om_tsv_row_is(const struct tsv *t, const char *const names[], int n);

/* Writes each line of `comment` (may be NULL) as "# line\n". */
void om_tsv_put_comment(FILE *f, const char *comment);

/* Writes v with the fewest significant digits (15 .. 17) that strtod
 * reads back as exactly v. */
void om_tsv_put_number(FILE *f, double v);

/* What a TSV writer puts after the comment: its header row and rows. */
typedef void (*om_tsv_put_fn)(FILE *f, const void *data);

/*
 * The text of a TSV file: `comment` (may be NULL, may be several lines) as
 * '#' lines, then what put(f, data) writes; *text malloc'd and
 * NUL-terminated. Returns 0 or -ENOMEM.
 */
int om_tsv_format(const char *comment, om_tsv_put_fn put, const void *data,
		  char **text, size_t *len);

/* The same text written to path as om_file_write does. */
int om_tsv_write_file(const char *path, const char *comment, om_tsv_put_fn put,
		      const void *data, const struct om_log *log);

#endif
