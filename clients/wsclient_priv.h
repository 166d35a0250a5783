/*
 * What the files of clients/' WebSocket layer share and nothing outside
 * them includes: the connection and the context. The layers, each calling
 * only the ones below it: wsclient.c (the context, connecting, the public
 * calls); wsclient_raw.c (opts.raw: RFC 6455 framing of our own);
 * wsclient_uring.c and wsclient_batch.c (io_uring receives and sends);
 * wsclient_conn.c (the omote.v1 protocol, the send queue, the received
 * message, the loss of a wsi).
 */
#ifndef OM_WSCLIENT_PRIV_H
#define OM_WSCLIENT_PRIV_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "wsclient_types.h"


struct msg {
	struct msg *next;	/* conn.queue */
	uint8_t *buf;		/* WSC_PRE + len */
	size_t len, done;	/* done: bytes written so far */
};

struct wsc_arm;
struct wsc_uring;
struct wsc_batch;

struct wsc_conn {
	/*
	 * What an output read over io_uring touches comes first, in the
	 * first three cache lines (omote load: 10,000 connections, each
	 * touched once per output, a cache miss each line), and what a send
	 * reads in the first four (a publisher's, once a period: wsc_prefetch):
	 * the handshake's and control frames' buffers come after.
	 */
	struct wsc_conn *next;	/* wsc.conns */
	struct wsc *ws;
	const struct wsc_ops *ops;
	void *user;
	struct wsc_conn_opts opts;
	struct lws *wsi;	/* NULL while not connected */
	bool open, closing, finished, error_reported;
	bool batched;		/* a frame in the open wsc_batch */
	bool fixed;		/* its socket is in the batch ring's file
				 * table, at index fixed_fd (wsclient_batch.c) */
	int fixed_fd;
	/* opts.raw: wsclient_raw.c's RFC 6455 framing on an lws RAW socket */
	bool hs_sent, hs_done, pong_due, close_due;	/* close_due: echo */
	bool in_payload, f_fin, in_msg;
	int f_op;
	size_t fh_len;
	uint64_t f_left;	/* payload bytes of this frame still to come */
	uint8_t fh[14];		/* frame header being read */
	struct wsc_counters counters;
	uint8_t *rx;		/* message being received */
	size_t rx_len, rx_cap;
	bool rx_overflow;
	bool rx_decided, rx_skip;	/* ops->assemble asked; said no */
	char *url, *path, *host, *hostport;
	int port;
	bool tls;
	struct msg *head, *tail;
	size_t queued;
	unsigned retries;
	uint64_t backoff_us;
	struct wsc_timer retry;
	char close_why[160];
	char hs[2048];		/* the server's handshake response */
	char hs_accept[32];	/* the Sec-WebSocket-Accept it must carry */
	size_t hs_len;
	uint8_t ctl[125];	/* control frame payload (ping, close) */
	size_t ctl_len;
	uint8_t pong[125];	/* the ping's payload, for the pong due: a
				 * frame read before WRITEABLE reuses ctl */
	size_t pong_len;
	struct wsc_arm *arm;	/* wsc_fast_rx: its multishot recv */
	bool rx_failed;		/* that receive failed: close at WRITEABLE */
};

struct wsc {
	struct lws_context *ctx;
	struct wsc_conn *conns;
	bool stop, destroying;
	struct ev_loop *loop;	/* opts.epoll: lws runs on it */
	void *loops[1];		/* info.foreign_loops */
	struct wsc_uring *uring;	/* opts.uring (wsclient_uring.c) */
	struct wsc_batch *batch;	/* wsc_batch_begin (wsclient_batch.c) */
	void (*wake_fn)(void *arg);
	void *wake_arg;
	/* wsclient.c's: reconnect c later (wsc__lost, in wsclient_conn.c, is
	 * below the connecting it would otherwise call) */
	void (*retry)(struct wsc_conn *c);
};

/* wsclient_conn.c */
void wsc__queue_clear(struct wsc_conn *c);
/* The wsi is gone (or never came): tell the owner, maybe ws->retry(c). */
void wsc__lost(struct wsc_conn *c, const char *why);
/* Appends to the message being received (ops->assemble, the size bound). */
int wsc__rx_append(struct wsc_conn *c, const void *in, size_t len);
/* A whole message is in c->rx: hand it over, reset for the next. */
void wsc__deliver(struct wsc_conn *c);
/* A whole message still in the bytes read (one unfragmented frame):
 * handed over from there, not copied. -1: above opts.max_message. */
int wsc__deliver_whole(struct wsc_conn *c, const uint8_t *buf, size_t len);
/* After a write: drop the head message if it is done, ask for more. */
void wsc__written(struct wsc_conn *c, struct lws *wsi, bool head_done);
/* The "omote.v1" protocol's lws callback; the raw one's, for the rest. */
int wsc__callback(struct lws *wsi, enum lws_callback_reasons reason,
		  void *user, void *in, size_t len);

/* wsclient_uring.c */
/* What the ring hands the bytes it received for an open opts.raw
 * connection: wsclient_raw.c's parser. -1: close it (c->close_why). */
typedef int (*wsc_rx_fn)(struct wsc_conn *c, const uint8_t *in, size_t len);
/* opts.uring: the context's ring on ws->loop, handing what it receives to
 * rx; a negative errno when the kernel lacks what it needs. */
int wsc__uring_new(struct wsc *ws, wsc_rx_fn rx, struct wsc_uring **out);
void wsc__uring_free(struct wsc_uring *u);
/* The connection's wsi is going: its multishot is cancelled, the data
 * still to come dropped. */
void wsc__uring_disarm(struct wsc_conn *c);

/* wsclient_raw.c */
/* Bytes received for an open opts.raw connection outside lws's reads
 * (wsclient_uring.c, as its wsc_rx_fn): its frames parsed. -1: close it
 * (c->close_why). */
int wsc__raw_rx(struct wsc_conn *c, const uint8_t *in, size_t len);
/*
 * wsc_send on an opts.raw connection with nothing ahead of `buf` (no queue,
 * no control frame or close due, nothing lws buffered) and no drained
 * callback: written at once, as one frame, instead of queued for a
 * WRITEABLE (whose epoll_ctl() to add POLLOUT and then drop it, and the
 * wake-up between, cost a publisher at 30 Hz more than its send). Takes
 * buf unless it returns 0 (queue it). 1: written, -1: the write failed.
 */
#define WSC_RAW_NOW_MAX 65536
int wsc__raw_send_now(struct wsc_conn *c, uint8_t *buf, size_t len);
/* The "omote.raw" protocol's lws callback. */
int wsc__raw_callback(struct lws *wsi, enum lws_callback_reasons reason,
		      void *user, void *in, size_t len);

/* wsclient_batch.c */
/* The open batch takes c's frame (at `frame`, len bytes, inside buf,
 * which it frees): 1; 0 when no batch is open (write it now). */
int wsc__batch_add(struct wsc_conn *c, uint8_t *buf, const uint8_t *frame,
		   size_t len);
void wsc__batch_free(struct wsc *ws);
/* c's socket is about to close: out of the batch ring's file table, which
 * would otherwise hold it open. */
void wsc__batch_forget(struct wsc_conn *c);

#endif
