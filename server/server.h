/*
 * The server's state, owned by the lws service thread: options, the avatar
 * registry, the session list, metrics, and the pool and store it drives.
 * Reached from callbacks through lws_context_user().
 */
#ifndef SRV_SERVER_H
#define SRV_SERVER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <libwebsockets.h>

#include "auth.h"
#include "core/model.h"
#include "metrics.h"

struct srv_options {
	const char *listen;		/* address, default 127.0.0.1 */
	int port;			/* 0: any free port */
	const char *store_dir;
	const char *web_root;
	const char *data_dir;		/* default-model.tsv, demo/ */
	const char *admin_token_file;
	const char *tls_cert, *tls_key;
	int workers;
	size_t max_message;		/* bytes, /v1/avatars */
	size_t max_enroll;		/* bytes, /v1/admin */
	int max_connections;
	double max_publish_rate;	/* Emotion messages per second */
	int max_viewers;		/* per avatar */
	int idle_timeout_s;
	int write_timeout_ms;
	int send_buffer;		/* SO_SNDBUF per session, bytes; 0: kernel */
	int fps;
	bool deflate;			/* offer permessage-deflate */
	bool demo;
	bool verbose;
	bool load_on_demand;		/* share.c: no preload of the store */
	int unload_idle_s;		/* share.c: 0 = keep avatars loaded */
	size_t view_vertices;		/* view mesh budget, 0: finest */
	int frame_idle_s;		/* full warp kept after FRAME viewers */
	int max_pending;		/* front.c: heads not yet in */
	int handshake_timeout_s;	/* front.c: a head's deadline */
	int hello_timeout_s;		/* ws.c: Hello's (admin token's) */
	size_t max_enroll_total;	/* bytes of enrolments in flight */
	bool folds;			/* FRAME's colour shaded by folds */
};

struct srv_avatar;
struct srv_session;
struct srv_pool;
struct srv_store;
struct srv_fanout;

/*
 * Within one iteration of the loop, once this many avatars' COEFFS and
 * BASIS frames are due, they are made and sent at once (srv_avatar_flush
 * from the receive of the last), not after the iteration's other reads: a
 * burst of emotions read together (every publisher's at the same instant)
 * then alternates 64 receives and their 128 sends (one fan-out chunk with
 * 2 viewers each), so the first outputs do not wait for the last emotion's
 * read and the viewers' side reads them meanwhile. On the shared 2-core
 * machine, against 0: p99 0.42-0.83 x at 256 and 512 avatars x 2 COEFFS
 * viewers (BENCHMARKS.md, "COEFFS (a): a burst's reads and sends
 * alternate").
 */
#define SRV_FLUSH_AT 64

struct srv {
	struct srv_options opt;
	struct lws_context *ctx;
	struct lws_vhost *vhost;
	struct srv_pool *pool;
	struct srv_store *store;
	struct om_model model;
	bool have_model;
	char admin_hash[SRV_HASH_LEN + 1];
	char server_id[64];
	struct srv_avatar *avatars;	/* srv.avatars, by srv_avatar.next */
	struct srv_avatar *due;		/* frames for srv_avatar_flush, by
					 * srv_avatar.due_next, referenced,
					 * first in first out */
	struct srv_avatar *due_last;	/* the last of them (NULL: none) */
	unsigned n_due;			/* how many */
	unsigned flush_at;		/* due ones flushed at once (0: at
					 * the loop iteration's end only;
					 * SRV_FLUSH_AT, OMOTE_FLUSH_AT) */
	bool flushing;			/* in srv_avatar_flush */
	struct srv_fanout *fanout;	/* batched sends, or NULL (fanout.h) */
	struct srv_session *sessions;	/* srv.sessions, doubly linked */
	uint64_t next_session_id;
	int ws_sessions;
	int pending_sessions;		/* no Hello / admin token yet */
	size_t enroll_bytes;		/* admin receive buffers + jobs */
	struct srv_metrics metrics;
	lws_sorted_usec_list_t sweep;	/* periodic: slow consumers */
	lws_sorted_usec_list_t unload;	/* periodic: idle avatars (share.c) */
	bool shutting_down;
	struct srv_front *front;	/* the listening socket (front.c) */
	struct srv_tls *tls;		/* its TLS and relays, or NULL */
	char demo_publish[SRV_TOKEN_LEN + 1], demo_view[SRV_TOKEN_LEN + 1];
	char ict_publish[SRV_TOKEN_LEN + 1], ict_view[SRV_TOKEN_LEN + 1];
};

static inline struct srv *
srv_of(struct lws *wsi)
{
	return lws_context_user(lws_get_context(wsi));
}

#endif
