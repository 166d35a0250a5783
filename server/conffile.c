/*
 * Configuration file to arguments (see conffile.h). The file only produces
 * arguments: main.c's getopt_long loop stays the one place where a value is
 * checked, so a bad value in the file gets the same message as on argv.
 */
#include "config.h"

#include <errno.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "conffile.h"

struct vec {
	char **v;
	int n, cap;
};

static int
vec_push(struct vec *a, char *s)
{
	if (!s)
		return -ENOMEM;
	if (a->n + 2 > a->cap) {
		int cap = a->cap ? 2 * a->cap : 16;
		char **v = realloc(a->v, (size_t)cap * sizeof(*v));

		if (!v) {
			free(s);
			return -ENOMEM;
		}
		a->v = v;
		a->cap = cap;
	}
	a->v[a->n++] = s;
	a->v[a->n] = NULL;
	return 0;
}

static void
say(char *err, size_t errlen, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

static void
say(char *err, size_t errlen, const char *fmt, ...)
{
	va_list ap;

	if (!errlen)
		return;
	va_start(ap, fmt);
	vsnprintf(err, errlen, fmt, ap);
	va_end(ap);
}

static char *
trim(char *s)
{
	char *e;

	while (*s == ' ' || *s == '\t')
		s++;
	e = s + strlen(s);
	while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r' ||
			 e[-1] == '\n'))
		*--e = '\0';
	return s;
}

/* The entry of `opts` named `key`; the file may not set these three. */
static const struct option *
find_option(const struct option *opts, const char *key)
{
	if (!strcmp(key, "config") || !strcmp(key, "help") ||
	    !strcmp(key, "version"))
		return NULL;
	for (; opts->name; opts++)
		if (!strcmp(opts->name, key))
			return opts;
	return NULL;
}

static char *
flag(const char *key, const char *value)
{
	char *s;

	if (asprintf(&s, value ? "--%s=%s" : "--%s", key, value) < 0)
		return NULL;
	return s;
}

/* Turns one line into at most one argument; -EINVAL with a message. */
static int
parse_line(const char *file, unsigned lineno, char *line,
	   const struct option *opts, struct vec *out, char *err,
	   size_t errlen)
{
	const struct option *o;
	char *eq, *key, *value;

	line = trim(line);
	if (!line[0] || line[0] == '#')
		return 0;
	eq = strchr(line, '=');
	if (!eq) {
		say(err, errlen, "%s:%u: expected 'key = value', got '%.60s'",
		    file, lineno, line);
		return -EINVAL;
	}
	*eq = '\0';
	key = trim(line);
	value = trim(eq + 1);
	if (!key[0]) {
		say(err, errlen, "%s:%u: a key is missing before '='", file,
		    lineno);
		return -EINVAL;
	}
	o = find_option(opts, key);
	if (!o) {
		say(err, errlen, "%s:%u: unknown key '%.60s'", file, lineno,
		    key);
		return -EINVAL;
	}
	if (o->has_arg == no_argument) {
		if (!strcmp(value, "false"))
			return 0;
		if (strcmp(value, "true")) {
			say(err, errlen, "%s:%u: '%s' takes true or false, "
			    "not '%.60s'", file, lineno, key, value);
			return -EINVAL;
		}
		return vec_push(out, flag(key, NULL));
	}
	if (!value[0] && o->has_arg == required_argument) {
		say(err, errlen, "%s:%u: '%s' needs a value", file, lineno,
		    key);
		return -EINVAL;
	}
	return vec_push(out, flag(key, value[0] ? value : NULL));
}

static int
read_file(const char *file, const struct option *opts, struct vec *out,
	  char *err, size_t errlen)
{
	FILE *f = fopen(file, "r");
	char *line = NULL;
	size_t cap = 0;
	ssize_t n;
	unsigned lineno = 0;
	int rc = 0;

	if (!f) {
		rc = -errno;
		say(err, errlen, "--config %s: %s", file, strerror(errno));
		return rc;
	}
	while ((n = getline(&line, &cap, f)) >= 0) {
		lineno++;
		if (strlen(line) != (size_t)n) {
			say(err, errlen, "%s:%u: a NUL byte; not a text file",
			    file, lineno);
			rc = -EINVAL;
			break;
		}
		rc = parse_line(file, lineno, line, opts, out, err, errlen);
		if (rc < 0)
			break;
	}
	if (rc == 0 && ferror(f)) {
		rc = errno ? -errno : -EIO;
		say(err, errlen, "--config %s: %s", file, strerror(-rc));
	}
	free(line);
	fclose(f);
	return rc;
}

/* Finds the --config argument; *at = its index, or -1. */
static int
find_config(int argc, char *const *argv, int *at, const char **file,
	    char *err, size_t errlen)
{
	*at = -1;
	for (int i = 1; i < argc && strcmp(argv[i], "--"); i++) {
		const char *f;

		if (!strcmp(argv[i], "--config")) {
			if (i + 1 >= argc) {
				say(err, errlen, "--config needs a file");
				return -EINVAL;
			}
			f = argv[i + 1];
		} else if (!strncmp(argv[i], "--config=", 9)) {
			f = argv[i] + 9;
		} else {
			continue;
		}
		if (*at >= 0) {
			say(err, errlen, "--config given twice");
			return -EINVAL;
		}
		if (!f[0]) {
			say(err, errlen, "--config needs a file");
			return -EINVAL;
		}
		*at = i;
		*file = f;
		if (!strcmp(argv[i], "--config"))
			i++;
	}
	return 0;
}

int
srv_conffile_expand(int argc, char *const *argv, const struct option *opts,
		    int *out_argc, char ***out_argv, char *err, size_t errlen)
{
	struct vec out = { 0 };
	const char *file = NULL;
	int at, rc;

	rc = find_config(argc, argv, &at, &file, err, errlen);
	if (rc < 0)
		return rc;
	rc = vec_push(&out, strdup(argc > 0 ? argv[0] : "omote-server"));
	if (rc == 0 && at >= 0)
		rc = read_file(file, opts, &out, err, errlen);
	for (int i = 1; rc == 0 && i < argc; i++) {
		if (i == at) {
			if (!strcmp(argv[i], "--config"))
				i++;
			continue;
		}
		rc = vec_push(&out, strdup(argv[i]));
	}
	if (rc < 0) {
		if (rc == -ENOMEM)
			say(err, errlen, "out of memory");
		srv_conffile_free(out.v);
		return rc;
	}
	*out_argc = out.n;
	*out_argv = out.v;
	return 0;
}

void
srv_conffile_free(char **argv)
{
	if (!argv)
		return;
	for (char **p = argv; *p; p++)
		free(*p);
	free(argv);
}
