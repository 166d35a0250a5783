/*
 * A stand-in for the few libwebsockets calls the server's protocol code
 * makes, so that fuzz_envelope can drive srv_ws_callback() with raw
 * WebSocket payloads and no socket: a connection is a struct lws the harness
 * owns, writes are captured, timers fire on a fake clock.
 */
#ifndef OM_LWS_FAKE_H
#define OM_LWS_FAKE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <libwebsockets.h>

struct lws_context {
	void *user;
};

struct lws {
	struct lws_context *ctx;
	char uri[256];
	bool binary, first, final;	/* the fragment being received */
	bool want_write;		/* lws_callback_on_writable() called */
	bool killed;			/* lws_set_timeout(..., KILL_ASYNC) */
	int close_status;		/* from lws_close_reason() */
	/* Called for each lws_write() on this connection. */
	void (*on_write)(struct lws *wsi, const uint8_t *buf, size_t len);
	void *user;
	bool refuse_writes;		/* lws_write() fails: a dead peer */
};

/* The fake clock, microseconds; starts at 1 s. */
void lws_fake_advance(lws_usec_t us);

/* Runs every timer whose time has come (each at most once per call). */
void lws_fake_run_timers(void);

/* Forgets every timer (between inputs, after everything is torn down). */
void lws_fake_reset_timers(void);

#endif
