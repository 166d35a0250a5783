/*
 * Batched sends over io_uring for the fan-out (ws_write.c): one output's
 * WebSocket frame, built once (server frames are unmasked, so the bytes are
 * the same for every viewer), sent to every viewer socket that has nothing
 * pending, with one io_uring_enter() per SRV_FANOUT_CHUNK sends (per
 * SRV_FANOUT_DEPTH with fan-out threads) instead of one send() each. Every send is MSG_DONTWAIT: a socket that cannot take
 * the whole frame completes at once with what it took (or -EAGAIN), never
 * waits in the ring, and the caller hands the rest to lws (which then
 * writes it before anything else on that connection).
 *
 * The sends' kernel work (TCP, and on loopback the viewer socket's whole
 * receive path) runs in the thread that calls io_uring_enter(). With
 * fan-out threads (OMOTE_FANOUT_THREADS=N, default 0: none) each full
 * batch is handed to one of them, which owns its own ring and submits it,
 * so the one lws service thread only queues: its CPU per output is the
 * topic's walk and the queueing, the sends run on the other core. A batch
 * of fewer than SRV_FANOUT_HANDOFF_MIN sends is submitted on the service
 * thread's own ring, as without threads. Finished
 * batches come back through a mutexed list and wake(wake_arg) (the server's
 * lws_cancel_service()); the service thread reports them with
 * srv_fanout_reap(). Until a send's completion is reported its viewer's
 * bytes are in flight: the caller writes nothing else to that socket and
 * keeps its fd open (srv_fanout_sync() before closing it). Without threads
 * a batch is submitted and reported within its publish, on the service
 * thread, as before.
 *
 * Without io_uring (the kernel refuses it, or OMOTE_IO_URING=0, as for the
 * store) srv_fanout_new() returns NULL and the fan-out writes through lws.
 * Service thread only, every function (the fan-out threads are internal).
 */
#ifndef SRV_FANOUT_H
#define SRV_FANOUT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define SRV_FANOUT_DEPTH 1024	/* sends per io_uring_enter(), at most */
/* Without fan-out threads a batch goes out once it holds this many sends
 * (OMOTE_FANOUT_CHUNK), not SRV_FANOUT_DEPTH: a COEFFS burst's flush
 * (room.c) then sends its first avatars' outputs while it solves the
 * rest, and the viewers' side reads them meanwhile, instead of every
 * output of the first 512 avatars waiting for the 512th's solve. One
 * io_uring_enter() per 128 sends costs < 0.02 us an output. */
#define SRV_FANOUT_CHUNK 128
#define SRV_FANOUT_THREADS_MAX 8
/* smaller batches: on the caller's ring (OMOTE_FANOUT_HANDOFF_MIN) */
#define SRV_FANOUT_HANDOFF_MIN 256

struct srv_fanout;

/* A send's completion: res is the bytes sent or -errno; user and keep as
 * given to srv_fanout_add(). On the service thread. */
typedef void (*srv_fanout_done_fn)(void *user, void *keep,
				   const uint8_t *buf, size_t len, int res);
/* Called by a fan-out thread when a batch has finished: must be
 * thread-safe and make the service thread call srv_fanout_reap(). */
typedef void (*srv_fanout_wake_fn)(void *wake_arg);

/* threads < 0: OMOTE_FANOUT_THREADS, else 0 (0: submit on this thread). */
struct srv_fanout *srv_fanout_new(srv_fanout_done_fn done, int threads,
				  srv_fanout_wake_fn wake, void *wake_arg);
/* Waits for what is in flight (reports nothing more), ends the threads. */
void srv_fanout_free(struct srv_fanout *f);

/* Between begin and end, srv_fanout_add() queues; otherwise it refuses.
 * Batches nest: the outermost end submits (or hands over). */
void srv_fanout_begin(struct srv_fanout *f);
/*
 * Queues len bytes at buf to fd; buf is kept alive by the caller until its
 * completion (keep, e.g. a reference the completion drops). A full batch is
 * submitted (without threads: its completions reported) or handed over
 * first. false: not in a batch (f NULL or not begun): write it yourself.
 */
bool srv_fanout_add(struct srv_fanout *f, int fd, const uint8_t *buf,
		    size_t len, void *user, void *keep);
/* Submits or hands over what is queued; without threads reports every
 * completion, in queue order. */
void srv_fanout_end(struct srv_fanout *f);

/* The finished batches' completions, in each batch's queue order, inside a
 * batch of their own (what a completion queues goes out with it). */
void srv_fanout_reap(struct srv_fanout *f);
/* Hands over what is queued, waits until nothing is in flight and reports
 * it all: after it no send holds any fd given before. */
void srv_fanout_sync(struct srv_fanout *f);

/*
 * fd is about to be closed (the session's LWS_CALLBACK_CLOSED, nothing of
 * it in flight: srv_fanout_sync() first): its socket leaves the service
 * thread's registered files, which would otherwise keep it open, and a new
 * socket with the same number gets registered afresh.
 */
void srv_fanout_forget(struct srv_fanout *f, int fd);

/* Counters for /metrics and the benchmarks. */
struct srv_fanout_stats {
	uint64_t sends, enters, partial, again, handed;
	uint64_t fixed;		/* fds in the registered table now */
	int threads;
};
void srv_fanout_stats(const struct srv_fanout *f, struct srv_fanout_stats *st);

#endif
