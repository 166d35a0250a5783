/*
 * What the network subcommands share: reading tokens (never from argv for
 * the admin token), checking avatar ids like the server does, and sending
 * wire messages on a wsclient connection.
 */
#ifndef OM_NETUTIL_H
#define OM_NETUTIL_H

#include <stdbool.h>
#include <signal.h>
#include <stddef.h>

#include "wire.h"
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

/*
 * Reads a whole file (at most `max` bytes) into a new NUL-terminated buffer
 * *out of *len bytes, caller frees. Messages name the file. Returns 0,
 * -errno, -EFBIG or -ENOMEM.
 */
int net_read_file(const char *path, size_t max, char **out, size_t *len);

/* 1..64 of [a-z0-9_-], as the server requires. */
bool net_avatar_id_ok(const char *id);

/* The same for --avatar: 0, or -EINVAL with a message on stderr. */
int net_check_avatar(const char *id);

/* Decodes a message from the server into *m (wire_msg_fini it after);
 * an undecodable one is said on stderr: -EBADMSG. */
int net_decode(const uint8_t *buf, size_t len, struct wire_msg *m);

/* Encodes and queues `m`; returns wsc_send's result or -ENOMEM. */
int net_send(struct wsc_conn *c, const struct wire_msg *m);

/* Sends Hello {version 1, role, token, mode, max_fps, NET_CLIENT}; FRAME
 * viewers ask for FRAME_PACKED. */
int net_send_hello(struct wsc_conn *c, enum wire_role role, const char *token,
		   enum wire_mode mode, unsigned max_fps);

/* The same with the frame codec chosen. */
int net_send_hello_codec(struct wsc_conn *c, enum wire_role role,
			 const char *token, enum wire_mode mode,
			 unsigned max_fps, enum wire_frame_codec codec);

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

/*
 * The connection flags of view, stream and replay, for their longopts[]:
 * --url, --avatar, --token, --token-file ('u', 'a', 't', 'T').
 */
#define NET_CONN_OPTIONS \
	{ "url", required_argument, NULL, 'u' }, \
	{ "avatar", required_argument, NULL, 'a' }, \
	{ "token", required_argument, NULL, 't' }, \
	{ "token-file", required_argument, NULL, 'T' }

struct net_conn_args {
	const char *url, *avatar, *token, *token_file;
};

/* Keeps getopt's answer `c` with its argument when it is one of
 * NET_CONN_OPTIONS: true, else false (the command's own option). */
bool net_conn_arg(struct net_conn_args *a, int c, const char *arg);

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
	struct wsc_timer tick, deadline;
};

/*
 * Installs the signal handlers, opens the connection (`user` goes to the
 * ops), arms the tick and, when timeout_s > 0, the deadline, and runs the
 * loop until the session is over. Returns 2 when wsc_open fails (its
 * message is on stderr), else the session's status.
 */
int net_session_run(struct net_session *s, const struct wsc_conn_opts *co,
		    const struct wsc_ops *ops, void *user, double timeout_s);

/* The command is done (status: the exit status, 0: unchanged): closes. */
void net_session_end(struct net_session *s, int status);

/* For the command's ops->closed: reports the close as above and, unless
 * it is retried, stops the loop. */
void net_session_closed(struct net_session *s, const char *why,
			bool retrying);

#endif
