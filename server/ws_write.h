/*
 * The write path of an omote.v1 session (ws_write.c), called by the protocol
 * callback (ws.c). Service thread only.
 */
#ifndef SRV_WS_WRITE_H
#define SRV_WS_WRITE_H

#include "session.h"

/* LWS_CALLBACK_SERVER_WRITEABLE: one write. 0, or -1 to close. */
int srv_ws_writeable(struct srv_session *ss);

/* A viewer's newest output may have changed: write it now or ask for
 * WRITEABLE. */
void srv_ws_kick(struct srv_session *ss);

/* The fan-out's completion of a batched send (fanout.h's srv_fanout_done_fn):
 * the rest of a partial one handed to lws, a failed one's session closed. */
void srv_ws_fanout_done(void *user, void *keep, const uint8_t *buf,
			size_t len, int res);
/* fanout.h's srv_fanout_wake_fn: lws_cancel_service() of the srv at s
 * (thread-safe); the loop's LWS_CALLBACK_EVENT_WAIT_CANCELLED reaps. */
void srv_ws_fanout_wake(void *s);
/* LWS_CALLBACK_CLOSED, before lws closes the socket: waits for a frame of
 * ss's still in flight on a fan-out thread (its fd must not be reused). */
void srv_ws_closing(struct srv_session *ss);
/* Before lws writes to ss itself (the echo of a peer's close): a frame in
 * flight completes first, the rest of a short one handed to lws. */
void srv_ws_settle(struct srv_session *ss);

/*
 * The idle policy (--idle-timeout), lws's connection validity done here:
 * a peer silent for idle_timeout_s is pinged, and dropped when it stays
 * silent as long again. srv_ws_heard: a frame (a message or a PONG) came.
 * srv_ws_keepalive: from the sweep, each session. lws's own keeps one timer
 * per connection in a sorted list, an O(n) insertion each time one is
 * re-armed: with 10,000 viewers that was 75 % of the server's CPU.
 */
void srv_ws_heard(struct srv_session *ss);
void srv_ws_keepalive(struct srv_session *ss, lws_usec_t now);

#endif
