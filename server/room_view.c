/*
 * What a viewer is sent (see room.h): the output a new viewer starts from
 * (srv_avatar_want), the newest output a viewer can take (srv_avatar_latest:
 * for FRAME_PACKED only a key or a delta on the frame it has) and the key
 * frames coded on demand, in a worker, for a FRAME_PACKED viewer that needs
 * one. Service thread only.
 */
#include "config.h"

#include <assert.h>
#include <stdlib.h>
#include <string.h>

#include "log.h"
#include "omote.pb-c.h"
#include "room.h"
#include "worker.h"

/*
 * Whether FRAME_PACKED viewer `v` can take output `o` as it is: it has it
 * already, or o carries a key frame, or o's delta is against the frame it
 * has (and it asked for no key).
 */
static bool
serves(const struct srv_output *o, const struct srv_view *v)
{
	if (o->packed_key)
		return true;
	if (v->want_key || !v->have)
		return false;
	return v->have == o->frame_no ||
		(o->packed_delta && v->have == o->packed_base);
}

/* The output of the ring with frame number `no`, or NULL. */
static struct srv_output *
ring_find(struct srv_avatar *a, uint64_t no)
{
	for (int i = 0; i < SRV_OUTPUT_RING; i++)
		if (a->out[i] && a->out[i]->frame_no == no)
			return a->out[i];
	return NULL;
}

/* --- key frames on demand ------------------------------------------------ */

struct key_job {
	struct srv_job job;
	struct srv_avatar *a;
	struct srv_output *o;		/* referenced; read-only meanwhile */
	struct srv_msg *key;
	int rc;
};

static void
key_run(struct srv_job *job, struct srv_ring *ring)
{
	struct key_job *j = (struct key_job *)job;
	struct srv_msg *none;

	j->rc = srv_codec_frames_packed(j->o, NULL, true, &j->key, &none);
}

static void
key_done(struct srv_job *job)
{
	struct key_job *j = (struct key_job *)job;
	struct srv_avatar *a = j->a;
	struct srv *s = a->srv;

	a->key_job = false;
	if (job->cancelled || !a->listed || j->rc < 0) {
		if (j->rc < 0 && !job->cancelled)
			srv_err("avatar %s: key frame: %s", a->id,
				strerror(-j->rc));
	} else {
		s->metrics.packed_keys++;
		s->metrics.packed_sum_s += job->seconds;
		assert(!j->o->packed_key);	/* one key job an output */
		j->o->packed_key = j->key;
		j->key = NULL;
		srv_topic_publish(&a->outputs, j->o);
	}
	srv_msg_unref(j->key);
	srv_output_unref(j->o);
	srv_avatar_unref(a);
	free(j);
}

/*
 * A FRAME_PACKED viewer needs a key frame that output `o`, the newest,
 * lacks: coded in a worker (a few ms; that viewer waits for it, not for
 * the next synthesis). A synthesis in flight codes its delta against `o`:
 * once `o` has its key the viewer takes both (srv_avatar_latest), so no
 * further key is needed for it.
 */
static void
want_key(struct srv_avatar *a, struct srv_output *o)
{
	struct key_job *j;

	if (a->key_coming || a->key_job)
		return;		/* on its way */
	j = srv_job_new(sizeof(*j), key_run, key_done);
	j->a = a;
	j->o = srv_output_ref(o);
	a->key_job = true;
	srv_avatar_ref(a);
	srv_pool_submit(a->srv->pool, &j->job);
}

bool
srv_output_has_mode(const struct srv_output *o, int mode)
{
	switch (mode) {
	case OMOTE__V1__MODE__FRAME:
		return o->range != NULL;
	case OMOTE__V1__MODE__MESH:
		return o->mesh != NULL;
	case SRV_MODE_PACKED:
		return o->packed_key || o->packed_delta;
	case OMOTE__V1__MODE__COEFFS:
		return o->alpha != NULL;
	default:
		return true;
	}
}

/*
 * What FRAME_PACKED viewer `v` can take now: the newest output, or, when
 * it cannot decode that, the newest's base if it can decode that one
 * (a key or a delta on the frame it has) and has not had it (or has it
 * and asked for a key, which b has): the newest follows as a delta on it
 * at once, instead of after a key job. Not for a paced viewer, whose next
 * write is a pace away. Else a key is coded for the newest and only this
 * viewer waits for it.
 */
static struct srv_output *
latest_packed(struct srv_avatar *a, const struct srv_view *v, bool *behind)
{
	struct srv_output *o = srv_avatar_newest_packed(a), *b;

	if (!o || serves(o, v))
		return o;
	b = o->packed_delta && !v->paced ?
		ring_find(a, o->packed_base) : NULL;
	/* A viewer that asked for a key while at b takes b's key: coded for
	 * its request as o was synthesised, it would be wasted were a
	 * second key coded for o. Never an older frame than it has. */
	if (b && (b->frame_no > v->have ||
		  (b->frame_no == v->have && v->want_key)) &&
	    serves(b, v)) {
		*behind = true;
		return b;
	}
	want_key(a, o);
	return NULL;
}

struct srv_output *
srv_avatar_latest(struct srv_avatar *a, const struct srv_view *v,
		  bool *behind)
{
	*behind = false;
	if (v->mode == SRV_MODE_PACKED)
		return latest_packed(a, v, behind);
	for (int i = 0; i < SRV_OUTPUT_RING; i++)
		if (a->out[i] && srv_output_has_mode(a->out[i], v->mode))
			return a->out[i];
	return NULL;
}

void
srv_avatar_want(struct srv_avatar *a, int mode)
{
	struct srv_output *o = a->out[0], *p = srv_avatar_newest_packed(a);

	/* A FRAME viewer waits for the full warp, whose completion requests
	 * its frame: no mesh-only job meanwhile for each one that joins. */
	if (mode == OMOTE__V1__MODE__FRAME &&
	    !srv_engine_has_full(a->engine)) {
		srv_avatar_full_start(a);
		return;
	}
	/* A new viewer must see the current state even if nothing changes;
	 * a FRAME_PACKED one starts from a key frame: the current output's,
	 * or the next output codes one. */
	if (mode == SRV_MODE_PACKED) {
		if (p && p == o && !a->dirty) {
			if (!p->packed_key)
				want_key(a, p);
			return;
		}
		a->key_wanted = true;
		srv_avatar_request(a);
		return;
	}
	if (!o || !srv_output_has_mode(o, mode) || a->dirty)
		srv_avatar_request(a);
}
