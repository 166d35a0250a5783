/*
 * Batched sends over io_uring for the fan-out (ws_write.c): one output's
 * WebSocket frame, built once (server frames are unmasked, so the bytes are
 * the same for every viewer), sent to every viewer socket that has nothing
 * pending, with one io_uring_enter() per SRV_FANOUT_DEPTH sends instead of
 * one send() each. Every send is MSG_DONTWAIT: a socket that cannot take
 * the whole frame completes at once with what it took (or -EAGAIN), never
 * waits in the ring, and the caller hands the rest to lws (which then
 * writes it before anything else on that connection). Service thread only:
 * a batch is begun and ended within one publish, so nothing else writes to
 * those sockets between a send's queueing and its completion.
 *
 * Without io_uring (the kernel refuses it, or OMOTE_IO_URING=0, as for the
 * store) srv_fanout_new() returns NULL and the fan-out writes through lws.
 */
#ifndef SRV_FANOUT_H
#define SRV_FANOUT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define SRV_FANOUT_DEPTH 1024	/* sends per io_uring_enter(), at most */

struct srv_fanout;

/* A send's completion: res is the bytes sent or -errno; user and keep as
 * given to srv_fanout_add(). */
typedef void (*srv_fanout_done_fn)(void *user, void *keep,
				   const uint8_t *buf, size_t len, int res);

struct srv_fanout *srv_fanout_new(srv_fanout_done_fn done);
void srv_fanout_free(struct srv_fanout *f);

/* Between begin and end, srv_fanout_add() queues; otherwise it refuses.
 * Batches nest: the outermost end submits. */
void srv_fanout_begin(struct srv_fanout *f);
/*
 * Queues len bytes at buf to fd; buf is kept alive by the caller until its
 * completion (keep, e.g. a reference the completion drops). A full ring is
 * submitted first (its completions reported). false: not in a batch (f NULL
 * or not begun): write it yourself.
 */
bool srv_fanout_add(struct srv_fanout *f, int fd, const uint8_t *buf,
		    size_t len, void *user, void *keep);
/* Submits what is queued and reports every completion, in queue order. */
void srv_fanout_end(struct srv_fanout *f);

/* Counters for /metrics and the benchmarks. */
struct srv_fanout_stats {
	uint64_t sends, enters, partial, again;
};
void srv_fanout_stats(const struct srv_fanout *f, struct srv_fanout_stats *st);

#endif
