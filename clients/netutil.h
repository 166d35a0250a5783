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

/* Installs SIGINT/SIGTERM handlers that set *flag (and ignores SIGPIPE). */
void net_catch_signals(volatile sig_atomic_t *flag);

#endif
