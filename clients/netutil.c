/* Helpers of the network subcommands (clients/netutil.h). */
#include "config.h"

#include <errno.h>
#include <signal.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

#include "cli.h"
#include "netutil.h"

int
net_read_token_file(const char *path, char *out, size_t cap)
{
	char line[NET_TOKEN_MAX + 2];
	FILE *f = fopen(path, "r");
	size_t n;
	char *p;

	if (!f) {
		int e = errno;

		cli_error("%s: %s", path, strerror(e));
		return -e;
	}
	if (!fgets(line, sizeof(line), f))
		line[0] = '\0';
	fclose(f);
	for (p = line; *p == ' ' || *p == '\t'; p++)
		;
	n = strlen(p);
	while (n && (p[n - 1] == '\n' || p[n - 1] == '\r' || p[n - 1] == ' ' ||
		     p[n - 1] == '\t'))
		n--;
	if (n == 0 || n >= cap || n > NET_TOKEN_MAX) {
		cli_error("%s: no token on its first line", path);
		return -EINVAL;
	}
	memcpy(out, p, n);
	out[n] = '\0';
	return 0;
}

int
net_token(const char *value, const char *file, char *out, size_t cap)
{
	if (value && file) {
		cli_error("give --token or --token-file, not both");
		return -EINVAL;
	}
	if (file)
		return net_read_token_file(file, out, cap);
	if (!value || !*value) {
		cli_error("--token or --token-file is required");
		return -EINVAL;
	}
	if (strlen(value) >= cap) {
		cli_error("--token: too long");
		return -EINVAL;
	}
	strcpy(out, value);
	return 0;
}

int
net_admin_token(const char *file, char *out, size_t cap)
{
	const char *env;

	if (file)
		return net_read_token_file(file, out, cap);
	env = getenv("OMOTE_ADMIN_TOKEN");
	if (!env || !*env) {
		cli_error("the admin token comes from --admin-token-file FILE "
			  "or the environment variable OMOTE_ADMIN_TOKEN "
			  "(never the command line)");
		return -EINVAL;
	}
	if (strlen(env) >= cap) {
		cli_error("OMOTE_ADMIN_TOKEN: too long");
		return -EINVAL;
	}
	strcpy(out, env);
	return 0;
}

int
net_read_file(const char *path, size_t max, char **out, size_t *len)
{
	FILE *f = fopen(path, "rb");
	char *buf = NULL;
	size_t n = 0, cap = 0;

	if (!f) {
		int e = errno;

		cli_error("%s: %s", path, strerror(e));
		return -e;
	}
	for (;;) {
		size_t r;

		if (n == cap) {
			char *p;

			cap = cap ? cap * 2 : 65536;
			p = realloc(buf, cap + 1);
			if (!p) {
				free(buf);
				fclose(f);
				return -ENOMEM;
			}
			buf = p;
		}
		r = fread(buf + n, 1, cap - n, f);
		n += r;
		if (n > max) {
			cli_error("%s: above %zu KiB, the limit", path,
				  max >> 10);
			free(buf);
			fclose(f);
			return -EFBIG;
		}
		if (r == 0)
			break;
	}
	fclose(f);
	buf[n] = '\0';
	*out = buf;
	*len = n;
	return 0;
}

bool
net_avatar_id_ok(const char *id)
{
	size_t n = strlen(id);

	if (n < 1 || n > 64)
		return false;
	for (size_t i = 0; i < n; i++)
		if (!((id[i] >= 'a' && id[i] <= 'z') ||
		      (id[i] >= '0' && id[i] <= '9') || id[i] == '_' ||
		      id[i] == '-'))
			return false;
	return true;
}

int
net_check_avatar(const char *id)
{
	if (net_avatar_id_ok(id))
		return 0;
	cli_error("--avatar '%s': 1 to 64 of a-z 0-9 _ -", id);
	return -EINVAL;
}

int
net_decode(const uint8_t *buf, size_t len, struct wire_msg *m)
{
	char why[256];

	if (wire_decode(buf, len, m, why, sizeof(why)) < 0) {
		cli_error("bad message from the server: %s", why);
		return -EBADMSG;
	}
	return 0;
}

int
net_send(struct wsc_conn *c, const struct wire_msg *m)
{
	uint8_t *buf;
	size_t len;
	int ret = wire_encode(m, WSC_PRE, &buf, &len);

	if (ret < 0)
		return ret;
	return wsc_send(c, buf, len);
}

int
net_send_hello(struct wsc_conn *c, enum wire_role role, const char *token,
	       enum wire_mode mode, unsigned max_fps)
{
	return net_send_hello_codec(c, role, token, mode, max_fps,
				    mode == WIRE_FRAME_MODE ?
				    WIRE_FRAME_PACKED : WIRE_FRAME_RAW);
}

int
net_send_hello_codec(struct wsc_conn *c, enum wire_role role,
		     const char *token, enum wire_mode mode, unsigned max_fps,
		     enum wire_frame_codec codec)
{
	struct wire_msg m = { .type = WIRE_HELLO };

	m.u.hello.version = 1;
	m.u.hello.role = role;
	m.u.hello.token = token;
	m.u.hello.mode = mode;
	m.u.hello.max_fps = max_fps;
	m.u.hello.client = NET_CLIENT;
	m.u.hello.frame_codec = codec;
	return net_send(c, &m);
}

bool
net_error_is_transient(int code)
{
	return code == 10 || code == 20;	/* NOT_READY, SHUTTING_DOWN */
}

void
net_avatar_path(const char *id, char *out, size_t cap)
{
	snprintf(out, cap, "/v1/avatars/%s", id);
}

int
net_raise_nofile(size_t need, char *why, size_t why_len)
{
	struct rlimit rl;

	if (getrlimit(RLIMIT_NOFILE, &rl) < 0)
		return 0;	/* nothing known: let the sockets tell */
	if (rl.rlim_cur < rl.rlim_max) {
		rlim_t was = rl.rlim_cur;

		rl.rlim_cur = rl.rlim_max;
		if (setrlimit(RLIMIT_NOFILE, &rl) < 0)
			rl.rlim_cur = was;
	}
	if (rl.rlim_cur != RLIM_INFINITY && rl.rlim_cur < need) {
		snprintf(why, why_len, "%zu open files needed (one per "
			 "connection), the limit is %llu (ulimit -Hn)", need,
			 (unsigned long long)rl.rlim_cur);
		return -EMFILE;
	}
	return 0;
}

static volatile sig_atomic_t *stop_flag;

static void
on_signal(int sig)
{
	if (stop_flag)
		*stop_flag = sig;
}

void
net_catch_signals(volatile sig_atomic_t *flag)
{
	struct sigaction sa;

	stop_flag = flag;
	memset(&sa, 0, sizeof(sa));
	sa.sa_handler = on_signal;
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	signal(SIGPIPE, SIG_IGN);
}

bool
net_conn_arg(struct net_conn_args *a, int c, const char *arg)
{
	switch (c) {
	case 'u': a->url = arg; return true;
	case 'a': a->avatar = arg; return true;
	case 't': a->token = arg; return true;
	case 'T': a->token_file = arg; return true;
	default: return false;
	}
}

/* ---- a command's session ---- */

static volatile sig_atomic_t interrupted;

static void
session_tick(struct wsc_timer *t)
{
	struct net_session *s = (struct net_session *)((char *)t -
		offsetof(struct net_session, tick));

	if (s->tick_fn)
		s->tick_fn(s);
	if (interrupted && !s->ending)
		net_session_end(s, s->interrupt_status);
	if (interrupted && s->interrupt_stops) {
		wsc_stop(s->ws);
		return;
	}
	wsc_timer_start(s->ws, &s->tick, (uint64_t)s->tick_ms * 1000,
			session_tick);
}

static void
session_deadline(struct wsc_timer *t)
{
	struct net_session *s = (struct net_session *)((char *)t -
		offsetof(struct net_session, deadline));

	s->timed_out(s);
	net_session_end(s, 1);
	wsc_stop(s->ws);	/* even if the close handshake hangs */
}

int
net_session_run(struct net_session *s, const struct wsc_conn_opts *co,
		const struct wsc_ops *ops, void *user, double timeout_s)
{
	net_catch_signals(&interrupted);
	if (wsc_open(s->ws, co, ops, user, &s->conn) < 0)
		return 2;
	wsc_timer_start(s->ws, &s->tick, (uint64_t)s->tick_ms * 1000,
			session_tick);
	if (timeout_s > 0)
		wsc_timer_start(s->ws, &s->deadline,
				(uint64_t)(timeout_s * 1e6), session_deadline);
	/* a connection that failed at once is over before the loop runs */
	if (!s->over)
		wsc_run(s->ws);
	return s->status;
}

void
net_session_end(struct net_session *s, int status)
{
	if (status)
		s->status = status;
	s->ending = true;
	wsc_close(s->conn);
}

void
net_session_closed(struct net_session *s, const char *why, bool retrying)
{
	/* wsc never retries a close we asked for */
	if (retrying) {
		cli_error("%s; reconnecting", why);
		return;
	}
	if (!s->ending) {
		cli_error("%s", why);
		s->status = 1;
	}
	s->ending = true;
	s->over = true;
	wsc_stop(s->ws);
}
