/*
 * What the network subcommands share: reading tokens (never from argv for
 * the admin token), checking avatar ids like the server does, and the
 * clients' codec: the messages of proto/omote.proto, packed and checked
 * through proto/envelope.h, on a wsclient connection.
 */
#ifndef OM_NETUTIL_H
#define OM_NETUTIL_H

#include <stdbool.h>
#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include "envelope.h"
#include "id.h"
#include "opts.h"
#include "wsclient.h"

#define NET_TOKEN_MAX 128

/* The client string of Hello. */
#define NET_CLIENT "omote-cli/" OMOTE_VERSION

/*
 * The first line of `path` without surrounding white space, into out[cap].
 * Empty or unreadable: -EINVAL / -errno with a message on stderr.
 */
int net_read_token_file(const char *path, char *out, size_t cap);

/*
 * A publish/view token from --token (value) or --token-file (path); exactly
 * one of them must be given. Messages on stderr.
 */
int net_token(const char *value, const char *file, char *out, size_t cap);

/* The admin token: --admin-token-file, else $OMOTE_ADMIN_TOKEN. */
int net_admin_token(const char *file, char *out, size_t cap);

/* Whether `id` is an avatar id (om_avatar_id_valid, the server's rule): 0,
 * or -EINVAL with a message on stderr naming --avatar. */
int net_check_avatar(const char *id);

/*
 * Unpacks a message from the server through proto's checks: its size and
 * unknown fields (om_envelope_unpack, at most WSC_MESSAGE_MAX bytes), then
 * the lengths tied to its counts (om_envelope_check_output), so that the
 * byte fields may be indexed freely. On success the caller frees *out with
 * omote__v1__envelope__free_unpacked(*out, NULL). Returns 0, or -EBADMSG /
 * -EMSGSIZE with the reason in why[why_len].
 */
int net_unpack(const uint8_t *buf, size_t len, Omote__V1__Envelope **out,
	       char *why, size_t why_len);

/* net_unpack that says a refusal on stderr. */
int net_decode(const uint8_t *buf, size_t len, Omote__V1__Envelope **out);

/* Packs and queues `env`; returns wsc_send's result or -ENOMEM. */
int net_send(struct wsc_conn *c, const Omote__V1__Envelope *env);

/* Sends Hello {version 1, role, token, mode, max_fps, NET_CLIENT}; FRAME
 * viewers ask for FRAME_PACKED. */
int net_send_hello(struct wsc_conn *c, Omote__V1__Role role,
		   const char *token, Omote__V1__Mode mode, unsigned max_fps);

/* The same with the frame codec chosen. */
int net_send_hello_codec(struct wsc_conn *c, Omote__V1__Role role,
			 const char *token, Omote__V1__Mode mode,
			 unsigned max_fps, Omote__V1__FrameCodec codec);

/* Sends Emotion {seq, client_time_us, the six weights, transition_ms}. */
int net_send_emotion(struct wsc_conn *c, uint64_t seq,
		     uint64_t client_time_us,
		     const float weights[OM_PROTO_WEIGHTS],
		     uint32_t transition_ms);

/* Sends a KeyFrameRequest. */
int net_send_key_frame_request(struct wsc_conn *c);

/* An Enroll message's fields (omote.proto); all borrowed. */
struct net_enroll {
	const char *admin_token, *avatar;
	const void *scan;	/* the OpenEXR file, scan_len bytes */
	size_t scan_len;
	const char *landmarks;	/* the TSV's text */
	const char *domain;	/* "image", "cartesian" or NULL: the default */
	const char *model;	/* the TSV's text or NULL: the default */
	const char *request_id;	/* the same for a retry; NULL: none */
};

/*
 * Packs Enroll `e` with WSC_PRE bytes of headroom, for wsc_send. Returns 0
 * or -ENOMEM; the caller owns *buf.
 */
int net_pack_enroll(const struct net_enroll *e, uint8_t **buf, size_t *len);

/* Sends Delete {admin_token, avatar}. */
int net_send_delete(struct wsc_conn *c, const char *admin_token,
		    const char *avatar);

/*
 * True for fatal errors that a later attempt may not meet (NOT_READY while
 * the server precomputes after a restart, SHUTTING_DOWN): reconnecting
 * clients retry those instead of giving up.
 */
bool net_error_is_transient(int code);

/* "/v1/avatars/<id>" into out[cap]. */
void net_avatar_path(const char *id, char *out, size_t cap);

/*
 * Raises the soft open-file limit to the hard one (one socket per
 * connection, and lws sizes its fd table from the limit). Returns 0, or
 * -EMFILE with a message in why[] when even the hard limit leaves fewer
 * than `need` descriptors.
 */
int net_raise_nofile(size_t need, char *why, size_t why_len);

/* Installs SIGINT/SIGTERM handlers that set *flag (and ignores SIGPIPE). */
void net_catch_signals(volatile sig_atomic_t *flag);

struct net_conn_args {
	const char *url, *avatar, *token, *token_file;
};

/* The connection flags of view, stream and replay, for their option
 * tables (opts.h): --url, --avatar, --token, --token-file into *a. */
#define NET_CONN_OPTS(a) OPT_STR("url", &(a)->url), \
	OPT_STR("avatar", &(a)->avatar), OPT_STR("token", &(a)->token), \
	OPT_STR("token-file", &(a)->token_file)

/* A decoded message for the command, borrowed for the call. */
typedef void (*net_envelope_fn)(struct wsc_conn *c, Omote__V1__Envelope *m,
				void *user);

/*
 * A wsc_ops.message: decodes buf (net_decode: a refusal is said on stderr
 * and the message dropped), hands it to fn and frees it.
 */
void net_dispatch(struct wsc_conn *c, const uint8_t *buf, size_t len,
		  void *user, net_envelope_fn fn);

/* What a command's session does with its connection (user: the
 * command's, given to net_session_run). */
struct net_ops {
	void (*open)(struct wsc_conn *c, void *user);	/* send Hello */
	net_envelope_fn envelope;
	/* the connection closed, before net_session_closed (may be NULL) */
	void (*closed)(void *user);
};

/*
 * One command's connection, from wsc_open to its exit status: the Ctrl-C
 * tick, the --timeout deadline and what a close means (a drop that is
 * retried says so; an unexpected final one is an error; one the command
 * asked for is the end). The command embeds it, sets ws and the settings
 * below, and calls net_session_run.
 */
struct net_session {
	struct wsc *ws;		/* the command's */
	struct wsc_conn *conn;
	int status;		/* exit status so far */
	/* the command is closing on purpose: a close now is no error */
	bool ending;
	bool over;		/* closed for good, the loop stopped */
	/* settings */
	unsigned tick_ms;	/* how often Ctrl-C is looked for */
	int interrupt_status;	/* Ctrl-C: exit status (0: unchanged) */
	bool interrupt_stops;	/* Ctrl-C: stop the loop at once instead of
				 * waiting for the close (which waits for the
				 * send queue to drain) */
	void (*tick_fn)(struct net_session *s);	/* each tick, or NULL */
	/* --timeout ran out: says so on stderr (status 1 follows); needed
	 * when net_session_run gets a timeout */
	void (*timed_out)(struct net_session *s);
	/* reconnect only once a connection opened: a refused or wrong
	 * address is one message at once (enroll, whose retries resend) */
	bool retry_after_open;
	struct wsc_timer tick, deadline;
	const struct net_ops *ops;	/* net_session_run's */
	void *user;
};

/*
 * Installs the signal handlers, opens the connection (`user` goes to the
 * ops; each close is reported with net_session_closed), arms the tick and, when timeout_s > 0, the deadline, and runs the
 * loop until the session is over. Returns 2 when wsc_open fails (its
 * message is on stderr), else the session's status.
 */
int net_session_run(struct net_session *s, const struct wsc_conn_opts *co,
		    const struct net_ops *ops, void *user, double timeout_s);

/* The command is done (status: the exit status, 0: unchanged): closes. */
void net_session_end(struct net_session *s, int status);

/* Reports a close as above and, unless it is retried, stops the loop. */
void net_session_closed(struct net_session *s, const char *why,
			bool retrying);

#endif
