/*
 * What every `omote` subcommand shares: the log sink for core diagnostics,
 * and parsers for the flag values several commands take.
 */
#ifndef OM_CLI_H
#define OM_CLI_H

#include <stdbool.h>

#include "core/log.h"
#include "core/model.h"

/* Prints core diagnostics to stderr as "omote CMD: level: message". */
extern const struct om_log cli_log;

/* Sets the command name used in messages. */
void cli_set_command(const char *name);

/* Prints "omote CMD: message" to stderr. */
void cli_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/*
 * Parses "anger=0.5,happiness=1" into six weights (missing ones 0).
 * Unknown names, repeats, non-numbers and out-of-range values: -EINVAL with
 * a message naming the item.
 */
int cli_parse_weights(const char *text, double w[OM_EXPR_COUNT]);

/* Parses a double / int flag value; -EINVAL with a message naming the flag. */
int cli_parse_double(const char *flag, const char *text, double *out);
int cli_parse_int(const char *flag, const char *text, long min, long max,
		  long *out);

/* Where bad input lines come from, for cli_bad_line. */
struct cli_lines {
	const char *name;	/* "stdin" or the file's path */
	bool strict;		/* --strict: a bad line ends the reading */
};

/*
 * jsonl_read's `bad` callback of record, replay and stream (`lines` a
 * struct cli_lines): says "NAME:LINE: why" and that the line is skipped;
 * returns 0, or with strict, -EINVAL (the end of the reading).
 */
int cli_bad_line(void *lines, unsigned line, const char *why);

/* True when stderr is a terminal (progress lines are shown only then). */
bool cli_stderr_is_tty(void);

/*
 * Path of an installed or in-tree data file (e.g. "demo/scan.exr",
 * OM_MODEL_DEFAULT_FILE): the source tree's core/data when running from a
 * build directory, else the installed data directory. Static buffer.
 */
const char *cli_data_path(const char *name);

#endif
