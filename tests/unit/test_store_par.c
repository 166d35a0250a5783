/*
 * The store read by several threads at once, as the server's workers load
 * stored avatars in parallel after start-up: every read must find its
 * profile (a shared directory position once made some of them miss).
 */
#include "config.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "store.h"
#include "test.h"

#define THREADS 4
#define READS 150
#define AVATARS 6

static struct srv_store *store;

struct reader {
	pthread_t t;
	struct srv_ring *ring;	/* made and freed by main, like a worker's for
				   its life: liburing maps rings with raw
				   syscalls, so TSan would take a new ring at a
				   finished thread's address for a race */
	int failed, first_rc;
};

static void
profile(struct srv_profile *p, int i)
{
	static char scan[] = "not an EXR: the store keeps bytes as given";
	static char landmarks[] = "0\tforehead\t10\t10\n";

	memset(p, 0, sizeof(*p));
	snprintf(p->id, sizeof(p->id), "par%d", i);
	snprintf(p->domain, sizeof(p->domain), "image");
	memset(p->publish_hash, 'a', SRV_HASH_LEN);
	memset(p->view_hash, 'b', SRV_HASH_LEN);
	p->scan = scan;
	p->scan_len = sizeof(scan);
	p->landmarks = landmarks;
	p->landmarks_len = strlen(landmarks);
}

static void *
read_many(void *arg)
{
	struct reader *r = arg;
	struct srv_ring *ring = r->ring;

	for (int k = 0; k < READS; k++) {
		struct srv_profile p;
		char id[16];
		int rc;

		snprintf(id, sizeof(id), "par%d", k % AVATARS);
		rc = k % 5 == 4 ? 0 : srv_store_load_one(store, ring, id, &p);
		if (k % 5 == 4) {
			struct srv_profile *all;
			size_t n;

			/* start-up's listing, interleaved with the loads */
			rc = srv_store_list(store, &all, &n);
			if (rc == 0) {
				rc = n == AVATARS ? 0 : -1000 - (int)n;
				free(all);
			}
		} else if (rc == 0) {
			if (strcmp(p.id, id) || p.scan_len == 0)
				rc = -2000;
			srv_profile_fini(&p);
		}
		if (rc < 0 && !r->failed++)
			r->first_rc = rc;
	}
	return NULL;
}

static void
parallel_loads_all_succeed(void)
{
	struct reader r[THREADS] = { 0 };

	for (int i = 0; i < THREADS; i++)
		r[i].ring = srv_ring_create();
	for (int i = 0; i < THREADS; i++)
		CHECK(pthread_create(&r[i].t, NULL, read_many, &r[i]) == 0);
	for (int i = 0; i < THREADS; i++) {
		pthread_join(r[i].t, NULL);
		if (r[i].failed)
			printf("# thread %d: %d of %d reads failed, first %d\n",
			       i, r[i].failed, READS, r[i].first_rc);
		CHECK_INT_EQ(r[i].failed, 0);
	}
	for (int i = 0; i < THREADS; i++)
		srv_ring_destroy(r[i].ring);
}

int
main(void)
{
	char dir[] = "/tmp/omote-store-par-XXXXXX", cmd[64];
	struct srv_ring *ring;

	CHECK(mkdtemp(dir) != NULL);
	CHECK_INT_EQ(srv_store_open(dir, &store), 0);
	ring = srv_ring_create();
	for (int i = 0; i < AVATARS; i++) {
		struct srv_profile p;

		profile(&p, i);
		CHECK_INT_EQ(srv_store_put(store, ring, &p), 0);
	}
	srv_ring_destroy(ring);
	RUN(parallel_loads_all_succeed);
	srv_store_close(store);
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
	CHECK(system(cmd) == 0);
	return test_done();
}
