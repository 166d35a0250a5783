/*
 * omote load's state, shared by its three files: cmd_load.c (options,
 * publishers and viewers, the phases of a test), load_admin.c (enrolment
 * and deletion of the test avatars, the token files) and load_report.c
 * (the server's RSS and CPU, this process's CPU, the report).
 */
#ifndef OM_LOAD_H
#define OM_LOAD_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "latency.h"
#include "netutil.h"


#define MAX_AVATARS 1000
#define MAX_CONNS 20000
#define DRAIN_US 1500000	/* after the last emotion, wait for outputs */
#define PRIME_MAX_US 30000000	/* after the ramp, wait this long at most for
				 * every viewer's MeshInit or key frame */
#define MAX_SAMPLES 4000	/* RSS samples, one a second */
/* The first byte of an Envelope holding a MeshInit: field 5, LEN (2) */
#define ENVELOPE_MESH_INIT (OMOTE__V1__ENVELOPE__MSG_MESH_INIT << 3 | 2)

struct load;

struct peer {
	struct load *L;
	struct wsc_conn *conn;
	int avatar;
	bool publisher, welcomed, failed;
	bool down;		/* closed since it last opened */
	bool primed;		/* viewer: has what it needs to show frames */
	uint64_t last_seq;	/* viewer: newest seq shown; publisher: sent */
	uint64_t setup_bytes;	/* viewer: received up to its MeshInit */
	double phase;
	struct wsc_timer start;	/* ramp: when to connect */
	uint64_t send_at;	/* publisher: next emotion due (absolute; 0:
				   none, pub_fire skips it) */
	uint64_t first_sent;	/* publisher: its first emotion (absolute) */
};

struct avatar {
	char id[80];
	char token[NET_TOKEN_MAX + 1];
};

struct load {
	/* options */
	const char *url, *scan_path, *lm_path, *json_path, *prefix;
	const char *tokens_out;		/* --save-tokens */
	char admin[NET_TOKEN_MAX + 1];
	Omote__V1__Mode mode;
	long n_avatars, viewers_per;
	double rate, duration, ramp, max_p99_ms;
	bool enroll, keep, tty, deflate, raw_frames, spread;
	bool uring;		/* --recv uring: viewers on wsc_fast_rx */
	bool batch;		/* --send batch: wsc_batch_begin/end */
	long server_pid;		/* 0: not sampled */
	/* state */
	struct wsc *ws;
	struct avatar *avatars;
	struct peer *peers;
	size_t n_peers;
	struct peer **pubs;	/* the publishers among peers, in order */
	size_t n_pubs;
	uint64_t t0;		/* test start */
	uint64_t t_close;	/* when everything was closed */
	bool publishing, draining, finished;
	struct wsc_timer tick, phase_timer;
	struct wsc_timer pub_timer;	/* every publisher's emotions */
	/* enrolment / deletion, one avatar at a time */
	char *scan, *lm;
	size_t scan_len;
	long admin_i;
	bool admin_delete, admin_failed;
	struct wsc_conn *admin_conn;
	/* every avatar enrolled: cmd_load.c's, which begins the test
	 * (load_admin.c is below cmd_load.c and does not call into it) */
	void (*enrolled)(struct load *L);
	/* figures */
	uint64_t conns_made, conns_failed, emotions_sent, emotions_dropped;
	uint64_t frames, skipped, stale;
	uint64_t decoded;	/* outputs checked whole (load_check_output) */
	uint64_t errors[OM_ERROR_CODE_COUNT + 1];	/* last: undecodable */
	struct latency lat;
	uint64_t last_bytes_in, last_bytes_out;
	uint64_t out_bytes, out_count;	/* outputs while publishing */
	uint64_t setup_bytes, setup_count;
	uint64_t bytes_in_total, bytes_out_total;	/* when all closed */
	/* server RSS (kB, one a second from publishing start) and CPU */
	long rss[MAX_SAMPLES];
	size_t n_rss;
	double srv_cpu0, srv_cpu1, cpu0, cpu1;	/* s, publishing start / end */
	uint64_t frames0, frames1;		/* frames at those times */
	uint64_t wire0, wire1;			/* viewers' TCP bytes in */
	uint64_t t_pub;				/* publishing start */
	struct wsc_uring_stats ur0, ur1;	/* io_uring's, those times */
	struct wsc_batch_stats sb0, sb1;	/* the publishers' batches */
	uint64_t fast_rx;			/* viewers switched to it */
};

/* load_admin.c: enrol (or, with L->admin_delete, delete) avatar
 * L->admin_i and the ones after it, then call L->enrolled (or stop). */
void load_start_admin(struct load *L);
/* --tokens: the first L->n_avatars lines 'ID PUBLISH_TOKEN' of path. */
int load_read_tokens(struct load *L, const char *path);

/* load_wire.c: the Envelope field (*msg: COEFFS, BASIS_WEIGHTS or
 * MESH_DELTA) and its seq and client time, read from the wire bytes
 * without unpacking; false for any other message or bad bytes. */
bool load_peek_output(const uint8_t *buf, size_t len, int *msg,
		      uint64_t *seq, uint64_t *client_time_us);
/* load_wire.c: the same output unpacked whole (protobuf-c) as the check
 * of a sample: true if it decodes, is that message with that seq and
 * client time, and (COEFFS) has six weights and alpha of 3 float32 per
 * point. */
bool load_check_output(const uint8_t *buf, size_t len, int msg,
		       uint64_t seq, uint64_t client_time_us);

/* load_report.c */
/* VmRSS of pid in kB, or -1. */
long load_proc_rss_kb(long pid);
/* Publishing starts (end = false) or ends: CPU, wire and frame marks. */
void load_mark_cpu(struct load *L, bool end);
/* Prints the report (and writes --json); the exit status. */
int load_report(struct load *L, double secs);

#endif
