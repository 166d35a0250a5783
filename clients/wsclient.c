/*
 * libwebsockets 4.1 client layer (clients/wsclient.h). lws owns the wsi;
 * a wsc_conn outlives its wsi across reconnects and finds it again through
 * the wsi's opaque user data. Debian's 4.1.6 lacks lws_context_info_defaults
 * and LWS_PROTOCOL_LIST_TERM, so the structs are filled by hand. The top
 * layer (wsclient_priv.h lists them): the context, connecting, the public
 * calls; opts.raw (our own framing on a RAW socket) is in wsclient_raw.c,
 * the omote.v1 protocol's callback and a connection's queue in
 * wsclient_conn.c.
 */
#include "config.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netdb.h>
#include <netinet/in.h>
#include <linux/tcp.h>	/* glibc's tcp_info lacks the byte counts */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <time.h>

#include <ev.h>

#include "core/mem.h"
#include "wsclient.h"
#include "wsclient_priv.h"

#define BACKOFF_FIRST_US 200000
#define BACKOFF_MAX_US 5000000

uint64_t
wsc_now_us(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

static void connect_now(struct wsc_conn *c);

static void
retry_fire(struct wsc_timer *t)
{
	struct wsc_conn *c = (struct wsc_conn *)((char *)t -
		offsetof(struct wsc_conn, retry));

	connect_now(c);
}

/* struct wsc.retry: reconnect c later, exponential backoff with +-25 %
 * jitter, so that many clients of a restarted server do not return in
 * lockstep. */
static void
schedule_retry(struct wsc_conn *c)
{
	uint64_t d = c->backoff_us;

	d = d * 3 / 4 + (uint64_t)rand() % (d / 2 + 1);
	c->retries++;
	c->backoff_us = c->backoff_us * 2 > BACKOFF_MAX_US ?
			BACKOFF_MAX_US : c->backoff_us * 2;
	wsc_timer_start(c->ws, &c->retry, d, retry_fire);
}

static const struct lws_protocols protocols[] = {
	{ "omote.v1", wsc__callback, 0, 65536, 0, NULL, 0 },
	{ "omote.raw", wsc__raw_callback, 0, 0, 0, NULL, 0 },
	{ NULL, NULL, 0, 0, 0, NULL, 0 },
};

static void
lws_quiet(int level, const char *line)
{
	fprintf(stderr, "lws: %s", line);
}

/* permessage-deflate through lws's own extension, when asked for. */
static const struct lws_extension extensions[] = {
	{ "permessage-deflate", lws_extension_callback_pm_deflate,
	  "permessage-deflate; client_max_window_bits" },
	{ NULL, NULL, NULL },
};

int
wsc_create(struct wsc **out)
{
	return wsc_create_opts(NULL, out);
}

int
wsc_create_opts(const struct wsc_opts *opts, struct wsc **out)
{
	struct lws_context_creation_info info;
	struct wsc *ws = calloc(1, sizeof(*ws));

	if (!ws)
		return -ENOMEM;
	/* lws's own notices are noise for a CLI; OMOTE_LWS_DEBUG shows them */
	if (getenv("OMOTE_LWS_DEBUG"))
		lws_set_log_level(LLL_ERR | LLL_WARN | LLL_NOTICE | LLL_INFO,
				  lws_quiet);
	else
		lws_set_log_level(0, NULL);
	memset(&info, 0, sizeof(info));
	info.port = CONTEXT_PORT_NO_LISTEN;
	info.protocols = protocols;
	info.options = LWS_SERVER_OPTION_DO_SSL_GLOBAL_INIT;
	info.user = ws;
	info.fd_limit_per_thread = 0;
	/* RAW sockets read this much per wake-up: big, for throughput */
	info.pt_serv_buf_size = 256 * 1024;
	if (opts && opts->deflate)
		info.extensions = extensions;
	if (opts && opts->epoll) {
		ws->loop = ev_loop_new(EVBACKEND_EPOLL | EVFLAG_NOSIGMASK);
		if (!ws->loop) {
			free(ws);
			return -EIO;
		}
		/*
		 * Thousands of sockets each getting a small message a frame
		 * woke the loop every few messages (36,000 times a second for
		 * 2,000 viewers at 60 Hz), each wake-up costing more than the
		 * reads it served, in this process and in the sender's
		 * wake-ups of it. Collecting for 1 ms serves ~100 a time; it
		 * adds at most 1 ms to what is received.
		 */
		ev_set_io_collect_interval(ws->loop, 0.001);
		ws->loops[0] = ws->loop;
		info.foreign_loops = ws->loops;
		info.options |= LWS_SERVER_OPTION_LIBEV;
	}
	ws->retry = schedule_retry;
	ws->ctx = lws_create_context(&info);
	if (!ws->ctx) {
		if (ws->loop)
			ev_loop_destroy(ws->loop);
		free(ws);
		return -EIO;
	}
	if (ws->loop && opts->uring) {
		int rc = wsc__uring_new(ws, wsc__raw_rx, &ws->uring);

		if (rc < 0)
			fprintf(stderr, "io_uring receives unavailable (%s): "
				"epoll and a recv() per arrival\n",
				strerror(-rc));
	}
	*out = ws;
	return 0;
}

void
wsc_destroy(struct wsc *ws)
{
	struct wsc_conn *c, *next;

	if (!ws)
		return;
	/* stop reconnects first: destroying the context closes every wsi */
	ws->destroying = true;
	for (c = ws->conns; c; c = c->next) {
		c->closing = true;
		c->opts.reconnect = false;
		wsc_timer_stop(&c->retry);
	}
	wsc__batch_free(ws);	/* its sends end before the wsis go */
	lws_context_destroy(ws->ctx);
	wsc__uring_free(ws->uring);
	if (ws->loop)
		ev_loop_destroy(ws->loop);
	for (c = ws->conns; c; c = next) {
		next = c->next;
		wsc__queue_clear(c);
		OM_FREE_ALL(c->rx, c->url, c->path, c->host, c->hostport, c);
	}
	free(ws);
}

/* Splits "ws://host:port/prefix" into its parts; path gets `suffix`. */
static int
parse_url(struct wsc_conn *c, const char *url, const char *suffix)
{
	const char *p = url, *host, *end, *slash;
	size_t hl;

	if (!strncmp(p, "wss://", 6) || !strncmp(p, "https://", 8)) {
		c->tls = true;
		p = strstr(p, "//") + 2;
		c->port = 443;
	} else if (!strncmp(p, "ws://", 5) || !strncmp(p, "http://", 7)) {
		p = strstr(p, "//") + 2;
		c->port = 80;
	} else {
		return -EINVAL;
	}
	slash = strchr(p, '/');
	end = slash ? slash : p + strlen(p);
	if (*p == '[') {	/* [v6]:port */
		const char *rb = memchr(p, ']', (size_t)(end - p));

		if (!rb)
			return -EINVAL;
		host = p + 1;
		hl = (size_t)(rb - host);
		p = rb + 1;
	} else {
		const char *colon = memchr(p, ':', (size_t)(end - p));

		host = p;
		hl = (size_t)((colon ? colon : end) - p);
		p = colon ? colon : end;
	}
	if (hl == 0)
		return -EINVAL;
	if (*p == ':') {
		char *e;
		long port = strtol(p + 1, &e, 10);

		if (e != end || port < 1 || port > 65535)
			return -EINVAL;
		c->port = (int)port;
	} else if (p != end) {
		return -EINVAL;
	}
	c->host = strndup(host, hl);
	if (!c->host)
		return -ENOMEM;
	if (asprintf(&c->hostport, "%s:%d", c->host, c->port) < 0)
		return -ENOMEM;
	{
		size_t pl = slash ? strlen(slash) : 0;

		while (pl && slash[pl - 1] == '/')
			pl--;		/* "http://h/" + "/v1/..." */
		if (asprintf(&c->path, "%.*s%s", (int)pl, slash ? slash : "",
			     suffix ? suffix : "") < 0)
			return -ENOMEM;
		if (!c->path[0]) {
			free(c->path);
			c->path = strdup("/");
			if (!c->path)
				return -ENOMEM;
		}
	}
	return 0;
}

static void
connect_now(struct wsc_conn *c)
{
	struct lws_client_connect_info i;

	if (c->closing) {
		c->finished = true;
		return;
	}
	memset(&i, 0, sizeof(i));
	i.context = c->ws->ctx;
	i.address = c->host;
	i.port = c->port;
	i.path = c->path;
	i.host = c->host;
	i.origin = c->host;
	i.protocol = "omote.v1";
	if (c->opts.raw) {
		i.method = "RAW";
		i.protocol = "omote.raw";
	}
	i.ssl_connection = c->tls ? LCCSCF_USE_SSL : 0;
	i.opaque_user_data = c;
	i.pwsi = &c->wsi;
	c->error_reported = false;
	c->rx_overflow = false;
	c->rx_len = 0;
	c->rx_decided = c->rx_skip = false;
	c->hs_sent = c->hs_done = c->pong_due = c->close_due = false;
	c->hs_len = c->fh_len = 0;
	c->in_payload = c->in_msg = false;
	if (!lws_client_connect_via_info(&i)) {
		/* lws may or may not have called CONNECTION_ERROR already;
		 * wsc__lost() runs once either way */
		char why[200];

		snprintf(why, sizeof(why), "cannot connect to %s",
			 c->hostport);
		wsc__lost(c, why);
	}
}

int
wsc_open(struct wsc *ws, const struct wsc_conn_opts *opts,
	 const struct wsc_ops *ops, void *user, struct wsc_conn **out)
{
	struct wsc_conn *c = calloc(1, sizeof(*c));
	int ret;

	if (!c)
		return -ENOMEM;
	c->ws = ws;
	c->ops = ops;
	c->user = user;
	c->opts = *opts;
	c->opts.url = NULL;
	c->opts.path = NULL;
	if (!c->opts.max_message)
		c->opts.max_message = WSC_MESSAGE_MAX;
	if (!c->opts.max_queue)
		c->opts.max_queue = 64;
	c->backoff_us = BACKOFF_FIRST_US;
	ret = parse_url(c, opts->url, opts->path);
	if (ret == 0 && c->opts.raw && c->tls) {
		fprintf(stderr, "omote: --url '%s': wss:// needs libwebsockets' "
			"own framing, not the raw one\n", opts->url);
		ret = -EPROTONOSUPPORT;
	}
	if (ret < 0) {
		if (ret == -EINVAL)
			fprintf(stderr, "omote: --url '%s': expected "
				"ws://HOST:PORT (or wss://, http://)\n",
				opts->url);
		free(c->host);
		free(c->hostport);
		free(c->path);
		free(c);
		return ret;
	}
	c->next = ws->conns;
	ws->conns = c;
	*out = c;
	connect_now(c);
	return 0;
}

int
wsc_send(struct wsc_conn *c, uint8_t *buf, size_t len)
{
	struct msg *m;

	if (!c->open || !c->wsi || c->closing) {
		free(buf);
		return -ENOTCONN;
	}
	if (c->opts.raw) {
		int rc = wsc__raw_send_now(c, buf, len);

		if (rc)
			return rc > 0 ? 0 : -EIO;
	}
	if (c->queued >= c->opts.max_queue) {
		free(buf);
		return -ENOBUFS;
	}
	m = calloc(1, sizeof(*m));
	if (!m) {
		free(buf);
		return -ENOMEM;
	}
	m->buf = buf;
	m->len = len;
	if (c->tail)
		c->tail->next = m;
	else
		c->head = m;
	c->tail = m;
	c->queued++;
	lws_callback_on_writable(c->wsi);
	return 0;
}

void
wsc_close(struct wsc_conn *c)
{
	bool was_finished = c->finished;

	c->closing = true;
	wsc_timer_stop(&c->retry);
	if (c->wsi && c->open) {
		lws_callback_on_writable(c->wsi);
	} else if (!c->wsi) {
		c->finished = true;
		if (!was_finished && c->ops->closed && !c->ws->destroying)
			c->ops->closed(c, "closed while not connected", false,
				       c->user);
	}
}

void
wsc_session_ok(struct wsc_conn *c)
{
	c->retries = 0;
	c->backoff_us = BACKOFF_FIRST_US;
}

void
wsc_prefetch(const struct wsc_conn *c)
{
	/* the send's fields are in the first four lines (wsclient_priv.h) */
	for (size_t off = 0; off < 256; off += 64)
		__builtin_prefetch((const char *)c + off);
}

bool
wsc_is_open(const struct wsc_conn *c)
{
	return c->open;
}

size_t
wsc_queued(const struct wsc_conn *c)
{
	return c->queued;
}

size_t
wsc_sending_done(const struct wsc_conn *c)
{
	return c->head ? c->head->done : 0;
}

const struct wsc_counters *
wsc_counters(const struct wsc_conn *c)
{
	return &c->counters;
}

int
wsc_tcp_bytes(const struct wsc_conn *c, uint64_t *in, uint64_t *out)
{
	struct tcp_info ti;
	socklen_t len = sizeof(ti);
	int fd = c->wsi && c->open ? (int)lws_get_socket_fd(c->wsi) : -1;

	if (fd < 0 || getsockopt(fd, IPPROTO_TCP, TCP_INFO, &ti, &len) < 0)
		return -ENOTCONN;
	*in = ti.tcpi_bytes_received;
	*out = ti.tcpi_bytes_acked;
	return 0;
}

int
wsc_run(struct wsc *ws)
{
	ws->stop = false;
	while (!ws->stop) {
		/* wsc_stop()'s lws_cancel_service() is an event of the loop */
		if (ws->loop)
			ev_run(ws->loop, EVRUN_ONCE);
		else if (lws_service(ws->ctx, 0) < 0)
			break;
	}
	return 0;
}

void
wsc_stop(struct wsc *ws)
{
	ws->stop = true;
	lws_cancel_service(ws->ctx);
}

void
wsc_set_wake(struct wsc *ws, void (*fn)(void *arg), void *arg)
{
	ws->wake_fn = fn;
	ws->wake_arg = arg;
}

void
wsc_wake(struct wsc *ws)
{
	lws_cancel_service(ws->ctx);
}

static void
timer_cb(lws_sorted_usec_list_t *sul)
{
	struct wsc_timer *t = (struct wsc_timer *)sul;

	t->fn(t);
}

void
wsc_timer_start(struct wsc *ws, struct wsc_timer *t, uint64_t delay_us,
		void (*fn)(struct wsc_timer *t))
{
	t->ws = ws;
	t->fn = fn;
	lws_sul_schedule(ws->ctx, 0, &t->sul, timer_cb, (lws_usec_t)delay_us);
}

void
wsc_timer_stop(struct wsc_timer *t)
{
	if (t->ws)
		lws_sul_cancel(&t->sul);
}

int
wsc_url_is_loopback(const char *url, char *why, size_t why_len)
{
	struct wsc_conn c;
	struct addrinfo hints, *res = NULL, *ai;
	int ret, rc;

	memset(&c, 0, sizeof(c));
	ret = parse_url(&c, url, NULL);
	if (ret < 0) {
		snprintf(why, why_len, "'%s' is not a ws:// URL", url);
		goto out;
	}
	memset(&hints, 0, sizeof(hints));
	hints.ai_socktype = SOCK_STREAM;
	rc = getaddrinfo(c.host, NULL, &hints, &res);
	if (rc) {
		snprintf(why, why_len, "%s does not resolve: %s", c.host,
			 gai_strerror(rc));
		ret = -EINVAL;
		goto out;
	}
	for (ai = res; ai; ai = ai->ai_next) {
		char text[INET6_ADDRSTRLEN] = "?";
		bool lo = false;

		if (ai->ai_family == AF_INET) {
			const struct sockaddr_in *s = (void *)ai->ai_addr;

			lo = (ntohl(s->sin_addr.s_addr) >> 24) == 127;
			inet_ntop(AF_INET, &s->sin_addr, text, sizeof(text));
		} else if (ai->ai_family == AF_INET6) {
			const struct sockaddr_in6 *s = (void *)ai->ai_addr;

			lo = IN6_IS_ADDR_LOOPBACK(&s->sin6_addr);
			inet_ntop(AF_INET6, &s->sin6_addr, text, sizeof(text));
		}
		if (!lo) {
			snprintf(why, why_len, "%s resolves to %s, which is not "
				 "a loopback address (127.0.0.0/8, ::1)",
				 c.host, text);
			ret = -EPERM;
			goto out;
		}
	}
out:
	if (res)
		freeaddrinfo(res);
	free(c.host);
	free(c.hostport);
	free(c.path);
	return ret;
}
