/*
 * The clients' WebSocket layer over libwebsockets 4.1: one lws context and
 * event loop, many connections, binary messages of subprotocol omote.v1,
 * bounded send queues written only from LWS_CALLBACK_CLIENT_WRITEABLE, and
 * reconnection with exponential backoff. Single-threaded: every call here
 * runs on the thread that calls wsc_run(), except wsc_wake().
 */
#ifndef OM_WSCLIENT_H
#define OM_WSCLIENT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <libwebsockets.h>

#include "wsclient_batch.h"
#include "wsclient_types.h"
#include "wsclient_uring.h"

/* One context for the process. Returns 0, -ENOMEM or -EIO (lws failed). */
int wsc_create(struct wsc **out);
/* The same with options (NULL: the defaults). */
int wsc_create_opts(const struct wsc_opts *opts, struct wsc **out);

/* Closes every connection and frees everything; NULL is a no-op. */
void wsc_destroy(struct wsc *ws);

/*
 * Starts a connection (asynchronously: the ops report the outcome). The
 * connection belongs to `ws`. Returns 0, -EINVAL (bad url, with a message
 * on stderr), -EPROTONOSUPPORT (raw with wss://, with a message) or
 * -ENOMEM.
 */
int wsc_open(struct wsc *ws, const struct wsc_conn_opts *opts,
	     const struct wsc_ops *ops, void *user, struct wsc_conn **out);

/*
 * Queues one binary message. Takes ownership of `buf`, which holds WSC_PRE
 * bytes of headroom followed by `len` bytes (om_envelope_pack with headroom WSC_PRE).
 * Messages above 64 KiB go out as fragments, one per writeable callback.
 * With opts.raw a message nothing is ahead of is written at once. Returns
 * 0, -ENOTCONN (not open; buf freed), -ENOBUFS (queue full; buf freed) or
 * -EIO (that immediate write failed: the connection is going; buf freed).
 */
int wsc_send(struct wsc_conn *c, uint8_t *buf, size_t len);

/*
 * Closes after the queue drains, without reconnecting. When not connected
 * (waiting to retry) the connection finishes at once and ops->closed runs.
 */
void wsc_close(struct wsc_conn *c);

/* The session on this connection was accepted (e.g. Welcome arrived):
 * the next drop starts the backoff from its shortest delay again. A server
 * that accepts the socket but refuses the session keeps backing off. */
void wsc_session_ok(struct wsc_conn *c);

/* Asks the cache early for what a wsc_send on c will read (a caller that
 * sends on thousands of connections in a row, a miss each otherwise). */
void wsc_prefetch(const struct wsc_conn *c);

bool wsc_is_open(const struct wsc_conn *c);
size_t wsc_queued(const struct wsc_conn *c);
/* Bytes of the message being written that are already out (progress). */
size_t wsc_sending_done(const struct wsc_conn *c);
const struct wsc_counters *wsc_counters(const struct wsc_conn *c);
/* Bytes on the wire (TCP_INFO: received, and sent and acknowledged) of the
 * open socket: frames, headers and compression included. 0 or -ENOTCONN. */
int wsc_tcp_bytes(const struct wsc_conn *c, uint64_t *in, uint64_t *out);

/* Runs the loop until wsc_stop(). Returns 0. */
int wsc_run(struct wsc *ws);
void wsc_stop(struct wsc *ws);

/* May be called from any thread: wakes the loop, which calls `fn(arg)`. */
void wsc_set_wake(struct wsc *ws, void (*fn)(void *arg), void *arg);
void wsc_wake(struct wsc *ws);

/* Arms (or re-arms) t to run t->fn after `delay_us` on the loop. */
void wsc_timer_start(struct wsc *ws, struct wsc_timer *t, uint64_t delay_us,
		     void (*fn)(struct wsc_timer *t));
void wsc_timer_stop(struct wsc_timer *t);

/* Monotonic microseconds (the clock of client_time_us and of timers). */
uint64_t wsc_now_us(void);

/*
 * Checks that every address `url`'s host resolves to is loopback
 * (127.0.0.0/8 or ::1). Returns 0, -EPERM (with a message naming the
 * address) or -EINVAL (bad url / does not resolve).
 */
int wsc_url_is_loopback(const char *url, char *why, size_t why_len);

#endif
