/*
 * opts.raw (clients/wsclient.h): RFC 6455 framing of our own on an lws RAW
 * socket, beside wsclient.c's lws client protocol.
 */
#include "config.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include <openssl/sha.h>

#include "wsclient_priv.h"

/* ---- opts.raw: RFC 6455 framing of our own on an lws RAW socket ----
 *
 * lws 4.1's client parser handles payload a byte at a time: about 8 ns a
 * byte, 120 MB/s per core, so a load generator receiving hundreds of
 * viewers' frames would measure itself. Here the payload of a frame is
 * copied in one piece; lws still does the event loop, timers and writes.
 * No extensions (permessage-deflate needs the lws path) and no TLS.
 */

static int
raw_fail(struct wsc_conn *c, const char *why)
{
	snprintf(c->close_why, sizeof(c->close_why), "%s", why);
	return -1;
}

/* Frame header (FIN, opcode, masked with a fresh key) before `payload`,
 * which has WSC_PRE bytes of headroom; masks the payload in place. */
static uint8_t *
raw_frame(int op, uint8_t *payload, size_t len, size_t *total)
{
	uint8_t key[4], *h;
	size_t hl = 2 + (len > 65535 ? 8 : len > 125 ? 2 : 0) + 4;
	uint32_t r = (uint32_t)rand();

	memcpy(key, &r, 4);
	h = payload - hl;
	h[0] = (uint8_t)(0x80 | op);
	if (len > 65535) {
		h[1] = 0x80 | 127;
		for (int i = 0; i < 8; i++)
			h[2 + i] = (uint8_t)((uint64_t)len >> (56 - 8 * i));
	} else if (len > 125) {
		h[1] = 0x80 | 126;
		h[2] = (uint8_t)(len >> 8);
		h[3] = (uint8_t)len;
	} else {
		h[1] = (uint8_t)(0x80 | len);
	}
	memcpy(payload - 4, key, 4);
	for (size_t i = 0; i < len; i++)
		payload[i] ^= key[i & 3];
	*total = hl + len;
	return h;
}

/* RFC 6455 4.2.2: base64(SHA-1(key + the protocol's GUID)). */
static void
expected_accept(const char *key, char *out, size_t out_len)
{
	static const char guid[] = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11";
	unsigned char md[SHA_DIGEST_LENGTH];
	char in[64];
	int n = snprintf(in, sizeof(in), "%s%s", key, guid);

	SHA1((const unsigned char *)in, (size_t)n, md);
	lws_b64_encode_string((const char *)md, SHA_DIGEST_LENGTH, out,
			      (int)out_len);
}

/* The value of header `name` (case-insensitive) in response `hs`, copied
 * into out; false when absent. */
static bool
header_value(const char *hs, const char *name, char *out, size_t out_len)
{
	size_t nl = strlen(name);

	for (const char *l = strstr(hs, "\r\n"); l; l = strstr(l, "\r\n")) {
		l += 2;
		if (!strncasecmp(l, name, nl) && l[nl] == ':') {
			const char *v = l + nl + 1;
			size_t len;

			v += strspn(v, " \t");
			len = strcspn(v, "\r\n");
			if (len >= out_len)
				return false;
			memcpy(out, v, len);
			out[len] = '\0';
			while (len && (out[len - 1] == ' ' || out[len - 1] == '\t'))
				out[--len] = '\0';
			return true;
		}
	}
	return false;
}

static int
raw_handshake_send(struct wsc_conn *c, struct lws *wsi)
{
	uint8_t buf[LWS_PRE + 1024], nonce[16];
	char key[32];
	int n;

	for (int i = 0; i < 16; i++)
		nonce[i] = (uint8_t)rand();
	lws_b64_encode_string((const char *)nonce, 16, key, sizeof(key));
	expected_accept(key, c->hs_accept, sizeof(c->hs_accept));
	n = snprintf((char *)buf + LWS_PRE, sizeof(buf) - LWS_PRE,
		     "GET %s HTTP/1.1\r\nHost: %s\r\nUpgrade: websocket\r\n"
		     "Connection: Upgrade\r\nSec-WebSocket-Key: %s\r\n"
		     "Sec-WebSocket-Version: 13\r\n"
		     "Sec-WebSocket-Protocol: omote.v1\r\nOrigin: %s\r\n\r\n",
		     c->path, c->hostport, key, c->host);
	if (n < 0 || (size_t)n >= sizeof(buf) - LWS_PRE)
		return raw_fail(c, "request path too long");
	c->hs_sent = true;
	if (lws_write(wsi, buf + LWS_PRE, (size_t)n, LWS_WRITE_RAW) < n)
		return raw_fail(c, "write failed");
	return 0;
}

static int
raw_writeable(struct wsc_conn *c, struct lws *wsi)
{
	struct msg *m = c->head;
	uint8_t *h, ctl[WSC_PRE + 125];
	size_t total;

	if (c->rx_failed)
		return -1;	/* wsclient_uring.c: its receive failed */
	if (!c->hs_sent)
		return raw_handshake_send(c, wsi);
	if (!c->hs_done)
		return 0;
	if (c->pong_due) {
		c->pong_due = false;
		memcpy(ctl + WSC_PRE, c->pong, c->pong_len);
		h = raw_frame(10, ctl + WSC_PRE, c->pong_len, &total);
		if (lws_write(wsi, h, total, LWS_WRITE_RAW) < (int)total)
			return raw_fail(c, "write failed");
		lws_callback_on_writable(wsi);
		return 0;
	}
	if (c->close_due || (!m && c->closing)) {
		ctl[WSC_PRE] = 1000 >> 8;	/* normal closure */
		ctl[WSC_PRE + 1] = 1000 & 0xff;
		h = raw_frame(8, ctl + WSC_PRE, 2, &total);
		lws_write(wsi, h, total, LWS_WRITE_RAW);
		return -1;
	}
	if (!m)
		return 0;
	h = raw_frame(2, m->buf + WSC_PRE, m->len, &total);
	if (lws_write(wsi, h, total, LWS_WRITE_RAW) < (int)total)
		return raw_fail(c, "write failed");
	c->counters.bytes_out += m->len;
	wsc__written(c, wsi, true);
	return 0;
}

int
wsc__raw_send_now(struct wsc_conn *c, uint8_t *buf, size_t len)
{
	uint8_t *h;
	size_t total;

	if (!c->hs_done || c->head || c->pong_due || c->close_due ||
	    c->closing || c->ops->drained || len > WSC_RAW_NOW_MAX ||
	    c->batched || lws_partial_buffered(c->wsi))
		return 0;
	h = raw_frame(2, buf + WSC_PRE, len, &total);
	if (wsc__batch_add(c, buf, h, total)) {
		c->batched = true;
		c->counters.bytes_out += len;
		c->counters.messages_out++;
		return 1;
	}
	if (lws_write(c->wsi, h, total, LWS_WRITE_RAW) < (int)total) {
		free(buf);
		raw_fail(c, "write failed");
		return -1;
	}
	c->counters.bytes_out += len;
	c->counters.messages_out++;
	free(buf);
	return 1;
}

/* A whole frame has arrived (its payload delivered or in c->ctl). */
static int
raw_frame_end(struct wsc_conn *c, struct lws *wsi)
{
	c->in_payload = false;
	switch (c->f_op) {
	case 8: {
		unsigned code = c->ctl_len >= 2 ?
				(unsigned)c->ctl[0] << 8 | c->ctl[1] : 1005;

		snprintf(c->close_why, sizeof(c->close_why),
			 "server closed the connection (%u%s%.*s)", code,
			 c->ctl_len > 2 ? ": " : "",
			 (int)(c->ctl_len > 2 ? c->ctl_len - 2 : 0),
			 (const char *)c->ctl + 2);
		/* echo the close, then go; a reconnect may follow, as on
		 * lws's path */
		wsc__queue_clear(c);
		c->close_due = true;
		lws_callback_on_writable(wsi);
		return 0;
	}
	case 9:
		/*
		 * Kept apart: the next frame's header resets ctl, and when
		 * that frame is read before WRITEABLE (an output the server
		 * wrote just after its ping, both in one read) the pong went
		 * out empty, which lws's server drops unseen ("PONG &&
		 * !len"): the viewer was closed a timeout later for a pong it
		 * had sent (tests/integration/clients.sh, under CPU load).
		 */
		memcpy(c->pong, c->ctl, c->ctl_len);
		c->pong_len = c->ctl_len;
		c->pong_due = true;
		lws_callback_on_writable(wsi);
		return 0;
	case 10:
		return 0;
	default:
		if (c->f_fin) {
			c->in_msg = false;
			wsc__deliver(c);
		}
		return 0;
	}
}

/* p starts a frame: true, with its header's and payload's lengths, when
 * all of it is in [p, p + n) and it is a whole message (FIN, BINARY, no
 * RSV bits, unmasked, under 64 KiB). */
static bool
whole_frame(const uint8_t *p, size_t n, size_t *hl, size_t *len)
{
	unsigned l7;

	if (n < 2 || p[0] != 0x82 || (p[1] & 0x80))
		return false;
	l7 = p[1] & 0x7f;
	if (l7 == 127 || (l7 == 126 && n < 4))
		return false;
	*hl = l7 == 126 ? 4 : 2;
	*len = l7 == 126 ? (size_t)p[2] << 8 | p[3] : l7;
	return n - *hl >= *len;
}

/* Frame headers byte by byte (2-10 of them), payload in one piece; a whole
 * message in one frame that is all in the buffer is not copied (omote
 * load's outputs: thousands a second). */
static int
raw_frames(struct wsc_conn *c, struct lws *wsi, const uint8_t *p, size_t n)
{
	size_t hl, len;

	while (n) {
		if (!c->in_payload && !c->fh_len && !c->in_msg &&
		    whole_frame(p, n, &hl, &len)) {
			c->counters.bytes_in += len;
			if (wsc__deliver_whole(c, p + hl, len) < 0) {
				snprintf(c->close_why, sizeof(c->close_why),
					 "message above %zu bytes",
					 c->opts.max_message);
				return -1;
			}
			p += hl + len;
			n -= hl + len;
			continue;
		}
		if (!c->in_payload) {
			size_t need;
			unsigned l7;

			c->fh[c->fh_len++] = *p++;
			n--;
			if (c->fh_len < 2)
				continue;
			if (c->fh[1] & 0x80)
				return raw_fail(c, "the server masked a frame");
			l7 = c->fh[1] & 0x7f;
			need = 2 + (l7 == 126 ? 2 : l7 == 127 ? 8 : 0);
			if (c->fh_len < need)
				continue;
			c->f_fin = c->fh[0] & 0x80;
			c->f_op = c->fh[0] & 0x0f;
			c->f_left = l7;
			if (l7 >= 126) {
				c->f_left = 0;
				for (size_t i = 2; i < need; i++)
					c->f_left = c->f_left << 8 | c->fh[i];
			}
			c->fh_len = 0;
			c->ctl_len = 0;
			if (c->fh[0] & 0x70)
				return raw_fail(c, "frame with RSV bits: no "
						"extension was negotiated");
			if (c->f_op >= 8 ? c->f_op > 10 || !c->f_fin ||
					   c->f_left > 125 :
			    c->f_op > 2 || (c->f_op == 0) != c->in_msg)
				return raw_fail(c, "bad frame sequence");
			if (c->f_op == 1 || c->f_op == 2)
				c->in_msg = true;
			c->in_payload = true;
			if (!c->f_left && raw_frame_end(c, wsi) < 0)
				return -1;
			continue;
		}
		size_t k = n < c->f_left ? n : (size_t)c->f_left;

		if (c->f_op >= 8) {
			memcpy(c->ctl + c->ctl_len, p, k);
			c->ctl_len += k;
		} else {
			c->counters.bytes_in += k;
			if (wsc__rx_append(c, p, k) < 0) {
				snprintf(c->close_why, sizeof(c->close_why),
					 "message above %zu bytes",
					 c->opts.max_message);
				return -1;
			}
		}
		p += k;
		n -= k;
		c->f_left -= k;
		if (!c->f_left && raw_frame_end(c, wsi) < 0)
			return -1;
	}
	return 0;
}

int
wsc__raw_rx(struct wsc_conn *c, const uint8_t *in, size_t len)
{
	return raw_frames(c, c->wsi, in, len);
}

/* The handshake response, then frames. */
static int
raw_rx(struct wsc_conn *c, struct lws *wsi, const uint8_t *in, size_t len)
{
	size_t room, used, hdr;
	char *end;

	if (c->hs_done)
		return raw_frames(c, wsi, in, len);
	room = sizeof(c->hs) - 1 - c->hs_len;
	used = len < room ? len : room;
	memcpy(c->hs + c->hs_len, in, used);
	c->hs_len += used;
	c->hs[c->hs_len] = '\0';
	end = strstr(c->hs, "\r\n\r\n");
	if (!end)
		return c->hs_len == sizeof(c->hs) - 1 ?
		       raw_fail(c, "handshake response too long") : 0;
	if (strncmp(c->hs, "HTTP/1.1 101", 12)) {
		char why[160];

		snprintf(why, sizeof(why), "handshake refused: %.*s",
			 (int)strcspn(c->hs, "\r\n"), c->hs);
		return raw_fail(c, why);
	}
	if (!strcasestr(c->hs, "\r\nSec-WebSocket-Protocol: omote.v1\r\n"))
		return raw_fail(c, "handshake without subprotocol omote.v1");
	{
		char accept[64];

		if (!header_value(c->hs, "Sec-WebSocket-Accept", accept,
				  sizeof(accept)) ||
		    strcmp(accept, c->hs_accept))
			return raw_fail(c, "handshake: Sec-WebSocket-Accept "
					"missing or not the key's");
	}
	c->hs_done = true;
	c->open = true;
	c->counters.connects++;
	c->close_why[0] = '\0';
	if (c->ops->open)
		c->ops->open(c, c->user);
	/* what of `in` is past the response: the first frames */
	hdr = (size_t)(end + 4 - c->hs) - (c->hs_len - used);
	return raw_frames(c, wsi, in + hdr, len - hdr);
}

int
wsc__raw_callback(struct lws *wsi, enum lws_callback_reasons reason,
		  void *user, void *in, size_t len)
{
	struct wsc_conn *c = wsi ? lws_get_opaque_user_data(wsi) : NULL;

	switch (reason) {
	case LWS_CALLBACK_RAW_CONNECTED:
		if (!c)
			return -1;
		lws_callback_on_writable(wsi);
		return 0;
	case LWS_CALLBACK_RAW_RX:
		if (!c)
			return -1;
		return raw_rx(c, wsi, in, len);
	case LWS_CALLBACK_RAW_WRITEABLE:
		if (!c)
			return -1;
		return raw_writeable(c, wsi);
	case LWS_CALLBACK_RAW_CLOSE:	/* before lws closes the fd */
		if (c) {
			wsc__uring_disarm(c);
			wsc__batch_forget(c);
			wsc__lost(c, c->close_why[0] ? c->close_why :
				"connection closed");
		}
		return 0;
	default:
		return wsc__callback(wsi, reason, user, in, len);
	}
}
