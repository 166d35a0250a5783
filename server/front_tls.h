/*
 * TLS at the front door (front.c, issue 23): with --tls-cert, front.c
 * terminates TLS itself (OpenSSL, which Debian's lws is built against), so
 * that it reads the request head as it does without TLS and the same
 * answers (414, 431, HEAD /healthz, 400) and the same bounds on pending
 * connections hold. A connection whose head is accepted is then relayed:
 * lws gets one end of a socketpair, in plain HTTP, and this file moves the
 * bytes between it and the TLS socket, in order, with the back-pressure of
 * both sides (it reads from one only while the other takes what it read).
 * lws itself has no TLS then. Service thread only.
 */
#ifndef SRV_FRONT_TLS_H
#define SRV_FRONT_TLS_H

#include <stdbool.h>
#include <stddef.h>
#include <sys/types.h>

struct ev_loop;

struct srv_tls;		/* the certificate, the key, the relays */
struct srv_tls_conn;	/* one connection's TLS session */

/*
 * Loads the certificate chain and key (PEM). Returns 0 or -EINVAL with the
 * file and OpenSSL's reason logged, or -ENOMEM.
 */
int srv_tls_create(const char *cert, const char *key, struct ev_loop *loop,
		   int send_buffer, struct srv_tls **out);

/* Closes every relay (lws sees its end close) and frees the context. */
void srv_tls_destroy(struct srv_tls *t);

/* A server-side session on the accepted socket `fd`; NULL if no memory. */
struct srv_tls_conn *srv_tls_conn_create(struct srv_tls *t, int fd);

/* Frees the session (not the socket). */
void srv_tls_conn_destroy(struct srv_tls_conn *c);

/*
 * recv(2) and send(2) through TLS; the handshake happens on the first
 * calls. > 0: bytes; 0: the peer closed (read only); -1 with errno EAGAIN
 * (srv_tls_conn_wants_write() then says whether it waits for the socket
 * to be writable rather than readable) or EPROTO for a TLS failure.
 */
ssize_t srv_tls_conn_read(struct srv_tls_conn *c, void *buf, size_t n);
ssize_t srv_tls_conn_write(struct srv_tls_conn *c, const void *buf,
			   size_t n);
bool srv_tls_conn_wants_write(const struct srv_tls_conn *c);

/* Bytes decrypted and not yet read (the socket may not be readable). */
size_t srv_tls_conn_pending(const struct srv_tls_conn *c);

/* Sends close_notify, without waiting for the peer's. */
void srv_tls_conn_close_notify(struct srv_tls_conn *c);

/*
 * Takes `c` and its socket `fd` into a relay and returns the other end of
 * it, for lws to adopt (lws then owns that descriptor). On failure (-errno)
 * `c` and `fd` are closed.
 */
int srv_tls_relay_take(struct srv_tls *t, struct srv_tls_conn *c, int fd);

/*
 * The client's address ("ip:port") of the relay whose lws end is `fd`, in
 * buf; false if `fd` is no relay's (then it is a plain connection).
 */
bool srv_tls_peer(const struct srv_tls *t, int fd, char *buf, size_t n);

/* Connections being relayed now. */
int srv_tls_relays(const struct srv_tls *t);

#endif
