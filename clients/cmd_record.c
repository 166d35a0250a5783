/*
 * omote record: reads emotion states as JSON lines on stdin and writes them
 * with the time of arrival as "t" (seconds since the command started), so
 * that `omote replay` can publish them again at the original pace.
 */
#include "config.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "jsonl.h"
#include "opts.h"
#include "wsclient.h"

static void
usage(FILE *out)
{
	fprintf(out,
"usage: omote record [-o FILE] [--strict]\n"
"\n"
"Reads emotion states as JSON lines on stdin, e.g.\n"
"  {\"happiness\":0.8,\"transition_ms\":300}\n"
"and writes each, validated, with \"t\": the seconds since the start, to\n"
"FILE (default stdout), one line as soon as it arrives. A \"t\" in the input\n"
"is replaced. Bad lines are reported with their number and skipped (fatal\n"
"with --strict). Replay the file with 'omote replay FILE'.\n");
}

struct recorder {
	FILE *f;
	const char *name;
	uint64_t start;
};

static int
good_line(void *user, struct jsonl_emotion *e, unsigned line)
{
	struct recorder *r = user;
	char out[512];
	int n;

	e->has_t = true;	/* stamped on arrival: getline returns at once */
	e->t = (double)(wsc_now_us() - r->start) / 1e6;
	n = jsonl_format(e, out, sizeof(out));
	if (n < 0 || fwrite(out, 1, (size_t)n, r->f) != (size_t)n ||
	    fflush(r->f)) {
		cli_error("%s: write failed", r->name);
		return -EIO;
	}
	return 0;
}

int
cmd_record(int argc, char **argv)
{
	const char *path = NULL;
	bool strict = false;
	struct recorder r = { .start = wsc_now_us() };
	struct cli_lines lines = { "stdin", false };
	FILE *f = stdout;
	int status = 0;
	const struct opt opts[] = {
		OPT_OUTPUT(&path),
		OPT_YES("strict", &strict),
	};

	if (OPTS_PARSE(argc, argv, opts, usage, &status))
		return status;
	if (optind < argc) {
		usage(stderr);
		return 2;
	}
	if (path && !(f = fopen(path, "w"))) {
		cli_error("%s: %s", path, strerror(errno));
		return 1;
	}
	r.f = f;
	r.name = path ? path : "stdout";
	lines.strict = strict;
	if (jsonl_read(stdin, good_line, &r, cli_bad_line, &lines))
		status = 1;
	if (path && fclose(f)) {
		cli_error("%s: write failed", path);
		status = 1;
	}
	return status;
}
