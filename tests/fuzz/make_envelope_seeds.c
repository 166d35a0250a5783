/*
 * Writes the seed corpus of fuzz_envelope (tests/fuzz/corpus/envelope) in
 * its input format (fuzz_envelope.h): protobuf Envelopes made with the
 * generated code, one scenario per file, covering every message type a
 * client sends in each session state; with a second directory, every
 * Envelope also alone (the seeds of fuzz_proto). Run by hand when the
 * protocol changes:
 *   build-fuzz/tests/fuzz/make_envelope_seeds tests/fuzz/corpus/envelope \
 *       tests/fuzz/corpus/proto
 */
#include "config.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/exr.h"
#include "core/landmarks.h"
#include "envelope.h"
#include "fuzz_envelope.h"
#include "unit/head_fixture.h"

struct seed {
	uint8_t *buf;
	size_t len, cap;
};

static void
put_bytes(struct seed *s, const void *p, size_t n)
{
	if (s->len + n > s->cap) {
		s->cap = (s->len + n) * 2;
		s->buf = realloc(s->buf, s->cap);
		if (!s->buf)
			abort();
	}
	memcpy(s->buf + s->len, p, n);
	s->len += n;
}

static const char *raw_dir;	/* NULL: no single Envelopes */
static int raw_count;

static void
start(struct seed *s, unsigned sel)
{
	uint8_t b = (uint8_t)sel;

	s->len = 0;
	put_bytes(s, &b, 1);
}

/* One record: flags, 16-bit length, the packed envelope. */
static void
record(struct seed *s, unsigned flags, const Omote__V1__Envelope *env)
{
	uint8_t *buf, hdr[3];
	size_t len;

	if (om_envelope_pack(env, 0, &buf, &len) < 0 || len > 0xffff)
		abort();
	if (raw_dir) {
		char path[512];
		FILE *f;

		snprintf(path, sizeof(path), "%s/envelope-%02d", raw_dir,
			 raw_count++);
		f = fopen(path, "wb");
		if (!f || fwrite(buf, 1, len, f) != len || fclose(f))
			abort();
	}
	hdr[0] = (uint8_t)flags;
	hdr[1] = (uint8_t)len;
	hdr[2] = (uint8_t)(len >> 8);
	put_bytes(s, hdr, 3);
	put_bytes(s, buf, len);
	free(buf);
}

static void
finish(struct seed *s, const char *dir, const char *name)
{
	char path[512];
	FILE *f;

	snprintf(path, sizeof(path), "%s/%s", dir, name);
	f = fopen(path, "wb");
	if (!f || fwrite(s->buf, 1, s->len, f) != s->len || fclose(f)) {
		perror(path);
		exit(1);
	}
}

#define ENV(field, CASE, value)						\
	(Omote__V1__Envelope){ .base = env_init.base,			\
		.msg_case = OMOTE__V1__ENVELOPE__MSG_##CASE, .field = (value) }

static const Omote__V1__Envelope env_init = OMOTE__V1__ENVELOPE__INIT;

int
main(int argc, char **argv)
{
	Omote__V1__Hello hp = OMOTE__V1__HELLO__INIT, hv = hp;
	Omote__V1__Emotion em = OMOTE__V1__EMOTION__INIT, bad = em;
	Omote__V1__KeyFrameRequest kf = OMOTE__V1__KEY_FRAME_REQUEST__INIT;
	Omote__V1__StatsRequest sr = OMOTE__V1__STATS_REQUEST__INIT;
	Omote__V1__Enroll en = OMOTE__V1__ENROLL__INIT;
	Omote__V1__Delete del = OMOTE__V1__DELETE__INIT;
	float w[6] = { 0, 0, 0, 1, 0, 0.5f }, wb[5] = { 3, 0, 0, 0, 0 };
	struct om_scan *scan = head_scan(FZ_SCAN_COLS, FZ_SCAN_ROWS);
	struct om_landmarks lm;
	struct seed s = { 0 };
	const char *dir;
	void *exr;
	size_t exr_len, lm_len;
	char *lm_text;

	if (argc != 2 && argc != 3) {
		fprintf(stderr, "usage: make_envelope_seeds DIR [RAW-DIR]\n");
		return 2;
	}
	dir = argv[1];
	raw_dir = argc == 3 ? argv[2] : NULL;
	hp.version = hv.version = OM_PROTO_VERSION;
	hp.role = OMOTE__V1__ROLE__PUBLISHER;
	hp.token = FZ_PUBLISH_TOKEN;
	hp.client = "seed";
	hv.role = OMOTE__V1__ROLE__VIEWER;
	hv.token = FZ_VIEW_TOKEN;
	hv.mode = OMOTE__V1__MODE__MESH;
	hv.max_fps = 20;
	em.seq = 1;
	em.client_time_us = 123456;
	em.n_weights = 6;
	em.weights = w;
	bad.seq = 2;
	bad.n_weights = 5;
	bad.weights = wb;

	/* before Hello: the Hello itself, as a publisher and a viewer */
	start(&s, FZ_PATH_AVATAR);
	record(&s, 0, &ENV(hello, HELLO, &hp));
	record(&s, 0, &ENV(emotion, EMOTION, &em));
	finish(&s, dir, "hello-publisher");
	start(&s, FZ_PATH_AVATAR | FZ_OBSERVER);
	record(&s, FZ_REC_FRAGMENTS, &ENV(hello, HELLO, &hv));
	record(&s, 0, &ENV(key_frame_request, KEY_FRAME_REQUEST, &kf));
	finish(&s, dir, "hello-viewer");
	start(&s, FZ_PATH_UNKNOWN);
	record(&s, 0, &ENV(hello, HELLO, &hp));
	finish(&s, dir, "hello-unknown-avatar");
	start(&s, FZ_PATH_AVATAR);
	record(&s, 0, &ENV(stats_request, STATS_REQUEST, &sr));
	record(&s, 0, &ENV(emotion, EMOTION, &em));
	finish(&s, dir, "before-hello");

	/* a publisher: emotions (one easing, one bad), stats, a stray
	 * viewer request; a FRAME viewer watches */
	start(&s, FZ_PATH_AVATAR | FZ_HELLO_PUBLISHER << FZ_HELLO_SHIFT |
		  FZ_OBSERVER);
	record(&s, 1 << FZ_REC_TIME_SHIFT, &ENV(emotion, EMOTION, &em));
	em.seq = 3;
	em.transition_ms = 200;
	record(&s, 7 << FZ_REC_TIME_SHIFT, &ENV(emotion, EMOTION, &em));
	record(&s, 0, &ENV(emotion, EMOTION, &bad));
	record(&s, 0, &ENV(stats_request, STATS_REQUEST, &sr));
	record(&s, 0, &ENV(key_frame_request, KEY_FRAME_REQUEST, &kf));
	finish(&s, dir, "publisher");

	/* viewers of each mode while session C publishes; one stops
	 * reading, one is a dead peer */
	for (int mode = 0; mode < 4; mode++) {
		char name[32];

		start(&s, FZ_PATH_AVATAR | FZ_HELLO_BOTH << FZ_HELLO_SHIFT |
			  (unsigned)mode << FZ_MODE_SHIFT |
			  (mode == 3 ? FZ_DEAD_PEER : 0));
		em.seq = 10;
		em.transition_ms = 0;
		record(&s, 2 | 2 << FZ_REC_TIME_SHIFT,
		       &ENV(emotion, EMOTION, &em));
		record(&s, mode == 2 ? FZ_REC_NO_READ : 0,
		       &ENV(key_frame_request, KEY_FRAME_REQUEST, &kf));
		em.seq = 11;
		w[0] = 0.7f;
		record(&s, 2 | 3 << FZ_REC_TIME_SHIFT,
		       &ENV(emotion, EMOTION, &em));
		record(&s, 0, &ENV(stats_request, STATS_REQUEST, &sr));
		record(&s, 0, &ENV(emotion, EMOTION, &em));
		snprintf(name, sizeof(name), "viewer-mode-%d", mode);
		finish(&s, dir, name);
	}

	/* admin: enrol a small head, then delete it; a wrong token */
	head_landmarks(scan, &lm, false);
	if (om_exr_encode(scan, NULL, &exr, &exr_len, NULL) < 0 ||
	    om_landmarks_format(&lm, NULL, &lm_text, &lm_len) < 0 ||
	    exr_len > 60000)
		return 1;
	en.admin_token = FZ_ADMIN_TOKEN;
	en.avatar = "seed";
	en.scan.data = exr;
	en.scan.len = exr_len;
	en.landmarks = lm_text;
	start(&s, FZ_PATH_ADMIN);
	record(&s, 0, &ENV(enroll, ENROLL, &en));
	del.admin_token = FZ_ADMIN_TOKEN;
	del.avatar = "seed";
	record(&s, 0, &ENV(delete_, DELETE, &del));
	finish(&s, dir, "admin-enroll-delete");
	start(&s, FZ_PATH_ADMIN);
	en.admin_token = "wrong";
	en.domain = "cartesian";
	record(&s, FZ_REC_FRAGMENTS, &ENV(enroll, ENROLL, &en));
	finish(&s, dir, "admin-bad-token");
	start(&s, FZ_PATH_ADMIN);
	record(&s, FZ_REC_TEXT, &ENV(hello, HELLO, &hp));
	finish(&s, dir, "admin-text-frame");

	free(exr);
	free(lm_text);
	free(s.buf);
	om_scan_destroy(scan);
	return 0;
}
