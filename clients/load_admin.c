/*
 * omote load --enroll: enrols the test avatars one at a time over
 * /v1/admin before the test and deletes them after it (unless --keep);
 * --save-tokens writes them out and --tokens reads them back.
 */
#include "config.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "load.h"

/* ---- enrolment and deletion of the test avatars ---- */

static void
admin_envelope(struct wsc_conn *c, Omote__V1__Envelope *m, void *user)
{
	struct load *L = user;

	if (m->msg_case == OMOTE__V1__ENVELOPE__MSG_ENROLLED) {
		snprintf(L->avatars[L->admin_i].token,
			 sizeof(L->avatars[L->admin_i].token), "%s",
			 m->enrolled->publish_token);
		wsc_close(c);
	} else if (m->msg_case == OMOTE__V1__ENVELOPE__MSG_DELETED) {
		wsc_close(c);
	} else if (m->msg_case == OMOTE__V1__ENVELOPE__MSG_ERROR) {
		cli_error("%s %s: %s: %s", L->admin_delete ? "delete" : "enrol",
			  L->avatars[L->admin_i].id,
			  om_error_code_name(m->error->code),
			  m->error->message);
		L->admin_failed = true;
		wsc_close(c);
	}
}

static void
admin_open(struct wsc_conn *c, void *user)
{
	struct load *L = user;
	const char *id = L->avatars[L->admin_i].id;
	struct net_enroll e = { L->admin, id, L->scan, L->scan_len, L->lm,
				"image", NULL, NULL };
	uint8_t *buf;
	size_t len;

	if (L->admin_delete)
		net_send_delete(c, L->admin, id);
	else if (net_pack_enroll(&e, &buf, &len) == 0)
		wsc_send(c, buf, len);
}

/* --save-tokens: the enrolled avatars as --tokens reads them. */
static int
save_tokens(const struct load *L)
{
	FILE *f = fopen(L->tokens_out, "w");

	if (!f) {
		cli_error("--save-tokens %s: %s", L->tokens_out,
			  strerror(errno));
		return -errno;
	}
	for (long i = 0; i < L->n_avatars; i++)
		fprintf(f, "%s %s\n", L->avatars[i].id, L->avatars[i].token);
	if (fclose(f) != 0) {
		cli_error("--save-tokens %s: %s", L->tokens_out,
			  strerror(errno));
		return -EIO;
	}
	return 0;
}

static void
admin_closed(struct wsc_conn *c, const char *why, bool retrying, void *user)
{
	struct load *L = user;

	if (!L->admin_delete && !L->avatars[L->admin_i].token[0] &&
	    !L->admin_failed) {
		cli_error("enrol %s: %s", L->avatars[L->admin_i].id, why);
		L->admin_failed = true;
	}
	if (L->admin_failed && !L->admin_delete) {
		wsc_stop(L->ws);
		return;
	}
	if (++L->admin_i < L->n_avatars) {
		load_start_admin(L);
	} else if (L->admin_delete) {
		wsc_stop(L->ws);
	} else {
		if (L->tty)
			fprintf(stderr, "omote load: enrolled %ld avatars\n",
				L->n_avatars);
		if (L->tokens_out && save_tokens(L) < 0) {
			L->admin_failed = true;
			wsc_stop(L->ws);
			return;
		}
		L->enrolled(L);
	}
}

static void
admin_message(struct wsc_conn *c, const uint8_t *buf, size_t len, void *user)
{
	net_dispatch(c, buf, len, user, admin_envelope);
}

static const struct wsc_ops admin_ops = {
	.open = admin_open,
	.message = admin_message,
	.closed = admin_closed,
};

void
load_start_admin(struct load *L)
{
	struct wsc_conn_opts co = { .url = L->url, .path = "/v1/admin" };

	if (wsc_open(L->ws, &co, &admin_ops, L, &L->admin_conn) < 0) {
		L->admin_failed = true;
		wsc_stop(L->ws);
	}
}

/* ---- the token files ---- */

int
load_read_tokens(struct load *L, const char *path)
{
	FILE *f = fopen(path, "r");
	char line[512];
	long n = 0;
	unsigned no = 0;

	if (!f) {
		cli_error("%s: %s", path, strerror(errno));
		return -errno;
	}
	while (n < L->n_avatars && fgets(line, sizeof(line), f)) {
		char id[80], tok[NET_TOKEN_MAX + 1];

		no++;
		if (line[0] == '#' || line[strspn(line, " \t\r\n")] == '\0')
			continue;
		if (sscanf(line, "%79s %128s", id, tok) != 2 ||
		    !om_avatar_id_valid(id, strlen(id))) {
			cli_error("%s:%u: expected 'AVATAR_ID PUBLISH_TOKEN'",
				  path, no);
			fclose(f);
			return -EINVAL;
		}
		snprintf(L->avatars[n].id, sizeof(L->avatars[n].id), "%s", id);
		snprintf(L->avatars[n].token, sizeof(L->avatars[n].token), "%s",
			 tok);
		n++;
	}
	fclose(f);
	if (n < L->n_avatars) {
		cli_error("%s: %ld avatars, --avatars asks for %ld", path, n,
			  L->n_avatars);
		return -EINVAL;
	}
	return 0;
}
