/*
 * omote replay: publishes a file written by `omote record` (JSON lines with
 * "t") at the original pace: each line at its "t" after the connection is
 * up. A line without "t" follows the one before it at once.
 */
#include "config.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "jsonl.h"
#include "netutil.h"
#include "opts.h"
#include "publish.h"

static void
usage(FILE *out)
{
	fprintf(out,
"usage: omote replay FILE --url URL --avatar ID (--token T | --token-file F)\n"
"                    [--strict] [--no-reconnect] [--log-sends]\n"
"\n"
"Publishes the emotion states of FILE (JSON lines, as 'omote record' writes\n"
"them) to avatar ID, each at its \"t\" seconds after the start. Bad lines\n"
"are reported with their number and skipped (fatal with --strict).\n"
"  --log-sends   print \"sent seq N line L at SECONDS\" per state\n");
}

struct loader {
	struct pub *pub;
	struct cli_lines lines;
	double last_t;
};

static int
good_line(void *user, struct jsonl_emotion *e, unsigned line)
{
	struct loader *l = user;

	if (!e->has_t) {	/* follows the line before at once */
		e->has_t = true;
		e->t = l->last_t;
	}
	l->last_t = e->t;
	return pub_push(l->pub, e, line) < 0 ? -ENOMEM : 0;
}

int
cmd_replay(int argc, char **argv)
{
	struct pub_opts po = { .default_transition_ms = -1, .reconnect = true };
	struct net_conn_args a = { 0 };
	const char *path;
	char tok[NET_TOKEN_MAX + 1];
	bool strict = false;
	struct loader l = { 0 };
	struct pub *pub = NULL;
	FILE *f;
	int status;
	const struct opt opts[] = {
		NET_CONN_OPTS(&a),
		PUB_OPTS(&po),
		OPT_YES("strict", &strict),
	};

	if (OPTS_PARSE(argc, argv, opts, usage, &status))
		return status;
	if (optind != argc - 1 || !a.url || !a.avatar) {
		usage(stderr);
		return 2;
	}
	path = argv[optind];
	if (pub_opts_connect(&po, &a, tok, sizeof(tok)) < 0)
		return 2;
	if (!(f = fopen(path, "r"))) {
		cli_error("%s: %s", path, strerror(errno));
		return 1;
	}
	if (pub_create(&po, &pub) < 0) {
		fclose(f);
		return 2;
	}
	l = (struct loader){ pub, { path, strict }, 0 };
	if (jsonl_read(f, good_line, &l, cli_bad_line, &l.lines)) {
		fclose(f);
		pub_destroy(pub);
		return 1;
	}
	fclose(f);
	pub_finish(pub, false);
	status = pub_run(pub);
	pub_destroy(pub);
	return status;
}
