/*
 * opts.uring (clients/wsclient.h): the receive side of opts.raw
 * connections over io_uring, for omote load's thousands of viewers.
 *
 * On the plain path every output a viewer receives costs an epoll report
 * and a recv() of its own (the system call's entry, exit and file lookup
 * were 30 % of omote load's CPU at 10,000 viewers). Here a switched
 * connection (wsc_fast_rx) has one multishot recv into a ring of provided
 * buffers, armed once. The ring is DEFER_TASKRUN: the kernel queues the
 * receives of sockets with data as task work and runs them all in the one
 * io_uring_enter() that run_due() makes, every UR_TICK (the loop collects
 * its I/O for as long anyway). The ring's eventfd is only a backstop: a
 * receive's task work is queued from the socket's wake-up, where this
 * kernel (6.18) defers the eventfd's signal through RCU, 8-17 ms late. lws
 * keeps the socket for writes and for closing it; its POLLIN is off
 * (lws_rx_flow_control), so a connection's bytes have one reader and keep
 * their order.
 */
#include "config.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <unistd.h>

#include <ev.h>
#include <liburing.h>

#include "wsclient_priv.h"
#include "wsclient_uring.h"

#define UR_SQ 4096
#define UR_CQ 32768		/* a wake-up's completions, one per socket */
#define UR_BUFS 8192		/* provided buffers: a power of two */
#define UR_BUF_SIZE 4096	/* a COEFFS output (757 B) or a few */
#define UR_BGID 7
#define UR_TICK 0.001		/* s: as the loop's io_collect_interval */

/* One multishot recv, alive until its last completion: after the
 * connection let go of it (c NULL) its data is dropped. */
struct wsc_arm {
	struct wsc_conn *c;
	size_t slot;		/* in wsc_uring.arms */
};

struct wsc_uring {
	struct wsc *ws;
	struct io_uring ring;
	struct io_uring_buf_ring *br;
	size_t br_size;
	uint8_t *bufs;
	int efd;
	bool taskrun_flag;	/* the kernel flags queued task work */
	ev_io wake;
	ev_timer tick;
	ev_prepare flush;
	struct wsc_arm **arms;	/* alive (freed at the end if still there) */
	size_t n_arms, cap_arms;
	struct wsc_uring_stats st;
	wsc_rx_fn rx;		/* wsclient_raw.c's parser */
};

static struct io_uring_sqe *
sqe_get(struct wsc_uring *u)
{
	struct io_uring_sqe *sqe = io_uring_get_sqe(&u->ring);

	if (!sqe) {
		io_uring_submit(&u->ring);
		u->st.enters++;
		sqe = io_uring_get_sqe(&u->ring);
	}
	return sqe;
}

static int
arm_submit(struct wsc_uring *u, struct wsc_arm *a, int fd)
{
	struct io_uring_sqe *sqe = sqe_get(u);

	if (!sqe)
		return -EBUSY;
	io_uring_prep_recv_multishot(sqe, fd, NULL, 0, 0);
	sqe->flags |= IOSQE_BUFFER_SELECT;
	sqe->buf_group = UR_BGID;
	io_uring_sqe_set_data(sqe, a);
	return 0;
}

static void
arm_free(struct wsc_uring *u, struct wsc_arm *a)
{
	u->arms[a->slot] = u->arms[--u->n_arms];
	u->arms[a->slot]->slot = a->slot;
	free(a);
}

/* The connection stops receiving here: lws's close will follow (the
 * writeable callback of a failed connection returns -1). */
static void
arm_fail(struct wsc_arm *a, const char *why)
{
	struct wsc_conn *c = a->c;

	a->c = NULL;
	c->arm = NULL;
	c->rx_failed = true;
	if (why && !c->close_why[0])
		snprintf(c->close_why, sizeof(c->close_why), "%s", why);
	if (c->wsi)
		lws_callback_on_writable(c->wsi);
}

/* One completion; returns the buffer it used to the ring (at *nbuf). */
static void
complete(struct wsc_uring *u, const struct io_uring_cqe *cqe, unsigned *nbuf)
{
	struct wsc_arm *a = io_uring_cqe_get_data(cqe);
	int res = cqe->res;
	bool more = cqe->flags & IORING_CQE_F_MORE;

	u->st.cqes++;
	if (cqe->flags & IORING_CQE_F_BUFFER) {
		unsigned bid = cqe->flags >> IORING_CQE_BUFFER_SHIFT;
		uint8_t *b = u->bufs + (size_t)bid * UR_BUF_SIZE;

		if (a && a->c && res > 0) {
			u->st.bytes += (uint64_t)res;
			if (u->rx(a->c, b, (size_t)res) < 0)
				arm_fail(a, NULL);
		}
		io_uring_buf_ring_add(u->br, b, UR_BUF_SIZE, (unsigned short)bid,
				      io_uring_buf_ring_mask(UR_BUFS), (int)*nbuf);
		++*nbuf;
	}
	if (!a || more)
		return;		/* a cancel's own completion, or more to come */
	if (a->c && (res > 0 || res == -ENOBUFS)) {
		/* out of buffers (they return below) or the CQ overflowed:
		 * arm again, the bytes still queued in the socket */
		u->st.rearms++;
		if (arm_submit(u, a, (int)lws_get_socket_fd(a->c->wsi)) == 0)
			return;
		arm_fail(a, "io_uring: no submission entry to receive");
	} else if (a->c) {
		char why[96];

		snprintf(why, sizeof(why), "%s%s", res ? "receive failed: " :
			 "connection closed", res ? strerror(-res) : "");
		arm_fail(a, why);
	}
	arm_free(u, a);
}

/*
 * The memory completion `ahead` will touch, asked for early: a run of the
 * receives is a CQ of completions for connections all over the heap (each
 * a miss: its arm, then its connection and what that points to), which
 * the loop below would otherwise wait for one after the other. Far ahead
 * the arm; nearer, the connection it names (its arm in cache by then) and
 * the bytes read; nearest, the connection's owner (omote load's viewer).
 */
static void
prefetch(const struct wsc_uring *u, unsigned head, unsigned tail)
{
	const struct io_uring_cqe *cq = u->ring.cq.cqes;
	unsigned mask = u->ring.cq.ring_mask;
	int left = (int)(tail - head);	/* what the tail read showed */
	const struct wsc_arm *a;

	if (left > 8)
		__builtin_prefetch(io_uring_cqe_get_data(&cq[(head + 8) & mask]));
	if (left > 4) {
		const struct io_uring_cqe *e = &cq[(head + 4) & mask];

		a = io_uring_cqe_get_data(e);
		if (a && a->c) {
			__builtin_prefetch(a->c);
			__builtin_prefetch((const char *)a->c + 64);
			__builtin_prefetch((const char *)a->c + 128);
		}
		if (e->flags & IORING_CQE_F_BUFFER)
			__builtin_prefetch(u->bufs + (size_t)(e->flags >>
				IORING_CQE_BUFFER_SHIFT) * UR_BUF_SIZE);
	}
	if (left > 2) {
		a = io_uring_cqe_get_data(&cq[(head + 2) & mask]);
		if (a && a->c)
			__builtin_prefetch(a->c->user);
	}
}

static void
reap(struct wsc_uring *u)
{
	struct io_uring_cqe *cqe;
	unsigned head, n = 0, nbuf = 0;
	unsigned tail = io_uring_smp_load_acquire(u->ring.cq.ktail);

	io_uring_for_each_cqe(&u->ring, head, cqe) {
		prefetch(u, head, tail);
		complete(u, cqe, &nbuf);
		n++;
		if (nbuf == UR_BUFS / 2) {	/* the ring's room for adds */
			io_uring_buf_ring_advance(u->br, (int)nbuf);
			nbuf = 0;
		}
	}
	io_uring_buf_ring_advance(u->br, (int)nbuf);
	io_uring_cq_advance(&u->ring, n);
}

/*
 * Runs the receives due and reaps them. A DEFER_TASKRUN ring runs its task
 * work in io_uring_enter(GETEVENTS), but at most max(20, min_complete)
 * items a call, the rest left for a later call and no new eventfd signal
 * (6.x kernels): waiting for a CQ's worth with a zero timeout runs them
 * all in one call (-ETIME is its usual answer).
 */
static void
run_due(struct wsc_uring *u)
{
	struct __kernel_timespec ts = { 0, 0 };
	struct io_uring_getevents_arg arg = {
		.ts = (uint64_t)(uintptr_t)&ts,
	};
	unsigned flags = IORING_ENTER_GETEVENTS;

	if (u->ring.features & IORING_FEAT_EXT_ARG)
		flags |= IORING_ENTER_EXT_ARG;
	for (int i = 0; i < 16; i++) {
		unsigned n = io_uring_sq_ready(&u->ring);

		/* submits what is queued too (the SQ's tail is published
		 * by io_uring_submit's helper, so count and flush it) */
		if (n)
			io_uring_submit(&u->ring);
		io_uring_enter2(u->ring.ring_fd, 0,
				flags & IORING_ENTER_EXT_ARG ? UR_CQ : 0, flags,
				flags & IORING_ENTER_EXT_ARG ?
				(sigset_t *)&arg : NULL, sizeof(arg));
		u->st.enters++;
		reap(u);
		/* completions beyond the CQ wait in the kernel: go again */
		if (!(IO_URING_READ_ONCE(*u->ring.sq.kflags) &
		      IORING_SQ_CQ_OVERFLOW))
			break;
	}
}

/* Nothing queued to run or reap (TASKRUN_FLAG: the kernel says so in the
 * shared flags, at once): a run would be a system call for nothing. */
static bool
idle(const struct wsc_uring *u)
{
	return u->taskrun_flag && !io_uring_cq_ready(&u->ring) &&
	       !io_uring_sq_ready(&u->ring) &&
	       !(IO_URING_READ_ONCE(*u->ring.sq.kflags) &
		 (IORING_SQ_TASKRUN | IORING_SQ_CQ_OVERFLOW));
}

/* The eventfd: task work was queued. Its signal comes 8-17 ms late (the
 * file's comment), so a tick has usually run it by then. */
static void
on_wake(struct ev_loop *loop, ev_io *w, int revents)
{
	struct wsc_uring *u = w->data;
	uint64_t v;

	if (read(u->efd, &v, sizeof(v)) < 0 && errno != EAGAIN)
		return;
	if (idle(u))
		return;
	u->st.wakeups++;
	run_due(u);
}

/* Every UR_TICK while connections are armed: what arrived since. */
static void
on_tick(struct ev_loop *loop, ev_timer *w, int revents)
{
	struct wsc_uring *u = w->data;

	if (!u->n_arms) {
		ev_timer_stop(loop, w);
		return;
	}
	if (idle(u))
		return;
	u->st.ticks++;
	run_due(u);
}

/* Before the loop sleeps: submit what was queued (arms, cancels), and
 * take what completed at submission. */
static void
on_flush(struct ev_loop *loop, ev_prepare *w, int revents)
{
	struct wsc_uring *u = w->data;

	while (io_uring_sq_ready(&u->ring) && io_uring_submit(&u->ring) > 0) {
		u->st.enters++;
		reap(u);
	}
}

int
wsc__uring_new(struct wsc *ws, wsc_rx_fn rx, struct wsc_uring **out)
{
	struct io_uring_params p = {
		.flags = IORING_SETUP_CQSIZE | IORING_SETUP_SINGLE_ISSUER |
			 IORING_SETUP_DEFER_TASKRUN | IORING_SETUP_TASKRUN_FLAG,
		.cq_entries = UR_CQ,
	};
	struct io_uring_buf_reg reg = { 0 };
	struct wsc_uring *u = calloc(1, sizeof(*u));
	int rc;

	if (!u)
		return -ENOMEM;
	u->ws = ws;
	u->rx = rx;
	u->efd = -1;
	rc = io_uring_queue_init_params(UR_SQ, &u->ring, &p);
	if (rc == -EINVAL) {	/* before 6.1: task work at every entry */
		memset(&p, 0, sizeof(p));
		p.flags = IORING_SETUP_CQSIZE;
		p.cq_entries = UR_CQ;
		rc = io_uring_queue_init_params(UR_SQ, &u->ring, &p);
	}
	if (rc < 0) {
		free(u);
		return rc;
	}
	u->taskrun_flag = p.flags & IORING_SETUP_TASKRUN_FLAG;
	u->br_size = UR_BUFS * sizeof(struct io_uring_buf);
	u->br = mmap(NULL, u->br_size, PROT_READ | PROT_WRITE,
		     MAP_ANONYMOUS | MAP_PRIVATE, -1, 0);
	u->bufs = malloc((size_t)UR_BUFS * UR_BUF_SIZE);
	if (u->br == MAP_FAILED || !u->bufs) {
		rc = -ENOMEM;
		goto fail;
	}
	reg.ring_addr = (unsigned long)u->br;
	reg.ring_entries = UR_BUFS;
	reg.bgid = UR_BGID;
	rc = io_uring_register_buf_ring(&u->ring, &reg, 0);
	if (rc < 0)	/* before 5.19: no provided-buffer rings */
		goto fail;
	io_uring_buf_ring_init(u->br);
	for (int i = 0; i < UR_BUFS; i++)
		io_uring_buf_ring_add(u->br, u->bufs + (size_t)i * UR_BUF_SIZE,
				      UR_BUF_SIZE, (unsigned short)i,
				      io_uring_buf_ring_mask(UR_BUFS), i);
	io_uring_buf_ring_advance(u->br, UR_BUFS);
	u->efd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
	if (u->efd < 0) {
		rc = -errno;
		goto fail;
	}
	rc = io_uring_register_eventfd(&u->ring, u->efd);
	if (rc < 0)
		goto fail;
	ev_io_init(&u->wake, on_wake, u->efd, EV_READ);
	u->wake.data = u;
	ev_io_start(ws->loop, &u->wake);
	ev_timer_init(&u->tick, on_tick, UR_TICK, UR_TICK);
	u->tick.data = u;
	ev_prepare_init(&u->flush, on_flush);
	u->flush.data = u;
	ev_prepare_start(ws->loop, &u->flush);
	*out = u;
	return 0;
fail:
	if (u->efd >= 0)
		close(u->efd);
	io_uring_queue_exit(&u->ring);
	if (u->br != MAP_FAILED && u->br)
		munmap(u->br, u->br_size);
	free(u->bufs);
	free(u);
	return rc;
}

void
wsc__uring_free(struct wsc_uring *u)
{
	if (!u)
		return;
	ev_io_stop(u->ws->loop, &u->wake);
	ev_timer_stop(u->ws->loop, &u->tick);
	ev_prepare_stop(u->ws->loop, &u->flush);
	io_uring_queue_exit(&u->ring);	/* cancels what is armed */
	while (u->n_arms)
		arm_free(u, u->arms[0]);
	free(u->arms);
	munmap(u->br, u->br_size);
	free(u->bufs);
	close(u->efd);
	free(u);
}

void
wsc__uring_disarm(struct wsc_conn *c)
{
	struct wsc_uring *u = c->ws->uring;
	struct wsc_arm *a = c->arm;
	struct io_uring_sqe *sqe;

	if (!a)
		return;
	a->c = NULL;
	c->arm = NULL;
	sqe = sqe_get(u);
	if (sqe) {	/* else the ring's exit cancels it */
		io_uring_prep_cancel(sqe, a, 0);
		io_uring_sqe_set_data(sqe, NULL);
	}
}

int
wsc_fast_rx(struct wsc_conn *c)
{
	struct wsc_uring *u = c->ws->uring;
	struct wsc_arm *a;

	if (!u || !c->opts.raw || !c->wsi || !c->hs_done || c->closing ||
	    c->rx_failed)
		return -ENOTSUP;
	if (c->arm)
		return 0;
	if (u->n_arms == u->cap_arms) {
		size_t cap = u->cap_arms ? 2 * u->cap_arms : 1024;
		struct wsc_arm **v = realloc(u->arms, cap * sizeof(*v));

		if (!v)
			return -ENOMEM;
		u->arms = v;
		u->cap_arms = cap;
	}
	a = calloc(1, sizeof(*a));
	if (!a)
		return -ENOMEM;
	if (arm_submit(u, a, (int)lws_get_socket_fd(c->wsi)) < 0) {
		free(a);
		return -EBUSY;
	}
	a->c = c;
	a->slot = u->n_arms;
	u->arms[u->n_arms++] = a;
	c->arm = a;
	if (!ev_is_active(&u->tick))
		ev_timer_start(u->ws->loop, &u->tick);
	/* lws reads no more of it (applied when its callback returns, before
	 * the loop polls again; the multishot is submitted then too) */
	lws_rx_flow_control(c->wsi, 0);
	return 0;
}

bool
wsc_uring_stats(const struct wsc *ws, struct wsc_uring_stats *st)
{
	if (!ws->uring)
		return false;
	*st = ws->uring->st;
	return true;
}
