/*
 * The omote.v1 protocol callback (ws.c): what main.c hands lws, and the
 * sweep and shutdown of the WebSocket sessions. Service thread only.
 */
#ifndef SRV_WS_H
#define SRV_WS_H

#include <stddef.h>

#include <libwebsockets.h>

#include "server.h"

struct srv_session;

/* The protocol callback of omote.v1; other reasons go to HTTP (http.h). */
int srv_ws_callback(struct lws *wsi, enum lws_callback_reasons reason,
		    void *user, void *in, size_t len);

/* Starts the periodic sweep of slow consumers. */
void srv_ws_start(struct srv *s);

/* Sends SHUTTING_DOWN to every session and closes it. */
void srv_ws_shutdown(struct srv *s);

#endif
