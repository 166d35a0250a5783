/*
 * Batched sends (wsc_batch_begin / wsc_batch_end, wsclient.h): between the
 * two, a frame wsc__raw_send_now would write at once with lws_write(), one
 * send() each, is queued as a send SQE instead, and the end submits them
 * all with one io_uring_enter() per WSC_BATCH_DEPTH. `omote load`'s
 * publishers: 1,000 emotions a tick were 1,000 system calls, whose entry,
 * exit and file lookup are a good part of a small send's cost on this
 * guest. MSG_DONTWAIT: a full socket completes at once with what it took;
 * the rest of the frame goes to lws_write(), which sends or keeps it and
 * writes it before anything else on the connection, as after a short
 * write of its own. Nothing else is written on a connection between its
 * add and the end (the loop does not run between the two calls).
 *
 * The sends name their sockets by a registered file (a sparse table, index =
 * fd, a socket entered at its first batched send and taken out when it
 * closes: wsc__batch_forget), not by fd: the file's lookup and its reference
 * count's two atomics per send are spared.
 */
#include "config.h"

#include <errno.h>
#include <liburing.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/socket.h>

#include <libwebsockets.h>

#include "wsclient_batch.h"
#include "wsclient_priv.h"

#define WSC_BATCH_DEPTH 1024

struct wsc_bslot {
	struct wsc_conn *c;
	int fd;			/* c's socket, read at the add (its wsi is
				 * in cache then, a miss by the flush) */
	uint8_t *buf;		/* taken from wsc_send; freed after */
	const uint8_t *frame;	/* inside buf */
	size_t len;
	int res;
};

struct wsc_batch {
	struct io_uring ring;
	bool ring_ok, open;
	unsigned n_files;	/* the file table's size; 0: no table */
	struct wsc_bslot *slots;
	size_t n, cap;
	struct wsc_batch_stats st;
};

/* The completions in the CQ: their results into the slots; how many. */
static unsigned
reap(struct wsc_batch *b)
{
	struct io_uring_cqe *cqe;
	unsigned head, got = 0;

	io_uring_for_each_cqe(&b->ring, head, cqe) {
		b->slots[cqe->user_data].res = cqe->res;
		got++;
	}
	io_uring_cq_advance(&b->ring, got);
	return got;
}

/*
 * A MSG_DONTWAIT send completes inside the submission, so once
 * io_uring_enter() returns its CQEs are there: read them, and enter again
 * to wait only for any that are not (asking the first call to wait cost
 * the wait's set-up and its locks every time, for nothing).
 */
static void
flush(struct wsc_batch *b)
{
	size_t done = 0;

	while (done < b->n) {
		unsigned k = 0, seen = 0;

		for (size_t i = done; i < b->n && k < WSC_BATCH_DEPTH;
		     i++, k++) {
			struct io_uring_sqe *sqe = io_uring_get_sqe(&b->ring);
			struct wsc_bslot *s = &b->slots[i];

			io_uring_prep_send(sqe, s->fd, s->frame, s->len,
					   MSG_DONTWAIT | MSG_NOSIGNAL);
			if (s->c->fixed)
				sqe->flags |= IOSQE_FIXED_FILE;
			io_uring_sqe_set_data64(sqe, i);
		}
		for (bool wait = false; seen < k; wait = true) {
			int rc = wait ? io_uring_submit_and_wait(&b->ring,
								 k - seen) :
				 io_uring_submit(&b->ring);

			b->st.enters++;
			if (rc < 0 && rc != -EINTR && rc != -EAGAIN &&
			    rc != -EBUSY) {
				/* a send in the ring reads its frame until it
				 * completes: nothing may be freed before */
				fprintf(stderr, "wsclient: io_uring_enter: "
					"%s\n", strerror(-rc));
				abort();
			}
			seen += reap(b);
		}
		done += k;
	}
}

/* A send's outcome: the rest of a short one to lws, a failure closes. */
static void
finish(struct wsc_batch *b, struct wsc_bslot *s)
{
	struct wsc_conn *c = s->c;
	size_t sent = s->res > 0 ? (size_t)s->res : 0;

	c->batched = false;
	if (s->res < 0 && s->res != -EAGAIN) {
		snprintf(c->close_why, sizeof(c->close_why),
			 "write failed: %s", strerror(-s->res));
		lws_set_timeout(c->wsi, PENDING_TIMEOUT_KILLED_BY_PARENT,
				LWS_TO_KILL_ASYNC);
		b->st.failed++;
	} else if (sent < s->len) {
		b->st.short_sends++;
		if (lws_write(c->wsi, (uint8_t *)s->frame + sent,
			      s->len - sent, LWS_WRITE_RAW) <
		    (int)(s->len - sent)) {
			snprintf(c->close_why, sizeof(c->close_why),
				 "write failed");
			lws_set_timeout(c->wsi,
					PENDING_TIMEOUT_KILLED_BY_PARENT,
					LWS_TO_KILL_ASYNC);
			b->st.failed++;
		}
	}
	free(s->buf);
}

void
wsc_batch_begin(struct wsc *ws)
{
	struct wsc_batch *b = ws->batch;

	if (!b) {
		b = ws->batch = calloc(1, sizeof(*b));
		if (!b)
			return;		/* the plain path */
		b->ring_ok = io_uring_queue_init(WSC_BATCH_DEPTH, &b->ring,
						 IORING_SETUP_SUBMIT_ALL) == 0;
		if (b->ring_ok) {
			struct rlimit rl;

			/* one entry per possible fd (omote load raised the
			 * limit for its connections); none: plain fds */
			if (getrlimit(RLIMIT_NOFILE, &rl) == 0 &&
			    rl.rlim_cur <= 1u << 20 &&
			    io_uring_register_files_sparse(&b->ring,
				(unsigned)rl.rlim_cur) == 0)
				b->n_files = (unsigned)rl.rlim_cur;
		}
	}
	b->open = b->ring_ok;
}

void
wsc_batch_end(struct wsc *ws)
{
	struct wsc_batch *b = ws->batch;

	if (!b || !b->open)
		return;
	b->open = false;
	if (!b->n)
		return;
	flush(b);
	b->st.sends += b->n;
	for (size_t i = 0; i < b->n; i++)
		finish(b, &b->slots[i]);
	b->n = 0;
}

bool
wsc_batch_stats(const struct wsc *ws, struct wsc_batch_stats *st)
{
	memset(st, 0, sizeof(*st));
	if (!ws->batch || !ws->batch->ring_ok)
		return false;
	*st = ws->batch->st;
	return true;
}

int
wsc__batch_add(struct wsc_conn *c, uint8_t *buf, const uint8_t *frame,
	       size_t len)
{
	struct wsc_batch *b = c->ws->batch;
	int fd;

	if (!b || !b->open)
		return 0;
	if (b->n == b->cap) {
		size_t cap = b->cap ? 2 * b->cap : 256;
		struct wsc_bslot *s = realloc(b->slots, cap * sizeof(*s));

		if (!s)
			return 0;	/* written at once instead */
		b->slots = s;
		b->cap = cap;
	}
	fd = lws_get_socket_fd(c->wsi);
	if (c->fixed && c->fixed_fd != fd)	/* a closing not seen: the */
		c->fixed = false;	/* slot may be another's by now */
	if (!c->fixed && fd >= 0 && (unsigned)fd < b->n_files &&
	    io_uring_register_files_update(&b->ring, (unsigned)fd, &fd,
					   1) == 1) {
		c->fixed = true;
		c->fixed_fd = fd;
	}
	b->slots[b->n++] = (struct wsc_bslot){
		.c = c, .fd = fd, .buf = buf, .frame = frame, .len = len,
	};
	return 1;
}

void
wsc__batch_forget(struct wsc_conn *c)
{
	struct wsc_batch *b = c->ws->batch;
	int none = -1;

	if (!c->fixed)
		return;
	c->fixed = false;
	/* a send in flight holds its own reference: none is (the loop
	 * does not run inside a batch) */
	if (b && b->ring_ok)
		io_uring_register_files_update(&b->ring,
					       (unsigned)c->fixed_fd, &none, 1);
}

void
wsc__batch_free(struct wsc *ws)
{
	struct wsc_batch *b = ws->batch;

	if (!b)
		return;
	wsc_batch_end(ws);
	if (b->ring_ok)
		io_uring_queue_exit(&b->ring);
	free(b->slots);
	free(b);
	ws->batch = NULL;
}
