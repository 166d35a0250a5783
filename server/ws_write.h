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

#endif
