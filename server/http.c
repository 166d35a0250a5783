/*
 * HTTP on the WebSocket port: /healthz and /metrics answered here, every
 * other path served from the web root by lws's file mount (main.c). Bodies
 * are small and made whole before the headers go out.
 */
#include "config.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fanout.h"
#include "front.h"
#include "http.h"
#include "log.h"
#include "metrics.h"
#include "room.h"
#include "server.h"
#include "session.h"

struct srv_http {
	char *body;		/* malloc'd */
	size_t len, sent;
};

_Static_assert(sizeof(struct srv_http) <= sizeof(struct srv_session),
	       "HTTP state lives in the session's storage");

#define CHUNK 16384

static int
respond(struct lws *wsi, struct srv_http *h, unsigned status,
	const char *type, char *body, size_t len)
{
	uint8_t buf[LWS_PRE + 1024], *start = &buf[LWS_PRE], *p = start;
	uint8_t *end = &buf[sizeof(buf) - 1];

	h->body = body;
	h->len = len;
	h->sent = 0;
	if (lws_add_http_common_headers(wsi, status, type, len, &p, end) ||
	    lws_add_http_header_by_name(wsi,
			(const unsigned char *)"cache-control:",
			(const unsigned char *)"no-store", 8, &p, end) ||
	    lws_finalize_write_http_header(wsi, start, &p, end))
		return 1;
	lws_callback_on_writable(wsi);
	return 0;
}

static int
request(struct lws *wsi, struct srv_http *h)
{
	struct srv *s = srv_of(wsi);
	char uri[128], *body = NULL;
	size_t len = 0;

	memset(h, 0, sizeof(*h));
	if (lws_hdr_copy(wsi, uri, sizeof(uri), WSI_TOKEN_GET_URI) < 0)
		uri[0] = '\0';
	s->metrics.http_requests++;
	if (!strcmp(uri, "/healthz")) {
		const char *t = s->shutting_down ? "shutting down\n" : "ok\n";

		body = strdup(t);
		if (!body)
			return 1;
		return respond(wsi, h, s->shutting_down ? 503 : 200,
			       "text/plain", body, strlen(body));
	}
	if (!strcmp(uri, "/metrics")) {
		struct srv_front_stats fs;
		struct srv_fanout_stats fo;

		srv_avatar_memory(s, &s->metrics.avatar_bytes,
				  &s->metrics.full_warps);
		srv_front_stats(s->front, &fs);
		s->metrics.front_pending = (uint64_t)fs.pending;
		s->metrics.front_timed_out = fs.timed_out;
		s->metrics.front_evicted = fs.evicted;
		s->metrics.tls_relays = (uint64_t)fs.relays;
		srv_fanout_stats(s->fanout, &fo);
		s->metrics.fanout_sends = fo.sends;
		s->metrics.fanout_enters = fo.enters;
		s->metrics.fanout_short = fo.partial + fo.again;
		s->metrics.fanout_threads = (uint64_t)fo.threads;
		s->metrics.fanout_handed = fo.handed;
		s->metrics.fanout_fixed = fo.fixed;
		if (srv_metrics_format(&s->metrics, &body, &len) < 0)
			return 1;
		return respond(wsi, h, 200, "text/plain; version=0.0.4", body,
			       len);
	}
	body = strdup("not found\n");
	if (!body)
		return 1;
	return respond(wsi, h, 404, "text/plain", body, strlen(body));
}

static int
writeable(struct lws *wsi, struct srv_http *h)
{
	uint8_t buf[LWS_PRE + CHUNK];
	size_t n = h->len - h->sent;
	bool last;

	if (!h->body)
		return 0;
	if (n > CHUNK)
		n = CHUNK;
	last = h->sent + n == h->len;
	memcpy(&buf[LWS_PRE], h->body + h->sent, n);
	if (lws_write(wsi, &buf[LWS_PRE], n, last ? LWS_WRITE_HTTP_FINAL :
		      LWS_WRITE_HTTP) != (int)n)
		return -1;
	h->sent += n;
	if (!last) {
		lws_callback_on_writable(wsi);
		return 0;
	}
	free(h->body);
	h->body = NULL;
	return lws_http_transaction_completed(wsi) ? -1 : 0;
}

int
srv_http_callback(struct lws *wsi, enum lws_callback_reasons reason,
		  void *user, void *in, size_t len)
{
	struct srv_http *h = user;

	switch (reason) {
	case LWS_CALLBACK_HTTP:
		return request(wsi, h);
	case LWS_CALLBACK_HTTP_WRITEABLE:
		return h ? writeable(wsi, h) : 0;
	case LWS_CALLBACK_CLOSED_HTTP:
		if (h) {
			free(h->body);
			h->body = NULL;
		}
		break;
	default:
		break;
	}
	return lws_callback_http_dummy(wsi, reason, user, in, len);
}
