/*
 * The front door: omote-server's own listening socket, in front of lws
 * (issue 23, findings 2 and 7). It accepts, reads each plain-HTTP request
 * head itself, answers what lws would only drop (414, 431, HEAD /healthz,
 * 400 for an upgrade without the omote.v1 subprotocol), and hands every
 * other connection, with the bytes read, to lws (lws_adopt_socket_vhost_
 * readbuf). Connections whose head has not arrived are "pending": at most
 * max_pending of them, each for at most handshake_timeout_s; a newcomer
 * beyond the limit, or beyond the open-file budget, closes the oldest. When
 * accept() fails for want of descriptors, accepting pauses (100 ms, doubling
 * to 1.6 s) instead of spinning. With a certificate, front.c terminates
 * TLS itself (front_tls.h) and all of the above holds inside TLS; lws then
 * speaks plain HTTP to a relay. Service thread only.
 */
#ifndef SRV_FRONT_H
#define SRV_FRONT_H

#include <stdbool.h>
#include <stdint.h>

#include "front_head.h"

struct ev_loop;
struct lws_vhost;

struct srv_front_options {
	const char *listen;	/* address, e.g. "127.0.0.1" or "::" */
	int port;		/* 0: any free port */
	const char *tls_cert, *tls_key;	/* PEM files; NULL: plain HTTP */
	int send_buffer;	/* SO_SNDBUF of a relayed TLS socket; 0: kernel */
	int max_pending;	/* connections without a complete head */
	int handshake_timeout_s;	/* a pending connection's life */
};

struct srv_front_stats {
	uint64_t accepted, adopted, refused, evicted, timed_out;
	uint64_t accept_pauses;	/* EMFILE, ENFILE, ENOBUFS, ENOMEM */
	int pending;
	int relays;		/* TLS connections relayed to lws */
};

struct srv_front;

/*
 * Binds and listens (not yet accepting). Returns 0 or -errno, logged with
 * the address.
 */
int srv_front_create(const struct srv_front_options *opt,
		     struct ev_loop *loop, struct srv_front **out);

/* Its TLS (front_tls.h), NULL without --tls-cert. */
struct srv_tls *srv_front_tls(const struct srv_front *f);

/* The port bound (the one asked, or the one the kernel chose for 0). */
int srv_front_port(const struct srv_front *f);

/* Starts accepting into `vh`. */
void srv_front_start(struct srv_front *f, struct lws_vhost *vh);

void srv_front_stats(const struct srv_front *f, struct srv_front_stats *st);

/*
 * Stops accepting and closes every pending connection and the listener;
 * TLS relays go on carrying what lws says until srv_front_destroy().
 */
void srv_front_stop(struct srv_front *f);

/* srv_front_stop(), then closes the relays (lws sees their ends close). */
void srv_front_destroy(struct srv_front *f);

#endif
