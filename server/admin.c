/*
 * Enrolment and deletion (see admin.h). An enrolment is acknowledged only
 * after srv_store_put() returned, so an acknowledged profile survives any
 * crash; tokens are made here and only their hashes leave this file.
 */
#include "config.h"

#include <errno.h>
#include <malloc.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "admin.h"
#include "auth.h"
#include "engine.h"
#include "envelope.h"
#include "id.h"
#include "log.h"
#include "propose.h"
#include "room.h"
#include "store.h"
#include "worker.h"

struct admin_job {
	struct srv_job job;
	struct srv *srv;
	uint64_t session;
	bool delete;
	struct srv_profile p;
	const struct om_model *model;
	char publish[SRV_TOKEN_LEN + 1], view[SRV_TOKEN_LEN + 1];
	struct srv_engine *engine;
	struct srv_msg *mesh_init, *basis_init;
	int rc, code;
	char msg[256];
	size_t held;		/* bytes counted in srv.enroll_bytes */
};

/* Ids with an admin command running: refused a second one meanwhile. */
static bool
busy(struct srv *s, const char *id)
{
	for (struct srv_session *ss = s->sessions; ss; ss = ss->next)
		if (ss->kind == SRV_SESSION_ADMIN &&
		    ss->state == SRV_SESSION_BUSY && !strcmp(ss->path_id, id))
			return true;
	return false;
}

/* A Progress report on its way from the worker to the admin session. */
struct progress_job {
	struct srv_job job;
	struct srv *srv;
	uint64_t session;
	char stage[16];
	float fraction;
};

static void
progress_done(struct srv_job *job)
{
	struct progress_job *p = (struct progress_job *)job;
	struct srv_session *ss = srv_session_find(p->srv, p->session);

	if (ss && !job->cancelled)
		srv_session_send(ss, srv_codec_progress(p->stage, p->fraction));
	free(p);
}

static void
progress(void *user, const char *stage, float fraction)
{
	struct admin_job *j = user;
	struct progress_job *p = calloc(1, sizeof(*p));

	if (!p)
		return;		/* a report less */
	p->job.done = progress_done;
	p->srv = j->srv;
	p->session = j->session;
	snprintf(p->stage, sizeof(p->stage), "%s", stage);
	p->fraction = fraction;
	srv_pool_post(j->srv->pool, &p->job);
}

static void
admin_run(struct srv_job *job, struct srv_ring *ring)
{
	struct admin_job *j = (struct admin_job *)job;

	if (j->delete) {
		j->rc = srv_store_delete(j->srv->store, ring, j->p.id);
		return;
	}
	j->rc = srv_engine_create(&j->p, j->model, j->srv->opt.view_vertices,
				  progress, j, &j->engine, &j->code, j->msg,
				  sizeof(j->msg));
	if (j->rc < 0) {
		/* a refused scan's hundreds of MB go back to the system, not
		 * to this worker's arena (issue 23, finding 3) */
		malloc_trim(0);
		return;
	}
	if (!j->srv->opt.folds)
		srv_engine_drop_crease(j->engine);
	j->mesh_init = srv_codec_mesh_init(j->engine, false);
	j->basis_init = srv_codec_mesh_init(j->engine, true);
	if (!j->mesh_init || !j->basis_init) {
		j->rc = -ENOMEM;
		j->code = OMOTE__V1__ERROR_CODE__INTERNAL;
		snprintf(j->msg, sizeof(j->msg), "out of memory");
		return;
	}
	progress(j, "store", 0.9f);
	j->rc = srv_store_put(j->srv->store, ring, &j->p);
	if (j->rc < 0) {
		j->code = OMOTE__V1__ERROR_CODE__STORE_FAILED;
		snprintf(j->msg, sizeof(j->msg), "could not store avatar '%s': "
			 "%s; nothing changed", j->p.id, strerror(-j->rc));
	}
}

static void
install(struct srv *s, struct admin_job *j)
{
	struct srv_avatar *old = srv_avatar_find(s, j->p.id), *a;

	if (old) {
		srv_session_evict(s, old,
				  OMOTE__V1__ERROR_CODE__UNKNOWN_AVATAR,
				  "the avatar was re-enrolled; reconnect "
				  "with its new token");
		srv_avatar_unlist(old);
	}
	a = srv_avatar_new(s, j->p.id);
	snprintf(a->publish_hash, sizeof(a->publish_hash), "%s",
		 j->p.publish_hash);
	snprintf(a->view_hash, sizeof(a->view_hash), "%s", j->p.view_hash);
	snprintf(a->domain, sizeof(a->domain), "%s", j->p.domain);
	a->engine = j->engine;
	srv_engine_geometry(a->engine, &a->geo);
	a->mesh_init = j->mesh_init;
	a->basis_init = j->basis_init;
	a->state = SRV_AVATAR_READY;
	j->engine = NULL;
	j->mesh_init = j->basis_init = NULL;
	s->metrics.avatars++;
	s->metrics.enrolments++;
}

static void
admin_done(struct srv_job *job)
{
	struct admin_job *j = (struct admin_job *)job;
	struct srv *s = j->srv;
	struct srv_session *ss = srv_session_find(s, j->session);
	struct srv_avatar *a;

	if (job->cancelled) {
		j->rc = -ECANCELED;
		j->code = OMOTE__V1__ERROR_CODE__SHUTTING_DOWN;
		snprintf(j->msg, sizeof(j->msg), "shutting down");
	}
	if (j->delete && j->rc == 0) {
		a = srv_avatar_find(s, j->p.id);
		if (a) {
			srv_session_evict(s, a,
					  OMOTE__V1__ERROR_CODE__UNKNOWN_AVATAR,
					  "the avatar was deleted");
			srv_avatar_unlist(a);
		}
		s->metrics.deletions++;
		srv_info("avatar %s: deleted", j->p.id);
	} else if (j->delete) {
		j->code = j->rc == -ENOENT ?
			OMOTE__V1__ERROR_CODE__UNKNOWN_AVATAR :
			OMOTE__V1__ERROR_CODE__STORE_FAILED;
		snprintf(j->msg, sizeof(j->msg), "%s '%s'",
			 j->rc == -ENOENT ? "no avatar enrolled under" :
			 "could not delete", j->p.id);
	} else if (j->rc == 0) {
		install(s, j);
		a = srv_avatar_find(s, j->p.id);
		srv_info("avatar %s: enrolled (%zu vertices, %zu moving, "
			 "%.0f ms)", j->p.id, a->geo.vertex_count,
			 a->geo.region_vertices, job->seconds * 1e3);
	}
	if (ss) {
		ss->state = SRV_SESSION_ACTIVE;
		if (j->rc < 0)
			srv_session_error(ss, j->code, false, "%s", j->msg);
		else if (j->delete)
			srv_session_send(ss, srv_codec_deleted(j->p.id));
		else {
			a = srv_avatar_find(s, j->p.id);
			srv_session_send(ss, srv_codec_enrolled(j->p.id,
				j->publish, j->view, a->geo.region_vertices,
				a->geo.psi_bytes, job->seconds * 1e3));
		}
	}
	s->enroll_bytes -= j->held;
	srv_engine_destroy(j->engine);
	srv_msg_unref(j->mesh_init);
	srv_msg_unref(j->basis_init);
	srv_profile_fini(&j->p);
	free(j);
}

static bool
admin_ok(struct srv_session *ss, const char *token)
{
	if (srv_token_matches(token, ss->srv->admin_hash)) {
		srv_session_authenticated(ss);
		return true;
	}
	srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_TOKEN, true,
			  "admin_token is not this server's admin token");
	return false;
}

static bool
id_ok(struct srv_session *ss, const char *id)
{
	if (!om_avatar_id_valid(id, strlen(id))) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_AVATAR_ID,
				  false, "avatar id '%.80s' is not 1..64 of "
				  "[a-z0-9_-]", id);
		return false;
	}
	if (!strcmp(id, "demo")) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_AVATAR_ID,
				  false, "avatar id 'demo' is reserved for the "
				  "built-in demo avatar");
		return false;
	}
	if (busy(ss->srv, id)) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__ENROLL_FAILED,
				  false, "a command on '%s' is already "
				  "running", id);
		return false;
	}
	return true;
}

static void
submit(struct srv_session *ss, struct admin_job *j)
{
	j->job.run = admin_run;
	j->job.done = admin_done;
	j->job.bulk = true;	/* running avatars keep a worker */
	j->srv = ss->srv;
	j->session = ss->id;
	ss->state = SRV_SESSION_BUSY;
	snprintf(ss->path_id, sizeof(ss->path_id), "%s", j->p.id);
	srv_pool_submit(ss->srv->pool, &j->job);
}

static void
enroll(struct srv_session *ss, const Omote__V1__Enroll *m)
{
	struct admin_job *j;

	if (!admin_ok(ss, m->admin_token) || !id_ok(ss, m->avatar))
		return;
	if (!m->scan.len) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_SCAN, false,
				  "Enroll.scan is empty");
		return;
	}
	if (!m->landmarks[0]) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_LANDMARKS,
				  false, "Enroll.landmarks is empty");
		return;
	}
	if (m->request_id[0] &&
	    !srv_request_id_valid(m->request_id, strlen(m->request_id))) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_MESSAGE, false,
				  "Enroll.request_id '%.64s' is not 1..%d "
				  "printable ASCII characters", m->request_id,
				  SRV_REQUEST_ID_MAX);
		return;
	}
	if (srv_domain_check(m->domain) < 0) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_MESSAGE, false,
				  "Enroll.domain '%.32s': expected \"image\" "
				  "or \"cartesian\"", m->domain);
		return;
	}
	j = calloc(1, sizeof(*j));
	if (!j)
		abort();
	snprintf(j->p.id, sizeof(j->p.id), "%s", m->avatar);
	snprintf(j->p.domain, sizeof(j->p.domain), "%s",
		 m->domain[0] ? m->domain : "image");
	j->p.scan = malloc(m->scan.len);
	j->p.landmarks = strdup(m->landmarks);
	j->p.model = m->model[0] ? strdup(m->model) : NULL;
	if (m->request_id[0]) {
		const unsigned char *k = srv_store_secret(ss->srv->store);

		srv_token_derive(k, "publish", j->p.id, m->request_id,
				 j->publish);
		srv_token_derive(k, "view", j->p.id, m->request_id, j->view);
	} else if (srv_token_new(j->publish) < 0 ||
		   srv_token_new(j->view) < 0) {
		j->publish[0] = '\0';
	}
	if (!j->p.scan || !j->p.landmarks || (m->model[0] && !j->p.model) ||
	    !j->publish[0]) {
		srv_profile_fini(&j->p);
		free(j);
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__INTERNAL, false,
				  "out of memory");
		return;
	}
	memcpy(j->p.scan, m->scan.data, m->scan.len);
	j->p.scan_len = m->scan.len;
	j->p.landmarks_len = strlen(m->landmarks);
	j->p.model_len = j->p.model ? strlen(j->p.model) : 0;
	srv_token_hash(j->publish, j->p.publish_hash);
	srv_token_hash(j->view, j->p.view_hash);
	j->model = ss->srv->have_model ? &ss->srv->model : NULL;
	/* with the receive buffers, bounded by --max-enroll-total */
	j->held = j->p.scan_len + j->p.landmarks_len + j->p.model_len;
	ss->srv->enroll_bytes += j->held;
	srv_info("session %llu: enrolling '%s' (%zu bytes of scan)",
		 (unsigned long long)ss->id, j->p.id, j->p.scan_len);
	submit(ss, j);
}

static void
delete(struct srv_session *ss, const Omote__V1__Delete *m)
{
	struct admin_job *j;

	if (!admin_ok(ss, m->admin_token) || !id_ok(ss, m->avatar))
		return;
	j = calloc(1, sizeof(*j));
	if (!j)
		abort();
	j->delete = true;
	snprintf(j->p.id, sizeof(j->p.id), "%s", m->avatar);
	submit(ss, j);
}

void
srv_admin_message(struct srv_session *ss, const Omote__V1__Envelope *env)
{
	if (ss->state == SRV_SESSION_BUSY) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__UNEXPECTED_MESSAGE,
				  true, "%s while the previous command runs: "
				  "wait for its answer",
				  om_envelope_case_name(env));
		return;
	}
	switch (env->msg_case) {
	case OMOTE__V1__ENVELOPE__MSG_ENROLL:
		enroll(ss, env->enroll);
		break;
	case OMOTE__V1__ENVELOPE__MSG_DELETE:
		delete(ss, env->delete_);
		break;
	case OMOTE__V1__ENVELOPE__MSG_PROPOSE:
		if (admin_ok(ss, env->propose->admin_token))
			srv_propose(ss, env->propose);
		break;
	default:
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__UNEXPECTED_MESSAGE,
				  true, "%s on /v1/admin: expected Enroll, "
				  "Delete or Propose", om_envelope_case_name(env));
	}
}
