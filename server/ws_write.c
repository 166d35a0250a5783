/*
 * The write path of an omote.v1 session: the WRITEABLE handler, the only
 * place a queued message is written, and the fan-out's direct write of a
 * viewer's newest output (write_now). Service thread only; while a viewer's
 * frame is in a fan-out batch (in_batch, maybe on a fan-out thread) nothing
 * else is written to it: what comes due waits for the completion
 * (wake_after), which writes the newest then.
 */
#include "config.h"

#include <errno.h>
#include <stddef.h>
#include <string.h>

#include "fanout.h"
#include "log.h"
#include "room.h"
#include "session.h"
#include "ws_write.h"

static void
pace(lws_sorted_usec_list_t *sul)
{
	struct srv_session *ss = lws_container_of(sul, struct srv_session,
						  pace);

	lws_callback_on_writable(ss->wsi);
}

/*
 * Big messages are written SRV_WRITE_CHUNK at a time, one fragment per
 * WRITEABLE, copied from the shared message into this buffer: lws_write()
 * puts each fragment's header in the LWS_PRE bytes before it, which in the
 * shared buffer would be another session's payload. Handing lws a whole
 * multi-megabyte message instead makes it copy what the socket does not take
 * into a private buffer per session (a 27 MB MeshInit times every viewer
 * joining), and the one service thread stalls on those copies while
 * handshakes time out. Only the service thread writes: one buffer.
 */
static uint8_t chunk_buf[LWS_PRE + SRV_WRITE_CHUNK];

static void
sent(struct srv_session *ss, size_t n)
{
	ss->bytes_sent += n;
	ss->srv->metrics.bytes_sent += n;
}

/* The next fragment of ss->out. 0: written (maybe more to come), -1: lost. */
static int
write_fragment(struct srv_session *ss)
{
	struct srv_msg *m = ss->out;
	size_t n = m->len - ss->out_done;
	int flags;

	if (n > SRV_WRITE_CHUNK)
		n = SRV_WRITE_CHUNK;
	flags = ss->out_done ? LWS_WRITE_CONTINUATION : LWS_WRITE_BINARY;
	if (ss->out_done + n < m->len)
		flags |= LWS_WRITE_NO_FIN;
	memcpy(chunk_buf + LWS_PRE, srv_msg_payload(m) + ss->out_done, n);
	if (lws_write(ss->wsi, chunk_buf + LWS_PRE, n,
		      (enum lws_write_protocol)flags) < (int)n)
		return -1;
	sent(ss, n);
	ss->out_done += n;
	if (ss->out_done == m->len) {
		srv_msg_unref(m);
		ss->out = NULL;
		ss->out_done = 0;
	} else if (!ss->want_since) {
		/* a viewer that stops reading mid-message is a slow one */
		ss->want_since = lws_now_usecs();
	}
	return 0;
}

/*
 * A whole binary frame of m (FIN, unmasked: a server's) put in the LWS_PRE
 * bytes before its payload, as lws_write() would put it: the same bytes for
 * every session. Returns the frame's start; *total its length.
 */
static uint8_t *
frame_of(struct srv_msg *m, size_t *total)
{
	uint8_t *p = srv_msg_payload(m), *h;
	size_t len = m->len, hl = len < 126 ? 2 : len < 65536 ? 4 : 10;

	h = p - hl;
	h[0] = 0x82;
	if (hl == 2) {
		h[1] = (uint8_t)len;
	} else if (hl == 4) {
		h[1] = 126;
		h[2] = (uint8_t)(len >> 8);
		h[3] = (uint8_t)len;
	} else {
		h[1] = 127;
		for (int i = 0; i < 8; i++)
			h[2 + i] = (uint8_t)((uint64_t)len >> (56 - 8 * i));
	}
	*total = hl + len;
	return h;
}

/* In a fan-out batch (fanout.h): m's frame queued for this socket. */
static bool
batch_msg(struct srv_session *ss, struct srv_msg *m)
{
	const uint8_t *h;
	size_t total;

	if (!ss->srv->fanout || ss->in_batch)
		return false;
	h = frame_of(m, &total);
	if (!srv_fanout_add(ss->srv->fanout, ss->fd, h,
			    total, ss, srv_msg_ref(m))) {
		srv_msg_unref(m);
		return false;
	}
	ss->in_batch = true;
	return true;
}

static void
write_failed(struct srv_session *ss)
{
	/* As a failed write in WRITEABLE would: close it. */
	ss->state = SRV_SESSION_CLOSING;
	lws_set_timeout(ss->wsi, PENDING_TIMEOUT_USER_OK, LWS_TO_KILL_ASYNC);
}

/*
 * A batched send's completion (srv_fanout_done_fn). What the socket did not
 * take goes to lws as raw bytes of the frame already begun: lws sends or
 * keeps it (lws_partial_buffered()) and writes it before anything else on
 * the connection, exactly as after a partial lws_write(). So from here on
 * the viewer is on lws's path (WRITEABLE, latest-wins, the slow-consumer
 * sweep) until lws has flushed it.
 */
void
srv_ws_fanout_done(void *user, void *keep, const uint8_t *buf, size_t len,
		   int res)
{
	struct srv_session *ss = user;
	size_t done = res > 0 ? (size_t)res : 0;

	ss->in_batch = false;
	if (ss->gone) {		/* closing: its socket takes nothing more */
		srv_msg_unref(keep);
		return;
	}
	if (res < 0 && res != -EAGAIN)
		write_failed(ss);
	else if (done < len &&
		 lws_write(ss->wsi, (uint8_t *)buf + done, len - done,
			   LWS_WRITE_HTTP) < (int)(len - done))
		write_failed(ss);
	srv_msg_unref(keep);	/* lws copied what it kept */
	/* what was due while its bytes were in flight: now, the newest; a
	 * closing one's Error and close, and anything in the shutdown (maybe
	 * within lws_context_destroy()), from WRITEABLE */
	if (ss->wake_after) {
		ss->wake_after = false;
		if (ss->srv->shutting_down ||
		    ss->state == SRV_SESSION_CLOSING)
			lws_callback_on_writable(ss->wsi);
		else
			srv_ws_kick(ss);
	}
}

void
srv_ws_fanout_wake(void *s)
{
	lws_cancel_service(((struct srv *)s)->ctx);
}

void
srv_ws_settle(struct srv_session *ss)
{
	if (!ss->in_batch)
		return;
	ss->wake_after = false;	/* nothing more of ours before lws's */
	srv_fanout_sync(ss->srv->fanout);
}

void
srv_ws_closing(struct srv_session *ss)
{
	if (ss->in_batch) {
		ss->gone = true;
		srv_fanout_sync(ss->srv->fanout);
	}
	/* lws closes the fd after this callback */
	srv_fanout_forget(ss->srv->fanout, ss->fd);
}

/* Writes m (borrowed) whole, or its first fragment when it is big. In a
 * fan-out batch a small one is queued there (sent at the batch's end). */
static int
write_msg(struct srv_session *ss, struct srv_msg *m)
{
	int n;

	if (m->len > SRV_WRITE_CHUNK) {
		ss->out = srv_msg_ref(m);
		ss->out_done = 0;
		return write_fragment(ss);
	}
	if (batch_msg(ss, m)) {
		sent(ss, m->len);
		return 0;
	}
	/* Small: straight from the shared buffer. Its LWS_PRE bytes get the
	 * same header for every session, so sharing them is harmless. */
	n = lws_write(ss->wsi, srv_msg_payload(m), m->len, LWS_WRITE_BINARY);
	if (n < (int)m->len)
		return -1;
	sent(ss, m->len);
	return 0;
}

/* Writes the newest output, if this viewer lacks it. 1: wrote, 0: nothing. */
static int
viewer_write(struct srv_session *ss)
{
	struct srv_avatar *a = ss->avatar;
	struct srv_view v = {
		.mode = ss->packed ? SRV_MODE_PACKED : ss->mode,
		.have = ss->have,
		.want_key = ss->want_key,
		.paced = ss->max_fps > 0,
	};
	struct srv_output *o;
	struct srv_msg *m;
	lws_usec_t now;
	bool behind;

	if (ss->need_init) {
		m = ss->mode == OMOTE__V1__MODE__MESH ? a->mesh_init :
			ss->mode == OMOTE__V1__MODE__COEFFS ? a->coeffs_init :
			a->basis_init;
		ss->need_init = false;
		return write_msg(ss, m) < 0 ? -1 : 1;
	}
	o = srv_avatar_latest(a, &v, &behind);
	if (!o || (o->frame_no == ss->have && !ss->force))
		return 0;
	if (ss->max_fps) {
		now = lws_now_usecs();
		if (now < ss->next_send) {
			lws_sul_schedule(ss->srv->ctx, 0, &ss->pace, pace,
					 ss->next_send - now);
			return 0;
		}
		ss->next_send = now + LWS_US_PER_SEC / ss->max_fps;
	}
	m = srv_avatar_message(a, o, &v);
	if (!m)
		return -1;
	if (write_msg(ss, m) < 0)
		return -1;
	if (ss->have && o->frame_no > ss->have + 1) {
		ss->frames_skipped += o->frame_no - ss->have - 1;
		ss->srv->metrics.frames_skipped += o->frame_no - ss->have - 1;
	}
	ss->have = o->frame_no;
	ss->want_key = ss->force = false;
	ss->frames_sent++;
	ss->srv->metrics.frames_sent++;
	if (behind)	/* the newest is due now, not at the next output */
		lws_callback_on_writable(ss->wsi);
	return 1;
}

/*
 * One write per WRITEABLE, in this order: the rest of a fragmented message
 * (nothing may come between its fragments), a control message, the close,
 * the viewer's newest output.
 */
int
srv_ws_writeable(struct srv_session *ss)
{
	bool init;
	int rc;

	if (ss->in_batch) {	/* a fan-out thread is sending to it */
		ss->wake_after = true;
		return 0;
	}
	ss->want_since = 0;
	if (ss->ping_due && !ss->out) {
		/* with a payload: lws hands an empty PONG to nobody */
		uint8_t ping[LWS_PRE + 4] = { [LWS_PRE] = 'o', 'm', 'o', 't' };

		ss->ping_due = false;
		if (lws_write(ss->wsi, ping + LWS_PRE, 4, LWS_WRITE_PING) < 4)
			return -1;
		/* the answer is due a timeout after the ping went out, not
		 * after it was asked for (a set-up in fragments delays it) */
		ss->heard = lws_now_usecs();
		lws_callback_on_writable(ss->wsi);	/* what it delayed */
		return 0;
	}
	if (ss->out) {
		if (write_fragment(ss) < 0)
			return -1;
		if (ss->out || ss->ctl_n || ss->close_status ||
		    ss->state == SRV_SESSION_ACTIVE)
			lws_callback_on_writable(ss->wsi);
		return 0;
	}
	if (ss->ctl_n) {
		struct srv_msg *m = ss->ctl[0];

		memmove(&ss->ctl[0], &ss->ctl[1],
			(size_t)--ss->ctl_n * sizeof(ss->ctl[0]));
		rc = write_msg(ss, m);
		srv_msg_unref(m);
		if (rc < 0)
			return -1;
		if (ss->out || ss->ctl_n || ss->close_status ||
		    ss->state == SRV_SESSION_ACTIVE)
			lws_callback_on_writable(ss->wsi);
		return 0;
	}
	if (ss->close_status) {
		lws_close_reason(ss->wsi, ss->close_status,
				 (unsigned char *)ss->close_reason,
				 strlen(ss->close_reason));
		return -1;
	}
	if (ss->state != SRV_SESSION_ACTIVE || !ss->avatar ||
	    ss->role != OMOTE__V1__ROLE__VIEWER)
		return 0;
	init = ss->need_init;
	rc = viewer_write(ss);
	if (rc < 0)
		return -1;
	/*
	 * After the set-up (or its first fragment) the newest output is due.
	 * After an output nothing is: the next one kicks this session itself,
	 * and asking anyway cost every viewer a second, empty WRITEABLE per
	 * output (a poll() over all descriptors to find it).
	 */
	if (rc > 0 && (init || ss->out))
		lws_callback_on_writable(ss->wsi);
	return 0;
}

/*
 * Each output goes to every viewer of the avatar: 2,000 BASIS viewers at
 * 60 Hz are 120,000 messages a second of 40 bytes, and the round trip
 * through lws_callback_on_writable(), poll() or epoll_ctl() and a WRITEABLE
 * callback cost more than the send. So the fan-out writes at once when
 * nothing can be ahead of the output on this connection: no set-up, control
 * message or fragment pending, no close, no WRITEABLE already asked for,
 * and nothing lws buffered from an earlier write (a partial send).
 * lws_write() from the service thread outside WRITEABLE is safe then: the
 * frame is whole, and what the socket does not take (at most one fragment,
 * SRV_WRITE_CHUNK) lws keeps and flushes before anything else, asking for
 * WRITEABLE itself. A viewer whose socket is full thus drops back to the
 * WRITEABLE path (latest-wins, the slow-consumer sweep) until lws has
 * flushed it. Not with permessage-deflate, whose state lws keeps per
 * message. Returns true if handled (written, paced, or failed and closing).
 */
static bool
write_now(struct srv_session *ss)
{
	int rc;

	if (ss->role != OMOTE__V1__ROLE__VIEWER ||
	    ss->state != SRV_SESSION_ACTIVE || ss->need_init || ss->out ||
	    ss->ctl_n || ss->close_status || ss->want_since || ss->ping_due ||
	    ss->in_batch || ss->srv->opt.deflate ||
	    lws_partial_buffered(ss->wsi))
		return false;
	/*
	 * A MESH or FRAME output is kilobytes: written only if the socket
	 * would report POLLOUT now (one poll() of this descriptor), as in
	 * WRITEABLE; otherwise a socket filled past that mark would keep the
	 * viewer's writes waiting for lws's flush, not for its reads, and a
	 * slow reader would be taken for a stuck one. Not worth a system call
	 * for a BASIS output's 40 bytes or a COEFFS one's 760.
	 */
	if (ss->mode != OMOTE__V1__MODE__BASIS &&
	    ss->mode != OMOTE__V1__MODE__COEFFS &&
	    lws_send_pipe_choked(ss->wsi))
		return false;
	rc = viewer_write(ss);
	if (rc < 0) {
		write_failed(ss);
	} else if (rc > 0 && ss->out) {
		lws_callback_on_writable(ss->wsi);	/* next fragment */
	}
	return true;
}

/*
 * An output's publish kicks its viewers in the topic's order (pubsub.c: a
 * list through the sessions), 10,000 of them, each session and its wsi a
 * few cache misses the kick would wait for one after the other. So each
 * kick asks early for what the next ones touch: the one after next's
 * session (the lines the fan-out reads: its state, mode, control queue,
 * viewer fields, subscription and counters), the next one's wsi (its
 * session having arrived since the kick before).
 */
static void
prefetch_next(const struct srv_session *ss)
{
	static const size_t lines[] = {
		offsetof(struct srv_session, state),
		offsetof(struct srv_session, avatar),
		offsetof(struct srv_session, ctl_n),
		offsetof(struct srv_session, out),
		offsetof(struct srv_session, need_init),
		offsetof(struct srv_session, sub),
		offsetof(struct srv_session, frames_sent),
	};
	const struct srv_session *n1, *n2;

	if (!ss->sub.on || !ss->sub.next)
		return;
	n1 = lws_container_of(ss->sub.next, struct srv_session, sub);
	__builtin_prefetch(n1->wsi);
	__builtin_prefetch((const char *)n1->wsi + 64);
	if (!n1->sub.next)
		return;
	n2 = lws_container_of(n1->sub.next, struct srv_session, sub);
	for (size_t i = 0; i < sizeof(lines) / sizeof(lines[0]); i++)
		__builtin_prefetch((const char *)n2 + lines[i]);
}

/* A viewer's newest output may have changed: write it now or ask for
 * WRITEABLE. */
void
srv_ws_kick(struct srv_session *ss)
{
	prefetch_next(ss);
	if (ss->in_batch) {	/* its completion kicks it again */
		ss->wake_after = true;
		return;
	}
	if (write_now(ss))
		return;
	if (!ss->want_since)
		ss->want_since = lws_now_usecs();
	lws_callback_on_writable(ss->wsi);
}

void
srv_ws_heard(struct srv_session *ss)
{
	ss->heard = lws_now_usecs();
	ss->pinged = false;
}

void
srv_ws_keepalive(struct srv_session *ss, lws_usec_t now)
{
	lws_usec_t idle = (lws_usec_t)ss->srv->opt.idle_timeout_s *
		LWS_US_PER_SEC;
	lws_usec_t heard = ss->heard ? ss->heard : ss->since;

	if (!idle || now - heard <= idle || ss->state == SRV_SESSION_CLOSING)
		return;
	if (ss->pinged && ss->ping_due)
		return;	/* not sent yet: a stuck writer is the sweep's to judge */
	if (ss->pinged) {	/* silent since the ping as long again */
		srv_info("session %llu (%s): no answer to a ping within %d s: "
			 "closed", (unsigned long long)ss->id, ss->peer,
			 ss->srv->opt.idle_timeout_s);
		ss->state = SRV_SESSION_CLOSING;
		lws_set_timeout(ss->wsi, PENDING_TIMEOUT_USER_OK,
				LWS_TO_KILL_ASYNC);
		return;
	}
	ss->pinged = ss->ping_due = true;
	ss->heard = now;
	lws_callback_on_writable(ss->wsi);
}
