/*
 * The omote.v1 protocol callback (ws.c): what main.c hands lws, and the
 * sweep and shutdown of the WebSocket sessions. Service thread only.
 */
#ifndef SRV_WS_H
#define SRV_WS_H

#include <stdbool.h>
#include <stddef.h>

#include <libwebsockets.h>

#include "server.h"

struct srv_session;

/* The protocol callback of omote.v1; other reasons go to HTTP (http.h). */
int srv_ws_callback(struct lws *wsi, enum lws_callback_reasons reason,
		    void *user, void *in, size_t len);

/*
 * A piece of a client message's payload, from lws's LWS_CALLBACK_RECEIVE or
 * ws_uring.c's own framing: `first` piece of the message, `final` its end,
 * `binary` its opcode. Assembled, checked and handled as one path.
 */
void srv_ws_received(struct srv_session *ss, const void *in, size_t len,
		     bool first, bool final, bool binary);

/* Starts the periodic sweep of slow consumers. */
void srv_ws_start(struct srv *s);

/* Sends SHUTTING_DOWN to every session and closes it. */
void srv_ws_shutdown(struct srv *s);

#endif
