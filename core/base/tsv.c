/*
 * Tab-separated rows for landmark and model files (core/tsv.h): one row at
 * a time into a fixed buffer, so a parser can use strtod on each field and
 * name the line of every problem.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "core/file.h"
#include "tsv.h"

void
om_tsv_init(struct tsv *t, const char *text, size_t len, const char *source,
	    const struct om_log *log)
{
	t->log = log;
	t->text = text;
	t->len = len;
	/* a UTF-8 byte order mark (editors on Windows write one) */
	t->pos = len >= 3 && !memcmp(text, "\xef\xbb\xbf", 3) ? 3 : 0;
	t->source = source ? source : "<text>";
	t->line = 0;
	t->nfields = 0;
}

int
om_tsv_next(struct tsv *t)
{
	while (t->pos < t->len) {
		const char *start = t->text + t->pos;
		const char *nl = memchr(start, '\n', t->len - t->pos);
		size_t n = nl ? (size_t)(nl - start) : t->len - t->pos;
		char *p;

		t->pos += n + (nl ? 1 : 0);
		t->line++;
		if (n > 0 && start[n - 1] == '\r')
			n--;
		if (memchr(start, '\0', n)) {
			om_tsv_error(t, "line", "contains a NUL byte; not a "
				     "text file");
			return -EINVAL;
		}
		if (n >= sizeof(t->buf)) {
			om_tsv_error(t, "line", "longer than %d bytes",
				     TSV_MAX_LINE - 1);
			return -EINVAL;
		}
		/* the input need not end in NUL: look at the copy only */
		memcpy(t->buf, start, n);
		t->buf[n] = '\0';
		if (n == 0 || t->buf[0] == '#' ||
		    strspn(t->buf, " \t") == n)
			continue;
		t->nfields = 0;
		for (p = t->buf;;) {
			char *tab = strchr(p, '\t');

			if (t->nfields == TSV_MAX_FIELDS) {
				om_tsv_error(t, "line", "more than %d fields",
					     TSV_MAX_FIELDS);
				return -EINVAL;
			}
			t->field[t->nfields++] = p;
			if (!tab)
				break;
			*tab = '\0';
			p = tab + 1;
		}
		return 1;
	}
	return 0;
}

void
om_tsv_error(const struct tsv *t, const char *field, const char *fmt, ...)
{
	char what[768];
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(what, sizeof(what), fmt, ap);
	va_end(ap);
	/* an empty input still has a line 1 to point at */
	om_log_error(t->log, "%s:%d: %s: %s", t->source,
		     t->line > 0 ? t->line : 1, field, what);
}

int
om_tsv_number(const struct tsv *t, int k, const char *name, double *out)
{
	const char *s;
	char *end;
	double v;

	if (k >= t->nfields) {
		om_tsv_error(t, name, "missing");
		return -EINVAL;
	}
	s = t->field[k];
	errno = 0;
	v = strtod(s, &end);
	if (end == s || *end) {
		om_tsv_error(t, name, "'%.40s%s' is not a number", s,
			     strlen(s) > 40 ? "..." : "");
		return -EINVAL;
	}
	if (!isfinite(v)) {
		om_tsv_error(t, name, "'%.40s%s' is not finite", s,
			     strlen(s) > 40 ? "..." : "");
		return -EINVAL;
	}
	*out = v;
	return 0;
}

int
om_tsv_int(const struct tsv *t, int k, const char *name, long min, long max,
	   long *out)
{
	const char *s;
	char *end;
	long v;

	if (k >= t->nfields) {
		om_tsv_error(t, name, "missing");
		return -EINVAL;
	}
	s = t->field[k];
	errno = 0;
	v = strtol(s, &end, 10);
	if (end == s || *end || errno) {
		om_tsv_error(t, name, "'%.40s%s' is not a whole number", s,
			     strlen(s) > 40 ? "..." : "");
		return -EINVAL;
	}
	if (v < min || v > max) {
		om_tsv_error(t, name, "%ld is outside %ld .. %ld", v, min, max);
		return -EINVAL;
	}
	*out = v;
	return 0;
}

bool
om_tsv_row_is(const struct tsv *t, const char *const names[], int n)
{
	if (t->nfields < n)
		return false;
	for (int k = 0; k < n; k++)
		if (strcmp(t->field[k], names[k]))
			return false;
	return true;
}

void
om_tsv_put_comment(FILE *f, const char *comment)
{
	while (comment && *comment) {
		size_t n = strcspn(comment, "\n");

		fprintf(f, "# %.*s\n", (int)n, comment);
		comment += n;
		if (*comment == '\n')
			comment++;
	}
}

void
om_tsv_put_number(FILE *f, double v)
{
	char buf[40];

	/* 15 digits are always exact for the short decimals people type;
	 * 17 are always enough for any double */
	for (int digits = 15; digits <= 17; digits++) {
		snprintf(buf, sizeof(buf), "%.*g", digits, v);
		if (strtod(buf, NULL) == v)
			break;
	}
	fputs(buf, f);
}

int
om_tsv_format(const char *comment, om_tsv_put_fn put, const void *data,
	      char **text, size_t *len)
{
	char *buf = NULL;
	size_t n = 0;
	FILE *f = open_memstream(&buf, &n);
	bool failed;

	if (!f)
		return -ENOMEM;
	om_tsv_put_comment(f, comment);
	put(f, data);
	failed = ferror(f) != 0;
	if (fclose(f) != 0 || failed) {
		free(buf);
		return -ENOMEM;
	}
	*text = buf;
	*len = n;
	return 0;
}

int
om_tsv_write_file(const char *path, const char *comment, om_tsv_put_fn put,
		  const void *data, const struct om_log *log)
{
	char *text = NULL;
	size_t len = 0;
	int ret = om_tsv_format(comment, put, data, &text, &len);

	if (ret == 0)
		ret = om_file_write(path, text, len, log);
	free(text);
	return ret;
}
