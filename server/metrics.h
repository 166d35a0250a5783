/*
 * Counters of the whole server, served as Prometheus text on /metrics.
 * Touched only on the service thread (workers report timings through their
 * job results), so no locks.
 */
#ifndef SRV_METRICS_H
#define SRV_METRICS_H

#include <stddef.h>
#include <stdint.h>

#define SRV_ERROR_CODES 32	/* > number of omote.v1.ErrorCode values */
#define SRV_SYNTH_BUCKETS 12

struct srv_metrics {
	uint64_t connections;		/* WebSocket sessions open now */
	uint64_t connections_total;
	uint64_t http_requests;
	uint64_t avatars;		/* enrolled and ready */
	uint64_t avatars_loading;
	uint64_t full_warps;		/* avatars with a FRAME warp built */
	uint64_t avatar_bytes;		/* heap of every ready avatar, set
					   when /metrics is formatted */
	uint64_t publishers;
	uint64_t viewers;
	uint64_t emotions;		/* Emotion messages accepted */
	uint64_t frames_computed;	/* synthesis jobs finished */
	uint64_t frames_sent;		/* outputs written to viewers */
	uint64_t frames_skipped;	/* outputs a viewer never got (latest-wins) */
	uint64_t bytes_sent;
	uint64_t bytes_received;
	uint64_t slow_consumers;	/* viewers closed with SLOW_CONSUMER */
	uint64_t enrolments;
	uint64_t deletions;
	uint64_t errors[SRV_ERROR_CODES];	/* Error messages sent, by code */
	uint64_t synth_bucket[SRV_SYNTH_BUCKETS];	/* counts <= bound */
	uint64_t synth_count;
	double synth_sum_s;
	uint64_t frames_packed;		/* outputs coded as FRAME_PACKED */
	uint64_t packed_keys;		/* of them with a key frame */
	double packed_sum_s;		/* worker time coding them */
	/* front.c's, set when /metrics is formatted */
	uint64_t front_pending;		/* connections without a head yet */
	uint64_t front_timed_out;	/* closed at --handshake-timeout */
	uint64_t front_evicted;		/* closed for a newcomer */
	uint64_t tls_relays;		/* TLS connections relayed to lws */
	/* fanout.c's, likewise: batched sends, io_uring_enter()s, sends that
	 * left bytes to lws (the socket took part, or nothing); its threads
	 * and the batches handed to them */
	uint64_t fanout_sends, fanout_enters, fanout_short, fanout_threads;
	uint64_t fanout_handed, fanout_fixed;
};

/* Records one synthesis duration (seconds). */
void srv_metrics_synth(struct srv_metrics *m, double seconds);

/* Quantile q (0..1) of synthesis time in ms, estimated from the histogram. */
double srv_metrics_synth_quantile_ms(const struct srv_metrics *m, double q);

/*
 * Formats every metric as Prometheus text exposition format 0.0.4.
 * *text is malloc'd, owned by the caller. Returns 0 or -ENOMEM.
 */
int srv_metrics_format(const struct srv_metrics *m, char **text, size_t *len);

#endif
