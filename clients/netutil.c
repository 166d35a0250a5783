/* Helpers of the network subcommands (clients/netutil.h). */
#include "config.h"

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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
