/*
 * libFuzzer target for srv_front_judge (server/front_head.c): every request
 * head that server/front.c reads, on plain HTTP and inside TLS, before lws
 * sees a byte. The input, cut at its first NUL and at SRV_FRONT_HEAD_MAX,
 * is a head (a blank line is added if it has none). Properties: the verdict
 * is one of the four; a refusal says why in a reason that fits; more than
 * SRV_FRONT_MAX_HEADERS lines is 431 whatever they say; HEAD's 200 only for
 * HEAD /healthz; and no upgrade to WebSocket reaches lws unless the head
 * has "omote.v1" somewhere (the tokens found here by strtok_r, apart from
 * front_head.c's own reading).
 */
#include "config.h"

#include <stdbool.h>
#include <strings.h>

#include "front_head.h"
#include "fuzz.h"

/* Lines after the request line up to the blank one, as HTTP counts them. */
static int
header_lines(const char *h)
{
	int n = 0;

	for (const char *l = strchr(h, '\n'); l && l[1] && l[1] != '\r' &&
	     l[1] != '\n'; l = strchr(l + 1, '\n'))
		n++;
	return n;
}

/* Whether the first "Upgrade:" header line has the token "websocket". */
static bool
upgrades(const char *h)
{
	char line[SRV_FRONT_HEAD_MAX], *save, *t;

	for (const char *l = strchr(h, '\n'); l; l = strchr(l, '\n')) {
		size_t n;

		l++;
		if (*l == '\r' || *l == '\n')
			return false;	/* the head's end */
		if (strncasecmp(l, "upgrade:", 8))
			continue;
		n = strcspn(l + 8, "\r\n");
		memcpy(line, l + 8, n);
		line[n] = '\0';
		for (t = strtok_r(line, " ,\t", &save); t;
		     t = strtok_r(NULL, " ,\t", &save))
			if (!strcasecmp(t, "websocket"))
				return true;
		return false;
	}
	return false;
}

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static char head[SRV_FRONT_HEAD_MAX + 8];
	struct srv_front_verdict v;
	size_t n = strnlen((const char *)data, size);

	if (n > SRV_FRONT_HEAD_MAX - 1)
		n = SRV_FRONT_HEAD_MAX - 1;
	memcpy(head, data, n);
	head[n] = '\0';
	if (!strstr(head, "\r\n\r\n") && !strstr(head, "\n\n"))
		memcpy(head + n, "\r\n\r\n", 5);
	memset(&v, 0x5a, sizeof(v));
	srv_front_judge(head, &v);
	if (!v.status) {
		FUZZ_CHECK(header_lines(head) <= SRV_FRONT_MAX_HEADERS);
		FUZZ_CHECK(!upgrades(head) || strstr(head, "omote.v1"));
		return 0;
	}
	FUZZ_CHECK(memchr(v.reason, '\0', sizeof(v.reason)) && v.reason[0]);
	if (header_lines(head) > SRV_FRONT_MAX_HEADERS)
		FUZZ_CHECK(!strcmp(v.status,
				   "431 Request Header Fields Too Large"));
	if (!strcmp(v.status, "200 OK"))
		FUZZ_CHECK(v.head_only && !strncmp(head, "HEAD /healthz ", 14));
	else
		FUZZ_CHECK(!v.head_only &&
			   (!strcmp(v.status, "400 Bad Request") ||
			    !strncmp(v.status, "431 ", 4)));
	return 0;
}
