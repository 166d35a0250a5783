/*
 * omote stream: publishes emotion weights to an avatar, either one state
 * from --weights or JSON lines from stdin (an agent front-end's pipe), with
 * reconnection when the connection drops.
 */
#include "config.h"

#include <errno.h>
#include <pthread.h>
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
"usage: omote stream --url URL --avatar ID (--token T | --token-file F)\n"
"                    [--weights NAME=W,...] [--transition MS] [--stdin]\n"
"                    [--strict] [--no-reconnect] [--log-sends]\n"
"\n"
"Publishes emotion weights to avatar ID on an omote server.\n"
"  --url URL          server, e.g. ws://127.0.0.1:8080\n"
"  --avatar ID        avatar id (1-64 of a-z 0-9 _ -)\n"
"  --token T          the avatar's publish token (or --token-file F)\n"
"  --weights LIST     one state, e.g. happiness=0.8,surprise=0.2 (others 0)\n"
"  --transition MS    ease over MS milliseconds (0..10000; for lines of\n"
"                     --stdin that do not set transition_ms)\n"
"  --stdin            read JSON lines, one state per line, e.g.\n"
"                     {\"happiness\":0.8,\"surprise\":0.2,\"transition_ms\":300,\"t\":1.5}\n"
"                     missing emotions are 0; \"t\" (s) schedules the line\n"
"                     after the start; bad lines are reported and skipped\n"
"  --strict           a bad line is fatal\n"
"  --no-reconnect     exit when the connection drops (default: retry with\n"
"                     backoff and resend the latest state)\n"
"  --log-sends        print \"sent seq N line L at SECONDS\" per state\n");
}

struct reader {
	struct pub *pub;
	struct cli_lines lines;
};

/* With --stdin the process exits while the reader may still block in
 * getline(); keeping the publisher reachable from here tells leak checkers
 * that it is live, not lost. */
static struct pub *live_pub;
static struct reader live_reader;

static int
good_line(void *user, struct jsonl_emotion *e, unsigned line)
{
	struct reader *r = user;

	return pub_push(r->pub, e, line) < 0 ? -ENOMEM : 0;
}

static void *
read_stdin(void *arg)
{
	struct reader *r = arg;

	pub_finish(r->pub, jsonl_read(stdin, good_line, r, cli_bad_line,
				      &r->lines) != 0);
	return NULL;
}

int
cmd_stream(int argc, char **argv)
{
	struct net_conn_args a = { 0 };
	const char *weights = NULL;
	struct pub_opts po = { .default_transition_ms = -1, .reconnect = true };
	char tok[NET_TOKEN_MAX + 1];
	bool use_stdin = false, strict = false;
	struct pub *pub = NULL;
	pthread_t thread;
	int status;
	const struct opt opts[] = {
		NET_CONN_OPTS(&a),
		PUB_OPTS(&po),
		OPT_STR("weights", &weights),
		OPT_WHOLE("transition", OPT_INT, &po.default_transition_ms, 0,
			  10000),
		OPT_YES("stdin", &use_stdin),
		OPT_YES("strict", &strict),
	};

	if (OPTS_PARSE(argc, argv, opts, usage, &status))
		return status;
	if (optind < argc || !a.url || !a.avatar ||
	    (!weights && !use_stdin) || (weights && use_stdin)) {
		if (!weights && !use_stdin && a.url && a.avatar)
			cli_error("give --weights or --stdin");
		else if (weights && use_stdin)
			cli_error("give --weights or --stdin, not both");
		usage(stderr);
		return 2;
	}
	if (pub_opts_connect(&po, &a, tok, sizeof(tok)) < 0)
		return 2;
	if (pub_create(&po, &pub) < 0)
		return 2;
	if (weights) {
		struct jsonl_emotion e = { 0 };

		if (cli_parse_weights(weights, e.weights) < 0) {
			pub_destroy(pub);
			return 2;
		}
		pub_push(pub, &e, 0);
		pub_finish(pub, false);
	} else {
		live_pub = pub;
		live_reader = (struct reader){ pub, { "stdin", strict } };
		/* stdin blocks, so it gets a thread; the loop stays free */
		if (pthread_create(&thread, NULL, read_stdin, &live_reader)) {
			pub_destroy(pub);
			return 1;
		}
		pthread_detach(thread);
		status = pub_run(pub);
		/* the reader may still be blocked in getline: leave it be;
		 * exit() ends it with the process */
		fflush(stdout);
		exit(status);
	}
	status = pub_run(pub);
	pub_destroy(pub);
	return status;
}
