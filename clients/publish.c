/*
 * Publisher engine (clients/publish.h). The loop thread owns everything but
 * the inbox, which producers fill under a mutex before waking the loop.
 * Times "t" count from the first established connection, so connecting
 * does not eat into the schedule.
 */
#include "config.h"

#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "netutil.h"
#include "publish.h"

struct item {
	struct jsonl_emotion e;
	unsigned line;
};

struct pub {
	struct pub_opts opts;
	struct net_session s;	/* s.ending: closing, no more is sent */
	pthread_mutex_t lock;
	struct item *inbox;		/* {lock} */
	size_t inbox_n, inbox_cap;	/* {lock} */
	bool eof, input_failed;		/* {lock} */
	struct item *items;		/* the loop's queue */
	size_t n, cap, head;
	bool started, ready, have_current;
	bool unsent;		/* current was taken while disconnected */
	unsigned current_line;
	uint64_t start_us, seq;
	struct {		/* the Emotion to send */
		uint64_t seq;
		float weights[OM_PROTO_WEIGHTS];
		uint32_t transition_ms;
	} current;
	struct wsc_timer due, linger;
	unsigned sent;
};

static void pump(struct pub *p);

int
pub_push(struct pub *p, const struct jsonl_emotion *e, unsigned line)
{
	int ret = 0;

	pthread_mutex_lock(&p->lock);
	if (p->inbox_n == p->inbox_cap) {
		size_t cap = p->inbox_cap ? p->inbox_cap * 2 : 64;
		struct item *a = realloc(p->inbox, cap * sizeof(*a));

		if (!a) {
			ret = -ENOMEM;
			goto out;
		}
		p->inbox = a;
		p->inbox_cap = cap;
	}
	p->inbox[p->inbox_n].e = *e;
	p->inbox[p->inbox_n].line = line;
	p->inbox_n++;
out:
	pthread_mutex_unlock(&p->lock);
	wsc_wake(p->s.ws);
	return ret;
}

void
pub_finish(struct pub *p, bool failed)
{
	pthread_mutex_lock(&p->lock);
	p->eof = true;
	p->input_failed |= failed;
	pthread_mutex_unlock(&p->lock);
	wsc_wake(p->s.ws);
}

static void
log_send(struct pub *p)
{
	if (p->opts.log_sends)
		printf("sent seq %llu line %u at %.6f\n",
		       (unsigned long long)p->current.seq, p->current_line,
		       (double)(wsc_now_us() - p->start_us) / 1e6);
}

static void
send_current(struct pub *p)
{
	int ret = net_send_emotion(p->s.conn, p->current.seq, wsc_now_us(),
				   p->current.weights,
				   p->current.transition_ms);

	if (ret < 0)
		cli_error("emotion seq %llu not sent: %s",
			  (unsigned long long)p->current.seq, strerror(-ret));
}

static void
take_inbox(struct pub *p, bool *eof)
{
	pthread_mutex_lock(&p->lock);
	if (p->inbox_n) {
		if (p->n - p->head + p->inbox_n > p->cap || p->head) {
			size_t live = p->n - p->head;
			size_t cap = live + p->inbox_n + 64;
			struct item *a = malloc(cap * sizeof(*a));

			if (a) {
				if (live)	/* p->items may still be NULL */
					memcpy(a, p->items + p->head,
					       live * sizeof(*a));
				free(p->items);
				p->items = a;
				p->cap = cap;
				p->n = live;
				p->head = 0;
			}
		}
		if (p->n + p->inbox_n <= p->cap) {
			memcpy(p->items + p->n, p->inbox,
			       p->inbox_n * sizeof(*p->items));
			p->n += p->inbox_n;
			p->inbox_n = 0;
		}
	}
	*eof = p->eof && p->inbox_n == 0;
	if (p->input_failed)
		p->s.status = 1;
	pthread_mutex_unlock(&p->lock);
}

static void
due_fire(struct wsc_timer *t)
{
	pump((struct pub *)((char *)t - offsetof(struct pub, due)));
}

static void
linger_fire(struct wsc_timer *t)
{
	struct pub *p = (struct pub *)((char *)t - offsetof(struct pub, linger));

	wsc_close(p->s.conn);
}

static void
pump(struct pub *p)
{
	bool eof;

	take_inbox(p, &eof);
	if (!p->started || p->s.ending)
		return;
	while (p->head < p->n) {
		struct item *it = &p->items[p->head];
		uint64_t now = wsc_now_us();

		if (it->e.has_t) {
			uint64_t due = p->start_us + (uint64_t)(it->e.t * 1e6);

			/* the loop wakes within ~1 ms of a timer: aim a
			 * little early and wait out the rest by polling */
			if (due > now + 200) {
				wsc_timer_start(p->s.ws, &p->due,
						due - now > 1500 ? due - now - 1000
								 : 100,
						due_fire);
				return;
			}
		}
		p->head++;
		memset(&p->current, 0, sizeof(p->current));
		p->current.seq = ++p->seq;
		for (int k = 0; k < OM_EXPR_COUNT; k++)
			p->current.weights[k] = (float)it->e.weights[k];
		p->current.transition_ms =
			it->e.has_transition || p->opts.default_transition_ms < 0
				? it->e.transition_ms
				: (unsigned)p->opts.default_transition_ms;
		p->have_current = true;
		p->current_line = it->line;
		if (p->ready) {
			send_current(p);
			p->sent++;
			log_send(p);
		} else {
			p->unsent = true;	/* latest wins: sent on Welcome */
		}
	}
	if (p->opts.log_sends)
		fflush(stdout);
	/* close only once the last state is out on a live session */
	if (eof && !p->s.ending && p->ready && !p->unsent) {
		/* all sent: wait briefly for a late Error, then close */
		p->s.ending = true;
		wsc_timer_start(p->s.ws, &p->linger, 200000, linger_fire);
	}
}

static void
on_open(struct wsc_conn *c, void *user)
{
	struct pub *p = user;

	if (net_send_hello(c, OMOTE__V1__ROLE__PUBLISHER, p->opts.token,
			   OMOTE__V1__MODE__MODE_UNSPECIFIED, 0) < 0)
		wsc_close(c);
}

static void
on_envelope(struct wsc_conn *c, Omote__V1__Envelope *m, void *user)
{
	struct pub *p = user;

	switch (m->msg_case) {
	case OMOTE__V1__ENVELOPE__MSG_WELCOME:
		if (!p->started) {
			p->started = true;
			p->start_us = wsc_now_us();
		}
		/* resume after the last seq the server applied */
		if (m->welcome->last_seq > p->seq)
			p->seq = m->welcome->last_seq;
		p->ready = true;
		if (wsc_counters(c)->connects > 1)
			cli_error("reconnected");
		wsc_session_ok(c);
		if (p->have_current && !p->s.ending) {
			p->current.seq = ++p->seq;
			send_current(p);
			log_send(p);
			p->unsent = false;
		}
		pump(p);
		break;
	case OMOTE__V1__ENVELOPE__MSG_ERROR:
		cli_error("server: %s: %s%s",
			  om_error_code_name(m->error->code),
			  m->error->message, m->error->fatal ? "" :
			  " (not fatal)");
		if (m->error->fatal && p->opts.reconnect &&
		    net_error_is_transient(m->error->code)) {
			/* the server closes; the backoff retries */
		} else if (m->error->fatal) {
			net_session_end(&p->s, 1);
		}
		break;
	default:
		break;	/* Stats and the like: nothing to do */
	}
}

static void
on_closed(void *user)
{
	struct pub *p = user;

	p->ready = false;
}

static const struct net_ops ops = {
	.open = on_open,
	.envelope = on_envelope,
	.closed = on_closed,
};

static void
wake(void *arg)
{
	pump(arg);
}

int
pub_opts_connect(struct pub_opts *o, const struct net_conn_args *a,
		 char *tok, size_t cap)
{
	if (net_token(a->token, a->token_file, tok, cap) < 0)
		return -EINVAL;
	o->url = a->url;
	o->avatar = a->avatar;
	o->token = tok;
	return 0;
}

int
pub_create(const struct pub_opts *opts, struct pub **out)
{
	struct pub *p;
	int ret;

	if (net_check_avatar(opts->avatar) < 0)
		return -EINVAL;
	p = calloc(1, sizeof(*p));
	if (!p)
		return -ENOMEM;
	p->opts = *opts;
	/* Ctrl-C: close (what is queued still goes out), exit status 1 */
	p->s.tick_ms = 100;
	p->s.interrupt_status = 1;
	pthread_mutex_init(&p->lock, NULL);
	ret = wsc_create(&p->s.ws);
	if (ret < 0) {
		pthread_mutex_destroy(&p->lock);
		free(p);
		return ret;
	}
	*out = p;
	return 0;
}

int
pub_run(struct pub *p)
{
	struct wsc_conn_opts co = { 0 };
	char path[128];

	net_avatar_path(p->opts.avatar, path, sizeof(path));
	co.url = p->opts.url;
	co.path = path;
	co.reconnect = p->opts.reconnect;
	wsc_set_wake(p->s.ws, wake, p);
	return net_session_run(&p->s, &co, &ops, p, 0);
}

void
pub_destroy(struct pub *p)
{
	if (!p)
		return;
	wsc_destroy(p->s.ws);
	pthread_mutex_destroy(&p->lock);
	free(p->inbox);
	free(p->items);
	free(p);
}
