/* Shared helpers of the omote subcommands (clients/cli.h). */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"

static const char *command = "omote";

static void
log_to_stderr(void *user, enum om_log_level level, const char *msg)
{
	static const char *const names[] = { "error", "warning", "info",
					     "debug" };

	if (level == OM_LOG_DEBUG)
		return;
	fprintf(stderr, "omote %s: %s: %s\n", command, names[level], msg);
}

const struct om_log cli_log = { log_to_stderr, NULL };

void
cli_set_command(const char *name)
{
	command = name;
}

void
cli_error(const char *fmt, ...)
{
	va_list ap;

	fprintf(stderr, "omote %s: ", command);
	va_start(ap, fmt);
	vfprintf(stderr, fmt, ap);
	va_end(ap);
	fputc('\n', stderr);
}

int
cli_bad_line(void *lines, unsigned line, const char *why)
{
	const struct cli_lines *l = lines;

	cli_error("%s:%u: %s%s", l->name, line, why, l->strict ? "" :
		  " (line skipped)");
	return l->strict ? -EINVAL : 0;
}

int
cli_parse_double(const char *flag, const char *text, double *out)
{
	char *end;
	double v;

	errno = 0;
	v = strtod(text, &end);
	if (end == text || *end || errno || !isfinite(v)) {
		cli_error("%s: '%s' is not a finite number", flag, text);
		return -EINVAL;
	}
	*out = v;
	return 0;
}

int
cli_parse_int(const char *flag, const char *text, long min, long max,
	      long *out)
{
	char *end;
	long v;

	errno = 0;
	v = strtol(text, &end, 10);
	if (end == text || *end || errno || v < min || v > max) {
		cli_error("%s: '%s' is not a whole number in [%ld, %ld]", flag,
			  text, min, max);
		return -EINVAL;
	}
	*out = v;
	return 0;
}

int
cli_parse_weights(const char *text, double w[OM_EXPR_COUNT])
{
	double out[OM_EXPR_COUNT] = { 0 };
	bool seen[OM_EXPR_COUNT] = { false };
	char *copy = strdup(text), *save = NULL, *item;
	int ret = 0;

	if (!copy)
		return -ENOMEM;
	for (item = strtok_r(copy, ",", &save); item;
	     item = strtok_r(NULL, ",", &save)) {
		char *eq = strchr(item, '=');
		int k;

		if (!eq) {
			cli_error("--weights: '%s' is not NAME=VALUE", item);
			ret = -EINVAL;
			break;
		}
		*eq = '\0';
		k = om_expr_find(item);
		if (k < 0) {
			cli_error("--weights: unknown expression '%s' (anger, "
				  "disgust, fear, happiness, sadness, surprise)",
				  item);
			ret = -EINVAL;
			break;
		}
		if (seen[k]) {
			cli_error("--weights: '%s' given twice", item);
			ret = -EINVAL;
			break;
		}
		seen[k] = true;
		ret = cli_parse_double("--weights", eq + 1, &out[k]);
		if (ret < 0)
			break;
	}
	free(copy);
	if (ret == 0)
		ret = om_weights_check(out, &cli_log);
	if (ret == 0)
		memcpy(w, out, sizeof(out));
	return ret;
}

bool
cli_stderr_is_tty(void)
{
	return isatty(STDERR_FILENO);
}

const char *
cli_data_path(const char *name)
{
	static char path[4096];

	/* Prefer the source tree while it exists, so a build directory works
	 * without installing; an installed binary finds its data dir. */
	snprintf(path, sizeof(path), "%s/%s", OMOTE_SRC_DATADIR, name);
	if (access(path, R_OK) == 0)
		return path;
	snprintf(path, sizeof(path), "%s/%s", OMOTE_DATADIR, name);
	return path;
}
