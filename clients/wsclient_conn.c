/*
 * A connection's life on its wsi, below wsclient.c (the context, connecting,
 * the public calls): the omote.v1 protocol's lws callback and what opts.raw
 * (wsclient_raw.c) shares with it: the send queue, the message being
 * received and the loss of the wsi, whose reconnect is struct wsc.retry.
 */
#include "config.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wsclient_priv.h"

#define CHUNK (64 * 1024)

void
wsc__queue_clear(struct wsc_conn *c)
{
	struct msg *m, *next;

	for (m = c->head; m; m = next) {
		next = m->next;
		free(m->buf);
		free(m);
	}
	c->head = c->tail = NULL;
	c->queued = 0;
}

void
wsc__lost(struct wsc_conn *c, const char *why)
{
	bool retry;

	if (c->error_reported)
		return;
	c->error_reported = true;
	c->wsi = NULL;
	c->open = false;
	c->counters.failures++;
	wsc__queue_clear(c);
	c->rx_len = 0;
	c->rx_decided = c->rx_skip = false;
	retry = c->opts.reconnect && !c->closing &&
		(!c->opts.max_retries || c->retries < c->opts.max_retries);
	if (!retry)
		c->finished = true;
	if (c->ws->destroying)
		return;		/* the owner is tearing down: no callbacks */
	if (c->ops->closed)
		c->ops->closed(c, why, retry, c->user);
	if (retry && !c->finished)
		c->ws->retry(c);
}

int
wsc__rx_append(struct wsc_conn *c, const void *in, size_t len)
{
	if (c->rx_overflow)
		return 0;
	if (!c->rx_decided && len && c->ops->assemble) {
		c->rx_decided = true;
		c->rx_skip = !c->ops->assemble(c, in, len, c->user);
	}
	if (c->rx_skip) {
		/* keep only the head; nothing to bound, nothing to grow */
		if (c->rx_len < WSC_HEAD) {
			size_t n = WSC_HEAD - c->rx_len < len ?
				   WSC_HEAD - c->rx_len : len;

			if (!c->rx && !(c->rx = malloc(WSC_HEAD)))
				return -1;
			if (c->rx_cap < WSC_HEAD)
				c->rx_cap = WSC_HEAD;
			memcpy(c->rx + c->rx_len, in, n);
			c->rx_len += n;
		}
		return 0;
	}
	if (c->rx_len + len > c->opts.max_message) {
		c->rx_overflow = true;
		return -1;
	}
	if (c->rx_len + len > c->rx_cap) {
		size_t cap = c->rx_cap ? c->rx_cap : 65536;
		uint8_t *p;

		while (cap < c->rx_len + len)
			cap *= 2;
		p = realloc(c->rx, cap);
		if (!p)
			return -1;
		c->rx = p;
		c->rx_cap = cap;
	}
	memcpy(c->rx + c->rx_len, in, len);
	c->rx_len += len;
	return 0;
}

int
wsc__deliver_whole(struct wsc_conn *c, const uint8_t *buf, size_t len)
{
	if (len > c->opts.max_message)
		return -1;
	if (len > WSC_HEAD && c->ops->assemble &&
	    !c->ops->assemble(c, buf, len, c->user))
		len = WSC_HEAD;
	c->counters.messages_in++;
	if (c->ops->message && !c->closing)
		c->ops->message(c, buf, len, c->user);
	return 0;
}

void
wsc__deliver(struct wsc_conn *c)
{
	c->counters.messages_in++;
	if (c->ops->message && !c->closing)
		c->ops->message(c, c->rx, c->rx_len, c->user);
	c->rx_len = 0;
	c->rx_decided = c->rx_skip = false;
	if (c->rx_cap > (1u << 20)) {
		/* a MeshInit is megabytes, the frames after it are small:
		 * do not keep its buffer per viewer */
		free(c->rx);
		c->rx = NULL;
		c->rx_cap = 0;
	}
}

void
wsc__written(struct wsc_conn *c, struct lws *wsi, bool head_done)
{
	struct msg *m = c->head;

	if (head_done) {
		c->head = m->next;
		if (!c->head)
			c->tail = NULL;
		c->queued--;
		c->counters.messages_out++;
		free(m->buf);
		free(m);
	}
	if (c->head || c->closing)
		lws_callback_on_writable(wsi);
	else if (c->ops->drained)
		c->ops->drained(c, c->user);
}

static int
write_some(struct wsc_conn *c, struct lws *wsi)
{
	struct msg *m = c->head;
	size_t n;
	int flags;

	if (!m) {
		if (c->closing) {
			lws_close_reason(wsi, LWS_CLOSE_STATUS_NORMAL, NULL, 0);
			return -1;
		}
		return 0;
	}
	n = m->len - m->done;
	if (n > CHUNK)
		n = CHUNK;
	/* fragments: the first is BINARY, later ones CONTINUATION; all but
	 * the last carry NO_FIN. Each overwrites the WSC_PRE bytes before it,
	 * which belong to the fragment already sent. */
	flags = m->done ? LWS_WRITE_CONTINUATION : LWS_WRITE_BINARY;
	if (m->done + n < m->len)
		flags |= LWS_WRITE_NO_FIN;
	if (lws_write(wsi, m->buf + WSC_PRE + m->done, n,
		      (enum lws_write_protocol)flags) < (int)n) {
		snprintf(c->close_why, sizeof(c->close_why), "write failed");
		return -1;
	}
	m->done += n;
	c->counters.bytes_out += n;
	wsc__written(c, wsi, m->done == m->len);
	return 0;
}

int
wsc__callback(struct lws *wsi, enum lws_callback_reasons reason, void *user,
	      void *in, size_t len)
{
	struct wsc_conn *c = wsi ? lws_get_opaque_user_data(wsi) : NULL;
	struct wsc *ws;

	switch (reason) {
	case LWS_CALLBACK_EVENT_WAIT_CANCELLED:
		ws = lws_context_user(lws_get_context(wsi));
		if (ws && ws->wake_fn)
			ws->wake_fn(ws->wake_arg);
		return 0;
	case LWS_CALLBACK_CLIENT_ESTABLISHED:
		if (!c)
			return -1;
		c->open = true;
		c->counters.connects++;
		c->close_why[0] = '\0';
		if (c->ops->open)
			c->ops->open(c, c->user);
		return 0;
	case LWS_CALLBACK_CLIENT_CONNECTION_ERROR:
		if (!c)
			return 0;
		{
			char why[200];

			snprintf(why, sizeof(why), "cannot connect to %s: %s",
				 c->hostport,
				 in ? (const char *)in : "connection error");
			wsc__lost(c, why);
		}
		return 0;
	case LWS_CALLBACK_WS_PEER_INITIATED_CLOSE:
		if (c && len >= 2) {
			const uint8_t *p = in;
			unsigned code = (unsigned)p[0] << 8 | p[1];

			snprintf(c->close_why, sizeof(c->close_why),
				 "server closed the connection (%u%s%.*s)",
				 code, len > 2 ? ": " : "",
				 (int)(len > 100 ? 98 : len - 2),
				 (const char *)p + 2);
		}
		return 0;
	case LWS_CALLBACK_CLIENT_CLOSED:
		if (c)
			wsc__lost(c, c->close_why[0] ? c->close_why :
				"connection closed");
		return 0;
	case LWS_CALLBACK_CLIENT_RECEIVE:
		if (!c)
			return -1;
		c->counters.bytes_in += len;
		if (wsc__rx_append(c, in, len) < 0) {
			snprintf(c->close_why, sizeof(c->close_why),
				 "message above %zu bytes", c->opts.max_message);
			return -1;
		}
		if (lws_is_final_fragment(wsi) &&
		    !lws_remaining_packet_payload(wsi))
			wsc__deliver(c);
		return 0;
	case LWS_CALLBACK_CLIENT_WRITEABLE:
		if (!c)
			return -1;
		return write_some(c, wsi);
	case LWS_CALLBACK_WSI_DESTROY:
		/* wsc__lost() already ran for any wsi that was ever ours */
		if (c && c->wsi == wsi)
			wsc__lost(c, c->close_why[0] ? c->close_why :
				"connection closed");
		return 0;
	default:
		return 0;
	}
}
