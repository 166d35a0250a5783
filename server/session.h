/*
 * One WebSocket session (lws per-session storage): its path and role, the
 * bytes of the message being received, a short queue of control messages
 * (Welcome, Error, Stats, MeshInit, ...) and, for a viewer, what it has been
 * sent. Output frames are never queued: on each WRITEABLE, or at once from
 * the fan-out when nothing is ahead of it (ws.c write_now), a viewer
 * is sent the newest output against the frame it last got (latest-wins), so the
 * memory a viewer holds is this struct, at most SRV_CTL_MAX control
 * messages (shared), its receive buffer (<= the message limit) and what lws
 * holds of one partly written fragment (<= SRV_WRITE_CHUNK): big messages
 * (MeshInit, key frames) go out in fragments from the shared buffer.
 */
#ifndef SRV_SESSION_H
#define SRV_SESSION_H

#include <stdbool.h>
#include <stdint.h>

#include <libwebsockets.h>

#include "codec.h"
#include "id.h"
#include "pubsub.h"
#include "server.h"

#define SRV_CTL_MAX 6
#define SRV_WRITE_CHUNK (128 * 1024)	/* bytes per WRITEABLE, at most */

enum srv_session_kind {
	SRV_SESSION_AVATAR,	/* /v1/avatars/<id> */
	SRV_SESSION_ADMIN,	/* /v1/admin */
};

enum srv_session_state {
	SRV_SESSION_HELLO,	/* waiting for Hello (or admin command) */
	SRV_SESSION_ACTIVE,
	SRV_SESSION_BUSY,	/* admin: a command is running */
	SRV_SESSION_CLOSING,	/* fatal Error queued; input ignored */
};

struct srv_session {
	struct srv *srv;
	struct lws *wsi;
	int fd;				/* lws_get_socket_fd(wsi), at the
					 * upgrade: an lws call (a cache
					 * miss in its wsi) per output less */
	uint64_t id;
	struct srv_session *next, *prev;	/* srv.sessions */
	enum srv_session_kind kind;
	enum srv_session_state state;
	char path_id[OM_AVATAR_ID_MAX + 1];
	char peer[64];
	char client[65];		/* Hello.client */
	lws_usec_t since;		/* the upgrade */
	bool pending;			/* counted in srv.pending_sessions */

	struct srv_avatar *avatar;	/* referenced, after Hello */
	int role, mode;
	uint32_t max_fps;
	uint64_t last_seq;		/* publisher: newest Emotion.seq applied */
	double bucket;			/* publisher: rate tokens left */
	lws_usec_t bucket_t;

	uint8_t *rx;			/* message being assembled */
	size_t rx_len, rx_cap;
	bool rx_skip;			/* refused: dropping the rest */
	int rx_refused;			/* its ErrorCode, sent at its end */
	char rx_why[160];
	bool rx_text;

	struct srv_msg *ctl[SRV_CTL_MAX];	/* FIFO, ctl[0] first */
	int ctl_n;
	int close_status;		/* after the queue drains; 0: none */
	char close_reason[64];

	/* A message above SRV_WRITE_CHUNK being written in fragments (ws.c):
	 * referenced, shared with every other session sending it. */
	struct srv_msg *out;
	size_t out_done;		/* payload bytes already written */

	/* Viewer. */
	bool need_init;			/* MeshInit not sent yet */
	bool packed;			/* FRAME with FRAME_PACKED */
	bool want_key;
	bool force;			/* resend even if the newest was sent */
	uint64_t have;			/* frame_no it last got, 0: none */
	lws_usec_t next_send;		/* max_fps pacing */
	lws_usec_t want_since;		/* asked for WRITEABLE, not served */
	lws_usec_t heard;		/* last frame from the peer (0: none
					 * since the upgrade), srv_ws_heard */
	bool ping_due, pinged;		/* srv_ws_keepalive */
	bool in_batch;			/* a frame queued in srv.fanout, or in
					 * flight on a fan-out thread */
	bool wake_after;		/* kicked meanwhile: at its completion */
	bool gone;			/* closed: completion only drops it */
	lws_sorted_usec_list_t pace;
	struct srv_sub sub;		/* srv_avatar.outputs, a viewer's */

	uint64_t frames_sent, frames_skipped, bytes_sent, emotions;
};

/* Queues a message (takes a reference) and asks for WRITEABLE. */
void srv_session_send(struct srv_session *ss, struct srv_msg *m);

/*
 * Queues Error{code, message, fatal}; a fatal one closes the session with the
 * WebSocket status that fits the code once it is written. Counted.
 */
void srv_session_error(struct srv_session *ss, int code, bool fatal,
		       const char *fmt, ...)
	__attribute__((format(printf, 4, 5)));

/* Closes every session of avatar `a` with a fatal Error of `code`. */
void srv_session_evict(struct srv *s, const struct srv_avatar *a, int code,
		       const char *why);

/*
 * Before Hello (or, on /v1/admin, before the admin token matched) a session
 * is pending: counted against --max-pending, closed after --hello-timeout,
 * and its messages may hold SRV_PREAUTH_MAX bytes (an unauthenticated peer
 * holds little). This ends that.
 */
#define SRV_PREAUTH_MAX 4096
void srv_session_authenticated(struct srv_session *ss);

/* The session with this id, or NULL (closed). */
struct srv_session *srv_session_find(struct srv *s, uint64_t id);

#endif
