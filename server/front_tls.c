/*
 * TLS at the front door (see front_tls.h): OpenSSL sessions read and
 * written by front.c while it judges a head, then relays to lws. A relay
 * copies through one shared scratch buffer and keeps on the heap only what
 * the other side did not take yet; while it holds such bytes it stops
 * reading from their source, so that a slow viewer's TLS socket fills lws's
 * end of the socketpair and lws sees the viewer as slow, as without TLS.
 */
#include "config.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netdb.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/queue.h>
#include <sys/socket.h>
#include <unistd.h>

#include <ev.h>
#include <openssl/err.h>
#include <openssl/ssl.h>

#include "front_tls.h"
#include "log.h"

#define CHUNK (16 * 1024)	/* a TLS record's worth */

struct srv_tls_conn {
	SSL *ssl;
	bool want_write;	/* the last call waits for a writable socket */
};

struct srv_tls {
	SSL_CTX *ctx;
	struct ev_loop *loop;
	int send_buffer;
	LIST_HEAD(, relay) relays;
	int nrelays;
	char scratch[CHUNK];
};

static void
ssl_reason(const char *what, const char *file)
{
	char buf[256];
	unsigned long e = ERR_get_error();

	ERR_error_string_n(e, buf, sizeof(buf));
	srv_err("%s %s: %s", what, file, e ? buf : "unknown TLS error");
	ERR_clear_error();
}

int
srv_tls_create(const char *cert, const char *key, struct ev_loop *loop,
	       int send_buffer, struct srv_tls **out)
{
	struct srv_tls *t = calloc(1, sizeof(*t));

	if (!t)
		return -ENOMEM;
	t->loop = loop;
	t->send_buffer = send_buffer;
	t->ctx = SSL_CTX_new(TLS_server_method());
	if (!t->ctx) {
		free(t);
		return -ENOMEM;
	}
	SSL_CTX_set_min_proto_version(t->ctx, TLS1_2_VERSION);
	/* partial writes and a retry from a moved buffer: the relay keeps
	 * what TLS did not take on the heap; idle sessions give their
	 * record buffers back */
	SSL_CTX_set_mode(t->ctx, SSL_MODE_ENABLE_PARTIAL_WRITE |
			 SSL_MODE_ACCEPT_MOVING_WRITE_BUFFER |
			 SSL_MODE_RELEASE_BUFFERS);
	if (SSL_CTX_use_certificate_chain_file(t->ctx, cert) != 1) {
		ssl_reason("--tls-cert", cert);
		goto bad;
	}
	if (SSL_CTX_use_PrivateKey_file(t->ctx, key, SSL_FILETYPE_PEM) != 1) {
		ssl_reason("--tls-key", key);
		goto bad;
	}
	if (SSL_CTX_check_private_key(t->ctx) != 1) {
		ssl_reason("--tls-key does not match --tls-cert", key);
		goto bad;
	}
	*out = t;
	return 0;
bad:
	SSL_CTX_free(t->ctx);
	free(t);
	return -EINVAL;
}

struct srv_tls_conn *
srv_tls_conn_create(struct srv_tls *t, int fd)
{
	struct srv_tls_conn *c = calloc(1, sizeof(*c));

	if (!c)
		return NULL;
	c->ssl = SSL_new(t->ctx);
	if (!c->ssl || SSL_set_fd(c->ssl, fd) != 1) {
		SSL_free(c->ssl);
		free(c);
		ERR_clear_error();
		return NULL;
	}
	SSL_set_accept_state(c->ssl);
	return c;
}

void
srv_tls_conn_destroy(struct srv_tls_conn *c)
{
	if (c)
		SSL_free(c->ssl);
	free(c);
}

/* OpenSSL's result of a read or write `n` as recv(2)'s. */
static ssize_t
result(struct srv_tls_conn *c, int n, bool reading)
{
	int e;

	c->want_write = false;
	if (n > 0)
		return n;
	e = SSL_get_error(c->ssl, n);
	ERR_clear_error();
	switch (e) {
	case SSL_ERROR_WANT_READ:
		errno = EAGAIN;
		return -1;
	case SSL_ERROR_WANT_WRITE:
		c->want_write = true;
		errno = EAGAIN;
		return -1;
	case SSL_ERROR_ZERO_RETURN:
		if (reading)
			return 0;
		errno = EPIPE;
		return -1;
	case SSL_ERROR_SYSCALL:
		if (errno == EAGAIN || errno == EINTR)
			return -1;
		if (reading && n == 0)
			return 0;	/* closed without close_notify */
		if (!errno)
			errno = EPIPE;
		return -1;
	default:
		errno = EPROTO;
		return -1;
	}
}

ssize_t
srv_tls_conn_read(struct srv_tls_conn *c, void *buf, size_t n)
{
	errno = 0;
	return result(c, SSL_read(c->ssl, buf, n > CHUNK ? CHUNK : (int)n),
		      true);
}

ssize_t
srv_tls_conn_write(struct srv_tls_conn *c, const void *buf, size_t n)
{
	errno = 0;
	return result(c, SSL_write(c->ssl, buf, n > CHUNK ? CHUNK : (int)n),
		      false);
}

bool
srv_tls_conn_wants_write(const struct srv_tls_conn *c)
{
	return c->want_write;
}

size_t
srv_tls_conn_pending(const struct srv_tls_conn *c)
{
	return (size_t)SSL_pending(c->ssl);
}

void
srv_tls_conn_close_notify(struct srv_tls_conn *c)
{
	if (SSL_is_init_finished(c->ssl))
		SSL_shutdown(c->ssl);
	ERR_clear_error();
}

/* ------------------------------------------------------------ relays ---- */

/* Bytes read from one side that the other did not take yet (heap). */
struct held {
	char *b;
	size_t off, len;
};

struct relay {
	LIST_ENTRY(relay) link;
	struct srv_tls *t;
	struct srv_tls_conn *c;
	int net, app;		/* the client's socket; our socketpair end */
	int lws_fd;		/* the socketpair end lws has */
	char peer[64];		/* the client's address, for lws's logs */
	ev_io net_io, app_io;
	struct held in;		/* from the client, for lws */
	struct held out;	/* from lws, for the client */
};

static void
relay_close(struct relay *r)
{
	ev_io_stop(r->t->loop, &r->net_io);
	ev_io_stop(r->t->loop, &r->app_io);
	close(r->app);
	srv_tls_conn_close_notify(r->c);	/* best effort */
	srv_tls_conn_destroy(r->c);
	close(r->net);
	free(r->in.b);
	free(r->out.b);
	LIST_REMOVE(r, link);
	r->t->nrelays--;
	free(r);
}

/*
 * The four ends: like recv(2) and send(2); a read also says whether its
 * source is drained for now (what is left wakes epoll again: libev watches
 * levels), so that a message costs no read that finds nothing.
 */
static ssize_t
net_read(struct relay *r, void *b, size_t n, bool *drained)
{
	ssize_t got = srv_tls_conn_read(r->c, b, n);

	*drained = !srv_tls_conn_pending(r->c);
	return got;
}

static ssize_t
net_write(struct relay *r, const void *b, size_t n)
{
	return srv_tls_conn_write(r->c, b, n);
}

static ssize_t
app_read(struct relay *r, void *b, size_t n, bool *drained)
{
	ssize_t got = recv(r->app, b, n, 0);

	*drained = got < (ssize_t)n;
	return got;
}

static ssize_t
app_write(struct relay *r, const void *b, size_t n)
{
	return send(r->app, b, n, MSG_NOSIGNAL);
}

enum { GONE = -1, STILL, MOVED, DONE };

/*
 * One direction, once: what is held to `wr`, or else a read from `rd`
 * (whatever `wr` does not take of it held). MOVED: go on; DONE: bytes
 * moved, and the source is drained or the sink full; STILL: nothing moved
 * (an end would block); GONE: an end closed or failed.
 */
static int
move(struct relay *r, struct held *h,
     ssize_t (*rd)(struct relay *, void *, size_t, bool *),
     ssize_t (*wr)(struct relay *, const void *, size_t))
{
	const char *from = h->b + h->off;
	ssize_t n = (ssize_t)h->len, w;
	bool drained = false;

	if (!h->len) {
		n = rd(r, r->t->scratch, CHUNK, &drained);
		if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR))
			return GONE;
		if (n < 0)
			return STILL;
		from = r->t->scratch;
	}
	w = wr(r, from, (size_t)n);
	if (w < 0 && errno != EAGAIN && errno != EINTR)
		return GONE;
	if (w < 0)
		w = 0;
	if (h->len) {
		h->off += (size_t)w;
		h->len -= (size_t)w;
		if (h->len)
			return w > 0 ? DONE : STILL;
		free(h->b);
		h->b = NULL;
		h->off = 0;
		return MOVED;	/* all out: read the source again */
	}
	if (w < n) {
		h->b = malloc((size_t)(n - w));
		if (!h->b)
			return GONE;
		memcpy(h->b, from + w, (size_t)(n - w));
		h->off = 0;
		h->len = (size_t)(n - w);
		return DONE;
	}
	return drained ? DONE : MOVED;
}

/*
 * Moves bytes the ways asked until they stop moving; false when the relay
 * is over (one side closed or failed: lws sees its end close and ends the
 * session).
 */
static bool
pump(struct relay *r, bool in, bool out)
{
	while (in || out) {
		int k;

		if (in) {
			k = move(r, &r->in, net_read, app_write);
			if (k == GONE)
				return false;
			in = k == MOVED;
		}
		if (out) {
			k = move(r, &r->out, app_read, net_write);
			if (k == GONE)
				return false;
			out = k == MOVED;
		}
	}
	return true;
}

/* What each socket is to be watched for now that nothing moves. */
static void
rearm(struct relay *r)
{
	int net = (r->in.len ? 0 : EV_READ) |
		  (r->out.len || srv_tls_conn_wants_write(r->c) ? EV_WRITE : 0);
	int app = (r->out.len ? 0 : EV_READ) | (r->in.len ? EV_WRITE : 0);

	if ((r->net_io.events & (EV_READ | EV_WRITE)) != net) {
		ev_io_stop(r->t->loop, &r->net_io);
		ev_io_set(&r->net_io, r->net, net);
		if (net)
			ev_io_start(r->t->loop, &r->net_io);
	}
	if ((r->app_io.events & (EV_READ | EV_WRITE)) != app) {
		ev_io_stop(r->t->loop, &r->app_io);
		ev_io_set(&r->app_io, r->app, app);
		if (app)
			ev_io_start(r->t->loop, &r->app_io);
	}
}

static void
relay_cb(struct ev_loop *loop, ev_io *w, int revents)
{
	struct relay *r = w->data;
	bool net = w == &r->net_io;

	/* the client's socket readable: client to lws; lws's, the other
	 * way; a socket writable: what is held for it (TLS may want the
	 * client's socket writable to go on either way) */
	if (!pump(r, net ? revents & (EV_READ | EV_WRITE) :
		  revents & EV_WRITE,
		  net ? revents & EV_WRITE : revents & EV_READ)) {
		relay_close(r);
		return;
	}
	rearm(r);
}

/* "ip:port" of the peer of socket fd (numeric; IPv6 in brackets). */
static void
peer_name(int fd, char *buf, size_t n)
{
	struct sockaddr_storage sa;
	socklen_t len = sizeof(sa);
	char host[INET6_ADDRSTRLEN], port[8];

	if (getpeername(fd, (struct sockaddr *)&sa, &len) < 0 ||
	    getnameinfo((struct sockaddr *)&sa, len, host, sizeof(host), port,
			sizeof(port), NI_NUMERICHOST | NI_NUMERICSERV)) {
		snprintf(buf, n, "?");
		return;
	}
	snprintf(buf, n, sa.ss_family == AF_INET6 ? "[%s]:%s" : "%s:%s",
		 host, port);
}

int
srv_tls_relay_take(struct srv_tls *t, struct srv_tls_conn *c, int fd)
{
	struct relay *r = calloc(1, sizeof(*r));
	int sv[2];

	if (!r || socketpair(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK |
			     SOCK_CLOEXEC, 0, sv) < 0) {
		int e = r ? errno : ENOMEM;

		free(r);
		srv_tls_conn_destroy(c);
		close(fd);
		return -e;
	}
	/* the client's socket gets the send buffer a session's has: what
	 * a slow viewer can have queued stays what it is without TLS */
	if (t->send_buffer > 0)
		setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &t->send_buffer,
			   sizeof(t->send_buffer));
	r->t = t;
	r->c = c;
	r->net = fd;
	r->app = sv[0];
	r->lws_fd = sv[1];
	peer_name(fd, r->peer, sizeof(r->peer));
	LIST_INSERT_HEAD(&t->relays, r, link);
	t->nrelays++;
	ev_io_init(&r->net_io, relay_cb, fd, EV_READ);
	ev_io_init(&r->app_io, relay_cb, sv[0], EV_READ);
	r->net_io.data = r->app_io.data = r;
	ev_io_start(t->loop, &r->net_io);
	ev_io_start(t->loop, &r->app_io);
	/* bytes already decrypted wake no one: move them now (after lws
	 * adopted its end, which front.c does next; the socketpair buffers
	 * them meanwhile) */
	if (srv_tls_conn_pending(c))
		ev_feed_event(t->loop, &r->net_io, EV_READ);
	return sv[1];
}

bool
srv_tls_peer(const struct srv_tls *t, int fd, char *buf, size_t n)
{
	const struct relay *r;

	if (!t)
		return false;
	LIST_FOREACH(r, &t->relays, link)
		if (r->lws_fd == fd) {
			snprintf(buf, n, "%s", r->peer);
			return true;
		}
	return false;
}

int
srv_tls_relays(const struct srv_tls *t)
{
	return t ? t->nrelays : 0;
}

void
srv_tls_destroy(struct srv_tls *t)
{
	if (!t)
		return;
	while (!LIST_EMPTY(&t->relays))
		relay_close(LIST_FIRST(&t->relays));
	SSL_CTX_free(t->ctx);
	free(t);
}
