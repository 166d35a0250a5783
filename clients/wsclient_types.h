/*
 * The types of the clients' WebSocket layer (wsclient.h): a header of
 * their own so that its lower files (wsclient_conn.c, wsclient_raw.c,
 * wsclient_uring.c, wsclient_batch.c) need nothing of wsclient.c, the
 * context and the public calls above them.
 */
#ifndef OM_WSCLIENT_TYPES_H
#define OM_WSCLIENT_TYPES_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <libwebsockets.h>

#define WSC_PRE LWS_PRE		/* headroom every send buffer reserves */
#define WSC_MESSAGE_MAX (64u << 20)	/* default receive bound, bytes */

struct wsc;
struct wsc_conn;

/* Callbacks of one connection; `user` is the pointer given to wsc_open. */
struct wsc_ops {
	/* The WebSocket is up (again, after a reconnect): send Hello. */
	void (*open)(struct wsc_conn *c, void *user);
	/* One complete binary message, borrowed for the call. */
	void (*message)(struct wsc_conn *c, const uint8_t *buf, size_t len,
			void *user);
	/* Connecting failed or the connection dropped; `why` says how.
	 * retrying: a reconnect is scheduled. Otherwise the connection is
	 * finished (it stays allocated until wsc_destroy). */
	void (*closed)(struct wsc_conn *c, const char *why, bool retrying,
		       void *user);
	/* All queued messages were written (may be NULL). */
	void (*drained)(struct wsc_conn *c, void *user);
	/* May be NULL. Called with the first bytes of each message (at least
	 * one): false means do not assemble it; ->message then gets only its
	 * first WSC_HEAD bytes (or fewer) once it has all arrived. For load
	 * tests that need to know a megabyte set-up came, not its contents. */
	bool (*assemble)(struct wsc_conn *c, const uint8_t *head, size_t len,
			 void *user);
};

#define WSC_HEAD 64

/* Options of the whole context. */
struct wsc_opts {
	bool deflate;		/* offer permessage-deflate (RFC 7692) */
	bool epoll;		/* lws on a libev epoll loop, not poll() */
	bool uring;		/* with epoll: wsc_fast_rx() receives over
				 * io_uring (wsclient_uring.c); unavailable
				 * (old kernel): a note, and the plain path */
};

struct wsc_conn_opts {
	const char *url;	/* ws[s]://host[:port][/prefix], http[s] too */
	const char *path;	/* appended to the url's path: /v1/avatars/x */
	bool reconnect;		/* retry with backoff after a drop */
	unsigned max_retries;	/* 0: forever (while reconnect) */
	size_t max_message;	/* receive bound, bytes; 0: WSC_MESSAGE_MAX */
	size_t max_queue;	/* queued sends before -ENOBUFS; 0: 64 */
	bool raw;		/* own framing on a RAW socket: ws:// only, no
				 * extensions, several times lws's receive
				 * throughput (wsclient.c says why) */
};

/* Per-connection counters (bytes are WebSocket payload bytes). */
struct wsc_counters {
	uint64_t bytes_in, bytes_out, messages_in, messages_out;
	unsigned connects, failures;	/* established / failed or dropped */
};

/* A timer on the loop; embed it and use container_of-style casts. */
struct wsc_timer {
	lws_sorted_usec_list_t sul;	/* first: the callback casts back */
	struct wsc *ws;
	void (*fn)(struct wsc_timer *t);
};

#endif
