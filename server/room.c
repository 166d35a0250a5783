/*
 * Avatars, emotion state and the latest-wins synthesis loop (see room.h).
 * One job per avatar at a time: while it runs, new emotions only update
 * `cur` and set `dirty`, and the job's completion starts the next one with
 * the newest weights. So a publisher faster than synthesis is coalesced and
 * nothing queues up, whatever the message rate. A job takes the weights
 * when a worker starts it (srv_live), not when it is queued: behind other
 * avatars' jobs on a busy server it still shows the newest emotion. A
 * frame for COEFFS and BASIS viewers only is microseconds and runs at once
 * on the service thread instead (synth_submit).
 */
#include "config.h"

#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/warp.h"

#include "fanout.h"
#include "log.h"
#include "omote.pb-c.h"
#include "room.h"
#include "worker.h"

struct srv_avatar *
srv_avatar_find(struct srv *s, const char *id)
{
	for (struct srv_avatar *a = s->avatars; a; a = a->next)
		if (!strcmp(a->id, id))
			return a;
	return NULL;
}

struct srv_avatar *
srv_avatar_new(struct srv *s, const char *id)
{
	struct srv_avatar *a = calloc(1, sizeof(*a));

	if (!a)
		abort();	/* small and fixed: OOM here is fatal */
	a->srv = s;
	a->refs = 1;		/* the registry's */
	a->listed = true;
	pthread_mutex_init(&a->live_lock, NULL);
	snprintf(a->id, sizeof(a->id), "%s", id);
	a->next = s->avatars;
	s->avatars = a;
	return a;
}

void
srv_avatar_ref(struct srv_avatar *a)
{
	a->refs++;
}

static void
avatar_destroy(struct srv_avatar *a)
{
	lws_sul_cancel(&a->tick);
	lws_sul_cancel(&a->full_check);
	om_warp_destroy(a->full_pending);
	for (int i = 0; i < SRV_OUTPUT_RING; i++)
		srv_output_unref(a->out[i]);
	srv_output_unref(a->spare);
	srv_msg_unref(a->mesh_init);
	srv_msg_unref(a->basis_init);
	srv_msg_unref(a->coeffs_init);
	srv_synth_destroy(a->synth);
	srv_engine_destroy(a->engine);
	pthread_mutex_destroy(&a->live_lock);
	free(a);
}

void
srv_avatar_unref(struct srv_avatar *a)
{
	if (a && --a->refs == 0)
		avatar_destroy(a);
}

void
srv_avatar_unlist(struct srv_avatar *a)
{
	struct srv *s = a->srv;

	if (!a->listed)
		return;
	for (struct srv_avatar **p = &s->avatars; *p; p = &(*p)->next)
		if (*p == a) {
			*p = a->next;
			break;
		}
	a->listed = false;
	if (a->state == SRV_AVATAR_READY)
		s->metrics.avatars--;
	else if (a->state == SRV_AVATAR_LOADING)
		s->metrics.avatars_loading--;
	lws_sul_cancel(&a->tick);
	lws_sul_cancel(&a->full_check);
	srv_avatar_unref(a);
}

/* --- precompute at start-up ------------------------------------------ */

struct load_job {
	struct srv_job job;
	struct srv_avatar *a;
	struct srv_profile p;
	const struct om_model *model;
	size_t view_vertices;
	struct srv_engine *engine;
	struct srv_msg *mesh_init, *basis_init;
	int code;
	char msg[256];
};

static void
load_run(struct srv_job *job, struct srv_ring *ring)
{
	struct load_job *j = (struct load_job *)job;
	int rc;

	if (!j->p.scan) {	/* listed at start-up: read the data now */
		struct srv_profile full;

		rc = srv_store_load_one(j->a->srv->store, ring, j->p.id, &full);
		if (rc < 0) {
			j->code = OMOTE__V1__ERROR_CODE__INTERNAL;
			snprintf(j->msg, sizeof(j->msg), "store: %s",
				 strerror(-rc));
			return;
		}
		srv_profile_fini(&j->p);
		j->p = full;
	}
	if (srv_engine_create(&j->p, j->model, j->view_vertices, NULL, NULL,
			      &j->engine, &j->code, j->msg,
			      sizeof(j->msg)) < 0)
		return;
	if (!j->a->srv->opt.folds)
		srv_engine_drop_crease(j->engine);
	j->mesh_init = srv_codec_mesh_init(j->engine, false);
	j->basis_init = srv_codec_mesh_init(j->engine, true);
}

static void
load_done(struct srv_job *job)
{
	struct load_job *j = (struct load_job *)job;
	struct srv_avatar *a = j->a;
	struct srv *s = a->srv;

	if (a->listed)
		s->metrics.avatars_loading--;
	if (j->engine && j->mesh_init && j->basis_init && !job->cancelled) {
		a->engine = j->engine;
		srv_engine_geometry(a->engine, &a->geo);
		a->mesh_init = j->mesh_init;
		a->basis_init = j->basis_init;
		a->state = SRV_AVATAR_READY;
		if (a->listed)
			s->metrics.avatars++;
		srv_info("avatar %s: ready (%dx%d, %zu vertices, %zu moving, "
			 "%.0f ms)", a->id, a->geo.cols, a->geo.rows,
			 a->geo.vertex_count, a->geo.region_vertices,
			 job->seconds * 1e3);
	} else {
		a->state = SRV_AVATAR_FAILED;
		snprintf(a->fail_msg, sizeof(a->fail_msg), "%s",
			 job->cancelled ? "shutting down" :
			 j->msg[0] ? j->msg : "out of memory");
		if (!job->cancelled)
			srv_err("avatar %s: precompute failed: %s", a->id,
				a->fail_msg);
		srv_engine_destroy(j->engine);
		srv_msg_unref(j->mesh_init);
		srv_msg_unref(j->basis_init);
	}
	srv_profile_fini(&j->p);
	srv_avatar_unref(a);
	free(j);
}

void
srv_avatar_load(struct srv_avatar *a, struct srv_profile *p)
{
	struct load_job *j = srv_job_new(sizeof(*j), load_run, load_done);

	j->a = a;
	j->p = *p;
	memset(p, 0, sizeof(*p));
	j->model = a->srv->have_model ? &a->srv->model : NULL;
	j->view_vertices = a->srv->opt.view_vertices;
	snprintf(a->publish_hash, sizeof(a->publish_hash), "%s",
		 j->p.publish_hash);
	snprintf(a->view_hash, sizeof(a->view_hash), "%s", j->p.view_hash);
	snprintf(a->domain, sizeof(a->domain), "%s", j->p.domain);
	a->state = SRV_AVATAR_LOADING;
	a->srv->metrics.avatars_loading++;
	srv_avatar_ref(a);
	srv_pool_submit(a->srv->pool, &j->job);
}

/* --- synthesis ----------------------------------------------------------- */

struct synth_job {
	struct srv_job job;
	struct srv_avatar *a;
	double w[OM_EXPR_COUNT];	/* a->live's, as the job started */
	uint64_t version;		/* of a->live, likewise */
	struct srv_output *out;
	struct srv_output *base;	/* FRAME_PACKED delta base, or NULL */
	bool frame, mesh, packed;
	bool coeffs;			/* alpha for COEFFS viewers */
	bool key;			/* FRAME_PACKED key frame too */
	double packed_s;		/* of job.seconds: FRAME_PACKED coding */
	int rc;
};

static double
now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void
synth_run(struct srv_job *job, struct srv_ring *ring)
{
	struct synth_job *j = (struct synth_job *)job;
	struct srv_avatar *a = j->a;
	struct srv_output *o = j->out;
	size_t n = (size_t)a->geo.cols * (size_t)a->geo.rows;

	pthread_mutex_lock(&a->live_lock);
	memcpy(j->w, a->live.w, sizeof(j->w));
	o->seq = a->live.seq;
	o->client_time_us = a->live.client_time_us;
	j->version = a->live.version;
	pthread_mutex_unlock(&a->live_lock);
	for (int k = 0; k < OM_EXPR_COUNT; k++)
		o->weights[k] = (float)j->w[k];
	if (!j->frame && !j->mesh && !j->coeffs)
		return;		/* BASIS viewers only: weights suffice */
	if (!a->synth && (j->rc = srv_synth_create(a->engine, &a->synth)) < 0)
		return;
	srv_synth_set_folds(a->synth, a->srv->opt.folds);
	if (j->coeffs) {
		o->alpha_len = a->n_alpha;
		o->alpha = srv_output_alpha(o, o->alpha_len);
		if (!o->alpha) {
			j->rc = -ENOMEM;
			return;
		}
	}
	if (!j->frame && !j->mesh) {
		/* COEFFS (and BASIS) only: targets and one dgetrs, no Psi
		 * alpha, no raster; the viewers evaluate Psi alpha */
		j->rc = srv_synth_alpha(a->synth, j->w, true, o->alpha);
		return;
	}
	if (j->frame) {
		o->range = malloc(n * sizeof(*o->range));
		o->rgb = malloc(n * 3);
	}
	if (j->mesh)
		o->mesh = malloc(o->nv * 3 * sizeof(*o->mesh) + 1);
	if ((j->frame && (!o->range || !o->rgb)) || (j->mesh && !o->mesh)) {
		j->rc = -ENOMEM;
		return;
	}
	j->rc = srv_synth_run(a->synth, j->w, o->range, o->rgb, o->mesh);
	if (j->rc == 0 && o->mesh)	/* the closed eyes' lids (MeshDelta) */
		o->n_eye_lifts = srv_synth_eye_lifts(a->synth, o->eye_lifts);
	if (j->rc == 0 && j->coeffs)	/* the view mesh's run solved it */
		j->rc = srv_synth_alpha(a->synth, j->w, !j->mesh, o->alpha);
	/* Coded here, not on the service thread: milliseconds per frame. */
	if (j->rc == 0 && j->packed) {
		double t0 = now_s();

		j->rc = srv_codec_frames_packed(o, j->base, j->key,
						&o->packed_key,
						&o->packed_delta);
		o->packed_base = j->base ? j->base->frame_no : 0;
		j->packed_s = now_s() - t0;
	}
}

static void synth_submit(struct srv_avatar *a);

/* --- the full-grid warp for FRAME ---------------------------------------- */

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

/* Installs a built full warp; only between synthesis jobs (engine.h). */
static void
full_install(struct srv_avatar *a, struct om_warp *warp)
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
			full_install(a, j->warp);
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
	j = srv_job_new(sizeof(*j), full_run, full_done);
	j->a = a;
	j->engine = a->engine;
	a->full_building = true;
	srv_avatar_ref(a);
	srv_pool_submit(a->srv->pool, &j->job);
}

/* The ring's oldest output leaves: kept as the next frame's when nobody
 * else holds it (a frame's malloc and free of its block, alpha and
 * Coeffs message were 3 % of the service thread at 450 avatars x 2 COEFFS
 * viewers, the free's cache misses on a 4-frame-old block most of it). */
static void
ring_drop(struct srv_avatar *a, struct srv_output *o)
{
	if (!o || o->refs > 1 || a->spare) {
		srv_output_unref(o);
		return;
	}
	srv_output_reuse(o);
	a->spare = o;
}

/* A synthesis's end (the worker's job's done, or the service thread's
 * own frame): its output published. */
static void
synth_finish(struct synth_job *j)
{
	struct srv_job *job = &j->job;
	struct srv_avatar *a = j->a;
	struct srv *s = a->srv;

	a->busy = false;
	a->key_coming = false;
	if (a->full_pending) {
		full_install(a, a->full_pending);
		a->full_pending = NULL;
		a->dirty = a->redo = true;	/* FRAME viewers wait for a key */
	}
	srv_output_unref(j->base);
	if (job->cancelled || !a->listed) {
		srv_output_unref(j->out);
	} else if (j->rc < 0) {
		srv_err("avatar %s: synthesis failed: %s", a->id,
			strerror(-j->rc));
		srv_output_unref(j->out);
	} else {
		if (j->frame || j->mesh || j->coeffs) {
			s->metrics.frames_computed++;
			srv_metrics_synth(&s->metrics,
					  job->seconds - j->packed_s);
		}
		if (j->packed) {
			s->metrics.frames_packed++;
			s->metrics.packed_keys += j->key;
			s->metrics.packed_sum_s += j->packed_s;
		}
		ring_drop(a, a->out[SRV_OUTPUT_RING - 1]);
		memmove(&a->out[1], &a->out[0],
			(SRV_OUTPUT_RING - 1) * sizeof(a->out[0]));
		a->out[0] = j->out;
		/* the viewers' small frames go out in io_uring batches */
		srv_fanout_begin(s->fanout);
		srv_topic_publish(&a->outputs, j->out);
		srv_fanout_end(s->fanout);
		/* Changes made while the job waited in the queue are in its
		 * output already (srv_live): no second job for them. */
		if (!a->redo && j->version == a->live.version)
			a->dirty = false;
		if (a->dirty)
			synth_submit(a);
	}
	srv_avatar_unref(a);
}

static void
synth_done(struct srv_job *job)
{
	synth_finish((struct synth_job *)job);
	free(job);
}

struct srv_output *
srv_avatar_newest_packed(struct srv_avatar *a)
{
	for (int i = 0; i < SRV_OUTPUT_RING; i++)
		if (a->out[i] && (a->out[i]->packed_key ||
				  a->out[i]->packed_delta))
			return a->out[i];
	return NULL;
}

static void
synth_submit(struct srv_avatar *a)
{
	struct srv *s = a->srv;
	struct synth_job *j, here;
	struct srv_output *o;
	bool frame, mesh;

	if (a->state != SRV_AVATAR_READY || !a->listed)
		return;
	if (!srv_avatar_viewers(a)) {
		a->dirty = a->redo = false;	/* nobody to show it to */
		return;
	}
	frame = a->viewers[OMOTE__V1__MODE__FRAME] > 0;
	if (!frame && !a->viewers[OMOTE__V1__MODE__MESH] && !s->flushing) {
		/* due at the end of this iteration: the emotions still to be
		 * read in it only update a->live (busy), as for a queued job */
		a->busy = true;
		a->due_next = NULL;
		if (s->due_last)
			s->due_last->due_next = a;
		else
			s->due = a;
		s->due_last = a;
		s->n_due++;
		srv_avatar_ref(a);
		return;
	}
	if (frame && !srv_engine_has_full(a->engine)) {
		/* Built in a worker; its completion requests the frame.
		 * Until then the other modes go on without it. */
		srv_avatar_full_start(a);
		frame = false;
		if (!a->viewers[OMOTE__V1__MODE__MESH] &&
		    !a->viewers[OMOTE__V1__MODE__BASIS] &&
		    !a->viewers[OMOTE__V1__MODE__COEFFS])
			return;		/* stays dirty */
	}
	mesh = a->viewers[OMOTE__V1__MODE__MESH] > 0;
	/* a frame made here, at once, needs no job of the heap */
	if (frame || mesh) {
		j = calloc(1, sizeof(*j));
		if (!j)
			abort();
	} else {
		j = memset(&here, 0, sizeof(here));
	}
	if (!a->n_alpha)	/* once: its engine's warp is cold later */
		a->n_alpha = (size_t)srv_engine_points(a->engine) * 3;
	o = a->spare ? a->spare : srv_output_new(a->n_alpha);
	a->spare = NULL;
	j->job.run = synth_run;
	j->job.done = synth_done;
	j->a = a;
	j->frame = frame;
	j->mesh = mesh;
	j->coeffs = a->viewers[OMOTE__V1__MODE__COEFFS] > 0;
	j->packed = frame && a->packed_viewers > 0;
	if (j->packed)
		j->base = srv_avatar_newest_packed(a);
	if (j->base)
		srv_output_ref(j->base);
	/* Keys only when a viewer needs one (want_key): a key and a delta
	 * cost twice a delta. */
	j->key = j->packed && (a->key_wanted || !j->base);
	if (j->key)
		a->key_wanted = false;
	a->key_coming = j->key;
	o->frame_no = ++a->frame_no;
	o->cols = a->geo.cols;
	o->rows = a->geo.rows;
	o->nv = a->geo.vertex_count;
	j->out = o;
	a->busy = true;
	a->dirty = a->redo = false;
	srv_avatar_ref(a);
	if (!j->frame && !j->mesh) {
		/*
		 * COEFFS and BASIS only: the targets and one solve at most,
		 * a few us, less than the hand-off to a worker and back
		 * cost (a futex wake, lws_cancel_service()'s eventfd, two
		 * context switches, the cache lines crossing cores: 36 us an
		 * avatar frame with them). Done on the service thread, at
		 * the end of this iteration of the loop (srv_avatar_flush);
		 * synth_done() may submit the next frame, never this one
		 * again (nothing changes meanwhile).
		 */
		double t0 = now_s();

		synth_run(&j->job, NULL);
		j->job.seconds = now_s() - t0;
		synth_finish(j);
		return;
	}
	srv_pool_submit(a->srv->pool, &j->job);
}

/*
 * The flush's avatars were last touched a frame ago, and between two of an
 * avatar's frames every other avatar's solve streams its inverse through
 * the cache: each avatar's lines, its ring's oldest output (reused next),
 * its first viewer's link and its synth are misses the frame would wait
 * for one after the other. So each step asks early for the next avatar's
 * lines and, its own having arrived meanwhile, for what they point to,
 * which the solve's microseconds then hide.
 */
static void
prefetch_due(const struct srv_avatar *a)
{
	const struct srv_avatar *n = a->due_next;
	const struct srv_output *o = a->out[SRV_OUTPUT_RING - 1];

	if (n)
		for (size_t at = offsetof(struct srv_avatar, engine);
		     at < sizeof(*n); at += 64)
			__builtin_prefetch((const char *)n + at);
	if (o) {
		__builtin_prefetch(o);
		__builtin_prefetch((const char *)o + 64);
		__builtin_prefetch(o->coeffs);
	}
	__builtin_prefetch(a->spare);
	__builtin_prefetch(a->outputs.subs);
	__builtin_prefetch(a->synth);
}

void
srv_avatar_flush(struct srv *s)
{
	if (!s->due)
		return;
	/* every avatar's outputs of this iteration in batches of
	 * SRV_FANOUT_CHUNK sends, sent as the loop goes (fanout.h), in the
	 * order their emotions were read: a burst's first emotion does not
	 * wait for every later avatar's solve */
	s->n_due = 0;
	srv_fanout_begin(s->fanout);
	while (s->due) {
		struct srv_avatar *a = s->due;

		s->due = a->due_next;
		if (!s->due)
			s->due_last = NULL;
		prefetch_due(a);
		a->due_next = NULL;
		a->busy = false;
		s->flushing = true;
		synth_submit(a);	/* may run it, or queue it for a worker */
		s->flushing = false;
		srv_avatar_unref(a);
	}
	srv_fanout_end(s->fanout);
}

void
srv_avatar_request(struct srv_avatar *a)
{
	a->dirty = a->redo = true;
	if (!a->busy)
		synth_submit(a);
}

/* cur changed: published for the next job to take as it starts. */
static void
weights_changed(struct srv_avatar *a)
{
	pthread_mutex_lock(&a->live_lock);
	memcpy(a->live.w, a->cur, sizeof(a->live.w));
	a->live.seq = a->seq;
	a->live.client_time_us = a->client_time_us;
	a->live.version++;
	pthread_mutex_unlock(&a->live_lock);
	a->dirty = true;
	if (!a->busy)
		synth_submit(a);
}

/* Smoothstep easing: starts and ends at rest. */
static double
ease(double t)
{
	return t * t * (3 - 2 * t);
}

static void
tick(lws_sorted_usec_list_t *sul)
{
	struct srv_avatar *a = lws_container_of(sul, struct srv_avatar, tick);
	double t;

	if (!a->dur_us)
		return;
	t = (double)(lws_now_usecs() - a->t0) / (double)a->dur_us;
	if (t >= 1) {
		memcpy(a->cur, a->to, sizeof(a->cur));
		a->dur_us = 0;
	} else {
		for (int k = 0; k < OM_EXPR_COUNT; k++)
			a->cur[k] = a->from[k] + (a->to[k] - a->from[k]) *
				ease(t);
		lws_sul_schedule(a->srv->ctx, 0, &a->tick, tick,
				 LWS_US_PER_SEC / a->srv->opt.fps);
	}
	weights_changed(a);
}

void
srv_avatar_emotion(struct srv_avatar *a, const double w[OM_EXPR_COUNT],
		   uint32_t transition_ms, uint64_t seq,
		   uint64_t client_time_us)
{
	a->seq = seq;
	a->client_time_us = client_time_us;
	memcpy(a->to, w, sizeof(a->to));
	if (transition_ms == 0) {
		/* the tick is scheduled only while a transition runs: no lws
		 * call (and its miss on the avatar's timer) per emotion */
		if (a->dur_us)
			lws_sul_cancel(&a->tick);
		a->dur_us = 0;
		memcpy(a->cur, w, sizeof(a->cur));
		weights_changed(a);
		return;
	}
	memcpy(a->from, a->cur, sizeof(a->from));
	a->t0 = lws_now_usecs();
	a->dur_us = (lws_usec_t)transition_ms * 1000;
	lws_sul_schedule(a->srv->ctx, 0, &a->tick, tick,
			 LWS_US_PER_SEC / a->srv->opt.fps);
}

int
srv_avatar_viewers(const struct srv_avatar *a)
{
	int n = 0;

	for (int m = OMOTE__V1__MODE__FRAME; m <= OMOTE__V1__MODE__COEFFS; m++)
		n += a->viewers[m];
	return n;
}

void
srv_avatar_memory(struct srv *s, uint64_t *bytes, uint64_t *full)
{
	*bytes = *full = 0;
	for (struct srv_avatar *a = s->avatars; a; a = a->next) {
		if (a->state != SRV_AVATAR_READY)
			continue;
		*bytes += srv_engine_bytes(a->engine, true) +
			a->mesh_init->len + a->basis_init->len +
			(a->coeffs_init ? a->coeffs_init->len : 0);
		*full += srv_engine_has_full(a->engine);
	}
}
