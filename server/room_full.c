/*
 * The full-grid warp of an avatar's FRAME viewers (see room.h): built in a
 * worker on demand, installed between synthesis jobs, dropped after
 * --frame-idle-s without FRAME viewers. Service thread (the build on a
 * worker).
 */
#include "config.h"

#include <stdlib.h>

#include "core/warp.h"

#include "log.h"
#include "omote.pb-c.h"
#include "room.h"
#include "worker.h"

struct full_job {
	struct srv_job job;
	struct srv_avatar *a;
	const struct srv_engine *engine;	/* a's, read-only meanwhile */
	struct om_warp *warp;
	int rc;
	char msg[256];
};

static void
full_run(struct srv_job *job, struct srv_ring *ring)
{
	struct full_job *j = (struct full_job *)job;

	j->rc = srv_engine_full_build(j->engine, &j->warp, j->msg,
				      sizeof(j->msg));
}

/* Period of the drop check: a quarter of the idle time, 0.25 .. 10 s. */
static lws_usec_t
full_check_period(const struct srv *s)
{
	lws_usec_t us = (lws_usec_t)s->opt.frame_idle_s * LWS_US_PER_SEC / 4;

	return us < LWS_US_PER_SEC / 4 ? LWS_US_PER_SEC / 4 :
		us > 10 * LWS_US_PER_SEC ? 10 * LWS_US_PER_SEC : us;
}

static void full_check(lws_sorted_usec_list_t *sul);

void
srv_avatar_full_install(struct srv_avatar *a, struct om_warp *warp)
{
	srv_engine_full_set(a->engine, warp);
	a->frame_gone_since = 0;
	lws_sul_schedule(a->srv->ctx, 0, &a->full_check, full_check,
			 full_check_period(a->srv));
}

static void
full_check(lws_sorted_usec_list_t *sul)
{
	struct srv_avatar *a = lws_container_of(sul, struct srv_avatar,
						full_check);
	struct srv *s = a->srv;
	lws_usec_t now = lws_now_usecs();

	if (!a->engine || !srv_engine_has_full(a->engine))
		return;
	if (a->viewers[OMOTE__V1__MODE__FRAME] > 0) {
		a->frame_gone_since = 0;
	} else if (!a->frame_gone_since) {
		a->frame_gone_since = now;
	} else if (now - a->frame_gone_since >=
		   (lws_usec_t)s->opt.frame_idle_s * LWS_US_PER_SEC &&
		   !a->busy) {
		/* Nothing uses it between jobs: the avatar's synth remakes
		 * its full synth if the warp comes back. */
		srv_engine_full_set(a->engine, NULL);
		srv_info("avatar %s: full-grid warp dropped (no FRAME viewer "
			 "for %d s)", a->id, s->opt.frame_idle_s);
		return;
	}
	lws_sul_schedule(s->ctx, 0, &a->full_check, full_check,
			 full_check_period(s));
}

static void
full_done(struct srv_job *job)
{
	struct full_job *j = (struct full_job *)job;
	struct srv_avatar *a = j->a;

	a->full_building = false;
	if (job->cancelled || !a->listed || j->rc < 0) {
		if (j->rc < 0 && !job->cancelled)
			srv_err("avatar %s: full-grid warp failed: %s", a->id,
				j->msg);
		om_warp_destroy(j->warp);
	} else {
		srv_info("avatar %s: full-grid warp for FRAME built (%zu "
			 "vertices, Psi %.1f MB, %.0f ms)", a->id,
			 om_warp_region_size(j->warp),
			 om_warp_psi_bytes(j->warp) / 1e6, job->seconds * 1e3);
		if (a->busy) {
			a->full_pending = j->warp;	/* synth_done installs */
		} else {
			srv_avatar_full_install(a, j->warp);
			srv_avatar_request(a);
		}
	}
	srv_avatar_unref(a);
	free(j);
}

void
srv_avatar_full_start(struct srv_avatar *a)
{
	struct full_job *j;

	if (a->full_building || a->full_pending)
		return;
	j = calloc(1, sizeof(*j));
	if (!j)
		abort();
	j->job.run = full_run;
	j->job.done = full_done;
	j->a = a;
	j->engine = a->engine;
	a->full_building = true;
	srv_avatar_ref(a);
	srv_pool_submit(a->srv->pool, &j->job);
}
