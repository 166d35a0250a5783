/* The subcommands' option tables (clients/opts.h). */
#include "config.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "core/warp.h"
#include "envelope.h"
#include "opts.h"

/* getopt's answers for the table's flags: their index above every
 * character, so a short form never collides with one */
#define FIRST_KEY 256
#define MAX_FLAGS 64

static int
take(const struct opt *o, const char *value)
{
	char flag[64];
	double d;
	long l;

	snprintf(flag, sizeof(flag), "--%s", o->name);
	switch (o->kind) {
	case OPT_STRING:
	case OPT_MAYBE:
		*(const char **)o->dest = value;
		return 0;
	case OPT_SET:
	case OPT_CLEAR:
		*(bool *)o->dest = o->kind == OPT_SET;
		return 0;
	case OPT_DOUBLE:
	case OPT_DEGREES:
		if (cli_parse_double(flag, value, &d) < 0)
			return -EINVAL;
		if (o->range && ((o->open & OPT_OPEN_LO ? d <= o->lo : d < o->lo) ||
				 (o->open & OPT_OPEN_HI ? d >= o->hi : d > o->hi))) {
			cli_error("%s: %s", flag, o->range);
			return -EINVAL;
		}
		*(double *)o->dest = o->kind == OPT_DEGREES ? d * M_PI / 180 : d;
		return 0;
	case OPT_LONG:
	case OPT_INT:
	case OPT_UINT:
		if (cli_parse_int(flag, value, (long)o->lo, (long)o->hi, &l) < 0)
			return -EINVAL;
		if (o->kind == OPT_LONG)
			*(long *)o->dest = l;
		else if (o->kind == OPT_INT)
			*(int *)o->dest = (int)l;
		else
			*(unsigned *)o->dest = (unsigned)l;
		return 0;
	case OPT_CALL:
		if (o->parse(value, o->dest) < 0) {
			cli_error("%s: '%s' %s", flag, value, o->range);
			return -EINVAL;
		}
		return 0;
	}
	return -EINVAL;
}

static const struct opt *
by_letter(const struct opt *table, size_t n, int c)
{
	for (size_t i = 0; i < n; i++)
		if (table[i].letter && table[i].letter == c)
			return &table[i];
	return NULL;
}

bool
opts_parse(int argc, char **argv, const struct opt *table, size_t n,
	   void (*usage)(FILE *out), int *status)
{
	struct option lo[MAX_FLAGS + 2];
	char shorts[2 * MAX_FLAGS + 2] = "h";
	size_t ns = 1;
	int c;

	if (n > MAX_FLAGS)
		n = MAX_FLAGS;	/* a command's table, never input */
	for (size_t i = 0; i < n; i++) {
		const struct opt *o = &table[i];
		bool none = o->kind == OPT_SET || o->kind == OPT_CLEAR;

		lo[i] = (struct option){ o->name, none ? no_argument :
			o->kind == OPT_MAYBE ? optional_argument :
			required_argument, NULL, FIRST_KEY + (int)i };
		if (o->letter) {
			shorts[ns++] = o->letter;
			if (!none)
				shorts[ns++] = ':';
		}
	}
	shorts[ns] = '\0';
	lo[n] = (struct option){ "help", no_argument, NULL, 'h' };
	lo[n + 1] = (struct option){ 0 };
	optind = 1;
	while ((c = getopt_long(argc, argv, shorts, lo, NULL)) != -1) {
		const struct opt *o = c >= FIRST_KEY ? &table[c - FIRST_KEY] :
			by_letter(table, n, c);

		if (c == 'h') {
			usage(stdout);
			*status = 0;
			return true;
		}
		if (!o)
			usage(stderr);
		if (!o || take(o, optarg) < 0) {
			*status = 2;
			return true;
		}
		if (o->seen)
			*o->seen = true;
	}
	return false;
}

int
opts_axis(const char *value, void *out)
{
	double *axis = out;
	char *end;

	axis[0] = strtod(value, &end);
	if (end == value || *end != ',')
		return -EINVAL;
	value = end + 1;
	axis[1] = strtod(value, &end);
	return end != value && !*end && isfinite(axis[0]) &&
	       isfinite(axis[1]) ? 0 : -EINVAL;
}

int
opts_domain(const char *value, void *domain)
{
	return om_domain_parse(value, domain);
}

int
opts_mode(const char *value, void *mode)
{
	return om_mode_parse(value, mode);
}
