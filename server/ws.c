/*
 * The omote.v1 protocol callback: session set-up from the URL, message
 * assembly under the size limits, Hello / Emotion / KeyFrameRequest /
 * StatsRequest, and the WRITEABLE handler that is the only place anything
 * is written. Also the service-thread end of the worker pool
 * (LWS_CALLBACK_EVENT_WAIT_CANCELLED) and the slow-consumer sweep.
 */
#include "config.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>

#include "admin.h"
#include "auth.h"
#include "emotion_wire.h"
#include "envelope.h"
#include "fanout.h"
#include "front_tls.h"
#include "id.h"
#include "http.h"
#include "log.h"
#include "room.h"
#include "session.h"
#include "share.h"
#include "worker.h"
#include "ws.h"
#include "ws_write.h"

#define SWEEP_US (250 * LWS_US_PER_MS)

static void
sweep(lws_sorted_usec_list_t *sul)
{
	struct srv *s = lws_container_of(sul, struct srv, sweep);
	lws_usec_t now = lws_now_usecs();
	lws_usec_t limit = (lws_usec_t)s->opt.write_timeout_ms * LWS_US_PER_MS;

	lws_usec_t hello = (lws_usec_t)s->opt.hello_timeout_s * LWS_US_PER_SEC;

	for (struct srv_session *ss = s->sessions; ss; ss = ss->next) {
		srv_ws_keepalive(ss, now);
		/* a session that never says who it is keeps no slot */
		if (ss->pending && now - ss->since > hello) {
			srv_session_authenticated(ss);	/* counted once */
			srv_session_error(ss,
				OMOTE__V1__ERROR_CODE__UNEXPECTED_MESSAGE,
				true, "no %s within %d s of the upgrade",
				ss->kind == SRV_SESSION_ADMIN ?
				"admin token" : "Hello",
				s->opt.hello_timeout_s);
			continue;
		}
		if (!ss->want_since || now - ss->want_since <= limit)
			continue;
		/* It cannot take even the Error: count, log, drop. */
		ss->want_since = 0;
		ss->state = SRV_SESSION_CLOSING;
		s->metrics.slow_consumers++;
		s->metrics.errors[OMOTE__V1__ERROR_CODE__SLOW_CONSUMER]++;
		srv_warn("session %llu (%s %s): fatal SLOW_CONSUMER: "
			 "unwritable for more than %d ms",
			 (unsigned long long)ss->id, ss->peer, ss->path_id,
			 s->opt.write_timeout_ms);
		lws_set_timeout(ss->wsi, PENDING_TIMEOUT_USER_OK,
				LWS_TO_KILL_ASYNC);
	}
	lws_sul_schedule(s->ctx, 0, &s->sweep, sweep, SWEEP_US);
}

void
srv_ws_start(struct srv *s)
{
	lws_sul_schedule(s->ctx, 0, &s->sweep, sweep, SWEEP_US);
}

void
srv_ws_shutdown(struct srv *s)
{
	s->shutting_down = true;
	lws_sul_cancel(&s->sweep);
	for (struct srv_session *ss = s->sessions; ss; ss = ss->next)
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__SHUTTING_DOWN,
				  true, "the server is shutting down");
}

/* A room published an output (pubsub.h): a viewer's newest may be it. */
static void
output_ready(struct srv_sub *sub, void *output)
{
	struct srv_session *ss = lws_container_of(sub, struct srv_session,
						  sub);

	(void)output;	/* latest-wins: the viewer takes the newest */
	if (ss->state == SRV_SESSION_ACTIVE)
		srv_ws_kick(ss);
}

/* --- set-up -------------------------------------------------------------- */

static void
established(struct srv *s, struct srv_session *ss, struct lws *wsi)
{
	char uri[256];
	int n;

	memset(ss, 0, sizeof(*ss));
	ss->srv = s;
	ss->wsi = wsi;
	ss->id = ++s->next_session_id;
	ss->next = s->sessions;
	if (s->sessions)
		s->sessions->prev = ss;
	s->sessions = ss;
	s->ws_sessions++;
	s->metrics.connections++;
	s->metrics.connections_total++;
	ss->since = lws_now_usecs();
	ss->fd = lws_get_socket_fd(wsi);
	/* behind front.c's TLS relay, lws's peer is the socketpair */
	if (!srv_tls_peer(s->tls, ss->fd, ss->peer,
			  sizeof(ss->peer)))
		lws_get_peer_simple(wsi, ss->peer, sizeof(ss->peer));
	/*
	 * A fixed, small kernel send buffer: loopback autotuning would queue
	 * megabytes of stale frames for a slow viewer before latest-wins had
	 * any say. Now what can be queued is this plus one message in lws.
	 */
	if (s->opt.send_buffer > 0 &&
	    setsockopt(ss->fd, SOL_SOCKET, SO_SNDBUF,
		       &s->opt.send_buffer, sizeof(s->opt.send_buffer)) < 0)
		srv_debug("session %llu: SO_SNDBUF: %s",
			  (unsigned long long)ss->id, strerror(errno));

	n = lws_hdr_copy(wsi, uri, sizeof(uri), WSI_TOKEN_GET_URI);
	if (n < 0)
		uri[0] = '\0';
	srv_debug("session %llu: %s connected to %s",
		  (unsigned long long)ss->id, ss->peer, uri);
	if (s->shutting_down) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__SHUTTING_DOWN,
				  true, "the server is shutting down");
		return;
	}
	if (s->ws_sessions > s->opt.max_connections) {
		srv_session_error(ss,
				  OMOTE__V1__ERROR_CODE__TOO_MANY_CONNECTIONS,
				  true, "the server holds %d connections, its "
				  "limit", s->opt.max_connections);
		return;
	}
	ss->pending = true;
	s->pending_sessions++;
	if (s->pending_sessions > s->opt.max_pending) {
		srv_session_error(ss,
				  OMOTE__V1__ERROR_CODE__TOO_MANY_CONNECTIONS,
				  true, "%d sessions have not said Hello yet, "
				  "the limit", s->opt.max_pending);
		return;
	}
	if (!strcmp(uri, "/v1/admin")) {
		ss->kind = SRV_SESSION_ADMIN;
		return;
	}
	ss->kind = SRV_SESSION_AVATAR;
	if (strncmp(uri, "/v1/avatars/", 12)) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_AVATAR_ID,
				  true, "path '%.64s': expected "
				  "/v1/avatars/<id> or /v1/admin", uri);
		return;
	}
	if (!om_avatar_id_valid(uri + 12, strlen(uri + 12))) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_AVATAR_ID,
				  true, "avatar id '%.80s' is not 1..64 of "
				  "[a-z0-9_-]", uri + 12);
		return;
	}
	snprintf(ss->path_id, sizeof(ss->path_id), "%s", uri + 12);
}

static void
closed(struct srv *s, struct srv_session *ss)
{
	struct srv_avatar *a = ss->avatar;

	if (!ss->srv)
		return;		/* never established */
	if (ss->prev)
		ss->prev->next = ss->next;
	else
		s->sessions = ss->next;
	if (ss->next)
		ss->next->prev = ss->prev;
	s->ws_sessions--;
	s->metrics.connections--;
	srv_session_authenticated(ss);	/* a pending one leaves the count */
	if (ss->kind == SRV_SESSION_ADMIN)
		s->enroll_bytes -= ss->rx_cap;
	if (a) {
		if (a->publisher == ss) {
			a->publisher = NULL;
			s->metrics.publishers--;
		} else if (ss->role == OMOTE__V1__ROLE__VIEWER) {
			srv_topic_unsubscribe(&a->outputs, &ss->sub);
			a->viewers[ss->mode]--;
			a->packed_viewers -= ss->packed;
			s->metrics.viewers--;
		}
		srv_avatar_unref(a);
	}
	lws_sul_cancel(&ss->pace);
	srv_msg_unref(ss->out);
	for (int i = 0; i < ss->ctl_n; i++)
		srv_msg_unref(ss->ctl[i]);
	free(ss->rx);
	srv_debug("session %llu: closed (%llu frames sent, %llu skipped)",
		  (unsigned long long)ss->id,
		  (unsigned long long)ss->frames_sent,
		  (unsigned long long)ss->frames_skipped);
	ss->srv = NULL;
}

/* --- messages from clients ----------------------------------------------- */

static void
hello(struct srv_session *ss, const Omote__V1__Hello *h)
{
	struct srv *s = ss->srv;
	struct srv_avatar *a;
	struct srv_welcome w = { 0 };
	bool pub = h->role == OMOTE__V1__ROLE__PUBLISHER;
	int mode = h->mode;

	if (strlen(h->client) > 64) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_MESSAGE, true,
				  "Hello.client is %zu bytes; at most 64",
				  strlen(h->client));
		return;
	}
	if (h->version != OM_PROTO_VERSION) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_VERSION, true,
				  "Hello.version %u: this server speaks "
				  "version %d", h->version, OM_PROTO_VERSION);
		return;
	}
	if (!pub && h->role != OMOTE__V1__ROLE__VIEWER) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_MESSAGE, true,
				  "Hello.role %d: expected PUBLISHER (1) or "
				  "VIEWER (2)", h->role);
		return;
	}
	if (mode == OMOTE__V1__MODE__MODE_UNSPECIFIED)
		mode = OMOTE__V1__MODE__MESH;
	if (!pub && (mode < OMOTE__V1__MODE__FRAME ||
		     mode > OMOTE__V1__MODE__COEFFS)) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_MODE, true,
				  "Hello.mode %d: expected FRAME (1), MESH (2), "
				  "BASIS (3) or COEFFS (4)", h->mode);
		return;
	}
	if (!pub && h->frame_codec != OMOTE__V1__FRAME_CODEC__FRAME_RAW &&
	    h->frame_codec != OMOTE__V1__FRAME_CODEC__FRAME_PACKED) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_MODE, true,
				  "Hello.frame_codec %d: expected FRAME_RAW (0) "
				  "or FRAME_PACKED (1)", h->frame_codec);
		return;
	}
	a = srv_share_sync(s, ss->path_id, srv_avatar_find(s, ss->path_id),
			   h->token);
	if (!a) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__UNKNOWN_AVATAR,
				  true, "no avatar enrolled under '%s'",
				  ss->path_id);
		return;
	}
	if (!srv_token_matches(h->token, a->publish_hash) &&
	    (pub || !srv_token_matches(h->token, a->view_hash))) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_TOKEN, true,
				  "Hello.token is not the %s token of '%s'",
				  pub ? "publish" : "view or publish", a->id);
		return;
	}
	if (a->state == SRV_AVATAR_LOADING) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__NOT_READY, true,
				  "avatar '%s' is still being precomputed; "
				  "retry shortly", a->id);
		return;
	}
	if (a->state == SRV_AVATAR_FAILED) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__INTERNAL, true,
				  "avatar '%s' failed to load: %s", a->id,
				  a->fail_msg);
		return;
	}
	if (!pub && srv_avatar_viewers(a) >= s->opt.max_viewers) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__TOO_MANY_VIEWERS,
				  true, "avatar '%s' has %d viewers, the limit",
				  a->id, s->opt.max_viewers);
		return;
	}
	if (!pub && mode == OMOTE__V1__MODE__COEFFS &&
	    !srv_avatar_coeffs_init(a)) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__INTERNAL, true,
				  "out of memory for the COEFFS set-up");
		return;
	}
	if (pub && a->publisher && h->ask_first) {
		const struct srv_session *p = a->publisher;

		srv_session_error(ss, OMOTE__V1__ERROR_CODE__PUBLISHER_EXISTS,
				  true, "'%s' has a publisher ('%s' from %s, "
				  "for %lld s); a Hello without ask_first "
				  "takes over", a->id, p->client, p->peer,
				  (long long)((lws_now_usecs() - p->since) /
					      LWS_US_PER_SEC));
		return;
	}
	ss->avatar = a;
	srv_avatar_ref(a);
	ss->role = h->role;
	ss->state = SRV_SESSION_ACTIVE;
	snprintf(ss->client, sizeof(ss->client), "%s", h->client);
	srv_session_authenticated(ss);
	if (pub) {
		if (a->publisher) {
			srv_session_error(a->publisher,
					  OMOTE__V1__ERROR_CODE__TAKEN_OVER,
					  true, "taken over by another publisher "
					  "('%s' from %s)", ss->client,
					  ss->peer);
			a->publisher = NULL;
		} else {
			s->metrics.publishers++;
		}
		a->publisher = ss;
		ss->mode = 0;
		ss->bucket = s->opt.max_publish_rate;
		ss->bucket_t = lws_now_usecs();
	} else {
		ss->mode = mode;
		ss->max_fps = h->max_fps;
		ss->need_init = mode != OMOTE__V1__MODE__FRAME;
		ss->packed = mode == OMOTE__V1__MODE__FRAME &&
			h->frame_codec == OMOTE__V1__FRAME_CODEC__FRAME_PACKED;
		a->viewers[mode]++;
		a->packed_viewers += ss->packed;
		s->metrics.viewers++;
		srv_topic_subscribe(&a->outputs, &ss->sub, output_ready);
	}
	w.avatar = a->id;
	w.server_id = s->server_id;
	w.role = ss->role;
	w.mode = ss->mode;
	w.geo = &a->geo;
	w.fps = (uint32_t)s->opt.fps;
	w.last_seq = a->seq;
	srv_session_send(ss, srv_codec_welcome(&w));
	srv_info("session %llu (%s): %s of '%s'%s%s", (unsigned long long)ss->id,
		 ss->peer, pub ? "publisher" : "viewer", a->id,
		 pub ? "" : ", mode ",
		 pub ? "" : mode == 1 ? "FRAME" : mode == 2 ? "MESH" :
		 mode == 3 ? "BASIS" : "COEFFS");
	if (!pub) {
		srv_avatar_want(a, ss->packed ? SRV_MODE_PACKED : mode);
		srv_ws_kick(ss);
	}
}

/* Token bucket: max_publish_rate per second, bursts of as many. Its
 * clock is the one received() read as this message arrived. */
static bool
rate_ok(struct srv_session *ss)
{
	double rate = ss->srv->opt.max_publish_rate;
	lws_usec_t now = ss->heard;

	ss->bucket += rate * (double)(now - ss->bucket_t) / 1e6;
	ss->bucket_t = now;
	if (ss->bucket > rate)
		ss->bucket = rate;
	if (ss->bucket < 1)
		return false;
	ss->bucket -= 1;
	return true;
}

static void
emotion(struct srv_session *ss, const struct om_emotion *e)
{
	double w[OM_EXPR_COUNT];
	char why[200];

	if (ss->role != OMOTE__V1__ROLE__PUBLISHER) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__UNEXPECTED_MESSAGE,
				  true, "Emotion from a viewer: only the "
				  "publisher sends emotions");
		return;
	}
	if (!rate_ok(ss)) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__RATE_LIMITED,
				  false, "above %g emotions per second; seq "
				  "%llu dropped", ss->srv->opt.max_publish_rate,
				  (unsigned long long)e->seq);
		return;
	}
	if (srv_codec_weights(e->weights, e->n_weights, w, why,
			      sizeof(why)) < 0) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_WEIGHTS, false,
				  "%s", why);
		return;
	}
	if (e->transition_ms > 10000) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_WEIGHTS, false,
				  "Emotion.transition_ms %u above 10000",
				  e->transition_ms);
		return;
	}
	if (e->seq && e->seq <= ss->last_seq)
		return;		/* older than one already applied */
	/* seq 0 (unsequenced) orders nothing: no wrap (omote.proto) */
	if (e->seq)
		ss->last_seq = e->seq;
	ss->emotions++;
	ss->srv->metrics.emotions++;
	srv_avatar_emotion(ss->avatar, w, e->transition_ms, e->seq,
			   e->client_time_us);
}

static void
stats(struct srv_session *ss)
{
	struct srv *s = ss->srv;
	struct srv_avatar *a = ss->avatar;
	struct srv_stats st = {
		.frames_sent = ss->frames_sent,
		.frames_skipped = ss->frames_skipped,
		.bytes_sent = ss->bytes_sent,
		.emotions = ss->emotions,
		.viewers = a ? (uint32_t)srv_avatar_viewers(a) : 0,
		.p50_ms = srv_metrics_synth_quantile_ms(&s->metrics, 0.5),
		.p99_ms = srv_metrics_synth_quantile_ms(&s->metrics, 0.99),
	};

	srv_session_send(ss, srv_codec_stats(&st));
}

/* protobuf-c's Emotion as the hand-written reader's (emotion_wire.h). */
static const struct om_emotion *
emotion_of(const Omote__V1__Emotion *m, struct om_emotion *e)
{
	size_t n = m->n_weights < OM_PROTO_WEIGHTS ? m->n_weights :
		OM_PROTO_WEIGHTS;

	e->seq = m->seq;
	e->client_time_us = m->client_time_us;
	e->transition_ms = m->transition_ms;
	e->n_weights = m->n_weights;	/* more than six: refused by count */
	memcpy(e->weights, m->weights, n * sizeof(*e->weights));
	return e;
}

static void
message(struct srv_session *ss, const uint8_t *buf, size_t len)
{
	size_t limit = ss->kind == SRV_SESSION_ADMIN ?
		ss->srv->opt.max_enroll : ss->srv->opt.max_message;
	Omote__V1__Envelope *env;
	struct om_emotion e;
	char why[200];
	int rc;

	/* A publisher's Emotion, the message of the hot path, is read
	 * without protobuf-c's allocations; anything else, and every
	 * message it refuses, goes through om_envelope_unpack(), which
	 * names what is wrong. */
	if (ss->kind == SRV_SESSION_AVATAR && ss->state == SRV_SESSION_ACTIVE &&
	    len <= limit && om_emotion_unpack(buf, len, &e) == 1) {
		emotion(ss, &e);
		return;
	}
	rc = om_envelope_unpack(buf, len, limit, &env, why, sizeof(why));
	if (rc < 0) {
		srv_session_error(ss, rc == -EMSGSIZE ?
				  OMOTE__V1__ERROR_CODE__TOO_LARGE :
				  OMOTE__V1__ERROR_CODE__BAD_MESSAGE, true,
				  "%s", why);
		return;
	}
	if (ss->kind == SRV_SESSION_ADMIN) {
		srv_admin_message(ss, env);
	} else if (ss->state == SRV_SESSION_HELLO) {
		/* StatsRequest too: an avatar's figures are for its clients */
		if (env->msg_case == OMOTE__V1__ENVELOPE__MSG_HELLO)
			hello(ss, env->hello);
		else
			srv_session_error(ss,
				OMOTE__V1__ERROR_CODE__UNEXPECTED_MESSAGE,
				true, "%s before Hello: the first message "
				"must be Hello", om_envelope_case_name(env));
	} else if (env->msg_case == OMOTE__V1__ENVELOPE__MSG_STATS_REQUEST) {
		stats(ss);
	} else if (env->msg_case == OMOTE__V1__ENVELOPE__MSG_EMOTION) {
		emotion(ss, emotion_of(env->emotion, &e));
	} else if (env->msg_case ==
		   OMOTE__V1__ENVELOPE__MSG_KEY_FRAME_REQUEST &&
		   ss->role == OMOTE__V1__ROLE__VIEWER) {
		ss->want_key = ss->force = true;
		srv_ws_kick(ss);
	} else {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__UNEXPECTED_MESSAGE,
				  true, "%s is not expected from a %s after "
				  "Welcome", om_envelope_case_name(env),
				  ss->role == OMOTE__V1__ROLE__PUBLISHER ?
				  "publisher" : "viewer");
	}
	omote__v1__envelope__free_unpacked(env, NULL);
}

/* A varint at p[*i] of n bytes: 1, 0 (cut short), -1 (over ten bytes). */
static int
prefix_varint(const uint8_t *p, size_t n, size_t *i, uint64_t *v)
{
	*v = 0;
	for (int k = 0; k < 10; k++) {
		if (*i >= n)
			return 0;
		*v |= (uint64_t)(p[*i] & 0x7f) << (7 * k);
		if (!(p[(*i)++] & 0x80))
			return 1;
	}
	return -1;
}

/*
 * An admin message's token, read from its first bytes (issue 23, finding
 * 1): Enroll, Delete and Propose carry admin_token as field 1, which protobuf
 * encoders write first, so a wrong token is refused before the 32 MiB
 * behind it is buffered. Returns 1 (it matches), 0 (not all here yet), -1
 * (it does not match), -2 (the message does not start so: it must then fit
 * SRV_PREAUTH_MAX and is judged whole).
 */
static int
admin_prefix(const struct srv *s, const uint8_t *p, size_t n)
{
	char tok[SRV_ADMIN_TOKEN_MAX + 1];
	size_t i = 1;
	uint64_t v;
	int rc;

	if (n < 1)
		return 0;
	/* Envelope field 12 (enroll), 14 (delete) or 18 (propose, whose tag
	 * 18 << 3 | 2 is the varint 0x92 0x01), length-delimited */
	if (p[0] == 0x92) {
		if (n < 2)
			return 0;
		if (p[1] != 0x01)
			return -2;
		i = 2;
	} else if (p[0] != (12 << 3 | 2) && p[0] != (14 << 3 | 2)) {
		return -2;
	}
	rc = prefix_varint(p, n, &i, &v);
	if (rc <= 0)
		return rc < 0 ? -2 : 0;
	if (i >= n)
		return 0;
	if (p[i++] != (1 << 3 | 2))
		return -2;
	rc = prefix_varint(p, n, &i, &v);
	if (rc <= 0)
		return rc < 0 ? -2 : 0;
	if (v > SRV_ADMIN_TOKEN_MAX)
		return -1;
	if (n - i < v)
		return 0;
	memcpy(tok, p + i, (size_t)v);
	tok[v] = '\0';
	rc = !memchr(tok, '\0', (size_t)v) &&
	     srv_token_matches(tok, s->admin_hash) ? 1 : -1;
	explicit_bzero(tok, sizeof(tok));
	return rc;
}

static void rx_free(struct srv_session *ss);

/*
 * Refuses the message being received without holding it: the rest of its
 * bytes are dropped as they come and the fatal Error goes out at its end,
 * so that a client still uploading reads the reason instead of a failed
 * write (and a hostile one still holds nothing; --hello-timeout bounds it).
 */
static void
rx_refuse(struct srv_session *ss, int code, const char *why)
{
	rx_free(ss);
	ss->rx_skip = true;
	ss->rx_refused = code;
	snprintf(ss->rx_why, sizeof(ss->rx_why), "%s", why);
}

/* Drops the receive buffer (and its count in enroll_bytes). */
static void
rx_free(struct srv_session *ss)
{
	if (ss->kind == SRV_SESSION_ADMIN)
		ss->srv->enroll_bytes -= ss->rx_cap;
	free(ss->rx);
	ss->rx = NULL;
	ss->rx_cap = ss->rx_len = 0;
}

/*
 * Grows the receive buffer to hold `need` bytes (at most `limit`). An admin
 * session's buffer counts against --max-enroll-total, with every enrolment
 * job's bytes (admin.c). Returns false after a fatal Error.
 */
static bool
rx_grow(struct srv_session *ss, size_t need, size_t limit)
{
	struct srv *s = ss->srv;
	size_t cap = ss->rx_cap ? ss->rx_cap : 4096;
	uint8_t *b;

	while (cap < need)
		cap *= 2;
	if (cap > limit)
		cap = limit;
	if (ss->kind == SRV_SESSION_ADMIN &&
	    s->enroll_bytes + (cap - ss->rx_cap) > s->opt.max_enroll_total) {
		char why[160];

		snprintf(why, sizeof(why), "enrolments in flight hold %zu of "
			 "%zu bytes (--max-enroll-total); retry when one is "
			 "done", s->enroll_bytes, s->opt.max_enroll_total);
		srv_info("session %llu: %s", (unsigned long long)ss->id, why);
		rx_refuse(ss, OMOTE__V1__ERROR_CODE__TOO_LARGE, why);
		return false;
	}
	b = realloc(ss->rx, cap);
	if (!b) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__INTERNAL, true,
				  "out of memory");
		return false;
	}
	if (ss->kind == SRV_SESSION_ADMIN)
		s->enroll_bytes += cap - ss->rx_cap;
	ss->rx = b;
	ss->rx_cap = cap;
	return true;
}

/* A pending admin session: is the token at the head of this message? */
static bool
admin_authenticate(struct srv_session *ss, const void *in, size_t len)
{
	uint8_t head[SRV_PREAUTH_MAX];
	size_t n = ss->rx_len < sizeof(head) ? ss->rx_len : sizeof(head);
	int rc;

	if (n)
		memcpy(head, ss->rx, n);
	if (len > sizeof(head) - n)
		len = sizeof(head) - n;
	if (len)
		memcpy(head + n, in, len);
	rc = admin_prefix(ss->srv, head, n + len);
	if (rc == 1)
		srv_session_authenticated(ss);
	if (rc != -1)
		return true;
	rx_refuse(ss, OMOTE__V1__ERROR_CODE__BAD_TOKEN,
		  "admin_token is not this server's admin token");
	return false;
}

/*
 * A piece of a message's payload: `first` of the message, `final` its
 * end, `binary` its opcode (lws's flags).
 */
static void
receive(struct srv_session *ss, const void *in, size_t len, bool first,
	bool final, bool binary)
{
	size_t limit;

	ss->srv->metrics.bytes_received += len;
	if (ss->state == SRV_SESSION_CLOSING)
		return;
	if (first) {
		ss->rx_len = 0;
		ss->rx_skip = false;
		ss->rx_text = !binary;
	}
	if (ss->rx_text) {
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__BAD_MESSAGE, true,
				  "text message: omote.v1 messages are binary "
				  "protobuf Envelopes");
		ss->close_status = LWS_CLOSE_STATUS_UNACCEPTABLE_OPCODE;
		return;
	}
	if (!ss->rx_skip && ss->kind == SRV_SESSION_ADMIN && ss->pending)
		admin_authenticate(ss, in, len);
	if (ss->rx_skip) {
		if (final)
			srv_session_error(ss, ss->rx_refused, true, "%s",
					  ss->rx_why);
		return;
	}
	/* who has not said who they are holds little */
	limit = ss->pending ? SRV_PREAUTH_MAX :
		ss->kind == SRV_SESSION_ADMIN ? ss->srv->opt.max_enroll :
		ss->srv->opt.max_message;
	if (ss->rx_len + len > limit) {
		if (ss->pending)
			srv_session_error(ss, OMOTE__V1__ERROR_CODE__TOO_LARGE,
					  true, "message of more than %zu bytes "
					  "before %s: at most %d (an admin "
					  "message starts with its admin_token)",
					  ss->rx_len + len,
					  ss->kind == SRV_SESSION_ADMIN ?
					  "the admin token" : "Hello",
					  SRV_PREAUTH_MAX);
		else
			srv_session_error(ss, OMOTE__V1__ERROR_CODE__TOO_LARGE,
					  true, "message of more than %zu bytes "
					  "exceeds the limit of %zu",
					  ss->rx_len + len, limit);
		rx_free(ss);
		return;
	}
	/* A message in one piece (an Emotion always is) is read where lws
	 * holds it, not copied into the session's buffer first: a copy, and
	 * that buffer's cold lines, per message. */
	if (first && final) {
		message(ss, len ? in : (const uint8_t *)"", len);
		return;
	}
	if (ss->rx_len + len > ss->rx_cap &&
	    !rx_grow(ss, ss->rx_len + len, limit)) {
		if (ss->rx_skip && final)
			srv_session_error(ss, ss->rx_refused, true, "%s",
					  ss->rx_why);
		return;
	}
	if (len) {
		memcpy(ss->rx + ss->rx_len, in, len);
		ss->rx_len += len;
	}
	if (!final)
		return;
	/* An empty message has no buffer yet: still a (refused) message. */
	message(ss, ss->rx_len ? ss->rx : (const uint8_t *)"", ss->rx_len);
	ss->rx_len = 0;
	/* Keep a small buffer; give back what an enrolment needed. */
	if (ss->rx_cap > 65536)
		rx_free(ss);
}

/* A piece of a client message's payload from lws's LWS_CALLBACK_RECEIVE
 * (receive() above), then the flush a burst's lot calls for. */
static void
received(struct srv_session *ss, const void *in, size_t len, bool first,
	 bool final, bool binary)
{
	struct srv *s = ss->srv;

	srv_ws_heard(ss);
	receive(ss, in, len, first, final, binary);
	/* a burst's emotions read flush_at at a time, each lot's frames
	 * sent before the next is read (OMOTE_FLUSH_AT) */
	if (s->flush_at && s->n_due >= s->flush_at)
		srv_avatar_flush(s);
}

int
srv_ws_callback(struct lws *wsi, enum lws_callback_reasons reason,
		void *user, void *in, size_t len)
{
	struct srv_session *ss = user;
	struct srv *s;

	switch (reason) {
	case LWS_CALLBACK_ESTABLISHED:
		established(srv_of(wsi), ss, wsi);
		return 0;
	case LWS_CALLBACK_RECEIVE:
		if (!ss || !ss->srv)
			return -1;
		received(ss, in, len, lws_is_first_fragment(wsi),
			 lws_is_final_fragment(wsi), lws_frame_is_binary(wsi));
		return 0;
	case LWS_CALLBACK_RECEIVE_PONG:
		if (ss && ss->srv)
			srv_ws_heard(ss);
		return 0;
	case LWS_CALLBACK_SERVER_WRITEABLE:
		if (!ss || !ss->srv)
			return -1;
		return srv_ws_writeable(ss);
	case LWS_CALLBACK_WS_PEER_INITIATED_CLOSE:
		/* lws echoes the close next: after a frame in flight */
		if (ss && ss->srv)
			srv_ws_settle(ss);
		return 0;
	case LWS_CALLBACK_CLOSED:
		if (ss && ss->srv)
			srv_ws_closing(ss);
		if (ss)
			closed(srv_of(wsi), ss);
		return 0;
	case LWS_CALLBACK_EVENT_WAIT_CANCELLED:
		s = lws_context_user(lws_get_context(wsi));
		if (s && s->pool)
			srv_pool_collect(s->pool);
		if (s)
			srv_fanout_reap(s->fanout);
		return 0;
	default:
		return srv_http_callback(wsi, reason, user, in, len);
	}
}
