/*
 * /v1/admin: Enroll, Delete and Propose (propose.h) with the admin token. Validation,
 * precomputation and the durable store write run on a worker; the service
 * thread then swaps the avatar in the registry and answers.
 */
#ifndef SRV_ADMIN_H
#define SRV_ADMIN_H

#include "omote.pb-c.h"
#include "session.h"

/* Handles one decoded message on an admin session. */
void srv_admin_message(struct srv_session *ss, const Omote__V1__Envelope *env);

#endif
