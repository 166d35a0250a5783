/*
 * Prometheus text for the server's counters. Names follow the Prometheus
 * conventions: omote_ prefix, _total for counters, a histogram in seconds.
 */
#include "config.h"

#include <errno.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>

#include "envelope.h"
#include "metrics.h"

static const double synth_bounds[SRV_SYNTH_BUCKETS] = {
	0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 5,
};

void
srv_metrics_synth(struct srv_metrics *m, double seconds)
{
	for (int i = 0; i < SRV_SYNTH_BUCKETS; i++)
		if (seconds <= synth_bounds[i])
			m->synth_bucket[i]++;	/* cumulative, as exposed */
	m->synth_count++;
	m->synth_sum_s += seconds;
}

double
srv_metrics_synth_quantile_ms(const struct srv_metrics *m, double q)
{
	double want = q * (double)m->synth_count;

	if (!m->synth_count)
		return 0;
	for (int i = 0; i < SRV_SYNTH_BUCKETS; i++)
		if ((double)m->synth_bucket[i] >= want)
			return synth_bounds[i] * 1e3;
	return synth_bounds[SRV_SYNTH_BUCKETS - 1] * 1e3;
}


/* front.c's counters: its door, before a request becomes a session */
static const struct {
	const char *name, *type, *help;
	size_t at;
} door[] = {
	{ "omote_front_pending", "gauge", "connections whose request head "
	  "has not arrived", offsetof(struct srv_metrics, front_pending) },
	{ "omote_front_timed_out_total", "counter", "connections closed "
	  "without a head at --handshake-timeout",
	  offsetof(struct srv_metrics, front_timed_out) },
	{ "omote_front_evicted_total", "counter", "connections without a "
	  "head closed for a newcomer",
	  offsetof(struct srv_metrics, front_evicted) },
	{ "omote_tls_relays", "gauge", "TLS connections relayed to the "
	  "WebSocket and HTTP layer",
	  offsetof(struct srv_metrics, tls_relays) },
	{ "omote_fanout_sends_total", "counter", "outputs sent in the "
	  "fan-out's io_uring batches",
	  offsetof(struct srv_metrics, fanout_sends) },
	{ "omote_fanout_enters_total", "counter", "io_uring_enter calls of "
	  "those batches", offsetof(struct srv_metrics, fanout_enters) },
	{ "omote_fanout_short_total", "counter", "batched sends the socket "
	  "did not take whole (the rest handed to lws)",
	  offsetof(struct srv_metrics, fanout_short) },
	{ "omote_fanout_handed_total", "counter", "batches handed to a "
	  "fan-out thread", offsetof(struct srv_metrics, fanout_handed) },
	{ "omote_fanout_threads", "gauge", "fan-out threads submitting "
	  "those batches (0: the service thread)",
	  offsetof(struct srv_metrics, fanout_threads) },
	{ "omote_fanout_fixed_files", "gauge", "viewer sockets in the "
	  "service thread's registered files (its batches' sends)",
	  offsetof(struct srv_metrics, fanout_fixed) },
};

static void
metric(FILE *f, const char *name, const char *type, const char *help,
       uint64_t v)
{
	fprintf(f, "# HELP %s %s\n# TYPE %s %s\n%s %llu\n", name, help, name,
		type, name, (unsigned long long)v);
}

int
srv_metrics_format(const struct srv_metrics *m, char **text, size_t *len)
{
	char *buf = NULL;
	size_t n = 0;
	FILE *f = open_memstream(&buf, &n);
	int codes = om_error_code_count();

	if (!f)
		return -ENOMEM;
	metric(f, "omote_connections", "gauge",
	       "WebSocket sessions open", m->connections);
	for (size_t i = 0; i < sizeof(door) / sizeof(door[0]); i++)
		metric(f, door[i].name, door[i].type, door[i].help,
		       *(const uint64_t *)((const char *)m + door[i].at));
	metric(f, "omote_connections_total", "counter",
	       "WebSocket sessions accepted", m->connections_total);
	metric(f, "omote_http_requests_total", "counter",
	       "HTTP requests answered by the server itself", m->http_requests);
	metric(f, "omote_avatars", "gauge", "avatars ready", m->avatars);
	metric(f, "omote_avatars_loading", "gauge",
	       "avatars being precomputed", m->avatars_loading);
	metric(f, "omote_full_warps", "gauge",
	       "avatars holding the full-grid warp FRAME needs", m->full_warps);
	metric(f, "omote_avatar_bytes", "gauge",
	       "heap bytes of the ready avatars (engines and set-up messages)",
	       m->avatar_bytes);
	metric(f, "omote_publishers", "gauge", "publishers connected",
	       m->publishers);
	metric(f, "omote_viewers", "gauge", "viewers connected", m->viewers);
	metric(f, "omote_emotions_total", "counter",
	       "Emotion messages accepted", m->emotions);
	metric(f, "omote_frames_computed_total", "counter",
	       "frames synthesised (once per avatar, all modes)",
	       m->frames_computed);
	metric(f, "omote_frames_packed_total", "counter",
	       "outputs coded as FRAME_PACKED (on a worker)",
	       m->frames_packed);
	metric(f, "omote_frame_packed_keys_total", "counter",
	       "FRAME_PACKED key frames coded (only when a viewer needs one)",
	       m->packed_keys);
	fprintf(f, "# HELP omote_frame_packed_seconds_total worker time coding "
		"FRAME_PACKED (not in omote_synth_seconds)\n"
		"# TYPE omote_frame_packed_seconds_total counter\n"
		"omote_frame_packed_seconds_total %.6f\n", m->packed_sum_s);
	metric(f, "omote_frames_sent_total", "counter",
	       "outputs written to viewers", m->frames_sent);
	metric(f, "omote_frames_skipped_total", "counter",
	       "outputs a slow viewer skipped (latest-wins)", m->frames_skipped);
	metric(f, "omote_bytes_sent_total", "counter",
	       "WebSocket payload bytes sent", m->bytes_sent);
	metric(f, "omote_bytes_received_total", "counter",
	       "WebSocket payload bytes received", m->bytes_received);
	metric(f, "omote_slow_consumers_total", "counter",
	       "viewers closed for staying unwritable", m->slow_consumers);
	metric(f, "omote_enrolments_total", "counter", "enrolments stored",
	       m->enrolments);
	metric(f, "omote_deletions_total", "counter", "avatars deleted",
	       m->deletions);
	fprintf(f, "# HELP omote_errors_total Error messages sent, by code\n"
		"# TYPE omote_errors_total counter\n");
	for (int c = 1; c < codes && c < SRV_ERROR_CODES; c++)
		fprintf(f, "omote_errors_total{code=\"%s\"} %llu\n",
			om_error_code_name(c),
			(unsigned long long)m->errors[c]);
	fprintf(f, "# HELP omote_synth_seconds time to synthesise one frame\n"
		"# TYPE omote_synth_seconds histogram\n");
	for (int i = 0; i < SRV_SYNTH_BUCKETS; i++)
		fprintf(f, "omote_synth_seconds_bucket{le=\"%g\"} %llu\n",
			synth_bounds[i],
			(unsigned long long)m->synth_bucket[i]);
	fprintf(f, "omote_synth_seconds_bucket{le=\"+Inf\"} %llu\n"
		"omote_synth_seconds_sum %.6f\n"
		"omote_synth_seconds_count %llu\n",
		(unsigned long long)m->synth_count, m->synth_sum_s,
		(unsigned long long)m->synth_count);
	if (fclose(f) != 0) {
		free(buf);
		return -ENOMEM;
	}
	*text = buf;
	*len = n;
	return 0;
}
