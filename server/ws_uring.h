/*
 * A publisher's frames received over io_uring instead of lws's recv() per
 * socket per wake-up (ws_uring.c). Service thread only.
 */
#ifndef SRV_WS_URING_H
#define SRV_WS_URING_H

#include <ev.h>
#include <stdbool.h>
#include <stddef.h>

#include "session.h"

struct srv_wsu;

/*
 * The ring and its loop watchers on `loop` (lws's). NULL when off: unless
 * OMOTE_WS_URING=1 (the default is lws's path), with OMOTE_IO_URING=0,
 * --deflate (its frames are lws's to inflate), or io_uring set-up failing
 * (logged); sessions then stay on lws's path.
 */
/*
 * What a session's frames are handed to: the WebSocket layer's
 * srv_ws_received (ws.h), srv_ws_heard and srv_ws_settle (ws_write.h),
 * which call this file's hooks in turn; main.c passes them, so that this
 * file includes neither header (no include cycle).
 */
struct srv_wsu_ops {
	void (*received)(struct srv_session *ss, const void *in, size_t len,
			 bool first, bool final, bool binary);
	void (*heard)(struct srv_session *ss);
	void (*settle)(struct srv_session *ss);
};

struct srv_wsu *srv_wsu_create(struct srv *s, struct ev_loop *loop,
			       const struct srv_wsu_ops *ops);
/* After lws_context_destroy() (every session CLOSED). NULL: no-op. */
void srv_wsu_destroy(struct srv_wsu *u);

/*
 * After a whole message on lws's path: an ACTIVE publisher is switched
 * before the loop next sleeps, if lws then holds no part of a frame.
 */
void srv_wsu_want(struct srv_session *ss);

/* From WRITEABLE: a pong or the echo of the peer's close owed on this
 * path. 1: written, 0: nothing owed, -1: close now. */
int srv_wsu_writeable(struct srv_session *ss);

/* Before lws starts its own close (WRITEABLE returning -1): the multishot
 * is cancelled and lws reads the socket again (the peer's close answer). */
void srv_wsu_release(struct srv_session *ss);

/* LWS_CALLBACK_CLOSED, before lws closes the fd: nothing of ours still
 * reads it (its file would stay open, and its number be reused). */
void srv_wsu_closed(struct srv_session *ss);

#endif
