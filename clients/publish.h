/*
 * The publisher behind `omote stream` and `omote replay`: a queue of
 * emotion states (filled by the caller, possibly from another thread), sent
 * in order, each at its "t" after the start, over one reconnecting
 * connection; after a reconnect the latest state is sent again.
 */
#ifndef OM_PUBLISH_H
#define OM_PUBLISH_H

#include <stdbool.h>
#include <stddef.h>

#include "jsonl.h"
#include "opts.h"

struct pub_opts {
	const char *url, *avatar, *token;
	int default_transition_ms;	/* for lines without transition_ms */
	bool log_sends;		/* stdout: "sent seq N line L at S" */
	bool reconnect;
};

/* The publisher flags of stream and replay, for their option tables
 * (opts.h): --no-reconnect, --log-sends into *o. */
#define PUB_OPTS(o) OPT_NO("no-reconnect", &(o)->reconnect), \
	OPT_YES("log-sends", &(o)->log_sends)

struct net_conn_args;

/*
 * The connection flags into *o, with the token (--token, --token-file or
 * the environment, net_token) read into tok[cap]. Returns 0 or -EINVAL
 * (message on stderr).
 */
int pub_opts_connect(struct pub_opts *o, const struct net_conn_args *a,
		     char *tok, size_t cap);

struct pub;

/* Returns 0, -EINVAL (bad url or avatar, message on stderr), -ENOMEM. */
int pub_create(const struct pub_opts *opts, struct pub **out);
void pub_destroy(struct pub *p);

/* Any thread: appends one state (`line` names it in messages). */
int pub_push(struct pub *p, const struct jsonl_emotion *e, unsigned line);

/* Any thread: no more states will come; pub_run returns once they are out.
 * failed: the input had a fatal problem (exit status 1 regardless). */
void pub_finish(struct pub *p, bool failed);

/* Runs until everything is sent (or a fatal error / signal). Exit status. */
int pub_run(struct pub *p);

#endif
