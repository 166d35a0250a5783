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

/*
 * From now on receive this open opts.raw connection through the context's
 * io_uring (opts.uring): one multishot recv instead of an epoll report and
 * a recv() per arrival; lws still writes and closes it. Call it once the
 * big messages are in (a MeshInit: megabytes in 4 KiB buffers would cost
 * more than lws's 256 KiB reads). 0, or -ENOTSUP (no ring, not raw, not
 * open), -ENOMEM, -EBUSY (no submission entry): it stays on lws's reads.
 */
int wsc_fast_rx(struct wsc_conn *c);

/* opts.uring's counters since wsc_create_opts. */
struct wsc_uring_stats {
	uint64_t wakeups;	/* the eventfd woke the loop, work queued */
	uint64_t ticks;		/* the 1 ms timer ran the receives due */
	uint64_t enters;	/* io_uring_enter() calls */
	uint64_t cqes, bytes;	/* completions, bytes they received */
	uint64_t rearms;	/* multishots armed again (buffers ran out) */
};
/* False (and *st untouched) when the context has no ring. */
bool wsc_uring_stats(const struct wsc *ws, struct wsc_uring_stats *st);

/*
 * Sends in one batch (wsclient_batch.c): between begin and end, a message
 * wsc_send would write at once on an opts.raw connection (nothing queued
 * or buffered ahead of it, one message per connection) is queued as an
 * io_uring send, and the end submits them all with one io_uring_enter()
 * (per 1,024). Nothing of the loop may run between the two. Without
 * io_uring (an old kernel) both are no-ops and wsc_send writes at once.
 */
void wsc_batch_begin(struct wsc *ws);
void wsc_batch_end(struct wsc *ws);
struct wsc_batch_stats {
	uint64_t sends;		/* sends submitted in batches */
	uint64_t enters;	/* io_uring_enter() calls they took */
	uint64_t short_sends;	/* handed in part to lws_write() */
	uint64_t failed;	/* failed: the connection closed */
};
/* False (and *st zeroed) when no batch has had a ring. */
bool wsc_batch_stats(const struct wsc *ws, struct wsc_batch_stats *st);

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
