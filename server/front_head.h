/*
 * The request head's judgment, for front.c (see front.h): pure, so that a
 * fuzz target (tests/fuzz/fuzz_front.c) can take it alone.
 */
#ifndef SRV_FRONT_HEAD_H
#define SRV_FRONT_HEAD_H

#include <stdbool.h>

/* The longest request head read here (request line and headers), and
 * the most header lines: larger is 414 (request line) or 431. */
#define SRV_FRONT_HEAD_MAX 8192
#define SRV_FRONT_MAX_HEADERS 64

/*
 * What a complete request head (NUL-terminated) gets: status NULL, lws
 * takes it; else front.c answers "status" itself, with `reason` as the
 * body (head_only: HEAD, no body), and closes.
 */
struct srv_front_verdict {
	const char *status;	/* "431 ...", "400 Bad Request", "200 OK" */
	bool head_only;
	char reason[96];
};

/* Judges a head: at most SRV_FRONT_MAX_HEADERS lines; HEAD /healthz; an
 * upgrade to WebSocket names omote.v1 among its subprotocols. */
void srv_front_judge(const char *head, struct srv_front_verdict *v);

#endif
