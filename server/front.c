/*
 * The front door (see front.h): accept, read the request head, answer or
 * hand over to lws. One array of pending connections, scanned by a 250 ms
 * tick for deadlines; a connection being refused stays pending while its
 * answer drains, so that the client reads the status before the close.
 */
#include "config.h"

#include <errno.h>
#include <netdb.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <ev.h>
#include <libwebsockets.h>

#include "front.h"
#include "front_tls.h"
#include "log.h"

#define TICK_S 0.25
#define DRAIN_S 2.0		/* a refused client's time to read the answer */
#define PAUSE_MIN_S 0.1
#define PAUSE_MAX_S 1.6
#define ACCEPTS_PER_WAKE 64
#define IDLE_S 1.0		/* a pending connection this old may be evicted */
#define HEAD_START 1024		/* a head's first buffer; most are smaller */
/* descriptors kept free of sockets for the store, workers and logs */
#define FD_RESERVE 32

struct pend {
	ev_io io;
	int fd;
	bool draining;		/* answered; discarding until EOF */
	struct srv_tls_conn *tls;	/* with --tls-cert: its session */
	bool peeked;		/* its first byte seen: TLS, not plain HTTP */
	ev_tstamp since;
	size_t len, cap;
	char *buf;		/* cap bytes, grown to SRV_FRONT_HEAD_MAX */
};

struct srv_front {
	struct srv_front_options opt;
	struct ev_loop *loop;
	struct lws_vhost *vh;
	struct srv_tls *tls;	/* NULL: plain HTTP */
	int fd, port;
	long fd_budget;		/* a socket numbered above this: nearly out */
	ev_io accept_io;
	ev_timer tick, pause;
	ev_tstamp pause_s;
	struct pend **pend;	/* opt.max_pending slots, NULL = free */
	int npend;
	struct srv_front_stats st;
};

static void
pend_free(struct srv_front *f, int i, bool close_fd)
{
	struct pend *p = f->pend[i];

	ev_io_stop(f->loop, &p->io);
	srv_tls_conn_destroy(p->tls);
	if (close_fd)
		close(p->fd);
	free(p->buf);
	free(p);
	f->pend[i] = NULL;
	f->npend--;
}

/*
 * The pending connection waiting longest, if it has waited IDLE_S: a burst
 * of clients that all send their heads at once is not evicted, a flood of
 * silent connections is (and answered ones are draining anyway).
 */
static int
oldest(const struct srv_front *f)
{
	ev_tstamp now = ev_now(f->loop);
	int best = -1;

	for (int i = 0; i < f->opt.max_pending; i++)
		if (f->pend[i] && !f->pend[i]->draining &&
		    now - f->pend[i]->since >= IDLE_S &&
		    (best < 0 || f->pend[i]->since < f->pend[best]->since))
			best = i;
	return best;
}

/* recv(2) and send(2), through TLS with --tls-cert */
static ssize_t
pend_recv(struct pend *p, char *buf, size_t n)
{
	return p->tls ? srv_tls_conn_read(p->tls, buf, n) :
		recv(p->fd, buf, n, 0);
}

static ssize_t
pend_send(struct pend *p, const char *buf, size_t n)
{
	return p->tls ? srv_tls_conn_write(p->tls, buf, n) :
		send(p->fd, buf, n, MSG_NOSIGNAL);
}

/* Watches for what the connection waits for (a TLS handshake may wait for
 * a writable socket). */
static void
pend_watch(struct srv_front *f, struct pend *p)
{
	int ev = EV_READ | (!p->draining && p->tls &&
			    srv_tls_conn_wants_write(p->tls) ? EV_WRITE : 0);

	if ((p->io.events & (EV_READ | EV_WRITE)) == ev)
		return;
	ev_io_stop(f->loop, &p->io);
	ev_io_set(&p->io, p->fd, ev);
	ev_io_start(f->loop, &p->io);
}

/* Answers with a status and closes after the client read it (DRAIN_S). */
static void
answer(struct srv_front *f, int i, const char *status, const char *reason,
       bool body)
{
	struct pend *p = f->pend[i];
	char out[512];
	int n;

	if (body)
		n = snprintf(out, sizeof(out), "HTTP/1.1 %s\r\nContent-Type: "
			     "text/plain\r\nContent-Length: %zu\r\nConnection: "
			     "close\r\n\r\n%s\n", status, strlen(reason) + 1,
			     reason);
	else
		n = snprintf(out, sizeof(out), "HTTP/1.1 %s\r\nContent-Type: "
			     "text/plain\r\nContent-Length: %zu\r\nConnection: "
			     "close\r\n\r\n", status, strlen(reason) + 1);
	/* a few hundred bytes into an empty socket buffer: one send (with
	 * TLS, one record) */
	if (pend_send(p, out, (size_t)n) != n) {
		pend_free(f, i, true);
		return;
	}
	if (p->tls)
		srv_tls_conn_close_notify(p->tls);
	shutdown(p->fd, SHUT_WR);
	p->draining = true;
	p->since = ev_now(f->loop);
	pend_watch(f, p);	/* draining reads the raw socket */
}

static void
refuse(struct srv_front *f, int i, const char *status, const char *reason)
{
	f->st.refused++;
	srv_debug("front: %s: %s", status, reason);
	answer(f, i, status, reason, true);
}

/* A complete head in p->buf (NUL-terminated at p->len): answer or adopt. */
static void
judge(struct srv_front *f, int i)
{
	struct pend *p = f->pend[i];
	struct srv_front_verdict v;
	size_t len;
	struct lws *wsi;
	char *head;
	int fd;

	srv_front_judge(p->buf, &v);
	if (v.status && v.head_only) {
		answer(f, i, v.status, v.reason, false);
		return;
	}
	if (v.status) {
		refuse(f, i, v.status, v.reason);
		return;
	}
	/* lws takes the socket and reads these bytes first; with TLS, the
	 * socketpair end of a relay */
	ev_io_stop(f->loop, &p->io);
	fd = p->fd;
	if (p->tls) {
		fd = srv_tls_relay_take(f->tls, p->tls, p->fd);
		p->tls = NULL;	/* the relay's, or closed */
		if (fd < 0) {
			srv_warn("front: no relay for a TLS connection: %s",
				 strerror(-fd));
			pend_free(f, i, false);
			return;
		}
	}
	/* no longer pending: lws serves the head inside the adoption */
	head = p->buf;
	len = p->len;
	p->buf = NULL;
	pend_free(f, i, false);	/* lws owns (or closes) the fd */
	wsi = lws_adopt_socket_vhost_readbuf(f->vh, fd, head, len);
	free(head);
	f->st.adopted++;
	if (!wsi)
		srv_debug("front: lws did not adopt a connection");
}

static void
pend_cb(struct ev_loop *loop, ev_io *w, int revents)
{
	struct srv_front *f = w->data;
	struct pend *p = lws_container_of(w, struct pend, io);
	int i = 0;
	ssize_t n;

	while (f->pend[i] != p)
		i++;
	if (p->draining) {
		char junk[4096];

		do
			n = recv(p->fd, junk, sizeof(junk), 0);
		while (n > 0);
		if (n == 0 || (errno != EAGAIN && errno != EINTR))
			pend_free(f, i, true);
		return;
	}
	if (p->tls && !p->peeked) {
		unsigned char b;

		n = recv(p->fd, &b, 1, MSG_PEEK);
		if (n < 0 && (errno == EAGAIN || errno == EINTR))
			return;
		if (n <= 0) {
			pend_free(f, i, true);
			return;
		}
		p->peeked = true;
		/* a TLS handshake record starts with 22; anything else is
		 * plain HTTP (or junk): told so in plain HTTP */
		if (b != 0x16) {
			srv_tls_conn_destroy(p->tls);
			p->tls = NULL;
			refuse(f, i, "400 Bad Request", "this port speaks TLS: "
			       "use https:// or wss://");
			return;
		}
	}
	/* once for plain HTTP; with TLS, until what is decrypted is read:
	 * the socket need not be readable again for it */
	do {
		if (p->len + 1 == p->cap && p->cap < SRV_FRONT_HEAD_MAX) {
			size_t cap = p->cap * 2 < SRV_FRONT_HEAD_MAX ?
				p->cap * 2 : SRV_FRONT_HEAD_MAX;
			char *b = realloc(p->buf, cap);

			if (!b) {
				pend_free(f, i, true);
				return;
			}
			p->buf = b;
			p->cap = cap;
		}
		n = pend_recv(p, p->buf + p->len, p->cap - 1 - p->len);
		if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
			pend_watch(f, p);
			return;
		}
		if (n <= 0) {
			pend_free(f, i, true);
			return;
		}
		p->len += (size_t)n;
		p->buf[p->len] = '\0';
		if (strstr(p->buf, "\r\n\r\n") || strstr(p->buf, "\n\n")) {
			judge(f, i);
			return;
		}
		if (p->len == SRV_FRONT_HEAD_MAX - 1) {
			if (!strchr(p->buf, '\n'))
				refuse(f, i, "414 URI Too Long", "the request "
				       "line is longer than 8 KiB");
			else
				refuse(f, i, "431 Request Header Fields Too "
				       "Large", "the request head is longer "
				       "than 8 KiB");
			return;
		}
	} while (p->tls && srv_tls_conn_pending(p->tls));
	pend_watch(f, p);
}

static void
take(struct srv_front *f, int fd)
{
	struct pend *p;
	int i, old;

	f->st.accepted++;
	/* the pending limit, or nearly out of descriptors: the oldest
	 * pending connection goes, so that a flood of idle connections
	 * cannot lock the door (a health check still gets in) */
	if (f->npend == f->opt.max_pending || fd > f->fd_budget) {
		old = oldest(f);
		if (old >= 0) {
			f->st.evicted++;
			pend_free(f, old, true);
		} else {
			/* every pending one is young or answered: the
			 * newcomer waits for its turn elsewhere */
			close(fd);
			f->st.refused++;
			return;
		}
	}
	p = calloc(1, sizeof(*p));
	if (p)
		p->buf = malloc(HEAD_START);
	if (p && p->buf && f->tls)
		p->tls = srv_tls_conn_create(f->tls, fd);
	if (!p || !p->buf || (f->tls && !p->tls)) {
		if (p)
			free(p->buf);
		free(p);
		close(fd);
		return;
	}
	p->cap = HEAD_START;
	for (i = 0; f->pend[i]; i++)
		;
	f->pend[i] = p;
	f->npend++;
	p->fd = fd;
	p->since = ev_now(f->loop);
	ev_io_init(&p->io, pend_cb, fd, EV_READ);
	p->io.data = f;
	ev_io_start(f->loop, &p->io);
}

static void
accept_cb(struct ev_loop *loop, ev_io *w, int revents)
{
	struct srv_front *f = w->data;

	for (int k = 0; k < ACCEPTS_PER_WAKE; k++) {
		int fd = accept4(f->fd, NULL, NULL,
				 SOCK_NONBLOCK | SOCK_CLOEXEC);

		if (fd >= 0) {
			take(f, fd);
			continue;
		}
		if (errno == EINTR || errno == ECONNABORTED)
			continue;
		if (errno == EMFILE || errno == ENFILE || errno == ENOBUFS ||
		    errno == ENOMEM) {
			/* the listener stays readable: do not spin on it */
			f->st.accept_pauses++;
			srv_warn("accept: %s; not accepting for %.0f ms",
				 strerror(errno), f->pause_s * 1e3);
			ev_io_stop(loop, &f->accept_io);
			ev_timer_set(&f->pause, f->pause_s, 0);
			ev_timer_start(loop, &f->pause);
			if (f->pause_s < PAUSE_MAX_S)
				f->pause_s *= 2;
			return;
		}
		if (errno != EAGAIN)
			srv_warn("accept: %s", strerror(errno));
		f->pause_s = PAUSE_MIN_S;
		return;
	}
}

static void
pause_cb(struct ev_loop *loop, ev_timer *w, int revents)
{
	struct srv_front *f = w->data;

	ev_io_start(loop, &f->accept_io);
}

static void
tick_cb(struct ev_loop *loop, ev_timer *w, int revents)
{
	struct srv_front *f = w->data;
	ev_tstamp now = ev_now(loop);

	for (int i = 0; i < f->opt.max_pending; i++) {
		struct pend *p = f->pend[i];

		if (!p)
			continue;
		if (p->draining ? now - p->since > DRAIN_S :
		    now - p->since > f->opt.handshake_timeout_s) {
			if (!p->draining)
				f->st.timed_out++;
			pend_free(f, i, true);
		}
	}
}

int
srv_front_create(const struct srv_front_options *opt, struct ev_loop *loop,
		 struct srv_front **out)
{
	struct addrinfo hints = { .ai_family = AF_UNSPEC,
				  .ai_socktype = SOCK_STREAM,
				  .ai_flags = AI_PASSIVE | AI_NUMERICSERV };
	struct addrinfo *ai = NULL;
	struct sockaddr_storage sa;
	socklen_t salen = sizeof(sa);
	struct srv_front *f;
	struct rlimit rl;
	char port[16];
	int one = 1, rc;

	f = calloc(1, sizeof(*f));
	if (!f)
		return -ENOMEM;
	f->opt = *opt;
	if (f->opt.max_pending < 1)
		f->opt.max_pending = 1;
	f->loop = loop;
	f->fd = -1;
	f->pause_s = PAUSE_MIN_S;
	f->pend = calloc((size_t)f->opt.max_pending, sizeof(*f->pend));
	f->fd_budget = getrlimit(RLIMIT_NOFILE, &rl) == 0 &&
		rl.rlim_cur != RLIM_INFINITY && rl.rlim_cur < (1u << 24) ?
		(long)rl.rlim_cur - FD_RESERVE : 1L << 24;
	if (!f->pend) {
		free(f);
		return -ENOMEM;
	}
	if (opt->tls_cert) {
		rc = srv_tls_create(opt->tls_cert, opt->tls_key, loop,
				    opt->send_buffer, &f->tls);
		if (rc < 0) {
			srv_front_destroy(f);
			return rc;
		}
	}
	snprintf(port, sizeof(port), "%d", opt->port);
	rc = getaddrinfo(opt->listen, port, &hints, &ai);
	if (rc) {
		srv_err("listen %s port %d: %s", opt->listen, opt->port,
			gai_strerror(rc));
		srv_front_destroy(f);
		return -EINVAL;
	}
	f->fd = socket(ai->ai_family, ai->ai_socktype | SOCK_NONBLOCK |
		       SOCK_CLOEXEC, ai->ai_protocol);
	if (f->fd < 0 ||
	    setsockopt(f->fd, SOL_SOCKET, SO_REUSEADDR, &one,
		       sizeof(one)) < 0 ||
	    bind(f->fd, ai->ai_addr, ai->ai_addrlen) < 0 ||
	    listen(f->fd, SOMAXCONN) < 0 ||
	    getsockname(f->fd, (struct sockaddr *)&sa, &salen) < 0) {
		rc = -errno;
		srv_err("listen %s port %d: %s", opt->listen, opt->port,
			strerror(errno));
		freeaddrinfo(ai);
		srv_front_destroy(f);
		return rc;
	}
	freeaddrinfo(ai);
	f->port = ntohs(sa.ss_family == AF_INET6 ?
			((struct sockaddr_in6 *)&sa)->sin6_port :
			((struct sockaddr_in *)&sa)->sin_port);
	ev_io_init(&f->accept_io, accept_cb, f->fd, EV_READ);
	f->accept_io.data = f;
	ev_timer_init(&f->pause, pause_cb, PAUSE_MIN_S, 0);
	f->pause.data = f;
	ev_timer_init(&f->tick, tick_cb, TICK_S, TICK_S);
	f->tick.data = f;
	*out = f;
	return 0;
}

struct srv_tls *
srv_front_tls(const struct srv_front *f)
{
	return f->tls;
}

int
srv_front_port(const struct srv_front *f)
{
	return f->port;
}

void
srv_front_start(struct srv_front *f, struct lws_vhost *vh)
{
	f->vh = vh;
	ev_io_start(f->loop, &f->accept_io);
	ev_timer_start(f->loop, &f->tick);
}

void
srv_front_stats(const struct srv_front *f, struct srv_front_stats *st)
{
	if (!f) {
		memset(st, 0, sizeof(*st));
		return;
	}
	*st = f->st;
	st->pending = f->npend;
	st->relays = srv_tls_relays(f->tls);
}

void
srv_front_stop(struct srv_front *f)
{
	if (!f)
		return;
	if (f->loop) {
		ev_io_stop(f->loop, &f->accept_io);
		ev_timer_stop(f->loop, &f->pause);
		ev_timer_stop(f->loop, &f->tick);
	}
	for (int i = 0; f->pend && i < f->opt.max_pending; i++)
		if (f->pend[i])
			pend_free(f, i, true);
	if (f->fd >= 0)
		close(f->fd);
	f->fd = -1;
}

void
srv_front_destroy(struct srv_front *f)
{
	if (!f)
		return;
	srv_front_stop(f);
	srv_tls_destroy(f->tls);
	free(f->pend);
	free(f);
}
