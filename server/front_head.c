/* The request head's judgment (see front_head.h). */
#include "config.h"

#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "front_head.h"

/* Case-insensitive search for a header line "Name:" (before the blank
 * line that ends the head); its value or NULL. */
static const char *
header(const char *head, const char *name, size_t *len)
{
	size_t n = strlen(name);

	for (const char *l = strchr(head, '\n'); l; l = strchr(l, '\n')) {
		const char *v, *e;

		l++;
		if (*l == '\r' || *l == '\n')
			break;	/* the blank line: what follows is no header */
		if (strncasecmp(l, name, n) || l[n] != ':')
			continue;
		v = l + n + 1;
		while (*v == ' ' || *v == '\t')
			v++;
		e = v + strcspn(v, "\r\n");
		*len = (size_t)(e - v);
		return v;
	}
	return NULL;
}

/*
 * Whether the comma-separated list [v, v + len) holds `token` (spaces and
 * tabs around the commas are HTTP's optional white space); `any_case` for
 * Upgrade's tokens, not for subprotocols, which lws compares exactly.
 */
static bool
has_token(const char *v, size_t len, const char *token, bool any_case)
{
	size_t n = strlen(token);

	while (len) {
		size_t k = 0, t;

		while (k < len && (v[k] == ' ' || v[k] == '\t' || v[k] == ','))
			k++;
		v += k;
		len -= k;
		t = 0;
		while (t < len && v[t] != ',' && v[t] != ' ' && v[t] != '\t')
			t++;
		if (t == n && !(any_case ? strncasecmp(v, token, n) :
				strncmp(v, token, n)))
			return true;
		v += t;
		len -= t;
	}
	return false;
}

void
srv_front_judge(const char *h, struct srv_front_verdict *out)
{
	struct srv_front_verdict v = { NULL, false, "" };
	const char *val;
	size_t vlen;
	int lines = 0;

	for (const char *l = strchr(h, '\n'); l && l[1] && l[1] != '\r' &&
	     l[1] != '\n'; l = strchr(l + 1, '\n'))
		lines++;
	if (lines > SRV_FRONT_MAX_HEADERS) {
		v.status = "431 Request Header Fields Too Large";
		snprintf(v.reason, sizeof(v.reason), "more than %d header "
			 "lines", SRV_FRONT_MAX_HEADERS);
	} else if (!strncmp(h, "HEAD /healthz ", 14)) {
		v.status = "200 OK";
		v.head_only = true;
		snprintf(v.reason, sizeof(v.reason), "ok");
	} else if ((val = header(h, "Upgrade", &vlen)) &&
		   has_token(val, vlen, "websocket", true)) {
		val = header(h, "Sec-WebSocket-Protocol", &vlen);
		if (!val) {
			v.status = "400 Bad Request";
			snprintf(v.reason, sizeof(v.reason), "a WebSocket "
				 "upgrade needs Sec-WebSocket-Protocol: "
				 "omote.v1");
		} else if (!has_token(val, vlen, "omote.v1", false)) {
			v.status = "400 Bad Request";
			snprintf(v.reason, sizeof(v.reason), "subprotocol "
				 "'%.*s' is unknown: this server speaks "
				 "omote.v1", (int)(vlen > 40 ? 40 : vlen), val);
		}
	}
	*out = v;
}
