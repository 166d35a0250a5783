/*
 * The server's configuration file: "key = value" lines whose keys are the
 * long flag names, turned into "--key=value" arguments placed before the
 * command line's, so that flags given on the command line override the file.
 * (Not "config.h": that name is meson's generated header.)
 */
#ifndef SRV_CONFFILE_H
#define SRV_CONFFILE_H

#include <getopt.h>
#include <stddef.h>

/*
 * Expands "--config FILE" or "--config=FILE" (at most once, before any
 * "--") in argv[0..argc): the result is argv[0], then one argument per key
 * of FILE in file order, then the other arguments of argv without the
 * --config pair. Keys must name an entry of `opts` (a getopt_long table,
 * ending with a zeroed entry) other than config, help and version. A key
 * whose option takes no argument takes "true" (the flag is passed) or
 * "false" (it is not). Blank lines and lines whose first non-blank is '#'
 * are skipped; a '#' after a value is part of the value.
 *
 * On success stores a new NULL-terminated vector in *out_argv (every string
 * malloc'd; free it with srv_conffile_free) and its length in *out_argc.
 * Without --config the vector is a copy of argv. Returns 0, -EINVAL for a
 * bad line or a bad --config (the message names the file and line),
 * -errno if FILE cannot be read, or -ENOMEM. On failure writes a
 * one-line message (no newline) into err[0..errlen).
 */
int srv_conffile_expand(int argc, char *const *argv,
			const struct option *opts, int *out_argc,
			char ***out_argv, char *err, size_t errlen);

/* Frees a vector from srv_conffile_expand; NULL is a no-op. */
void srv_conffile_free(char **argv);

#endif
