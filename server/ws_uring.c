/*
 * A publisher's frames received over io_uring (issue 24 (a)): on lws's path
 * every emotion costs an epoll report, lws's dispatch and a recv() of its
 * own, a system call per publisher per wake-up. Here, once a publisher's
 * Hello is accepted, its socket gets one multishot recv into a ring of
 * provided buffers and lws stops reading it (lws_rx_flow_control); the
 * client's frames (RFC 6455 5.2, masked) are parsed here and each data
 * frame's payload goes to ws.c's receive path with the flags lws gives, so
 * validation, limits and metrics are the same. lws keeps the socket for
 * writes and closing it.
 *
 * The ring is COOP_TASKRUN, not DEFER_TASKRUN: a socket's data queues task
 * work that wakes the service thread from epoll_wait() at once (EINTR, the
 * loop's check watcher reaps) or runs at its next system call if it is
 * busy; a deferred ring would need a tick or its eventfd, which this kernel
 * signals late (BENCHMARKS.md, the load client's receives).
 */
#include "config.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#include <liburing.h>

#include "log.h"
#include "room.h"
#include "session.h"
#include "ws_uring.h"

#define WSU_SQ 1024
#define WSU_CQ 16384		/* > WSU_BUFS: a multishot ends on a full CQ */
#define WSU_BUFS 8192		/* provided buffers (OMOTE_WS_URING_BUFS) */
#define WSU_BUF_SIZE 1024	/* an arrival each: an Emotion is ~60 bytes,
				 * longer frames span buffers */
#define WSU_BGID 1
#define WSU_CTL_MAX 125		/* a control frame's payload, at most */

/* One multishot recv, alive until its last completion (which frees it);
 * after its session let go of it (c NULL) what it read is dropped. */
struct wsu_arm {
	struct srv_wsu_conn *c;
};

/* A completion copied out of the CQ, queued on its session (reap). */
struct wsu_item {
	struct wsu_arm *a;
	int res;
	unsigned flags;
	int next;		/* the session's next, in srv_wsu.items, or -1 */
};

enum conn_state {
	CONN_DUE,		/* to switch before the loop sleeps */
	CONN_ARMED,		/* read here, lws's POLLIN off */
	CONN_RELEASED,		/* lws reads again (its close) */
};

struct srv_wsu_conn {
	struct srv_session *ss;		/* NULL: closed while due */
	struct wsu_arm *arm;
	enum conn_state state;
	struct srv_wsu_conn *due_next;	/* srv_wsu.due */
	int q_head, q_tail;		/* its completions in a reap, or -1 */
	struct srv_wsu_conn *q_next;	/* the reap's order of sessions */
	bool stopped;			/* closing: the rest is dropped */

	/* the frame being parsed */
	uint8_t hdr[14];
	unsigned hdr_len, hdr_need;	/* header bytes read, expected */
	uint64_t left;			/* its payload bytes still to come */
	uint8_t mask[4];
	unsigned mask_i;
	uint8_t opcode;
	bool fin;
	/* the data message it belongs to */
	bool in_msg, msg_binary, first;
	/* a control frame's payload, gathered */
	uint8_t ctl[WSU_CTL_MAX];
	unsigned ctl_len;
	/* owed, written from WRITEABLE (srv_wsu_writeable) */
	bool pong_due, close_due;
	unsigned pong_len, close_len;
	uint8_t pong[LWS_PRE + WSU_CTL_MAX];
	uint8_t close_buf[LWS_PRE + 2 + WSU_CTL_MAX];	/* the echo's frame */
};

struct srv_wsu {
	struct srv *srv;
	struct srv_wsu_ops ops;		/* the WebSocket layer's (ws_uring.h) */
	struct ev_loop *loop;
	struct io_uring ring;
	struct io_uring_buf_ring *br;
	size_t br_size;
	uint8_t *bufs;
	ev_prepare prepare;
	ev_check check;
	ev_idle again;		/* active: the loop polls without sleeping */
	struct srv_wsu_conn *due;
	unsigned nbufs;			/* provided buffers, a power of two */
	unsigned nbuf;			/* buffers to give back */
	struct wsu_item *items;		/* a reap's, one per CQ entry */
	bool reaping;
};

static int
arm_submit(struct srv_wsu *u, struct wsu_arm *a, int fd)
{
	struct io_uring_sqe *sqe = io_uring_get_sqe(&u->ring);

	if (!sqe && io_uring_submit(&u->ring) >= 0)
		sqe = io_uring_get_sqe(&u->ring);
	if (!sqe)
		return -EBUSY;
	io_uring_prep_recv_multishot(sqe, fd, NULL, 0, 0);
	sqe->flags |= IOSQE_BUFFER_SELECT;
	sqe->buf_group = WSU_BGID;
	io_uring_sqe_set_data(sqe, a);
	return 0;
}

/* Cancels c's multishot and waits for it: afterwards nothing of ours holds
 * the socket's file (its last completion, still to reap, drops its bytes).
 * A poll-armed receive is cancelled at once; the bound is for the service
 * thread's sake, should a kernel ever not. */
static void
disarm(struct srv_wsu *u, struct srv_wsu_conn *c)
{
	struct io_uring_sync_cancel_reg reg = {
		.addr = (uint64_t)(uintptr_t)c->arm,
		.timeout = { .tv_sec = 1, .tv_nsec = 0 },
	};
	int rc;

	if (!c->arm)
		return;
	c->arm->c = NULL;
	rc = io_uring_register_sync_cancel(&u->ring, &reg);
	if (rc < 0 && rc != -ENOENT && rc != -EALREADY)
		srv_warn("session %llu: cancelling its receive: %s",
			 (unsigned long long)c->ss->id, strerror(-rc));
	c->arm = NULL;
}

/* The session ends as lws ends one whose peer hung up. */
static void
hangup(struct srv_wsu_conn *c, int res)
{
	struct srv_session *ss = c->ss;

	c->stopped = true;
	srv_debug("session %llu: %s", (unsigned long long)ss->id,
		  res ? strerror(-res) : "the peer closed the connection");
	ss->state = SRV_SESSION_CLOSING;
	lws_set_timeout(ss->wsi, PENDING_TIMEOUT_USER_OK, LWS_TO_KILL_ASYNC);
}

/* A protocol error (RFC 6455 7.4.1, 1002): the close, as lws would. */
static void
refuse(struct srv_wsu_conn *c, const char *what)
{
	struct srv_session *ss = c->ss;

	c->stopped = true;
	srv_info("session %llu (%s %s): WebSocket protocol error: %s",
		 (unsigned long long)ss->id, ss->peer, ss->path_id, what);
	if (ss->state == SRV_SESSION_CLOSING)
		return;
	ss->state = SRV_SESSION_CLOSING;
	ss->close_status = LWS_CLOSE_STATUS_PROTOCOL_ERR;
	snprintf(ss->close_reason, sizeof(ss->close_reason), "%s", what);
	lws_callback_on_writable(ss->wsi);
}

/* A whole control frame (its payload unmasked in c->ctl). */
static void
control(struct srv_wsu_conn *c)
{
	struct srv_session *ss = c->ss;
	unsigned code;
	uint8_t *f;

	switch (c->opcode) {
	case 0x9:	/* ping: one pong owed at a time, as lws */
		if (c->pong_due)
			return;
		memcpy(c->pong + LWS_PRE, c->ctl, c->ctl_len);
		c->pong_len = c->ctl_len;
		c->pong_due = true;
		lws_callback_on_writable(ss->wsi);
		return;
	case 0xa:
		ss->srv->wsu->ops.heard(ss);
		return;
	default:	/* close: echoed, then the connection ends */
		break;
	}
	c->stopped = true;
	if (lws_partial_buffered(ss->wsi)) {
		/* mid-frame: no close can go out (lws drops it so too) */
		ss->state = SRV_SESSION_CLOSING;
		lws_set_timeout(ss->wsi, PENDING_TIMEOUT_USER_OK,
				LWS_TO_KILL_ASYNC);
		return;
	}
	/* the echo: a server's frame, unmasked, the peer's payload */
	f = c->close_buf + LWS_PRE;
	f[0] = 0x88;
	f[1] = (uint8_t)(c->ctl_len == 1 ? 0 : c->ctl_len);
	memcpy(f + 2, c->ctl, c->ctl_len);
	c->close_len = 2 + f[1];
	if (c->ctl_len >= 2) {
		/* statuses a peer may not send are answered 1002 (lws) */
		code = (unsigned)c->ctl[0] << 8 | c->ctl[1];
		if (code < 1000 || code == 1004 || code == 1005 ||
		    code == 1006 || (code >= 1012 && code < 3000)) {
			f[2] = LWS_CLOSE_STATUS_PROTOCOL_ERR >> 8;
			f[3] = LWS_CLOSE_STATUS_PROTOCOL_ERR & 0xff;
		}
	}
	ss->srv->wsu->ops.settle(ss);	/* as lws's PEER_INITIATED_CLOSE */
	ss->state = SRV_SESSION_CLOSING;
	c->close_due = true;
	lws_callback_on_writable(ss->wsi);
}

/* The frame header in c->hdr is whole: checked, and its fields taken. */
static void
header(struct srv_wsu_conn *c)
{
	const uint8_t *h = c->hdr;
	unsigned n7 = h[1] & 0x7f;
	char why[64];

	c->fin = h[0] & 0x80;
	c->opcode = h[0] & 0x0f;
	if (n7 < 126) {
		c->left = n7;
	} else if (n7 == 126) {
		c->left = (uint64_t)h[2] << 8 | h[3];
	} else {
		c->left = 0;
		for (int i = 0; i < 8; i++)
			c->left = c->left << 8 | h[2 + i];
	}
	memcpy(c->mask, h + c->hdr_len - 4, 4);
	c->mask_i = 0;
	c->ctl_len = 0;
	if (c->opcode & 8) {
		if (c->left > WSU_CTL_MAX) {
			snprintf(why, sizeof(why), "control frame of %llu "
				 "bytes", (unsigned long long)c->left);
			refuse(c, why);
		}
		return;
	}
	if (c->opcode == 0 && !c->in_msg) {
		refuse(c, "continuation frame outside a message");
		return;
	}
	if (c->opcode != 0 && c->in_msg) {
		refuse(c, "new message before the last one's final frame");
		return;
	}
	if (c->opcode != 0) {
		c->in_msg = true;
		c->msg_binary = c->opcode == 0x2;
		c->first = true;
	}
}

/* The first two header bytes are in: what they say of the rest. */
static void
header_start(struct srv_wsu_conn *c)
{
	uint8_t b0 = c->hdr[0], b1 = c->hdr[1];
	unsigned op = b0 & 0x0f, n7 = b1 & 0x7f;
	char why[64];

	if (b0 & 0x70) {
		snprintf(why, sizeof(why), "reserved bits 0x%02x set",
			 b0 & 0x70);
		refuse(c, why);
	} else if ((op > 0x2 && op < 0x8) || op > 0xa) {
		snprintf(why, sizeof(why), "reserved opcode 0x%x", op);
		refuse(c, why);
	} else if (!(b1 & 0x80)) {
		refuse(c, "unmasked client frame");
	} else if ((op & 8) && !(b0 & 0x80)) {
		refuse(c, "fragmented control frame");
	} else if ((op & 8) && n7 > WSU_CTL_MAX) {
		refuse(c, "control frame above 125 bytes");
	}
	c->hdr_need = 2 + (n7 == 126 ? 2 : n7 == 127 ? 8 : 0) + 4;
}

/* A data frame's payload bytes (unmasked). */
static void
data(struct srv_wsu_conn *c, const uint8_t *p, size_t n)
{
	bool final = c->fin && c->left == 0;

	c->ss->srv->wsu->ops.received(c->ss, p, n, c->first, final,
				       c->msg_binary);
	c->first = false;
	if (final)
		c->in_msg = false;
	if (c->ss->state == SRV_SESSION_CLOSING)
		c->stopped = true;	/* refused: its input is ignored */
}

/* Bytes read from c's socket, unmasked in place. */
static void
parse(struct srv_wsu_conn *c, uint8_t *p, size_t n)
{
	while (n && !c->stopped) {
		size_t k;

		if (c->hdr_len < c->hdr_need) {
			c->hdr[c->hdr_len++] = *p++;
			n--;
			if (c->hdr_len == 2)
				header_start(c);
			if (c->stopped || c->hdr_len < c->hdr_need)
				continue;
			if (c->hdr[1] == (0x80 | 127) && (c->hdr[2] & 0x80)) {
				refuse(c, "frame length above 2^63");
				continue;
			}
			header(c);
			if (c->stopped || c->left)
				continue;
		}
		k = n < c->left ? (size_t)n : (size_t)c->left;
		for (size_t i = 0; i < k; i++)
			p[i] ^= c->mask[c->mask_i++ & 3];
		c->left -= k;
		if (c->opcode & 8) {
			memcpy(c->ctl + c->ctl_len, p, k);
			c->ctl_len += (unsigned)k;
		} else if (k || !c->left) {
			data(c, p, k);
		}
		p += k;
		n -= k;
		if (c->left)
			continue;
		/* the frame is whole: the next header */
		c->hdr_len = 0;
		c->hdr_need = 2;
		if (c->opcode & 8)
			control(c);
	}
}

static void
rearm_or_end(struct srv_wsu *u, struct wsu_arm *a, int res)
{
	struct srv_wsu_conn *c = a->c;

	if (c && (res > 0 || res == -ENOBUFS) && !c->stopped) {
		/* out of buffers or the CQ was full: the bytes wait in the
		 * socket; armed again at the reap's end (run), with the
		 * buffers it gave back. Nothing closes a session meanwhile:
		 * lws does, from its own service. */
		u->srv->metrics.wsu_rearms++;
		if (arm_submit(u, a, lws_get_socket_fd(c->ss->wsi)) == 0)
			return;
		res = -EBUSY;
	}
	if (c) {
		c->arm = NULL;
		if (!c->stopped)
			hangup(c, res);
	}
	free(a);
}

/* One completion; its buffer goes back to the ring. */
static void
complete(struct srv_wsu *u, const struct wsu_item *it)
{
	struct wsu_arm *a = it->a;
	int res = it->res;

	u->srv->metrics.wsu_cqes++;
	if (it->flags & IORING_CQE_F_BUFFER) {
		unsigned bid = it->flags >> IORING_CQE_BUFFER_SHIFT;
		uint8_t *b = u->bufs + (size_t)bid * WSU_BUF_SIZE;

		if (a && a->c && !a->c->stopped && res > 0)
			parse(a->c, b, (size_t)res);
		io_uring_buf_ring_add(u->br, b, WSU_BUF_SIZE,
				      (unsigned short)bid,
				      io_uring_buf_ring_mask(u->nbufs),
				      (int)u->nbuf);
		u->nbuf++;
	}
	if (a && !(it->flags & IORING_CQE_F_MORE))
		rearm_or_end(u, a, res);
}

static void
give_back(struct srv_wsu *u)
{
	if (u->nbuf >= u->nbufs / 2 + 1) {
		io_uring_buf_ring_advance(u->br, (int)u->nbuf);
		u->nbuf = 0;
	}
}

/*
 * Takes what had completed when it started (what completes meanwhile, in
 * the system calls its messages' handling makes, waits for the next reap:
 * under load it would otherwise never end and starve lws's own service),
 * a session's completions together, sessions in the order they came. A
 * server behind reads several arrivals of each publisher at once, as lws's
 * one recv() of all a socket holds: taken in arrival order, each lot of
 * flush_at would make a frame of an older emotion of the same avatars,
 * solved and sent for nothing (p50 10 x lws's at 500 avatars here).
 * True if anything had completed.
 */
static bool
reap(struct srv_wsu *u)
{
	unsigned head = *u->ring.cq.khead, mask = u->ring.cq.ring_mask;
	unsigned n = io_uring_smp_load_acquire(u->ring.cq.ktail) - head;
	struct srv_wsu_conn *first = NULL, **last = &first, *c;

	for (unsigned i = 0; i < n; i++) {
		const struct io_uring_cqe *cqe = &u->ring.cq.cqes[(head + i) &
								  mask];
		struct wsu_item *it = &u->items[i];

		it->a = io_uring_cqe_get_data(cqe);
		it->res = cqe->res;
		it->flags = cqe->flags;
		it->next = -1;
		c = it->a ? it->a->c : NULL;
		if (!c) {	/* a cancel's, or let go: no order */
			complete(u, it);
			give_back(u);
			continue;
		}
		if (c->q_head < 0) {
			c->q_head = (int)i;
			c->q_next = NULL;
			*last = c;
			last = &c->q_next;
		} else {
			u->items[c->q_tail].next = (int)i;
		}
		c->q_tail = (int)i;
	}
	io_uring_cq_advance(&u->ring, n);	/* copied; buffers still ours */
	for (c = first; c; c = c->q_next) {
		int i = c->q_head;

		c->q_head = -1;
		for (; i >= 0; i = u->items[i].next) {
			complete(u, &u->items[i]);
			give_back(u);
		}
	}
	io_uring_buf_ring_advance(u->br, (int)u->nbuf);
	u->nbuf = 0;
	return n > 0;
}

/*
 * Runs the receives queued as task work and reaps them; the emotions they
 * delivered are flushed in lots of flush_at as they come (srv_ws_received)
 * and the rest here, as lws's path flushes at the loop iteration's end.
 */
static void
run(struct srv_wsu *u)
{
	unsigned kf = IO_URING_READ_ONCE(*u->ring.sq.kflags);
	bool any;

	if (u->reaping)
		return;
	u->reaping = true;
	/* the receives queued as task work, if its flag says any are */
	if (kf & (IORING_SQ_TASKRUN | IORING_SQ_CQ_OVERFLOW))
		io_uring_get_events(&u->ring);
	any = reap(u);
	if (io_uring_sq_ready(&u->ring))	/* the re-armed */
		io_uring_submit(&u->ring);
	u->reaping = false;
	if (any)
		srv_avatar_flush(u->srv);
}

/* lws holds no part of a frame: the last one it parsed was whole and
 * final, no next one begun (a data frame's first byte sets its first
 * fragment; what is left unseen is a control frame's first byte alone) */
static bool
at_boundary(struct srv_session *ss)
{
	return ss->state == SRV_SESSION_ACTIVE && !ss->rx_len &&
	       !lws_is_first_fragment(ss->wsi) &&
	       !lws_remaining_packet_payload(ss->wsi) &&
	       lws_is_final_fragment(ss->wsi) && !lws_partial_buffered(ss->wsi);
}

static void
switch_due(struct srv_wsu *u)
{
	struct srv_wsu_conn *c, *next;
	bool armed = false;

	for (c = u->due, u->due = NULL; c; c = next) {
		struct srv_session *ss = c->ss;
		struct wsu_arm *a;

		next = c->due_next;
		if (!ss) {		/* closed meanwhile */
			free(c);
			continue;
		}
		a = at_boundary(ss) ? calloc(1, sizeof(*a)) : NULL;
		if (!a || arm_submit(u, a, lws_get_socket_fd(ss->wsi)) < 0) {
			free(a);	/* another message asks again */
			ss->wsu = NULL;
			free(c);
			continue;
		}
		a->c = c;
		c->arm = a;
		c->state = CONN_ARMED;
		c->hdr_need = 2;
		/* outside lws's callbacks: applied now, and lws had read
		 * nothing it has not parsed */
		lws_rx_flow_control(ss->wsi, 0);
		u->srv->metrics.wsu_sessions++;
		srv_debug("session %llu: its frames are read on io_uring",
			  (unsigned long long)ss->id);
		armed = true;
	}
	if (armed)
		io_uring_submit(&u->ring);
}

/*
 * Before the loop sleeps. What completed during the reap (task work runs
 * at every system call's end) woke nobody: the loop then only polls, and
 * the check after it reaps.
 */
static void
on_prepare(struct ev_loop *loop, ev_prepare *w, int revents)
{
	struct srv_wsu *u = w->data;

	(void)revents;
	switch_due(u);
	run(u);
	if (io_uring_cq_ready(&u->ring) ||
	    (IO_URING_READ_ONCE(*u->ring.sq.kflags) &
	     (IORING_SQ_TASKRUN | IORING_SQ_CQ_OVERFLOW)))
		ev_idle_start(loop, &u->again);
}

static void
on_again(struct ev_loop *loop, ev_idle *w, int revents)
{
	(void)revents;
	ev_idle_stop(loop, w);
}

static void
on_check(struct ev_loop *loop, ev_check *w, int revents)
{
	(void)loop;
	(void)revents;
	run(w->data);
}

void
srv_wsu_want(struct srv_session *ss)
{
	struct srv_wsu *u = ss->srv->wsu;
	struct srv_wsu_conn *c;

	if (!u || ss->wsu || ss->kind != SRV_SESSION_AVATAR ||
	    ss->role != OMOTE__V1__ROLE__PUBLISHER ||
	    ss->state != SRV_SESSION_ACTIVE)
		return;
	c = calloc(1, sizeof(*c));
	if (!c)
		return;		/* lws's path goes on */
	c->ss = ss;
	c->state = CONN_DUE;
	c->q_head = -1;
	c->due_next = u->due;
	u->due = c;
	ss->wsu = c;
}

int
srv_wsu_writeable(struct srv_session *ss)
{
	struct srv_wsu_conn *c = ss->wsu;

	if (!c || c->state != CONN_ARMED)
		return 0;
	if (c->close_due) {
		/* lws's own echo (LRS_RETURNED_CLOSE): the close frame as
		 * raw bytes (public lws writes none), then the end, no
		 * answer awaited; what lws holds goes out before both */
		c->close_due = false;
		srv_wsu_release(ss);
		lws_write(ss->wsi, c->close_buf + LWS_PRE, c->close_len,
			  LWS_WRITE_HTTP);
		return -1;
	}
	if (c->pong_due && !ss->out) {
		c->pong_due = false;
		if (lws_write(ss->wsi, c->pong + LWS_PRE, c->pong_len,
			      LWS_WRITE_PONG) < (int)c->pong_len)
			return -1;
		lws_callback_on_writable(ss->wsi);	/* what it delayed */
		return 1;
	}
	return 0;
}

void
srv_wsu_release(struct srv_session *ss)
{
	struct srv_wsu_conn *c = ss->wsu;

	if (!c || c->state != CONN_ARMED)
		return;
	disarm(ss->srv->wsu, c);
	c->state = CONN_RELEASED;
	c->stopped = true;
	ss->srv->metrics.wsu_sessions--;
	/* applied now, also inside a callback returning -1 */
	lws_rx_flow_control(ss->wsi, LWS_RXFLOW_REASON_APPLIES_ENABLE |
			    LWS_RXFLOW_REASON_USER_BOOL |
			    LWS_RXFLOW_REASON_FLAG_PROCESS_NOW);
}

void
srv_wsu_closed(struct srv_session *ss)
{
	struct srv_wsu_conn *c = ss->wsu;

	if (!c)
		return;
	ss->wsu = NULL;
	if (c->state == CONN_DUE) {
		c->ss = NULL;	/* switch_due frees it */
		return;
	}
	if (c->state == CONN_ARMED) {
		disarm(ss->srv->wsu, c);
		ss->srv->metrics.wsu_sessions--;
	}
	free(c);
}

struct srv_wsu *
srv_wsu_create(struct srv *s, struct ev_loop *loop,
	       const struct srv_wsu_ops *ops)
{
	struct io_uring_params p = {
		.flags = IORING_SETUP_CQSIZE | IORING_SETUP_SINGLE_ISSUER |
			 IORING_SETUP_COOP_TASKRUN | IORING_SETUP_TASKRUN_FLAG,
		.cq_entries = WSU_CQ,
	};
	struct io_uring_buf_reg reg = { 0 };
	struct io_uring_sync_cancel_reg probe = {
		.addr = 0, .timeout = { .tv_sec = -1, .tv_nsec = -1 },
	};
	const char *e = getenv("OMOTE_IO_URING");
	struct srv_wsu *u;
	int rc;

	/* off unless asked for: not yet shown to gain (BENCHMARKS.md, "the
	 * publishers' frames received over io_uring") */
	if ((e && !strcmp(e, "0")) || s->opt.deflate ||
	    !srv_env_int("OMOTE_WS_URING", 0, 1, 0))
		return NULL;
	u = calloc(1, sizeof(*u));
	if (!u)
		return NULL;
	u->srv = s;
	u->ops = *ops;
	u->loop = loop;
	u->br = MAP_FAILED;
	/* a test's few make the receives run out (server-ws-frames-bufs) */
	u->nbufs = (unsigned)srv_env_int("OMOTE_WS_URING_BUFS", 1, 32768,
					 WSU_BUFS);
	if (u->nbufs & (u->nbufs - 1))
		u->nbufs = WSU_BUFS;
	rc = io_uring_queue_init_params(WSU_SQ, &u->ring, &p);
	if (rc < 0) {
		srv_warn("publishers' receive: no io_uring (%s); lws reads "
			 "them", strerror(-rc));
		free(u);
		return NULL;
	}
	/* a session's close waits for its receive's cancel (6.0 on) */
	rc = io_uring_register_sync_cancel(&u->ring, &probe);
	if (rc != -ENOENT)
		goto fail;
	u->br_size = u->nbufs * sizeof(struct io_uring_buf);
	u->br = mmap(NULL, u->br_size, PROT_READ | PROT_WRITE,
		     MAP_ANONYMOUS | MAP_PRIVATE, -1, 0);
	u->bufs = malloc((size_t)u->nbufs * WSU_BUF_SIZE);
	u->items = calloc(u->ring.cq.ring_entries, sizeof(*u->items));
	if (u->br == MAP_FAILED || !u->bufs || !u->items) {
		rc = -ENOMEM;
		goto fail;
	}
	reg.ring_addr = (unsigned long)u->br;
	reg.ring_entries = u->nbufs;
	reg.bgid = WSU_BGID;
	rc = io_uring_register_buf_ring(&u->ring, &reg, 0);
	if (rc < 0)
		goto fail;
	io_uring_buf_ring_init(u->br);
	for (unsigned i = 0; i < u->nbufs; i++)
		io_uring_buf_ring_add(u->br, u->bufs + (size_t)i * WSU_BUF_SIZE,
				      WSU_BUF_SIZE, (unsigned short)i,
				      io_uring_buf_ring_mask(u->nbufs), (int)i);
	io_uring_buf_ring_advance(u->br, (int)u->nbufs);
	ev_prepare_init(&u->prepare, on_prepare);
	u->prepare.data = u;
	ev_prepare_start(loop, &u->prepare);
	ev_check_init(&u->check, on_check);
	u->check.data = u;
	ev_check_start(loop, &u->check);
	ev_idle_init(&u->again, on_again);
	return u;
fail:
	srv_warn("publishers' receive: io_uring set-up failed (%s); lws reads "
		 "them", strerror(rc < 0 ? -rc : EINVAL));
	io_uring_queue_exit(&u->ring);
	if (u->br != MAP_FAILED)
		munmap(u->br, u->br_size);
	free(u->bufs);
	free(u->items);
	free(u);
	return NULL;
}

void
srv_wsu_destroy(struct srv_wsu *u)
{
	if (!u)
		return;
	ev_prepare_stop(u->loop, &u->prepare);
	ev_check_stop(u->loop, &u->check);
	ev_idle_stop(u->loop, &u->again);
	/* every session CLOSED has cancelled its receive: their last
	 * completions, which free their arms, are all in the CQ */
	io_uring_get_events(&u->ring);
	reap(u);
	io_uring_queue_exit(&u->ring);
	while (u->due) {
		struct srv_wsu_conn *c = u->due;

		u->due = c->due_next;
		if (c->ss)
			c->ss->wsu = NULL;
		free(c);
	}
	munmap(u->br, u->br_size);
	free(u->bufs);
	free(u->items);
	free(u);
}
