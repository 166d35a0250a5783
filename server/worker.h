/*
 * The compute pool: a fixed number of threads that run jobs (synthesis,
 * precomputation, enrolment with its store writes). A job has one owner at a
 * time: the submitter, then the pool, then, through the done queue, the
 * service thread, which the pool wakes with lws_cancel_service().
 */
#ifndef SRV_WORKER_H
#define SRV_WORKER_H

#include <stdbool.h>
#include <stddef.h>

struct lws_context;
struct srv_ring;

struct srv_job {
	/* On a worker. `ring` is that worker's io_uring (or fallback). */
	void (*run)(struct srv_job *job, struct srv_ring *ring);
	/*
	 * On the service thread, after run() or instead of it when the pool
	 * shuts down (cancelled = true). Takes ownership of the job.
	 */
	void (*done)(struct srv_job *job);
	bool cancelled;
	bool posted;		/* srv_pool_post(): done() only, never run */
	/*
	 * Enrolment-sized work (seconds of a worker): at most threads - 1 such
	 * jobs run at once (one with a single thread), so that the synthesis of
	 * running avatars always has a worker; later jobs pass a waiting one.
	 */
	bool bulk;
	double seconds;		/* wall time of run() */
	struct srv_job *next;	/* {pool.lock} todo or done list */
};

struct srv_pool;

/*
 * Starts `threads` workers (>= 1). `ctx` is woken when a job is done.
 * Returns 0, -EINVAL or -ENOMEM / -errno from pthread_create.
 */
int srv_pool_create(int threads, struct lws_context *ctx,
		    struct srv_pool **out);

/*
 * A zeroed job of `size` bytes (a struct whose first member is its struct
 * srv_job) with its run() and done(). Aborts when out of memory: a job is
 * small and of a fixed size.
 */
void *srv_job_new(size_t size,
		  void (*run)(struct srv_job *job, struct srv_ring *ring),
		  void (*done)(struct srv_job *job));

/* Queues a job (FIFO). Any thread. The pool owns it until done(). */
void srv_pool_submit(struct srv_pool *pool, struct srv_job *job);

/*
 * From a running job: hands `job` straight to the service thread, whose
 * done() then takes it (e.g. a progress report). Any thread.
 */
void srv_pool_post(struct srv_pool *pool, struct srv_job *job);

/* Service thread: calls done() of every finished job. */
void srv_pool_collect(struct srv_pool *pool);

/* Jobs queued or running. */
int srv_pool_pending(struct srv_pool *pool);

/*
 * Stops the workers after their current job, joins them, and calls done()
 * of every job (unrun ones with cancelled = true). Service thread.
 */
void srv_pool_destroy(struct srv_pool *pool);

#endif
