/*
 * The fan-out's batched sends over io_uring (see fanout.h).
 */
#include "config.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>

#include <liburing.h>

#include "fanout.h"
#include "log.h"

struct slot {
	const uint8_t *buf;
	size_t len;
	void *user, *keep;
	int res;
};

struct srv_fanout {
	struct io_uring ring;
	srv_fanout_done_fn done;
	int depth;			/* begins not yet ended */
	unsigned n;			/* queued, not submitted */
	struct slot slots[SRV_FANOUT_DEPTH];
	struct srv_fanout_stats st;
};

struct srv_fanout *
srv_fanout_new(srv_fanout_done_fn done)
{
	struct srv_fanout *f;
	const char *e = getenv("OMOTE_IO_URING");
	int rc;

	if (e && !strcmp(e, "0"))
		return NULL;
	f = calloc(1, sizeof(*f));
	if (!f)
		return NULL;
	/* One thread submits, and takes its completions itself. */
	rc = io_uring_queue_init(SRV_FANOUT_DEPTH, &f->ring,
				 IORING_SETUP_SUBMIT_ALL |
				 IORING_SETUP_SINGLE_ISSUER |
				 IORING_SETUP_DEFER_TASKRUN);
	if (rc == -EINVAL)	/* an older kernel */
		rc = io_uring_queue_init(SRV_FANOUT_DEPTH, &f->ring, 0);
	if (rc < 0) {
		srv_warn("fan-out: io_uring unavailable (%s); one send() per "
			 "viewer", strerror(-rc));
		free(f);
		return NULL;
	}
	f->done = done;
	return f;
}

void
srv_fanout_free(struct srv_fanout *f)
{
	if (!f)
		return;
	io_uring_queue_exit(&f->ring);
	free(f);
}

void
srv_fanout_begin(struct srv_fanout *f)
{
	if (f)
		f->depth++;
}

/* Submits the queued sends, waits for all of them (each completes at once:
 * MSG_DONTWAIT), reports them in queue order. */
static void
flush(struct srv_fanout *f)
{
	unsigned n = f->n, seen = 0;

	if (!n)
		return;
	f->n = 0;
	for (;;) {
		struct io_uring_cqe *cqe;
		unsigned head, k = 0;
		int rc;

		io_uring_for_each_cqe(&f->ring, head, cqe) {
			f->slots[cqe->user_data].res = cqe->res;
			k++;
		}
		io_uring_cq_advance(&f->ring, k);
		seen += k;
		if (seen == n)
			break;
		/* Submits what is still in the SQ (all of it, the first time)
		 * and waits. A send in the ring reads its frame until it
		 * completes, so nothing is reported before it has: an
		 * interrupted wait is waited again, a broken ring ends us. */
		rc = io_uring_submit_and_wait(&f->ring, n - seen);
		f->st.enters++;
		if (rc < 0 && rc != -EINTR && rc != -EAGAIN && rc != -EBUSY) {
			srv_err("fan-out: io_uring_enter: %s", strerror(-rc));
			abort();
		}
	}
	for (unsigned i = 0; i < n; i++) {
		struct slot *s = &f->slots[i];

		if (s->res == -EAGAIN)
			f->st.again++;
		else if (s->res >= 0 && (size_t)s->res < s->len)
			f->st.partial++;
		f->done(s->user, s->keep, s->buf, s->len, s->res);
	}
}

bool
srv_fanout_add(struct srv_fanout *f, int fd, const uint8_t *buf, size_t len,
	       void *user, void *keep)
{
	struct io_uring_sqe *sqe;
	struct slot *s;

	if (!f || !f->depth)
		return false;
	if (f->n == SRV_FANOUT_DEPTH)
		flush(f);
	sqe = io_uring_get_sqe(&f->ring);
	if (!sqe) {		/* cannot happen after flush(); be safe */
		flush(f);
		sqe = io_uring_get_sqe(&f->ring);
		if (!sqe)
			return false;
	}
	s = &f->slots[f->n];
	s->buf = buf;
	s->len = len;
	s->user = user;
	s->keep = keep;
	s->res = 0;
	io_uring_prep_send(sqe, fd, buf, len, MSG_DONTWAIT | MSG_NOSIGNAL);
	io_uring_sqe_set_data64(sqe, f->n);
	f->n++;
	f->st.sends++;
	return true;
}

void
srv_fanout_end(struct srv_fanout *f)
{
	if (!f || !f->depth || --f->depth)
		return;
	flush(f);
}

void
srv_fanout_stats(const struct srv_fanout *f, struct srv_fanout_stats *st)
{
	if (f)
		*st = f->st;
	else
		memset(st, 0, sizeof(*st));
}
