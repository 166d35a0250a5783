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

/* `value` into out[cap], or -EINVAL naming `what` when it does not fit. */
static int
copy_token(const char *what, const char *value, char *out, size_t cap)
{
	if (strlen(value) >= cap) {
		cli_error("%s: too long", what);
		return -EINVAL;
	}
	strcpy(out, value);
	return 0;
}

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
	return copy_token("--token", value, out, cap);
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
	return copy_token("OMOTE_ADMIN_TOKEN", env, out, cap);
}

int
net_check_avatar(const char *id)
{
	if (om_avatar_id_valid(id, strlen(id)))
		return 0;
	cli_error("--avatar '%s': 1 to %d of a-z 0-9 _ -", id,
		  OM_AVATAR_ID_MAX);
	return -EINVAL;
}

int
net_unpack(const uint8_t *buf, size_t len, Omote__V1__Envelope **out,
	   char *why, size_t why_len)
{
	Omote__V1__Envelope *env;
	int ret = om_envelope_unpack(buf, len, WSC_MESSAGE_MAX, &env, why,
				     why_len);

	if (ret < 0)
		return ret;
	ret = om_envelope_check_output(env, why, why_len);
	if (ret < 0) {
		omote__v1__envelope__free_unpacked(env, NULL);
		return ret;
	}
	*out = env;
	return 0;
}

int
net_decode(const uint8_t *buf, size_t len, Omote__V1__Envelope **out)
{
	char why[256];
	int ret = net_unpack(buf, len, out, why, sizeof(why));

	if (ret < 0)
		cli_error("bad message from the server: %s", why);
	return ret;
}

int
net_send(struct wsc_conn *c, const Omote__V1__Envelope *env)
{
	uint8_t *buf;
	size_t len;
	int ret = om_envelope_pack(env, WSC_PRE, &buf, &len);

	if (ret < 0)
		return ret;
	return wsc_send(c, buf, len);
}

int
net_send_hello(struct wsc_conn *c, Omote__V1__Role role, const char *token,
	       Omote__V1__Mode mode, unsigned max_fps)
{
	return net_send_hello_codec(c, role, token, mode, max_fps,
				    mode == OMOTE__V1__MODE__FRAME ?
				    OMOTE__V1__FRAME_CODEC__FRAME_PACKED :
				    OMOTE__V1__FRAME_CODEC__FRAME_RAW);
}

int
net_send_hello_codec(struct wsc_conn *c, Omote__V1__Role role,
		     const char *token, Omote__V1__Mode mode, unsigned max_fps,
		     Omote__V1__FrameCodec codec)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Hello h = OMOTE__V1__HELLO__INIT;

	h.version = OM_PROTO_VERSION;
	h.role = role;
	h.token = (char *)token;
	h.mode = mode;
	h.max_fps = max_fps;
	h.client = NET_CLIENT;
	h.frame_codec = codec;
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_HELLO;
	env.hello = &h;
	return net_send(c, &env);
}

int
net_send_emotion(struct wsc_conn *c, uint64_t seq, uint64_t client_time_us,
		 const float weights[OM_PROTO_WEIGHTS], uint32_t transition_ms)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Emotion e = OMOTE__V1__EMOTION__INIT;
	float w[OM_PROTO_WEIGHTS];

	memcpy(w, weights, sizeof(w));
	e.seq = seq;
	e.client_time_us = client_time_us;
	e.n_weights = OM_PROTO_WEIGHTS;
	e.weights = w;
	e.transition_ms = transition_ms;
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_EMOTION;
	env.emotion = &e;
	return net_send(c, &env);
}

int
net_send_key_frame_request(struct wsc_conn *c)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__KeyFrameRequest k = OMOTE__V1__KEY_FRAME_REQUEST__INIT;

	env.msg_case = OMOTE__V1__ENVELOPE__MSG_KEY_FRAME_REQUEST;
	env.key_frame_request = &k;
	return net_send(c, &env);
}

int
net_pack_enroll(const struct net_enroll *e, uint8_t **buf, size_t *len)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Enroll m = OMOTE__V1__ENROLL__INIT;

	/* protobuf-c wants a string even where it is empty */
	m.admin_token = (char *)e->admin_token;
	m.avatar = (char *)e->avatar;
	m.scan.data = (uint8_t *)e->scan;
	m.scan.len = e->scan_len;
	m.landmarks = (char *)e->landmarks;
	m.domain = (char *)(e->domain ? e->domain : "");
	m.model = (char *)(e->model ? e->model : "");
	m.request_id = (char *)(e->request_id ? e->request_id : "");
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_ENROLL;
	env.enroll = &m;
	return om_envelope_pack(&env, WSC_PRE, buf, len);
}

int
net_send_delete(struct wsc_conn *c, const char *admin_token,
		const char *avatar)
{
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Delete d = OMOTE__V1__DELETE__INIT;

	d.admin_token = (char *)admin_token;
	d.avatar = (char *)avatar;
	env.msg_case = OMOTE__V1__ENVELOPE__MSG_DELETE;
	env.delete_ = &d;
	return net_send(c, &env);
}

bool
net_error_is_transient(int code)
{
	return code == OMOTE__V1__ERROR_CODE__NOT_READY ||
	       code == OMOTE__V1__ERROR_CODE__SHUTTING_DOWN;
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

void
net_dispatch(struct wsc_conn *c, const uint8_t *buf, size_t len, void *user,
	     net_envelope_fn fn)
{
	Omote__V1__Envelope *m;

	if (net_decode(buf, len, &m) < 0)
		return;
	fn(c, m, user);
	omote__v1__envelope__free_unpacked(m, NULL);
}

static void
session_open(struct wsc_conn *c, void *session)
{
	struct net_session *s = session;

	s->ops->open(c, s->user);
}

static void
session_message(struct wsc_conn *c, const uint8_t *buf, size_t len,
		void *session)
{
	struct net_session *s = session;

	net_dispatch(c, buf, len, s->user, s->ops->envelope);
}

static void
session_closed(struct wsc_conn *c, const char *why, bool retrying,
	       void *session)
{
	struct net_session *s = session;

	if (s->ops->closed)
		s->ops->closed(s->user);
	/* (a retry then scheduled never fires: the loop stops) */
	if (s->retry_after_open && !wsc_counters(c)->connects)
		retrying = false;
	net_session_closed(s, why, retrying);
}

static const struct wsc_ops session_ops = {
	.open = session_open,
	.message = session_message,
	.closed = session_closed,
};

int
net_session_run(struct net_session *s, const struct wsc_conn_opts *co,
		const struct net_ops *ops, void *user, double timeout_s)
{
	net_catch_signals(&interrupted);
	s->ops = ops;
	s->user = user;
	if (wsc_open(s->ws, co, &session_ops, s, &s->conn) < 0)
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
