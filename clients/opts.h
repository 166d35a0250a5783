/*
 * The subcommands' option tables: each command lists its flags once, with
 * where each value goes and how it is checked, and opts_parse runs getopt
 * over that list. Every refusal names the flag; --help and -h print the
 * command's usage.
 */
#ifndef OM_OPTS_H
#define OM_OPTS_H

#include <getopt.h>	/* optind, after opts_parse */
#include <math.h>	/* INFINITY, for open ranges */
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

/* What a flag does with its value. */
enum opt_kind {
	OPT_STRING,	/* *(const char **)dest = the value */
	OPT_MAYBE,	/* the same with an optional value (NULL when none) */
	OPT_SET,	/* no value: *(bool *)dest = true */
	OPT_CLEAR,	/* no value: *(bool *)dest = false */
	OPT_DOUBLE,	/* a finite number into *(double *)dest, see range */
	OPT_DEGREES,	/* a finite number of degrees, as radians */
	OPT_LONG,	/* a whole number in [lo, hi] into *(long *)dest */
	OPT_INT,	/* the same into an int */
	OPT_UINT,	/* the same into an unsigned */
	OPT_CALL,	/* parse(value, dest) < 0: refused, see range */
};

/* OPT_DOUBLE's bounds that are open (the bound itself refused). */
enum { OPT_OPEN_LO = 1, OPT_OPEN_HI = 2 };

struct opt {
	const char *name;	/* without "--" */
	enum opt_kind kind;
	void *dest;
	/* OPT_LONG/INT/UINT: the range; OPT_DOUBLE: checked only when
	 * `range` is set, which is the refusal's text after "--NAME: "
	 * (OPT_CALL's after "--NAME: 'VALUE' ") */
	double lo, hi;
	unsigned open;		/* OPT_OPEN_* of OPT_DOUBLE's range */
	const char *range;
	int (*parse)(const char *value, void *dest);
	bool *seen;		/* set true when the flag is given, or NULL */
	char letter;		/* a short form too (-o), or 0 */
};

#define OPT_STR(n, d) { .name = (n), .kind = OPT_STRING, .dest = (d) }
#define OPT_YES(n, d) { .name = (n), .kind = OPT_SET, .dest = (d) }
#define OPT_NO(n, d) { .name = (n), .kind = OPT_CLEAR, .dest = (d) }
#define OPT_NUM(n, d) { .name = (n), .kind = OPT_DOUBLE, .dest = (d) }
#define OPT_NUM_IN(n, d, l, h, o, why) { .name = (n), .kind = OPT_DOUBLE, \
	.dest = (d), .lo = (l), .hi = (h), .open = (o), .range = (why) }
/* a number above 0 */
#define OPT_POSITIVE(n, d, why) \
	OPT_NUM_IN(n, d, 0, INFINITY, OPT_OPEN_LO, why)
#define OPT_WHOLE(n, k, d, l, h) { .name = (n), .kind = (k), .dest = (d), \
	.lo = (l), .hi = (h) }
#define OPT_FN(n, fn, d, why) { .name = (n), .kind = OPT_CALL, \
	.dest = (d), .parse = (fn), .range = (why) }
#define OPT_DOMAIN(d) \
	OPT_FN("domain", opts_domain, d, "is not image or cartesian")
#define OPT_MODE(d) \
	OPT_FN("mode", opts_mode, d, "is not frame, mesh, basis or coeffs")
/* --axis X,Z and --yaw DEG of om_import_params *p */
#define OPT_AXIS(p) { .name = "axis", .kind = OPT_CALL, .dest = (p)->axis, \
	.parse = opts_axis, .range = "is not X,Z", .seen = &(p)->axis_given }
#define OPT_YAW(p) { .name = "yaw", .kind = OPT_DEGREES, .dest = &(p)->yaw, \
	.seen = &(p)->yaw_given }
/* --scan S.exr --landmarks L.tsv --model M.tsv: an avatar's files */
#define OPT_AVATAR_FILES(scan, lm, model) OPT_STR("scan", scan), \
	OPT_STR("landmarks", lm), OPT_STR("model", model)
/* --output FILE, also -o FILE */
#define OPT_OUTPUT(d) { .name = "output", .kind = OPT_STRING, .dest = (d), \
	.letter = 'o' }

/*
 * Parses argv (from argv[1]; optind is left after the flags, as getopt
 * leaves it) against the n flags of table plus --help/-h. Returns false
 * when the command goes on, true when it ends with *status: 0 after
 * --help (usage on stdout), 2 after a refusal (the reason on stderr, and
 * usage too for an unknown flag or a missing value).
 */
bool opts_parse(int argc, char **argv, const struct opt *table, size_t n,
		void (*usage)(FILE *out), int *status);

#define OPTS_PARSE(argc, argv, table, usage, status) \
	opts_parse((argc), (argv), (table), sizeof(table) / sizeof((table)[0]), \
		   (usage), (status))

/* OPT_CALL parsers of values several commands take: 0 or -EINVAL. */
int opts_axis(const char *value, void *axis);	/* "X,Z" into double[2] */
int opts_domain(const char *value, void *domain);	/* enum om_domain */
int opts_mode(const char *value, void *mode);	/* Omote__V1__Mode */

#endif
