/*
 * The publishers' sends in one batch (wsclient_batch.c): io_uring sends
 * submitted together instead of a write each.
 */
#ifndef OM_WSCLIENT_BATCH_H
#define OM_WSCLIENT_BATCH_H

#include <stdbool.h>
#include <stdint.h>

#include "wsclient_types.h"

/*
 * Sends in one batch (wsclient_batch.c): between begin and end, a message
 * wsc_send would write at once on an opts.raw connection (nothing queued
 * or buffered ahead of it, one message per connection) is queued as an
 * io_uring send, and the end submits them all with one io_uring_enter()
 * (per 1,024). Nothing of the loop may run between the two. Without
 * io_uring (an old kernel) both are no-ops and wsc_send writes at once.
 */
void wsc_batch_begin(struct wsc *ws);
void wsc_batch_end(struct wsc *ws);
struct wsc_batch_stats {
	uint64_t sends;		/* sends submitted in batches */
	uint64_t enters;	/* io_uring_enter() calls they took */
	uint64_t short_sends;	/* handed in part to lws_write() */
	uint64_t failed;	/* failed: the connection closed */
};
/* False (and *st zeroed) when no batch has had a ring. */
bool wsc_batch_stats(const struct wsc *ws, struct wsc_batch_stats *st);

#endif
