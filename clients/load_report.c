/*
 * omote load's figures: the server's RSS and CPU from /proc, this process's
 * CPU, the viewers' wire bytes, and the report on stdout and --json.
 */
#include "config.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <unistd.h>

#include <jansson.h>

#include "cli.h"
#include "load.h"

/* ---- the server's RSS and CPU, this process's CPU ---- */

long
load_proc_rss_kb(long pid)
{
	char path[64], line[256];
	long kb = -1;
	FILE *f;

	snprintf(path, sizeof(path), "/proc/%ld/status", pid);
	f = fopen(path, "r");
	if (!f)
		return -1;
	while (fgets(line, sizeof(line), f))
		if (sscanf(line, "VmRSS: %ld", &kb) == 1)
			break;
	fclose(f);
	return kb;
}

/* utime + stime of pid (every thread) in seconds, or -1. */
static double
proc_cpu_s(long pid)
{
	char path[64], buf[1024], *p;
	unsigned long long ut, st;
	size_t n;
	FILE *f;

	snprintf(path, sizeof(path), "/proc/%ld/stat", pid);
	f = fopen(path, "r");
	if (!f)
		return -1;
	n = fread(buf, 1, sizeof(buf) - 1, f);
	fclose(f);
	buf[n] = '\0';
	/* the command name may hold spaces and ')': fields follow the last */
	p = strrchr(buf, ')');
	if (!p || sscanf(p + 1, " %*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u "
			 "%llu %llu", &ut, &st) != 2)
		return -1;
	return (double)(ut + st) / (double)sysconf(_SC_CLK_TCK);
}

static double
self_cpu_s(void)
{
	struct rusage ru;

	getrusage(RUSAGE_SELF, &ru);
	return (double)ru.ru_utime.tv_sec + (double)ru.ru_stime.tv_sec +
	       (double)(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) / 1e6;
}

/* TCP bytes every viewer has received (compression included). */
static uint64_t
viewer_wire_in(const struct load *L)
{
	uint64_t sum = 0, in, out;

	for (size_t i = 0; i < L->n_peers; i++)
		if (!L->peers[i].publisher && L->peers[i].conn &&
		    wsc_tcp_bytes(L->peers[i].conn, &in, &out) == 0)
			sum += in;
	return sum;
}

void
load_mark_cpu(struct load *L, bool end)
{
	double srv = L->server_pid ? proc_cpu_s(L->server_pid) : -1;
	uint64_t wire = viewer_wire_in(L);

	if (end) {
		wsc_uring_stats(L->ws, &L->ur1);
		wsc_batch_stats(L->ws, &L->sb1);
		L->srv_cpu1 = srv;
		L->cpu1 = self_cpu_s();
		L->frames1 = L->frames;
		L->wire1 = wire;
	} else {
		L->srv_cpu0 = srv;
		L->cpu0 = self_cpu_s();
		L->frames0 = L->frames;
		L->wire0 = wire;
		L->t_pub = wsc_now_us();
		wsc_uring_stats(L->ws, &L->ur0);
		wsc_batch_stats(L->ws, &L->sb0);
	}
}

/*
 * Server RSS after warm-up (the first quarter of the samples dropped):
 * first, last, min, max and the largest deviation from the first, as a
 * fraction. NULL without samples.
 */
static json_t *
rss_report(const struct load *L)
{
	size_t w = L->n_rss / 4, n = L->n_rss - w;
	const long *r = L->rss + w;
	long lo, hi;
	double dev = 0;
	json_t *j, *all;

	if (n == 0)
		return NULL;
	lo = hi = r[0];
	for (size_t i = 0; i < n; i++) {
		double d = fabs((double)(r[i] - r[0])) / (double)r[0];

		lo = r[i] < lo ? r[i] : lo;
		hi = r[i] > hi ? r[i] : hi;
		dev = d > dev ? d : dev;
	}
	all = json_array();
	for (size_t i = 0; i < L->n_rss; i++)
		json_array_append_new(all, json_integer(L->rss[i]));
	j = json_pack("{s:I, s:I, s:I, s:I, s:f, s:o}",
		      "first", (json_int_t)r[0], "last", (json_int_t)r[n - 1],
		      "min", (json_int_t)lo, "max", (json_int_t)hi,
		      "max_deviation", dev, "samples", all);
	printf("server RSS after warm-up: %ld -> %ld kB (min %ld, max %ld, "
	       "largest deviation %.2f %%)\n", r[0], r[n - 1], lo, hi,
	       100 * dev);
	return j;
}

/* --recv uring: how the viewers' receives went while publishing. */
static void
ur_report(const struct load *L)
{
	uint64_t w = L->ur1.ticks - L->ur0.ticks +
		     L->ur1.wakeups - L->ur0.wakeups,
		 e = L->ur1.enters - L->ur0.enters,
		 q = L->ur1.cqes - L->ur0.cqes;

	if (!L->uring) {
		printf("receives: plain (epoll and a recv() per arrival)\n");
		return;
	}
	printf("receives: io_uring, %llu viewers; while publishing %llu "
	       "completions in %llu runs (%.1f each), %llu io_uring_enter"
	       "(), %llu re-armed\n", (unsigned long long)L->fast_rx,
	       (unsigned long long)q, (unsigned long long)w,
	       w ? (double)q / (double)w : 0.0, (unsigned long long)e,
	       (unsigned long long)(L->ur1.rearms - L->ur0.rearms));
}

/* --send batch: the publishers' sends while publishing. */
static json_t *
sb_report(const struct load *L)
{
	uint64_t n = L->sb1.sends - L->sb0.sends,
		 e = L->sb1.enters - L->sb0.enters;

	if (!L->batch || !n) {
		printf("sends: plain (a send() per emotion)\n");
		return json_string("plain");
	}
	printf("sends: io_uring batches, %llu sends in %llu io_uring_enter() "
	       "(%.1f each), %llu short, %llu failed\n",
	       (unsigned long long)n, (unsigned long long)e,
	       e ? (double)n / (double)e : 0.0,
	       (unsigned long long)(L->sb1.short_sends - L->sb0.short_sends),
	       (unsigned long long)(L->sb1.failed - L->sb0.failed));
	return json_pack("{s:I, s:I, s:I, s:I}", "sends", (json_int_t)n,
			 "enters", (json_int_t)e, "short",
			 (json_int_t)(L->sb1.short_sends - L->sb0.short_sends),
			 "failed", (json_int_t)(L->sb1.failed - L->sb0.failed));
}

/* Bytes and CPU per output: the figures that compare modes and deflate. */
static json_t *
cost_report(struct load *L)
{
	uint64_t frames;
	double per_out = L->out_count ?
		(double)L->out_bytes / (double)L->out_count : 0;
	double per_setup = L->setup_count ?
		(double)L->setup_bytes / (double)L->setup_count : 0;
	double srv = -1, cli, wire;
	json_t *j;

	if (L->t_pub && !L->cpu1)
		load_mark_cpu(L, true);	/* interrupted while publishing */
	frames = L->frames1 - L->frames0;
	cli = L->cpu1 - L->cpu0;
	if (L->server_pid && L->srv_cpu0 >= 0 && L->srv_cpu1 >= 0)
		srv = L->srv_cpu1 - L->srv_cpu0;
	wire = frames && L->wire1 > L->wire0 ?
	       (double)(L->wire1 - L->wire0) / (double)frames : 0;
	printf("bytes per output: %.0f (%llu outputs while publishing), %.0f "
	       "on the wire; set-up per viewer: %.0f (%llu viewers)%s\n",
	       per_out, (unsigned long long)L->out_count, wire, per_setup,
	       (unsigned long long)L->setup_count,
	       L->deflate ? ", permessage-deflate offered" : "");
	printf("CPU while publishing: omote load %.2f s (%.3f ms per output)",
	       cli, frames ? 1e3 * cli / (double)frames : 0);
	if (srv >= 0)
		printf(", server %.2f s (%.3f ms per output)", srv,
		       frames ? 1e3 * srv / (double)frames : 0);
	printf("\n");
	ur_report(L);
	j = json_pack("{s:f, s:f, s:I, s:f, s:I, s:b, s:f, s:f}",
		      "bytes_per_output", per_out,
		      "wire_bytes_per_output", wire,
		      "outputs_measured", (json_int_t)L->out_count,
		      "setup_bytes_per_viewer", per_setup,
		      "viewers_set_up", (json_int_t)L->setup_count,
		      "deflate_offered", L->deflate,
		      "client_cpu_s", cli,
		      "client_cpu_ms_per_output",
		      frames ? 1e3 * cli / (double)frames : 0.0);
	json_object_set_new(j, "recv", json_string(L->uring ? "uring" :
						       "plain"));
	json_object_set_new(j, "send", sb_report(L));
	if (L->uring)
		json_object_set_new(j, "uring", json_pack(
			"{s:I, s:I, s:I, s:I, s:I, s:I, s:I}",
			"viewers", (json_int_t)L->fast_rx,
			"ticks", (json_int_t)(L->ur1.ticks - L->ur0.ticks),
			"wakeups", (json_int_t)(L->ur1.wakeups - L->ur0.wakeups),
			"enters", (json_int_t)(L->ur1.enters - L->ur0.enters),
			"cqes", (json_int_t)(L->ur1.cqes - L->ur0.cqes),
			"bytes", (json_int_t)(L->ur1.bytes - L->ur0.bytes),
			"rearms", (json_int_t)(L->ur1.rearms - L->ur0.rearms)));
	if (srv >= 0) {
		json_object_set_new(j, "server_cpu_s", json_real(srv));
		json_object_set_new(j, "server_cpu_ms_per_output",
				    json_real(frames ? 1e3 * srv /
					      (double)frames : 0.0));
	}
	return j;
}

/*
 * When each publisher sent its first emotion, in ms after the first of
 * them (index order; -1: never sent), printed as their span.
 */
static json_t *
start_report(const struct load *L)
{
	json_t *a = json_array();
	uint64_t t0 = UINT64_MAX, t1 = 0;

	for (size_t i = 0; i < L->n_peers; i++)
		if (L->peers[i].publisher && L->peers[i].first_sent) {
			t0 = L->peers[i].first_sent < t0 ? L->peers[i].first_sent : t0;
			t1 = L->peers[i].first_sent > t1 ? L->peers[i].first_sent : t1;
		}
	for (size_t i = 0; i < L->n_peers && a; i++)
		if (L->peers[i].publisher)
			json_array_append_new(a, json_real(
				L->peers[i].first_sent ?
				(double)(L->peers[i].first_sent - t0) / 1e3 : -1.0));
	if (t0 != UINT64_MAX)
		printf("publishers started %s, over %.3f ms\n",
		       L->spread ? "spread over a period" : "together",
		       (double)(t1 - t0) / 1e3);
	return a;
}

int
load_report(struct load *L, double secs)
{
	double p50 = latency_quantile(&L->lat, 0.5) / 1e3,
	       p90 = latency_quantile(&L->lat, 0.9) / 1e3,
	       p99 = latency_quantile(&L->lat, 0.99) / 1e3,
	       max = (double)L->lat.max_us / 1e3;
	bool p99_ok = L->max_p99_ms <= 0 || p99 <= L->max_p99_ms;
	bool got = L->lat.count > 0;
	json_t *j, *errs, *cost, *rss, *starts;
	uint64_t nerr = 0;

	if (L->tty)
		fputc('\n', stderr);
	printf("connections: %llu made, %llu failed\n",
	       (unsigned long long)L->conns_made,
	       (unsigned long long)L->conns_failed);
	printf("emotions sent: %llu (%llu dropped: client queue full)\n",
	       (unsigned long long)L->emotions_sent,
	       (unsigned long long)L->emotions_dropped);
	printf("frames received: %llu (%llu measured, %llu stale or key), "
	       "skipped: %llu\n", (unsigned long long)L->frames,
	       (unsigned long long)L->lat.count,
	       (unsigned long long)L->stale, (unsigned long long)L->skipped);
	printf("latency ms: p50 %.3f  p90 %.3f  p99 %.3f  max %.3f  "
	       "mean %.3f\n", p50, p90, p99, max, latency_mean(&L->lat) / 1e3);
	starts = start_report(L);
	printf("bytes/s: sent %.0f  received %.0f  over %.2f s (ramp, "
	       "publishing and drain)\n",
	       (double)L->bytes_out_total / secs, (double)L->bytes_in_total / secs,
	       secs);
	errs = json_object();
	printf("errors:");
	for (int k = 0; k <= OM_ERROR_CODE_COUNT; k++)
		if (L->errors[k]) {
			const char *name = k == OM_ERROR_CODE_COUNT ?
					   "UNDECODABLE" : om_error_code_name(k);

			printf(" %s %llu", name,
			       (unsigned long long)L->errors[k]);
			json_object_set_new(errs, name,
					    json_integer((json_int_t)L->errors[k]));
			nerr += L->errors[k];
		}
	printf("%s (%llu outputs unpacked whole as a check)\n",
	       nerr ? "" : " none", (unsigned long long)L->decoded);
	cost = cost_report(L);
	rss = rss_report(L);
	if (!p99_ok)
		printf("FAIL: p99 %.3f ms is above --max-p99-ms %g\n", p99,
		       L->max_p99_ms);
	if (!got)
		printf("FAIL: no output arrived\n");
	if (L->json_path) {
		j = json_pack("{s:s, s:s, s:i, s:i, s:f, s:f, s:f,"
			      " s:{s:I, s:I}, s:I, s:I, s:I, s:I, s:I,"
			      " s:{s:I, s:f, s:f, s:f, s:f, s:f},"
			      " s:{s:f, s:f}, s:o, s:f, s:b}",
			      "url", L->url, "mode", om_mode_name(L->mode),
			      "avatars", (int)L->n_avatars,
			      "viewers_per_avatar", (int)L->viewers_per,
			      "rate_hz", L->rate, "duration_s", L->duration,
			      "elapsed_s", secs,
			      "connections", "made", (json_int_t)L->conns_made,
			      "failed", (json_int_t)L->conns_failed,
			      "emotions_sent", (json_int_t)L->emotions_sent,
			      "emotions_dropped",
			      (json_int_t)L->emotions_dropped,
			      "frames_received", (json_int_t)L->frames,
			      "frames_stale", (json_int_t)L->stale,
			      "frames_skipped", (json_int_t)L->skipped,
			      "latency_ms", "count", (json_int_t)L->lat.count,
			      "p50", p50, "p90", p90, "p99", p99, "max", max,
			      "mean", latency_mean(&L->lat) / 1e3,
			      "bytes_per_s", "sent",
			      (double)L->bytes_out_total / secs, "received",
			      (double)L->bytes_in_total / secs,
			      "errors", errs, "max_p99_ms", L->max_p99_ms,
			      "passed", p99_ok && got);
		if (j) {
			json_object_update(j, cost);
			json_object_set_new(j, "spread", json_boolean(L->spread));
			json_object_set_new(j, "outputs_decoded",
					    json_integer((json_int_t)L->decoded));
			json_object_set(j, "publisher_start_ms", starts);
			if (rss)
				json_object_set(j, "server_rss_kb", rss);
		}
		if (!j || json_dump_file(j, L->json_path, JSON_INDENT(2)) < 0) {
			cli_error("%s: cannot write the report", L->json_path);
			json_decref(j);
			json_decref(starts);
			json_decref(cost);
			json_decref(rss);
			return 1;
		}
		json_decref(j);
	} else {
		json_decref(errs);
	}
	json_decref(starts);
	json_decref(cost);
	json_decref(rss);
	return p99_ok && got ? 0 : 1;
}
