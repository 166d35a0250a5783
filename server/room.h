/*
 * Avatars and their rooms: the registry, one publisher and any number of
 * viewers per avatar, the emotion state with its eased transitions, and the
 * latest-wins scheduling of synthesis: at most one job per avatar in
 * flight, newer requests coalesced into it if it has not started (it takes
 * the weights as it starts: srv_live) or into the next one, each result
 * published on the avatar's topic (pubsub.h), to which its viewers'
 * sessions subscribe. Service thread only, but for srv_live.
 */
#ifndef SRV_ROOM_H
#define SRV_ROOM_H

#include <pthread.h>
#include <stdbool.h>
#include <stdint.h>

#include <libwebsockets.h>

#include "codec.h"
#include "engine.h"
#include "omote.pb-c.h"
#include "pubsub.h"
#include "server.h"
#include "store.h"

struct srv_session;

/* FRAME viewers that asked for FRAME_PACKED: srv_avatar_want and _message
 * take it as a mode (not a wire value). */
#define SRV_MODE_PACKED 16

/* Outputs kept per avatar: a viewer whose last frame is older gets a key. */
#define SRV_OUTPUT_RING 4

enum srv_avatar_state {
	SRV_AVATAR_LOADING,	/* precompute job queued or running */
	SRV_AVATAR_READY,
	SRV_AVATAR_FAILED,	/* stored profile did not precompute */
};

struct srv_avatar {
	struct srv *srv;
	struct srv_avatar *next;	/* srv.avatars */
	int refs;			/* registry + jobs + sessions */
	bool listed;			/* in srv.avatars */
	bool demo;			/* built in, not in the store */
	lws_usec_t idle_since;		/* share.c: first sweep that saw it idle */
	char id[OM_AVATAR_ID_MAX + 1];
	enum srv_avatar_state state;
	char fail_msg[256];
	char publish_hash[SRV_HASH_LEN + 1], view_hash[SRV_HASH_LEN + 1];
	char domain[16];

	struct srv_engine *engine;	/* READY: read-only, shared by jobs */
	struct srv_geometry geo;
	struct srv_msg *mesh_init, *basis_init;
	struct srv_msg *coeffs_init;	/* made when a COEFFS viewer comes */
	struct srv_synth *synth;	/* owned by the job in flight */

	struct srv_session *publisher;
	struct srv_topic outputs;	/* viewers: each new output */
	int viewers[OMOTE__V1__MODE__COEFFS + 1];	/* by mode */
	int packed_viewers;		/* FRAME viewers taking FRAME_PACKED */

	/* Emotion state. Weights are the anger .. surprise order. */
	double from[OM_EXPR_COUNT], to[OM_EXPR_COUNT], cur[OM_EXPR_COUNT];
	lws_usec_t t0;			/* transition start, lws_now_usecs() */
	lws_usec_t dur_us;		/* 0: no transition running */
	uint64_t seq, client_time_us;	/* of the Emotion shown */
	lws_sorted_usec_list_t tick;

	/* The full-grid warp for FRAME, built when the first FRAME viewer
	 * needs it and dropped frame_idle_s after the last one left. */
	bool full_building;		/* its job is in flight */
	struct om_warp *full_pending;	/* built while a synthesis ran */
	lws_usec_t frame_gone_since;	/* 0: FRAME viewers seen */
	lws_sorted_usec_list_t full_check;

	/* What a synthesis shows: cur, seq and client_time_us as of the last
	 * change, taken by the job when it starts, not when it is queued, so
	 * a job that waited behind other avatars' shows the newest weights.
	 * Written by the service thread, read by a worker: live_lock. */
	pthread_mutex_t live_lock;
	struct srv_live {
		double w[OM_EXPR_COUNT];
		uint64_t seq, client_time_us;
		uint64_t version;	/* counts the changes */
	} live;

	bool busy;			/* a synthesis job is in flight, or
					 * the frame is due (srv.due) */
	struct srv_avatar *due_next;	/* srv.due, while due */
	bool dirty;			/* a change or a need since that job */
	bool redo;			/* a need its start cannot cover: a
					 * viewer's mode, a warp installed */
	bool key_wanted;		/* the next synthesis codes a key */
	bool key_coming;		/* the synthesis in flight codes one */
	bool key_job;			/* a key job is in flight */
	uint64_t frame_no;		/* last frame number handed out */
	struct srv_output *out[SRV_OUTPUT_RING];	/* [0] newest */
	/* The ring's oldest output when nobody else held it, emptied for
	 * the next frame (srv_output_reuse), or NULL. */
	struct srv_output *spare;
	size_t n_alpha;			/* the model's points x 3, 0: not
					 * known yet (synth_submit) */
};

/* Registry. */
struct srv_avatar *srv_avatar_find(struct srv *s, const char *id);
struct srv_avatar *srv_avatar_new(struct srv *s, const char *id);
void srv_avatar_ref(struct srv_avatar *a);
void srv_avatar_unref(struct srv_avatar *a);
/* Takes the avatar out of the registry (its registry reference dropped). */
void srv_avatar_unlist(struct srv_avatar *a);

/* Submits the precompute of `p` (taken over) for avatar `a`; a `p` with
 * only the meta (srv_store_list) has its data read by the job. */
void srv_avatar_load(struct srv_avatar *a, struct srv_profile *p);

/*
 * The frames of COEFFS- and BASIS-only avatars that became due in this
 * iteration of the event loop, computed on the service thread: called by
 * the loop after each iteration, so that the emotions one wake-up read
 * give one frame per avatar (the newest), as a worker's queue would.
 */
void srv_avatar_flush(struct srv *s);

/* New emotion (weights checked); transition_ms 0 jumps. */
void srv_avatar_emotion(struct srv_avatar *a, const double w[OM_EXPR_COUNT],
			uint32_t transition_ms, uint64_t seq,
			uint64_t client_time_us);

/* A viewer of `mode` joined: makes sure an output of that mode exists. */
void srv_avatar_want(struct srv_avatar *a, int mode);

/* Where a viewer stands: what a room needs to pick its next output. */
struct srv_view {
	int mode;		/* OMOTE__V1__MODE__*, or SRV_MODE_PACKED */
	uint64_t have;		/* frame_no it last got, 0: none */
	bool want_key;		/* it asked for a key frame */
	bool paced;		/* it set max_fps */
};

/*
 * The output to send viewer `v` of `a` next (borrowed), or NULL: the
 * newest holding data for its mode. A FRAME_PACKED viewer gets only what
 * it can decode: when the newest is neither a key nor a delta on the frame
 * it has, the newest's base if that one is (*behind set: the newest
 * follows at once, as a delta on it), else NULL while a worker codes the
 * newest's key. Only that viewer waits: the others are sent the newest.
 */
struct srv_output *srv_avatar_latest(struct srv_avatar *a,
				     const struct srv_view *v, bool *behind);

/* Whether output `o` carries what a viewer of `mode` (or SRV_MODE_PACKED)
 * is sent. */
bool srv_output_has_mode(const struct srv_output *o, int mode);

/*
 * (room_msg.c) The message taking viewer `v` from the frame it has to
 * output `o` (a key if it has none or asked for one); cached on `o` so that
 * every viewer with the same frame gets the same bytes. Borrowed. NULL on
 * OOM.
 */
struct srv_msg *srv_avatar_message(struct srv_avatar *a,
				   struct srv_output *o,
				   const struct srv_view *v);

/* The MeshInit of COEFFS viewers (borrowed), made on first use; NULL on
 * OOM. */
struct srv_msg *srv_avatar_coeffs_init(struct srv_avatar *a);

/* Viewers of all modes. */
int srv_avatar_viewers(const struct srv_avatar *a);

/*
 * room.c's, for room_view.c (no other file): another synthesis whatever
 * the weights (a viewer's mode, a warp); the full warp's build, unless it
 * exists or is being built; the newest output with FRAME_PACKED data, or
 * NULL.
 */
void srv_avatar_request(struct srv_avatar *a);
void srv_avatar_full_start(struct srv_avatar *a);
struct srv_output *srv_avatar_newest_packed(struct srv_avatar *a);

/* Heap bytes of the ready avatars (engines, cached MeshInit messages) and
 * how many hold the full-grid warp, for /metrics. */
void srv_avatar_memory(struct srv *s, uint64_t *bytes, uint64_t *full);

#endif
