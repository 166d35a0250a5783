/*
 * Worker threads over one mutex-protected FIFO. BLAS is pinned to one thread
 * per worker here, so that workers x BLAS threads never exceed the cores the
 * pool was sized for (deploy/ also sets OPENBLAS_NUM_THREADS=1).
 */
#include "config.h"

#include <errno.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <libwebsockets.h>

#include "log.h"
#include "store.h"
#include "worker.h"

/* OpenBLAS's own call, if OpenBLAS is the BLAS we were linked with. */
extern void openblas_set_num_threads(int n) __attribute__((weak));

struct srv_pool {
	struct lws_context *ctx;
	pthread_mutex_t lock;
	pthread_cond_t wake;
	struct srv_job *todo, **todo_tail;	/* {lock} */
	struct srv_job *done, **done_tail;	/* {lock} */
	int pending;				/* {lock} queued + running */
	int bulk_running, bulk_max;		/* {lock}, job.bulk */
	bool stop;				/* {lock} */
	int threads;
	pthread_t *tid;
};

static void
push(struct srv_job ***tail, struct srv_job *job)
{
	job->next = NULL;
	**tail = job;
	*tail = &job->next;
}

static double
now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void *
worker_main(void *arg)
{
	struct srv_pool *pool = arg;
	struct srv_ring *ring = srv_ring_create();

	if (openblas_set_num_threads)
		openblas_set_num_threads(1);
	pthread_mutex_lock(&pool->lock);
	for (;;) {
		struct srv_job *job, **at;
		double t0;

		for (;;) {
			/* the first job this worker may run */
			for (at = &pool->todo; *at; at = &(*at)->next)
				if (!(*at)->bulk ||
				    pool->bulk_running < pool->bulk_max)
					break;
			if (*at || pool->stop)
				break;
			pthread_cond_wait(&pool->wake, &pool->lock);
		}
		if (pool->stop)
			break;
		job = *at;
		*at = job->next;
		if (!job->next)
			pool->todo_tail = at;
		if (job->bulk)
			pool->bulk_running++;
		pthread_mutex_unlock(&pool->lock);

		t0 = now_s();
		job->run(job, ring);
		job->seconds = now_s() - t0;

		pthread_mutex_lock(&pool->lock);
		if (job->bulk) {
			pool->bulk_running--;
			/* a bulk job that waited may run now */
			pthread_cond_broadcast(&pool->wake);
		}
		push(&pool->done_tail, job);
		pthread_mutex_unlock(&pool->lock);
		lws_cancel_service(pool->ctx);	/* the only lws call allowed here */
		pthread_mutex_lock(&pool->lock);
	}
	pthread_mutex_unlock(&pool->lock);
	srv_ring_destroy(ring);
	return NULL;
}

int
srv_pool_create(int threads, struct lws_context *ctx, struct srv_pool **out)
{
	struct srv_pool *pool;
	int rc;

	if (threads < 1)
		return -EINVAL;
	pool = calloc(1, sizeof(*pool));
	if (!pool)
		return -ENOMEM;
	pool->tid = calloc((size_t)threads, sizeof(*pool->tid));
	if (!pool->tid) {
		free(pool);
		return -ENOMEM;
	}
	pool->ctx = ctx;
	pool->bulk_max = threads > 1 ? threads - 1 : 1;
	pthread_mutex_init(&pool->lock, NULL);
	pthread_cond_init(&pool->wake, NULL);
	pool->todo_tail = &pool->todo;
	pool->done_tail = &pool->done;
	for (int i = 0; i < threads; i++) {
		rc = pthread_create(&pool->tid[i], NULL, worker_main, pool);
		if (rc) {
			srv_err("worker: pthread_create: %s", strerror(rc));
			srv_pool_destroy(pool);
			return -rc;
		}
		pool->threads++;
	}
	*out = pool;
	return 0;
}

void *
srv_job_new(size_t size,
	    void (*run)(struct srv_job *job, struct srv_ring *ring),
	    void (*done)(struct srv_job *job))
{
	struct srv_job *job = calloc(1, size);

	if (!job)
		abort();
	job->run = run;
	job->done = done;
	return job;
}

void
srv_pool_submit(struct srv_pool *pool, struct srv_job *job)
{
	job->cancelled = false;
	job->posted = false;
	pthread_mutex_lock(&pool->lock);
	push(&pool->todo_tail, job);
	pool->pending++;
	pthread_cond_signal(&pool->wake);
	pthread_mutex_unlock(&pool->lock);
}

void
srv_pool_post(struct srv_pool *pool, struct srv_job *job)
{
	job->posted = true;
	job->cancelled = false;
	pthread_mutex_lock(&pool->lock);
	push(&pool->done_tail, job);
	pthread_mutex_unlock(&pool->lock);
	lws_cancel_service(pool->ctx);
}

void
srv_pool_collect(struct srv_pool *pool)
{
	struct srv_job *list, *next;
	int n = 0;

	pthread_mutex_lock(&pool->lock);
	list = pool->done;
	pool->done = NULL;
	pool->done_tail = &pool->done;
	pthread_mutex_unlock(&pool->lock);
	for (; list; list = next) {
		next = list->next;
		if (!list->posted)
			n++;	/* before done(), which frees the job */
		list->done(list);
	}
	if (n) {
		pthread_mutex_lock(&pool->lock);
		pool->pending -= n;
		pthread_mutex_unlock(&pool->lock);
	}
}

int
srv_pool_pending(struct srv_pool *pool)
{
	int n;

	pthread_mutex_lock(&pool->lock);
	n = pool->pending;
	pthread_mutex_unlock(&pool->lock);
	return n;
}

void
srv_pool_destroy(struct srv_pool *pool)
{
	struct srv_job *list, *next;

	if (!pool)
		return;
	pthread_mutex_lock(&pool->lock);
	pool->stop = true;
	pthread_cond_broadcast(&pool->wake);
	pthread_mutex_unlock(&pool->lock);
	for (int i = 0; i < pool->threads; i++)
		pthread_join(pool->tid[i], NULL);
	srv_pool_collect(pool);
	for (list = pool->todo; list; list = next) {
		next = list->next;
		list->cancelled = true;
		list->done(list);
	}
	pthread_mutex_destroy(&pool->lock);
	pthread_cond_destroy(&pool->wake);
	free(pool->tid);
	free(pool);
}
