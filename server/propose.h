/*
 * Propose on /v1/admin (proto/omote.proto): a head mesh or an OpenEXR scan
 * made ready to enrol, with the 11 proposed (or given) landmarks and the
 * six expressions as previews, for the web client's enrolment page. Fields
 * checked here, the work on the worker pool (bulk), the Proposal or a
 * non-fatal Error sent from the service thread.
 */
#ifndef SRV_PROPOSE_H
#define SRV_PROPOSE_H

#include "omote.pb-c.h"
#include "session.h"

void srv_propose(struct srv_session *ss, const Omote__V1__Propose *m);

#endif
