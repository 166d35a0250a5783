/*
 * The fan-out's batched sends over io_uring (see fanout.h).
 *
 * A batch goes service thread (filling f->cur) → {lock} todo → one fan-out
 * thread (its own ring: preps, submits, waits) → {lock} fin → service
 * thread (srv_fanout_reap: the completions) → f->spare. Only the thread
 * holding a batch touches its slots; the lists and counters between them
 * are under f->lock.
 */
#include "config.h"

#include <errno.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/socket.h>

#include <liburing.h>

#include "fanout.h"
#include "log.h"

struct slot {
	const uint8_t *buf;
	size_t len;
	void *user, *keep;
	int fd, res;
};

struct batch {
	struct batch *next;
	unsigned n;
	uint64_t enters;		/* set by the thread that submitted it */
	struct slot slots[SRV_FANOUT_DEPTH];
};

struct thread {
	struct srv_fanout *f;
	pthread_t t;
	int init_rc;			/* {f->lock} */
	bool ready;			/* {f->lock} */
};

struct srv_fanout {
	srv_fanout_done_fn done;
	srv_fanout_wake_fn wake;
	void *wake_arg;
	int depth;			/* begins not yet ended */
	struct batch *cur;		/* being filled, or NULL */
	struct batch *spare;		/* reported, to fill again */
	int nthreads;			/* 0: f->ring, on the service thread */
	unsigned handoff_min;		/* smaller batches: f->ring */
	unsigned chunk;			/* f->ring's batches go out at this */
	bool ring_up;
	struct io_uring ring;
	/* f->ring's registered files (io_uring_register_files_sparse): slot
	 * fd holds fd's socket once fixed[fd] (1; 2: refused, not again), so
	 * its sends skip the file lookup and reference count of every send
	 * (fget/fput: 4 % of the server at 10,000 viewers). The table keeps
	 * the socket open: srv_fanout_forget() before lws closes the fd. */
	uint8_t *fixed;
	unsigned nfixed;
	struct thread th[SRV_FANOUT_THREADS_MAX];

	pthread_mutex_t lock;
	pthread_cond_t work;		/* {lock} todo gained one, or stop */
	pthread_cond_t idle;		/* {lock} busy fell, or a thread ready */
	struct batch *todo, **todo_tail;	/* {lock} */
	struct batch *fin, **fin_tail;		/* {lock} */
	unsigned busy;			/* {lock} handed over, not in fin */
	bool stop;			/* {lock} */

	struct srv_fanout_stats st;	/* service thread's */
};

/* One thread submits to a ring, and takes its completions itself. */
static int
ring_init(struct io_uring *ring)
{
	int rc = io_uring_queue_init(SRV_FANOUT_DEPTH, ring,
				     IORING_SETUP_SUBMIT_ALL |
				     IORING_SETUP_SINGLE_ISSUER |
				     IORING_SETUP_DEFER_TASKRUN);

	if (rc == -EINVAL)	/* an older kernel */
		rc = io_uring_queue_init(SRV_FANOUT_DEPTH, ring, 0);
	return rc;
}

/* fd registered in f->ring's table (at index fd), registering it the
 * first time: false if it cannot be (outside the table, or refused). */
static bool
fix(struct srv_fanout *f, int fd)
{
	if (fd < 0 || (unsigned)fd >= f->nfixed)
		return false;
	if (!f->fixed[fd]) {
		f->fixed[fd] = io_uring_register_files_update(&f->ring,
							      (unsigned)fd,
							      &fd, 1) == 1 ?
			       1 : 2;
		if (f->fixed[fd] == 1)
			f->st.fixed++;
	}
	return f->fixed[fd] == 1;
}

/* f->ring's sparse table, one slot per possible fd (up to 65,536): the
 * sends' fixed files; without it (an older kernel) plain fds. */
static void
fixed_init(struct srv_fanout *f)
{
	struct rlimit rl;
	unsigned n = 65536;

	if (getrlimit(RLIMIT_NOFILE, &rl) == 0 && rl.rlim_cur < n)
		n = (unsigned)rl.rlim_cur;
	f->fixed = calloc(n, 1);
	if (!f->fixed)
		return;
	if (io_uring_register_files_sparse(&f->ring, n) < 0) {
		free(f->fixed);
		f->fixed = NULL;
		return;
	}
	f->nfixed = n;
}

/*
 * Preps, submits and waits for every send of b (each completes at once:
 * MSG_DONTWAIT), its results in b's slots. A send in the ring reads its
 * frame until it completes, so nothing returns before all have: an
 * interrupted wait is waited again, a broken ring ends us.
 */
static void
send_all(struct io_uring *ring, struct batch *b, struct srv_fanout *fx)
{
	unsigned n = b->n, seen = 0;

	b->enters = 0;
	for (unsigned i = 0; i < n; i++) {
		struct io_uring_sqe *sqe = io_uring_get_sqe(ring);
		struct slot *s = &b->slots[i];
		bool fixed = fx && fix(fx, s->fd);

		if (!sqe) {	/* n <= the ring's entries, all free */
			srv_err("fan-out: io_uring ring full");
			abort();
		}
		/* a fixed file's index is its fd (the table is sparse) */
		io_uring_prep_send(sqe, s->fd, s->buf, s->len,
				   MSG_DONTWAIT | MSG_NOSIGNAL);
		if (fixed)
			sqe->flags |= IOSQE_FIXED_FILE;
		io_uring_sqe_set_data64(sqe, i);
	}
	while (seen < n) {
		struct io_uring_cqe *cqe;
		unsigned head, k = 0;
		int rc = io_uring_submit_and_wait(ring, n - seen);

		b->enters++;
		if (rc < 0 && rc != -EINTR && rc != -EAGAIN && rc != -EBUSY) {
			srv_err("fan-out: io_uring_enter: %s", strerror(-rc));
			abort();
		}
		io_uring_for_each_cqe(ring, head, cqe) {
			b->slots[cqe->user_data].res = cqe->res;
			k++;
		}
		io_uring_cq_advance(ring, k);
		seen += k;
	}
}

static void *
thread_main(void *arg)
{
	struct thread *t = arg;
	struct srv_fanout *f = t->f;
	struct io_uring ring;
	int rc = ring_init(&ring);	/* here: its submitter is this thread */

	pthread_setname_np(pthread_self(), "omote-fanout");

	pthread_mutex_lock(&f->lock);
	t->init_rc = rc;
	t->ready = true;
	pthread_cond_broadcast(&f->idle);
	while (rc >= 0 && !f->stop) {
		struct batch *b = f->todo;

		if (!b) {
			pthread_cond_wait(&f->work, &f->lock);
			continue;
		}
		f->todo = b->next;
		if (!f->todo)
			f->todo_tail = &f->todo;
		pthread_mutex_unlock(&f->lock);
		send_all(&ring, b, NULL);
		pthread_mutex_lock(&f->lock);
		b->next = NULL;
		*f->fin_tail = b;
		f->fin_tail = &b->next;
		f->busy--;
		pthread_cond_broadcast(&f->idle);
		/* under the lock: srv_fanout_free() waits for it, so the wake
		 * never outlives what it wakes; one per list not yet reaped */
		if (f->fin == b)
			f->wake(f->wake_arg);
	}
	pthread_mutex_unlock(&f->lock);
	if (rc >= 0)
		io_uring_queue_exit(&ring);
	return NULL;
}

/* Ends the threads (after what is in flight) and forgets their batches. */
static void
stop_threads(struct srv_fanout *f)
{
	pthread_mutex_lock(&f->lock);
	while (f->busy)
		pthread_cond_wait(&f->idle, &f->lock);
	f->stop = true;
	pthread_cond_broadcast(&f->work);
	pthread_mutex_unlock(&f->lock);
	for (int i = 0; i < f->nthreads; i++)
		pthread_join(f->th[i].t, NULL);
	f->nthreads = 0;
	f->stop = false;
}

/* Starts n threads, each with its ring; false (none left) if one fails. */
static bool
start_threads(struct srv_fanout *f, int n)
{
	int rc = 0;

	for (int i = 0; i < n; i++) {
		f->th[i].f = f;
		if (pthread_create(&f->th[i].t, NULL, thread_main, &f->th[i])) {
			rc = -EAGAIN;
			break;
		}
		f->nthreads++;
	}
	pthread_mutex_lock(&f->lock);
	for (int i = 0; i < f->nthreads; i++) {
		while (!f->th[i].ready)
			pthread_cond_wait(&f->idle, &f->lock);
		if (f->th[i].init_rc < 0)
			rc = f->th[i].init_rc;
	}
	pthread_mutex_unlock(&f->lock);
	if (rc < 0) {
		srv_warn("fan-out: no fan-out threads (%s); the sends stay on "
			 "the service thread", strerror(-rc));
		stop_threads(f);
		return false;
	}
	return true;
}

struct srv_fanout *
srv_fanout_new(srv_fanout_done_fn done, int threads, srv_fanout_wake_fn wake,
	       void *wake_arg)
{
	struct srv_fanout *f;
	const char *e = getenv("OMOTE_IO_URING");
	int n = threads >= 0 ? threads :
		srv_env_int("OMOTE_FANOUT_THREADS", 0, SRV_FANOUT_THREADS_MAX,
			    0);
	int rc;

	if (e && !strcmp(e, "0"))
		return NULL;
	f = calloc(1, sizeof(*f));
	if (!f)
		return NULL;
	if (n > SRV_FANOUT_THREADS_MAX)
		n = SRV_FANOUT_THREADS_MAX;
	/* a test's 1 hands every batch over */
	f->handoff_min = (unsigned)srv_env_int("OMOTE_FANOUT_HANDOFF_MIN", 1,
					       SRV_FANOUT_DEPTH,
					       SRV_FANOUT_HANDOFF_MIN);
	f->chunk = (unsigned)srv_env_int("OMOTE_FANOUT_CHUNK", 1,
					 SRV_FANOUT_DEPTH, SRV_FANOUT_CHUNK);
	f->done = done;
	f->wake = wake;
	f->wake_arg = wake_arg;
	f->todo_tail = &f->todo;
	f->fin_tail = &f->fin;
	pthread_mutex_init(&f->lock, NULL);
	pthread_cond_init(&f->work, NULL);
	pthread_cond_init(&f->idle, NULL);
	/* this thread's, for the small batches (and all without threads) */
	rc = ring_init(&f->ring);
	if (rc < 0) {
		srv_warn("fan-out: io_uring unavailable (%s); one send() per "
			 "viewer", strerror(-rc));
		srv_fanout_free(f);
		return NULL;
	}
	f->ring_up = true;
	fixed_init(f);
	if (n && wake)
		start_threads(f, n);
	f->st.threads = f->nthreads;
	return f;
}

static void
free_list(struct batch *b)
{
	while (b) {
		struct batch *next = b->next;

		free(b);
		b = next;
	}
}

void
srv_fanout_free(struct srv_fanout *f)
{
	if (!f)
		return;
	if (f->nthreads)
		stop_threads(f);
	if (f->ring_up)
		io_uring_queue_exit(&f->ring);	/* drops the table's files */
	free(f->fixed);
	free_list(f->cur);
	free_list(f->spare);
	free_list(f->todo);
	free_list(f->fin);
	pthread_cond_destroy(&f->idle);
	pthread_cond_destroy(&f->work);
	pthread_mutex_destroy(&f->lock);
	free(f);
}

void
srv_fanout_begin(struct srv_fanout *f)
{
	if (f)
		f->depth++;
}

/* b's completions, in queue order; b back to the spares. */
static void
report(struct srv_fanout *f, struct batch *b)
{
	f->st.enters += b->enters;
	for (unsigned i = 0; i < b->n; i++) {
		struct slot *s = &b->slots[i];

		/* the sessions were last touched before the hand-over, maybe
		 * on the other core: ask for the next ones' early */
		if (i + 8 < b->n)
			__builtin_prefetch(b->slots[i + 8].user, 1);
		if (s->res == -EAGAIN)
			f->st.again++;
		else if (s->res >= 0 && (size_t)s->res < s->len)
			f->st.partial++;
		f->done(s->user, s->keep, s->buf, s->len, s->res);
	}
	b->n = 0;
	b->next = f->spare;
	f->spare = b;
}

/* The batch being filled goes out: to a fan-out thread, or (a small one,
 * whose hand-over, wake-up and later reap would cost more than its sends:
 * a loop iteration's two viewers of each of a few avatars) submitted here
 * and reported. */
static void
submit(struct srv_fanout *f)
{
	struct batch *b = f->cur;

	if (!b || !b->n)
		return;
	f->cur = NULL;		/* what the completions queue: a new one */
	if (!f->nthreads || b->n < f->handoff_min) {
		send_all(&f->ring, b, f);
		report(f, b);
		return;
	}
	f->st.handed++;
	b->next = NULL;
	pthread_mutex_lock(&f->lock);
	*f->todo_tail = b;
	f->todo_tail = &b->next;
	f->busy++;
	pthread_cond_signal(&f->work);
	pthread_mutex_unlock(&f->lock);
}

bool
srv_fanout_add(struct srv_fanout *f, int fd, const uint8_t *buf, size_t len,
	       void *user, void *keep)
{
	struct batch *b;
	struct slot *s;

	if (!f || !f->depth)
		return false;
	if (f->cur && f->cur->n >= (f->nthreads ? SRV_FANOUT_DEPTH : f->chunk))
		submit(f);
	if (!f->cur) {
		f->cur = f->spare;
		if (f->cur)
			f->spare = f->cur->next;
		else
			f->cur = malloc(sizeof(*f->cur));
		if (!f->cur)
			return false;
		f->cur->n = 0;
		f->cur->next = NULL;
	}
	b = f->cur;
	s = &b->slots[b->n++];
	s->buf = buf;
	s->len = len;
	s->user = user;
	s->keep = keep;
	s->fd = fd;
	s->res = 0;
	f->st.sends++;
	return true;
}

void
srv_fanout_end(struct srv_fanout *f)
{
	if (!f || !f->depth || --f->depth)
		return;
	submit(f);
}

void
srv_fanout_reap(struct srv_fanout *f)
{
	if (!f || !f->nthreads)
		return;
	srv_fanout_begin(f);
	for (;;) {
		struct batch *b;

		/* one at a time: a completion may reap (a session closing
		 * syncs), and each batch is reported once */
		pthread_mutex_lock(&f->lock);
		b = f->fin;
		if (b) {
			f->fin = b->next;
			if (!f->fin)
				f->fin_tail = &f->fin;
		}
		pthread_mutex_unlock(&f->lock);
		if (!b)
			break;
		report(f, b);
	}
	srv_fanout_end(f);
}

void
srv_fanout_sync(struct srv_fanout *f)
{
	if (!f)
		return;
	submit(f);
	if (!f->nthreads)
		return;
	pthread_mutex_lock(&f->lock);
	while (f->busy)
		pthread_cond_wait(&f->idle, &f->lock);
	pthread_mutex_unlock(&f->lock);
	/* its own batch's completions go out after; they hold no fd of
	 * the caller's (the caller queues none for what it closes) */
	srv_fanout_reap(f);
}

void
srv_fanout_forget(struct srv_fanout *f, int fd)
{
	int none = -1;

	if (!f || fd < 0 || (unsigned)fd >= f->nfixed || !f->fixed[fd])
		return;
	if (f->fixed[fd] == 1) {
		/* removing a slot cannot fail but for a bad index */
		io_uring_register_files_update(&f->ring, (unsigned)fd, &none,
					       1);
		f->st.fixed--;
	}
	f->fixed[fd] = 0;
}

void
srv_fanout_stats(const struct srv_fanout *f, struct srv_fanout_stats *st)
{
	if (f)
		*st = f->st;
	else
		memset(st, 0, sizeof(*st));
}
