/*
 * omote load: a bounded load test of a server on loopback. N publishers
 * stream a changing blend at a fixed rate, N*M viewers receive outputs; the
 * latency of every output is measured from its Emotion's send time
 * (client_time_us, echoed by the server, same process clock) to arrival.
 * One event loop drives every connection. Also bytes per output and per
 * set-up, the server's RSS and CPU (--server-pid), and this process's CPU.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "commands.h"
#include "core/file.h"
#include "load.h"
#include "opts.h"

static volatile sig_atomic_t interrupted;

/* --recv auto: io_uring receives from this many viewers. At 10,000 they
 * cost 0.62 x the plain path's CPU; at 500 the same CPU and a longer tail
 * (p90 29 ms against 10); at 1,000 COEFFS viewers (500 avatars x 2)
 * 0.78-0.93 x and no longer tail (deploy/docs/BENCHMARKS.md). The small
 * outputs (COEFFS, BASIS) from URING_FROM_SMALL, a MeshDelta's 27 KB or a
 * frame's in 4 KiB buffers from URING_FROM (not measured below). */
#define URING_FROM 2000
#define URING_FROM_SMALL 1000
#define CHECK_EVERY 1024	/* outputs: one of them unpacked whole */

static void
usage(FILE *out)
{
	fprintf(out,
"usage: omote load --url URL --avatars N --viewers M\n"
"                  --mode frame|mesh|basis|coeffs --rate HZ --duration SEC\n"
"                  [--ramp SEC] [--json REPORT.json]\n"
"                  [--max-p99-ms X] [--deflate] [--server-pid PID]\n"
"                  [--raw-frames] [--spread] [--recv auto|uring|plain]\n"
"                  [--send batch|plain]\n"
"                  (--tokens FILE | --enroll SCAN.exr --landmarks L.tsv\n"
"                   [--prefix P] [--keep [--save-tokens FILE]]\n"
"                   [--admin-token-file F])\n"
"\n"
"Load-tests a server: N publishers stream a changing emotion blend at HZ,\n"
"each avatar has M viewers. Reports connections made/failed, emotions sent,\n"
"frames received and skipped, latency (emotion sent -> output received)\n"
"p50/p90/p99/max, bytes/s each way and errors by code.\n"
"  --tokens FILE     avatars to use: lines 'ID PUBLISH_TOKEN' (the first N)\n"
"  --enroll SCAN     enrol N avatars PREFIX0..PREFIX<N-1> (default prefix\n"
"                    'load-') with the admin token ($OMOTE_ADMIN_TOKEN or\n"
"                    --admin-token-file) and delete them after (unless --keep)\n"
"  --save-tokens F   with --keep: write the enrolled avatars to F, in\n"
"                    the format of --tokens, for later runs\n"
"  --ramp SEC        open the connections over SEC seconds (default 1)\n"
"  --max-p99-ms X    exit status 1 when the p99 latency is above X ms\n"
"  --deflate         offer permessage-deflate on every connection\n"
"  --raw-frames      FRAME viewers ask for FRAME_RAW (default FRAME_PACKED)\n"
"  --spread          start publisher k of N k/N of a period after the first\n"
"                    (default: all at once, the worst case for the server)\n"
"  --server-pid PID  sample the server's RSS and CPU from /proc/PID\n"
"  --recv uring      viewers receive over io_uring once set up: one multishot\n"
"                    recv each, the receives of all sockets in one system\n"
"                    call a 1 ms tick (plain where the kernel lacks it, and\n"
"                    with --deflate); plain: epoll and a recv() per arrival;\n"
"                    auto (default): uring from %d viewers (%d with\n"
"                    coeffs or basis), where it was measured cheaper,\n"
"                    plain below (its latency tail)\n"
"  --send batch      (default) the publishers' emotions of a wake-up go out\n"
"                    in one io_uring submission (one system call for all);\n"
"                    plain: one send() each\n"
"Bounds: N <= %d, N*(M+1) <= %d connections, rate <= 1000 Hz, duration\n"
"<= 3600 s, loopback targets only. Exit status 1 also when no output\n"
"arrived at all. Progress on stderr; the report on stdout (and --json).\n",
		URING_FROM, URING_FROM_SMALL, MAX_AVATARS, MAX_CONNS);
}

static uint64_t
elapsed_us(const struct load *L)
{
	return wsc_now_us() - L->t0;
}

/* ---- publishers and viewers ---- */

/* A publisher's interval between emotions, microseconds. */
static uint64_t
period_us(const struct load *L)
{
	return (uint64_t)(1e6 / L->rate);
}

/* Publisher p's emotion, and its next deadline in p->send_at. */
static void
send_one(struct peer *p, uint64_t now)
{
	struct load *L = p->L;
	float w[OM_PROTO_WEIGHTS] = { 0 };
	uint64_t sent, period = period_us(L);
	double s;
	int ret;

	s = (double)elapsed_us(L) / 1e6;
	/* a blend that keeps changing, different per avatar: happiness and
	 * surprise swing against each other, a little sadness drifts */
	sent = wsc_now_us();
	if (!p->first_sent)
		p->first_sent = sent;
	w[3] = (float)(0.6 + 0.6 * sin(2.1 * s + p->phase));
	w[5] = (float)(0.6 + 0.6 * cos(1.3 * s + p->phase));
	w[4] = (float)(0.2 + 0.2 * sin(0.7 * s));
	ret = net_send_emotion(p->conn, ++p->last_seq, sent, w, 0);
	if (ret == 0)
		L->emotions_sent++;
	else
		L->emotions_dropped++;
	/* Against absolute deadlines: a loop busy with thousands of viewers
	 * wakes late, and re-arming from "now" would lower the rate by that
	 * lateness every time. More than a period behind: start afresh. */
	p->send_at = p->send_at && p->send_at + 2 * period > now ?
		     p->send_at + period : now + period;
}

/* Within this of its deadline a publisher sends in the current wake-up. */
#define PUB_SLACK_US 200

/*
 * Every publisher's emotions from one timer: those due (within
 * PUB_SLACK_US) are sent, and the timer wakes at the next deadline. One
 * timer per publisher cost a sorted insert into lws's timer list per
 * emotion, a walk of all the others (5 % of omote load's CPU with 300
 * publishers, perf). The walk is over the publishers alone (L->pubs, not
 * every peer: with --spread it runs every PUB_SLACK_US or so), and asks
 * early for the connection of the one due a few ahead: each is touched once
 * a period, a cache miss each.
 */
static void
pub_fire(struct wsc_timer *t)
{
	struct load *L = (struct load *)((char *)t -
		offsetof(struct load, pub_timer));
	uint64_t now = wsc_now_us(), next = now + period_us(L);

	if (!L->publishing)
		return;
	if (L->batch)	/* the due ones' sends in one system call */
		wsc_batch_begin(L->ws);
	for (size_t i = 0; i < L->n_pubs; i++) {
		struct peer *p = L->pubs[i];
		struct peer *q = i + 4 < L->n_pubs ? L->pubs[i + 4] : NULL;

		if (q && q->conn && q->send_at &&
		    q->send_at <= now + PUB_SLACK_US)
			wsc_prefetch(q->conn);
		if (!p->welcomed || !p->send_at)
			continue;
		if (p->send_at <= now + PUB_SLACK_US)
			send_one(p, now);
		if (p->send_at < next)
			next = p->send_at;
	}
	if (L->batch)
		wsc_batch_end(L->ws);
	wsc_timer_start(L->ws, &L->pub_timer, next > now ? next - now : 0,
			pub_fire);
}

static void
on_open(struct wsc_conn *c, void *user)
{
	struct peer *p = user;
	struct load *L = p->L;

	L->conns_made++;
	p->down = false;
	net_send_hello_codec(c, p->publisher ? OMOTE__V1__ROLE__PUBLISHER :
			     OMOTE__V1__ROLE__VIEWER,
			     L->avatars[p->avatar].token,
			     p->publisher ? OMOTE__V1__MODE__MODE_UNSPECIFIED :
			     L->mode, 0,
			     L->mode == OMOTE__V1__MODE__FRAME &&
			     !L->raw_frames ?
			     OMOTE__V1__FRAME_CODEC__FRAME_PACKED :
			     OMOTE__V1__FRAME_CODEC__FRAME_RAW);
}

/* The viewer has its set-up (MeshInit, or a FRAME viewer's first frame). */
static void
primed(struct peer *p)
{
	if (p->primed)
		return;
	p->primed = true;
	/* its megabyte set-up is in: the small outputs from here on over
	 * io_uring (--recv uring) */
	if (p->L->uring && !p->publisher && wsc_fast_rx(p->conn) == 0)
		p->L->fast_rx++;
	p->setup_bytes = wsc_counters(p->conn)->bytes_in;
	p->L->setup_bytes += p->setup_bytes;
	p->L->setup_count++;
}

static void
output(struct peer *p, uint64_t seq, uint64_t client_time_us, size_t len)
{
	struct load *L = p->L;
	uint64_t now = wsc_now_us();

	L->frames++;
	if (L->publishing || L->draining) {
		L->out_bytes += len;
		L->out_count++;
	}
	/* a key frame of a state from before this test (its time is not
	 * ours), or a repeat of a seq this viewer has seen */
	if (seq <= p->last_seq || client_time_us < L->t0 ||
	    client_time_us > now) {
		L->stale++;
		return;
	}
	if (p->last_seq && seq > p->last_seq + 1)
		L->skipped += seq - p->last_seq - 1;
	p->last_seq = seq;
	latency_add(&L->lat, now - client_time_us);
}

static void
on_message(struct wsc_conn *c, const uint8_t *buf, size_t len, void *user)
{
	struct peer *p = user;
	struct load *L = p->L;
	Omote__V1__Envelope *m;
	const Omote__V1__Error *e;
	char why[256];
	uint64_t seq, t_us;
	int msg;

	if (len && buf[0] == ENVELOPE_MESH_INIT) {
		primed(p);	/* only its head was kept (assemble) */
		return;
	}
	/* MESH, BASIS and COEFFS outputs, thousands a second: not unpacked
	 * (load_wire.c); a FRAME is unpacked below */
	if (load_peek_output(buf, len, &msg, &seq, &t_us)) {
		/* one in CHECK_EVERY unpacked whole too: the outputs are
		 * well-formed, not only their first fields */
		if (!(L->frames % CHECK_EVERY)) {
			L->decoded++;
			if (!load_check_output(buf, len, msg, seq, t_us))
				L->errors[OM_ERROR_CODE_COUNT]++;
		}
		output(p, seq, t_us, len);
		return;
	}
	if (net_unpack(buf, len, &m, why, sizeof(why)) < 0) {
		L->errors[OM_ERROR_CODE_COUNT]++;
		return;
	}
	switch (m->msg_case) {
	case OMOTE__V1__ENVELOPE__MSG_WELCOME:
		p->welcomed = true;
		if (p->publisher) {
			if (m->welcome->last_seq > p->last_seq)
				p->last_seq = m->welcome->last_seq;
			if (L->publishing)	/* again: at once */
				send_one(p, wsc_now_us());
		} else {
			p->last_seq = 0;
		}
		break;
	case OMOTE__V1__ENVELOPE__MSG_FRAME:
		primed(p);
		output(p, m->frame->seq, m->frame->client_time_us, len);
		break;
	case OMOTE__V1__ENVELOPE__MSG_ERROR:
		e = m->error;
		if (e->code >= 0 && e->code < OM_ERROR_CODE_COUNT)
			L->errors[e->code]++;
		if (e->fatal && !p->failed) {
			p->failed = true;
			if (e->code >= OM_ERROR_CODE_COUNT ||
			    L->errors[e->code] == 1)
				cli_error("%s %s: %s: %s",
					  p->publisher ? "publisher" : "viewer",
					  L->avatars[p->avatar].id,
					  om_error_code_name(e->code),
					  e->message);
		}
		break;
	default:
		break;
	}
	omote__v1__envelope__free_unpacked(m, NULL);
}

static void
on_closed(struct wsc_conn *c, const char *why, bool retrying, void *user)
{
	struct peer *p = user;
	struct load *L = p->L;

	if (!L->finished) {
		L->conns_failed++;
		if (L->conns_failed <= 3)
			cli_error("%s %s: %s", p->publisher ? "publisher" :
				  "viewer", L->avatars[p->avatar].id, why);
	}
	p->welcomed = false;	/* the conn stays, for its byte counters */
	p->down = true;
}

/* A MeshInit is megabytes per viewer; that it came is all a load test
 * needs, so it is not assembled (thousands at once would not fit). */
static bool
assemble(struct wsc_conn *c, const uint8_t *head, size_t len, void *user)
{
	return head[0] != ENVELOPE_MESH_INIT;
}

static const struct wsc_ops peer_ops = {
	.open = on_open,
	.message = on_message,
	.closed = on_closed,
	.assemble = assemble,
};

static void
start_fire(struct wsc_timer *t)
{
	struct peer *p = (struct peer *)((char *)t - offsetof(struct peer, start));
	struct load *L = p->L;
	/* own framing unless permessage-deflate (lws's extension) is on */
	struct wsc_conn_opts co = { .url = L->url, .max_queue = 16,
				    .raw = !L->deflate };
	char path[128];

	net_avatar_path(L->avatars[p->avatar].id, path, sizeof(path));
	co.path = path;
	if (wsc_open(L->ws, &co, &peer_ops, p, &p->conn) < 0) {
		L->conns_failed++;
		p->conn = NULL;
		p->down = true;
	}
}

/* ---- phases: ramp, publish, drain, report ---- */

static void
sum_bytes(const struct load *L, uint64_t *in, uint64_t *out)
{
	*in = *out = 0;
	for (size_t i = 0; i < L->n_peers; i++)
		if (L->peers[i].conn) {
			const struct wsc_counters *k =
				wsc_counters(L->peers[i].conn);

			*in += k->bytes_in;
			*out += k->bytes_out;
		}
}

static void
close_all(struct load *L)
{
	L->finished = true;
	L->t_close = wsc_now_us();
	sum_bytes(L, &L->bytes_in_total, &L->bytes_out_total);
	wsc_timer_stop(&L->pub_timer);
	for (size_t i = 0; i < L->n_peers; i++) {
		wsc_timer_stop(&L->peers[i].start);
		if (L->peers[i].conn)
			wsc_close(L->peers[i].conn);
	}
}

static void
phase_fire(struct wsc_timer *t)
{
	struct load *L = (struct load *)((char *)t -
		offsetof(struct load, phase_timer));

	if (L->publishing) {		/* duration over: drain */
		load_mark_cpu(L, true);
		L->publishing = false;
		L->draining = true;
		wsc_timer_start(L->ws, &L->phase_timer, DRAIN_US, phase_fire);
		return;
	}
	L->draining = false;
	close_all(L);
	if (L->enroll && !L->keep) {
		L->admin_delete = true;
		L->admin_i = 0;
		load_start_admin(L);
	} else {
		wsc_stop(L->ws);
	}
}

static void
tick_fire(struct wsc_timer *t)
{
	struct load *L = (struct load *)((char *)t - offsetof(struct load, tick));
	uint64_t in, out;

	if (interrupted && !L->finished) {
		cli_error("interrupted: reporting what was measured");
		wsc_timer_stop(&L->phase_timer);
		L->publishing = false;
		close_all(L);
		wsc_stop(L->ws);
		return;
	}
	if (L->publishing && L->server_pid && L->n_rss < MAX_SAMPLES) {
		long kb = load_proc_rss_kb(L->server_pid);

		if (kb > 0)
			L->rss[L->n_rss++] = kb;
	}
	/* progress: a live line on a terminal, else one every 10 s */
	if (!L->finished && L->t0 &&
	    (L->tty || (elapsed_us(L) / 1000000) % 10 == 9)) {
		size_t open = 0;

		for (size_t i = 0; i < L->n_peers; i++)
			open += L->peers[i].conn && wsc_is_open(L->peers[i].conn);
		sum_bytes(L, &in, &out);
		fprintf(stderr, "%somote load: %4.0f s  %zu/%zu open  sent %llu  "
			"frames %llu  p99 %.1f ms  in %.1f MB/s  %s",
			L->tty ? "\r" : "",
			(double)elapsed_us(L) / 1e6, open, L->n_peers,
			(unsigned long long)L->emotions_sent,
			(unsigned long long)L->frames,
			latency_quantile(&L->lat, 0.99) / 1e3,
			(double)(in - L->last_bytes_in) / 1e6 /
			(L->tty ? 1 : 10), L->tty ? "" : "\n");
		L->last_bytes_in = in;
		L->last_bytes_out = out;
	}
	wsc_timer_start(L->ws, &L->tick, 1000000, tick_fire);
}

/*
 * The ramp is over: once every viewer holds its MeshInit or first key frame
 * (megabytes each, which would otherwise count as latency) or PRIME_MAX_US
 * has passed, publish for --duration (then phase_fire drains).
 */
static void
ramp_done(struct wsc_timer *t)
{
	struct load *L = (struct load *)((char *)t -
		offsetof(struct load, phase_timer));
	size_t waiting = 0;

	for (size_t i = 0; i < L->n_peers; i++) {
		const struct peer *p = &L->peers[i];

		/* still connecting counts: a publisher that opened after
		 * the ramp would otherwise start late and publish for less
		 * than --duration */
		if (!p->failed && !p->down &&
		    (p->publisher ? !p->welcomed : !p->primed))
			waiting++;
	}
	if (waiting && wsc_now_us() - L->t0 <
			       (uint64_t)(L->ramp * 1e6) + PRIME_MAX_US) {
		wsc_timer_start(L->ws, &L->phase_timer, 100000, ramp_done);
		return;
	}
	if (waiting)
		cli_error("%zu connections still not ready; publishing anyway",
			  waiting);
	L->publishing = true;
	load_mark_cpu(L, false);
	/* All at once: every avatar's emotion lands in the same instant, the
	 * worst case for the server's pool. --spread: publisher k of n starts
	 * k / n of a period later, as independent users would. */
	{
		size_t n = 0, k = 0;
		uint64_t period = period_us(L), now = wsc_now_us();

		for (size_t i = 0; i < L->n_peers; i++)
			n += L->peers[i].publisher && L->peers[i].welcomed;
		for (size_t i = 0; i < L->n_peers; i++) {
			struct peer *p = &L->peers[i];

			if (!p->publisher || !p->welcomed)
				continue;
			p->send_at = L->spread ? now + period * k / n : now;
			k++;
		}
		pub_fire(&L->pub_timer);
	}
	wsc_timer_start(L->ws, &L->phase_timer, (uint64_t)(L->duration * 1e6),
			phase_fire);
}

/* Opens every connection over the ramp, then publishes. */
static void
begin_test(struct load *L)
{
	size_t n = 0;

	L->t0 = wsc_now_us();
	L->n_pubs = 0;
	for (long a = 0; a < L->n_avatars; a++) {
		for (long v = 0; v <= L->viewers_per; v++) {
			struct peer *p = &L->peers[n++];

			p->L = L;
			p->avatar = (int)a;
			/* viewers first, so they see the first emotions */
			p->publisher = v == L->viewers_per;
			p->phase = 0.7 * (double)a;
			if (p->publisher)
				L->pubs[L->n_pubs++] = p;
		}
	}
	L->n_peers = n;
	for (size_t i = 0; i < n; i++) {
		struct peer *p = &L->peers[i];
		/* spread the connections evenly over the ramp */
		uint64_t at = (uint64_t)(L->ramp * 1e6 * (double)i / (double)n);

		wsc_timer_start(L->ws, &p->start, at + 1, start_fire);
	}
	/* publishing starts when the ramp is over and lasts --duration */
	L->publishing = false;
	wsc_timer_start(L->ws, &L->phase_timer,
			(uint64_t)(L->ramp * 1e6) + 100000, ramp_done);
}

/* ---- options ---- */

int
cmd_load(int argc, char **argv)
{
	static struct load L;	/* the histogram is big: not on the stack */
	const char *tokens = NULL, *admin_file = NULL, *recv = "auto";
	const char *send = "batch";
	struct wsc_opts wo = { 0 };
	char why[256];
	int status = 1;
	const struct opt opts[] = {
		OPT_STR("url", &L.url),
		OPT_WHOLE("avatars", OPT_LONG, &L.n_avatars, 1, MAX_AVATARS),
		OPT_WHOLE("viewers", OPT_LONG, &L.viewers_per, 0, MAX_CONNS),
		OPT_MODE(&L.mode),
		OPT_NUM_IN("rate", &L.rate, 0, 1000, OPT_OPEN_LO,
			   "in (0, 1000] Hz"),
		OPT_NUM_IN("duration", &L.duration, 0, 3600, OPT_OPEN_LO,
			   "in (0, 3600] s"),
		OPT_NUM_IN("ramp", &L.ramp, 0, 600, 0, "in [0, 600] s"),
		OPT_STR("json", &L.json_path),
		OPT_POSITIVE("max-p99-ms", &L.max_p99_ms, "a positive number"),
		OPT_YES("deflate", &L.deflate),
		OPT_YES("raw-frames", &L.raw_frames),
		OPT_YES("spread", &L.spread),
		OPT_WHOLE("server-pid", OPT_LONG, &L.server_pid, 1, 1 << 30),
		OPT_STR("tokens", &tokens),
		{ .name = "enroll", .kind = OPT_STRING, .dest = &L.scan_path,
		  .seen = &L.enroll },
		OPT_STR("landmarks", &L.lm_path),
		OPT_STR("prefix", &L.prefix),
		OPT_YES("keep", &L.keep),
		OPT_STR("save-tokens", &L.tokens_out),
		OPT_STR("admin-token-file", &admin_file),
		OPT_STR("recv", &recv),
		OPT_STR("send", &send),
	};

	memset(&L, 0, sizeof(L));
	L.mode = OMOTE__V1__MODE__MESH;
	L.ramp = 1;
	L.prefix = "load-";
	L.n_avatars = -1;
	L.viewers_per = -1;
	if (OPTS_PARSE(argc, argv, opts, usage, &status))
		return status;
	if (L.server_pid && load_proc_rss_kb(L.server_pid) < 0) {
		cli_error("--server-pid %ld: no such process (/proc/%ld/status)",
			  L.server_pid, L.server_pid);
		return 2;
	}
	if (optind < argc || !L.url || L.n_avatars < 0 || L.viewers_per < 0 ||
	    L.rate <= 0 || L.duration <= 0) {
		cli_error("--url, --avatars, --viewers, --rate and --duration "
			  "are required");
		usage(stderr);
		return 2;
	}
	if (!tokens == !L.enroll) {
		cli_error("give --tokens FILE or --enroll SCAN --landmarks L");
		return 2;
	}
	if (strcmp(recv, "auto") && strcmp(recv, "uring") &&
	    strcmp(recv, "plain")) {
		cli_error("--recv %s: auto, uring or plain", recv);
		return 2;
	}
	if (strcmp(send, "batch") && strcmp(send, "plain")) {
		cli_error("--send %s: batch or plain", send);
		return 2;
	}
	L.batch = !strcmp(send, "batch");
	if (L.tokens_out && !(L.enroll && L.keep)) {
		cli_error("--save-tokens goes with --enroll and --keep");
		return 2;
	}
	if (L.enroll && !L.lm_path) {
		cli_error("--enroll needs --landmarks");
		return 2;
	}
	if ((uint64_t)L.n_avatars * (uint64_t)(L.viewers_per + 1) > MAX_CONNS) {
		cli_error("%ld avatars x (%ld viewers + 1 publisher) is above "
			  "%d connections", L.n_avatars, L.viewers_per,
			  MAX_CONNS);
		return 2;
	}
	/* a load test saturates what it targets: only this machine */
	if (wsc_url_is_loopback(L.url, why, sizeof(why)) < 0) {
		cli_error("%s", why);
		return 2;
	}
	if (net_raise_nofile((size_t)(L.n_avatars * (L.viewers_per + 1)) + 32,
			     why, sizeof(why)) < 0) {
		cli_error("%s", why);
		return 2;
	}
	L.avatars = calloc((size_t)L.n_avatars, sizeof(*L.avatars));
	L.peers = calloc((size_t)(L.n_avatars * (L.viewers_per + 1)),
			 sizeof(*L.peers));
	L.pubs = calloc((size_t)L.n_avatars, sizeof(*L.pubs));
	if (!L.avatars || !L.peers || !L.pubs)
		goto out;
	latency_init(&L.lat);
	L.tty = cli_stderr_is_tty();
	if (tokens) {
		if (load_read_tokens(&L, tokens) < 0) {
			status = 2;
			goto out;
		}
	} else {
		size_t lm_len;

		if (net_admin_token(admin_file, L.admin, sizeof(L.admin)) < 0) {
			status = 2;
			goto out;
		}
		for (long i = 0; i < L.n_avatars; i++)
			snprintf(L.avatars[i].id, sizeof(L.avatars[i].id),
				 "%s%ld", L.prefix, i);
		if (!om_avatar_id_valid(L.avatars[L.n_avatars - 1].id,
					strlen(L.avatars[L.n_avatars - 1].id))) {
			cli_error("--prefix '%s' makes bad avatar ids",
				  L.prefix);
			status = 2;
			goto out;
		}
		/* read both files whole: each enrolment sends them */
		if (om_file_read(L.scan_path, 32u << 20, &L.scan,
				 &L.scan_len, &cli_log) < 0 ||
		    om_file_read(L.lm_path, 1u << 20, &L.lm, &lm_len,
				 &cli_log) < 0)
			goto out;
	}
	wo.deflate = L.deflate;
	wo.epoll = true;	/* 2,000 sockets: poll() over all per wake-up */
	wo.uring = !L.deflate && (!strcmp(recv, "uring") ||
				  (!strcmp(recv, "auto") &&
				   L.n_avatars * L.viewers_per >=
				   (L.mode == OMOTE__V1__MODE__COEFFS ||
				    L.mode == OMOTE__V1__MODE__BASIS ?
				    URING_FROM_SMALL : URING_FROM)));
	if (wsc_create_opts(&wo, &L.ws) < 0)
		goto out;
	L.uring = wsc_uring_stats(L.ws, &L.ur0);
	net_catch_signals(&interrupted);
	wsc_timer_start(L.ws, &L.tick, 1000000, tick_fire);
	L.enrolled = begin_test;
	if (L.enroll)
		load_start_admin(&L);
	else
		begin_test(&L);
	wsc_run(L.ws);
	if (!L.finished) {
		close_all(&L);
	}
	if (L.admin_failed && !L.admin_delete) {
		wsc_destroy(L.ws);
		goto out;
	}
	status = load_report(&L, L.t0 && L.t_close > L.t0 ?
			    (double)(L.t_close - L.t0) / 1e6 : 1e-6);
	wsc_destroy(L.ws);
out:
	free(L.avatars);
	free(L.peers);
	free(L.pubs);
	free(L.scan);
	free(L.lm);
	return status;
}
