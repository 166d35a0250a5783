/*
 * opts.uring's receives (wsclient_uring.c): open opts.raw connections read
 * through one io_uring per context instead of epoll and a recv() each.
 */
#ifndef OM_WSCLIENT_URING_H
#define OM_WSCLIENT_URING_H

#include <stdbool.h>
#include <stdint.h>

#include "wsclient_types.h"

/*
 * From now on receive this open opts.raw connection through the context's
 * io_uring (opts.uring): one multishot recv instead of an epoll report and
 * a recv() per arrival; lws still writes and closes it. Call it once the
 * big messages are in (a MeshInit: megabytes in 4 KiB buffers would cost
 * more than lws's 256 KiB reads). 0, or -ENOTSUP (no ring, not raw, not
 * open), -ENOMEM, -EBUSY (no submission entry): it stays on lws's reads.
 */
int wsc_fast_rx(struct wsc_conn *c);

/* opts.uring's counters since wsc_create_opts. */
struct wsc_uring_stats {
	uint64_t wakeups;	/* the eventfd woke the loop, work queued */
	uint64_t ticks;		/* the 1 ms timer ran the receives due */
	uint64_t enters;	/* io_uring_enter() calls */
	uint64_t cqes, bytes;	/* completions, bytes they received */
	uint64_t rearms;	/* multishots armed again (buffers ran out) */
};
/* False (and *st untouched) when the context has no ring. */
bool wsc_uring_stats(const struct wsc *ws, struct wsc_uring_stats *st);

#endif
