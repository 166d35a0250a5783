/*
 * Propose on /v1/admin (proto/omote.proto): a head mesh or an OpenEXR scan
 * made ready to enrol, with the 11 proposed (or given) landmarks and the
 * six expressions as previews, for the web client's enrolment page. The
 * admin token is checked before (admin.c), the other fields here; the
 * work runs on the worker pool (bulk), and the Proposal or a non-fatal
 * Error goes out from the service thread.
 */
#ifndef SRV_PROPOSE_H
#define SRV_PROPOSE_H

#include "omote.pb-c.h"
#include "session.h"

void srv_propose(struct srv_session *ss, const Omote__V1__Propose *m);

#endif
