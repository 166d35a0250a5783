/*
 * Crash-safe avatar store over io_uring (see store.h). Every step is an "op"
 * run in batches: through the thread's ring when it has one, else by the
 * equivalent syscall, so both paths share the sequence that makes a profile
 * durable: write to tmp, fsync files, fsync dir, rename, fsync parent.
 */
#include "config.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <liburing.h>

#include "core/mem.h"
#include "log.h"
#include "store.h"

#define RING_DEPTH 64
/* A file above this is not a profile of ours (enrolment caps scans at 32 MiB). */
#define FILE_MAX (64u << 20)

struct srv_ring {
	bool ok;
	struct io_uring ring;
};

struct srv_store {
	char *dir;
	int avatars_fd, tmp_fd;		/* O_DIRECTORY */
	pthread_mutex_t lock;		/* serialises put and delete */
	unsigned char secret[SRV_SECRET_LEN];	/* DIR/token-secret */
};

static atomic_bool refused_logged;

struct srv_ring *
srv_ring_create(void)
{
	struct srv_ring *r = calloc(1, sizeof(*r));
	const char *e;
	int rc;

	if (!r)
		return NULL;
	/* OMOTE_IO_URING=0 takes the fallback path, as a seccomp policy would. */
	e = getenv("OMOTE_IO_URING");
	rc = e && !strcmp(e, "0") ? -EPERM :
		io_uring_queue_init(RING_DEPTH, &r->ring, 0);
	if (rc == 0)
		r->ok = true;
	else if (!atomic_exchange(&refused_logged, true))
		srv_warn("store: io_uring unavailable (%s); using plain "
			 "syscalls", strerror(-rc));
	return r;
}

void
srv_ring_destroy(struct srv_ring *r)
{
	if (!r)
		return;
	if (r->ok)
		io_uring_queue_exit(&r->ring);
	free(r);
}

enum op_kind { OP_OPEN, OP_READ, OP_WRITE, OP_FSYNC, OP_CLOSE, OP_RENAME,
	       OP_MKDIR, OP_UNLINK };

struct op {
	enum op_kind kind;
	int dfd, dfd2;		/* directory fds for *at ops */
	const char *path, *path2;
	int fd;
	void *buf;
	size_t len;
	int flags;		/* open flags, rename flags, unlink flags */
	bool link;		/* the next op runs only if this one succeeds */
	int res;		/* fd, bytes, or -errno */
};

static int
op_syscall(struct op *o)
{
	int rc = 0;
	ssize_t n;

	switch (o->kind) {
	case OP_OPEN:
		rc = openat(o->dfd, o->path, o->flags | O_CLOEXEC, 0600);
		break;
	case OP_READ:
		n = pread(o->fd, o->buf, o->len, 0);
		return n < 0 ? -errno : (int)n;
	case OP_WRITE:
		n = pwrite(o->fd, o->buf, o->len, 0);
		return n < 0 ? -errno : (int)n;
	case OP_FSYNC:
		rc = fsync(o->fd);
		break;
	case OP_CLOSE:
		rc = close(o->fd);
		break;
	case OP_RENAME:
		rc = renameat2(o->dfd, o->path, o->dfd2, o->path2,
			       (unsigned)o->flags);
		break;
	case OP_MKDIR:
		rc = mkdirat(o->dfd, o->path, 0700);
		break;
	case OP_UNLINK:
		rc = unlinkat(o->dfd, o->path, o->flags);
		break;
	}
	return rc < 0 ? -errno : rc;
}

static void
op_prep(struct io_uring_sqe *sqe, struct op *o)
{
	switch (o->kind) {
	case OP_OPEN:
		io_uring_prep_openat(sqe, o->dfd, o->path,
				     o->flags | O_CLOEXEC, 0600);
		break;
	case OP_READ:
		io_uring_prep_read(sqe, o->fd, o->buf, (unsigned)o->len, 0);
		break;
	case OP_WRITE:
		io_uring_prep_write(sqe, o->fd, o->buf, (unsigned)o->len, 0);
		break;
	case OP_FSYNC:
		io_uring_prep_fsync(sqe, o->fd, 0);
		break;
	case OP_CLOSE:
		io_uring_prep_close(sqe, o->fd);
		break;
	case OP_RENAME:
		io_uring_prep_renameat(sqe, o->dfd, o->path, o->dfd2, o->path2,
				       (unsigned)o->flags);
		break;
	case OP_MKDIR:
		io_uring_prep_mkdirat(sqe, o->dfd, o->path, 0700);
		break;
	case OP_UNLINK:
		io_uring_prep_unlinkat(sqe, o->dfd, o->path, o->flags);
		break;
	}
	if (o->link)
		sqe->flags |= IOSQE_IO_LINK;
	io_uring_sqe_set_data64(sqe, (uint64_t)(uintptr_t)o);
}

/* Runs ops[0..n) through the ring in chunks that keep link chains whole. */
static int
run_ring(struct io_uring *ring, struct op *ops, size_t n)
{
	size_t i = 0;

	while (i < n) {
		size_t k = 0;
		int rc;

		while (i + k < n && k < RING_DEPTH) {
			k++;
			if (!ops[i + k - 1].link && k > RING_DEPTH - 8)
				break;
		}
		while (k > 0 && ops[i + k - 1].link)	/* never cut a chain */
			k--;
		if (k == 0)
			return -E2BIG;
		for (size_t j = 0; j < k; j++)
			op_prep(io_uring_get_sqe(ring), &ops[i + j]);
		rc = io_uring_submit_and_wait(ring, (unsigned)k);
		if (rc < 0)
			return rc;
		for (size_t j = 0; j < k; j++) {
			struct io_uring_cqe *cqe;

			rc = io_uring_wait_cqe(ring, &cqe);
			if (rc < 0)
				return rc;
			((struct op *)(uintptr_t)io_uring_cqe_get_data64(cqe))
				->res = cqe->res;
			io_uring_cqe_seen(ring, cqe);
		}
		i += k;
	}
	return 0;
}

/* Runs a batch; afterwards each op's res is set. Returns 0 or -errno. */
static int
run_ops(struct srv_ring *r, struct op *ops, size_t n)
{
	bool skip = false;

	for (size_t i = 0; i < n; i++)
		ops[i].res = -ECANCELED;
	if (r && r->ok)
		return run_ring(&r->ring, ops, n);
	for (size_t i = 0; i < n; i++) {
		ops[i].res = skip ? -ECANCELED : op_syscall(&ops[i]);
		skip = ops[i].link && ops[i].res < 0;
	}
	return 0;
}

/* The result of a single op run on its own. */
static int
run_one(struct srv_ring *r, struct op o)
{
	int rc = run_ops(r, &o, 1);

	return rc < 0 ? rc : o.res;
}

/* Removes dfd/name and, if it is a directory, its files (one level). */
static void
remove_tree(int dfd, const char *name)
{
	int fd = openat(dfd, name, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	DIR *d;
	struct dirent *e;

	if (fd < 0) {
		unlinkat(dfd, name, 0);
		return;
	}
	d = fdopendir(fd);
	if (!d) {
		close(fd);
		return;
	}
	while ((e = readdir(d)))
		if (strcmp(e->d_name, ".") && strcmp(e->d_name, ".."))
			unlinkat(fd, e->d_name, 0);
	closedir(d);
	unlinkat(dfd, name, AT_REMOVEDIR);
}

static int
mkdir_p(const char *dir)
{
	char *p = strdup(dir);
	int rc = 0;

	if (!p)
		return -ENOMEM;
	for (char *s = p + 1; ; s++) {
		if (*s == '/' || !*s) {
			char c = *s;

			*s = '\0';
			if (mkdir(p, 0700) < 0 && errno != EEXIST) {
				rc = -errno;
				break;
			}
			*s = c;
			if (!c)
				break;
		}
	}
	free(p);
	return rc;
}

static int
open_dir(const char *dir, const char *sub, int *fd)
{
	char path[4096];
	int rc;

	snprintf(path, sizeof(path), "%s/%s", dir, sub);
	rc = mkdir_p(path);
	if (rc < 0)
		return rc;
	*fd = open(path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	return *fd < 0 ? -errno : 0;
}

/*
 * DIR/token-secret, made once (0600, durable before use) and shared by the
 * instances on one store; another instance making it at the same moment
 * wins (O_EXCL) and both read its bytes.
 */
static int
load_secret(const char *dir, unsigned char secret[SRV_SECRET_LEN])
{
	char path[4096];
	unsigned char fresh[SRV_SECRET_LEN];
	int fd, rc = 0;
	ssize_t n;

	snprintf(path, sizeof(path), "%s/token-secret", dir);
	fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
	if (fd >= 0) {
		if (srv_secret_new(fresh) < 0)
			rc = -EIO;
		else if (write(fd, fresh, sizeof(fresh)) !=
			 (ssize_t)sizeof(fresh) || fsync(fd) < 0)
			rc = -errno;
		close(fd);
		explicit_bzero(fresh, sizeof(fresh));
		if (rc < 0) {
			unlink(path);
			return rc;
		}
	} else if (errno != EEXIST) {
		return -errno;
	}
	fd = open(path, O_RDONLY | O_CLOEXEC);
	if (fd < 0)
		return -errno;
	n = read(fd, secret, SRV_SECRET_LEN);
	rc = n < 0 ? -errno : n != SRV_SECRET_LEN ? -EINVAL : 0;
	close(fd);
	return rc;
}

const unsigned char *
srv_store_secret(const struct srv_store *store)
{
	return store->secret;
}

int
srv_store_open(const char *dir, struct srv_store **out)
{
	struct srv_store *s = calloc(1, sizeof(*s));
	DIR *d;
	struct dirent *e;
	int rc, fd;

	if (!s)
		return -ENOMEM;
	s->avatars_fd = s->tmp_fd = -1;
	pthread_mutex_init(&s->lock, NULL);
	s->dir = strdup(dir);
	if (!s->dir) {
		rc = -ENOMEM;
		goto err;
	}
	rc = open_dir(dir, "avatars", &s->avatars_fd);
	if (rc == 0)
		rc = open_dir(dir, "tmp", &s->tmp_fd);
	if (rc == 0)
		rc = load_secret(dir, s->secret);
	if (rc < 0) {
		srv_err("store: %s: %s", dir, strerror(-rc));
		goto err;
	}
	/* Profiles are biometric data: files 0600, directories 0700 (main()
	 * sets umask 077 too). A store made by an older version had 0755:
	 * closing these two closes every profile inside them. */
	if (fchmod(s->avatars_fd, 0700) < 0 || fchmod(s->tmp_fd, 0700) < 0)
		srv_warn("store: %s: cannot make it private (chmod 0700): %s",
			 dir, strerror(errno));
	/* Leftovers of a write or delete that a crash interrupted. */
	fd = dup(s->tmp_fd);
	d = fd < 0 ? NULL : fdopendir(fd);
	if (d) {
		int removed = 0;

		while ((e = readdir(d)))
			if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) {
				remove_tree(s->tmp_fd, e->d_name);
				removed++;
			}
		closedir(d);
		if (removed)
			srv_info("store: removed %d interrupted write(s)",
				 removed);
	}
	*out = s;
	return 0;
err:
	srv_store_close(s);
	return rc;
}

void
srv_store_close(struct srv_store *s)
{
	if (!s)
		return;
	if (s->avatars_fd >= 0)
		close(s->avatars_fd);
	if (s->tmp_fd >= 0)
		close(s->tmp_fd);
	pthread_mutex_destroy(&s->lock);
	free(s->dir);
	free(s);
}

const char *
srv_store_dir(const struct srv_store *s)
{
	return s->dir;
}

void
srv_profile_fini(struct srv_profile *p)
{
	free(p->scan);
	free(p->landmarks);
	free(p->model);
	p->scan = p->landmarks = p->model = NULL;
}

/* meta: "key value" lines. */
static int
meta_format(const struct srv_profile *p, char *buf, size_t size)
{
	return snprintf(buf, size, "omote-profile 1\ndomain %s\n"
			"publish_sha256 %s\nview_sha256 %s\n", p->domain,
			p->publish_hash, p->view_hash);
}

static int
meta_parse(char *text, struct srv_profile *p)
{
	bool version = false;
	char *save = NULL;

	/* strtok_r: workers parse metas in parallel (strtok's state is
	 * process-wide). */
	for (char *line = strtok_r(text, "\n", &save); line;
	     line = strtok_r(NULL, "\n", &save)) {
		char *v = strchr(line, ' ');

		if (!v)
			return -EINVAL;
		*v++ = '\0';
		if (!strcmp(line, "omote-profile"))
			version = !strcmp(v, "1");
		else if (!strcmp(line, "domain"))
			snprintf(p->domain, sizeof(p->domain), "%s", v);
		else if (!strcmp(line, "publish_sha256") &&
			 strlen(v) == SRV_HASH_LEN)
			memcpy(p->publish_hash, v, SRV_HASH_LEN + 1);
		else if (!strcmp(line, "view_sha256") &&
			 strlen(v) == SRV_HASH_LEN)
			memcpy(p->view_hash, v, SRV_HASH_LEN + 1);
	}
	return version && p->domain[0] && p->publish_hash[0] &&
		p->view_hash[0] ? 0 : -EINVAL;
}

enum { F_SCAN, F_LANDMARKS, F_MODEL, F_META, NFILES };
static const char *const file_names[NFILES] = {
	"scan.exr", "landmarks.tsv", "model.tsv", "meta",
};

int
srv_store_put(struct srv_store *s, struct srv_ring *r,
	      const struct srv_profile *p)
{
	char tmpname[OM_AVATAR_ID_MAX + 32], meta[512], tok[SRV_TOKEN_LEN + 1];
	const void *data[NFILES] = { p->scan, p->landmarks, p->model, meta };
	size_t len[NFILES] = { p->scan_len, p->landmarks_len, p->model_len, 0 };
	struct op ops[NFILES * 3];
	int fds[NFILES], dfd = -1, rc, n = 0;
	struct stat st;

	for (int f = 0; f < NFILES; f++)
		fds[f] = -1;
	len[F_META] = (size_t)meta_format(p, meta, sizeof(meta));
	if (srv_token_new(tok) < 0)
		return -EIO;
	snprintf(tmpname, sizeof(tmpname), "%s.%.8s", p->id, tok);

	pthread_mutex_lock(&s->lock);
	rc = run_one(r, (struct op){ .kind = OP_MKDIR, .dfd = s->tmp_fd,
		.path = tmpname });
	if (rc < 0)
		goto err;
	dfd = openat(s->tmp_fd, tmpname, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	if (dfd < 0) {
		rc = -errno;
		goto err;
	}
	/* Batch 1: create the files. */
	for (int f = 0; f < NFILES; f++) {
		if (!data[f])
			continue;
		ops[n++] = (struct op){ .kind = OP_OPEN, .dfd = dfd,
			.path = file_names[f],
			.flags = O_WRONLY | O_CREAT | O_EXCL };
	}
	rc = run_ops(r, ops, (size_t)n);
	for (int f = 0, i = 0; rc == 0 && f < NFILES; f++) {
		if (!data[f])
			continue;
		if (ops[i].res < 0)
			rc = ops[i].res;
		else
			fds[f] = ops[i].res;
		i++;
	}
	if (rc < 0)
		goto err;
	/* Batch 2: write -> fsync -> close, one linked chain per file. */
	n = 0;
	for (int f = 0; f < NFILES; f++) {
		if (!data[f])
			continue;
		ops[n++] = (struct op){ .kind = OP_WRITE, .fd = fds[f],
			.buf = (void *)data[f], .len = len[f], .link = true };
		ops[n++] = (struct op){ .kind = OP_FSYNC, .fd = fds[f],
			.link = true };
		ops[n++] = (struct op){ .kind = OP_CLOSE, .fd = fds[f] };
	}
	rc = run_ops(r, ops, (size_t)n);
	for (int i = 0, f = 0; f < NFILES; f++) {
		if (!data[f])
			continue;
		if (ops[i + 2].res == 0)
			fds[f] = -1;	/* closed by the chain */
		/* A short write to a regular file is a full file system
		 * (the next write would say ENOSPC): say so, not "I/O
		 * error" (tests/integration/test_faults.py). */
		if (rc == 0 && ops[i].res != (int)len[f])
			rc = ops[i].res < 0 ? ops[i].res : -ENOSPC;
		if (rc == 0 && ops[i + 1].res < 0)
			rc = ops[i + 1].res;
		i += 3;
	}
	if (rc < 0)
		goto err;
	rc = run_one(r, (struct op){ .kind = OP_FSYNC, .fd = dfd });
	if (rc < 0)
		goto err;

	/* Swap in: exchange with the old profile, or a plain rename. */
	if (fstatat(s->avatars_fd, p->id, &st, 0) == 0)
		rc = run_one(r, (struct op){ .kind = OP_RENAME,
			.dfd = s->tmp_fd, .path = tmpname,
			.dfd2 = s->avatars_fd, .path2 = p->id,
			.flags = RENAME_EXCHANGE });
	else
		rc = run_one(r, (struct op){ .kind = OP_RENAME,
			.dfd = s->tmp_fd, .path = tmpname,
			.dfd2 = s->avatars_fd, .path2 = p->id });
	if (rc < 0)
		goto err;
	rc = run_one(r, (struct op){ .kind = OP_FSYNC, .fd = s->avatars_fd });
	if (rc == 0)
		rc = run_one(r, (struct op){ .kind = OP_FSYNC,
			.fd = s->tmp_fd });
	remove_tree(s->tmp_fd, tmpname);	/* the old profile, if any */
	close(dfd);
	pthread_mutex_unlock(&s->lock);
	if (rc < 0)
		srv_err("store: %s: fsync after rename: %s", p->id,
			strerror(-rc));
	return rc;
err:
	srv_err("store: writing %s: %s", p->id, strerror(-rc));
	for (int f = 0; f < NFILES; f++)
		if (fds[f] >= 0)
			close(fds[f]);
	if (dfd >= 0)
		close(dfd);
	remove_tree(s->tmp_fd, tmpname);
	pthread_mutex_unlock(&s->lock);
	return rc;
}

int
srv_store_delete(struct srv_store *s, struct srv_ring *r, const char *id)
{
	char tmpname[OM_AVATAR_ID_MAX + 32], tok[SRV_TOKEN_LEN + 1];
	int rc;

	if (srv_token_new(tok) < 0)
		return -EIO;
	snprintf(tmpname, sizeof(tmpname), "%s.del.%.8s", id, tok);
	pthread_mutex_lock(&s->lock);
	rc = run_one(r, (struct op){ .kind = OP_RENAME, .dfd = s->avatars_fd,
		.path = id, .dfd2 = s->tmp_fd, .path2 = tmpname });
	if (rc == 0)
		rc = run_one(r, (struct op){ .kind = OP_FSYNC,
			.fd = s->avatars_fd });
	if (rc == 0) {
		remove_tree(s->tmp_fd, tmpname);
		rc = run_one(r, (struct op){ .kind = OP_FSYNC,
			.fd = s->tmp_fd });
	}
	pthread_mutex_unlock(&s->lock);
	if (rc < 0 && rc != -ENOENT)
		srv_err("store: deleting %s: %s", id, strerror(-rc));
	return rc;
}

struct loading {
	struct srv_profile p;
	int dfd;
	int fd[NFILES];
	size_t size[NFILES];
	void *buf[NFILES];
	bool bad;
};

/*
 * A new open file description of the avatars directory for readdir. Not
 * dup(): a dup shares the directory position with every other reader of
 * avatars_fd, on any thread.
 */
static int
dir_open(struct srv_store *s)
{
	return openat(s->avatars_fd, ".", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
}

/*
 * Reads the profile `id` into (*out)[0], *count = 1, or *count = 0 when its
 * directory is missing or incomplete. (The batches below take any number
 * of profiles; start-up no longer reads them all, each avatar's load job
 * reads its own.)
 */
static int
load(struct srv_store *s, struct srv_ring *r, const char *id,
     struct srv_profile **out, size_t *count)
{
	struct loading *l = NULL;
	struct srv_profile *res = NULL;
	struct op *ops = NULL;
	size_t n = 0, nops, good = 0;
	int dfd, rc = 0;

	l = calloc(1, sizeof(*l));
	if (!l)
		return -ENOMEM;
	dfd = openat(s->avatars_fd, id, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	if (dfd >= 0) {
		snprintf(l[0].p.id, sizeof(l[0].p.id), "%s", id);
		l[0].dfd = dfd;
		for (int f = 0; f < NFILES; f++)
			l[0].fd[f] = -1;
		n = 1;
	}
	if (n == 0)
		goto done;
	ops = calloc(n * NFILES, sizeof(*ops));
	if (!ops) {
		rc = -ENOMEM;
		goto done;
	}
	/* Batch 1: open every file of every profile. */
	nops = 0;
	for (size_t i = 0; i < n; i++)
		for (int f = 0; f < NFILES; f++)
			ops[nops++] = (struct op){ .kind = OP_OPEN,
				.dfd = l[i].dfd, .path = file_names[f],
				.flags = O_RDONLY };
	rc = run_ops(r, ops, nops);
	if (rc < 0)
		goto done;
	for (size_t i = 0; i < n; i++)
		for (int f = 0; f < NFILES; f++) {
			struct op *o = &ops[i * NFILES + f];
			struct stat st;

			if (o->res < 0) {
				if (f != F_MODEL)
					l[i].bad = true;
				continue;
			}
			l[i].fd[f] = o->res;
			if (fstat(o->res, &st) < 0 || st.st_size > FILE_MAX) {
				l[i].bad = true;
				continue;
			}
			l[i].size[f] = (size_t)st.st_size;
			l[i].buf[f] = malloc(l[i].size[f] + 1);
			if (!l[i].buf[f])
				l[i].bad = true;
		}
	/* Batch 2: read them all, then close. */
	nops = 0;
	for (size_t i = 0; i < n; i++)
		for (int f = 0; f < NFILES; f++)
			if (l[i].buf[f] && !l[i].bad)
				ops[nops++] = (struct op){ .kind = OP_READ,
					.fd = l[i].fd[f], .buf = l[i].buf[f],
					.len = l[i].size[f] };
	rc = run_ops(r, ops, nops);
	if (rc < 0)
		goto done;
	nops = 0;
	for (size_t i = 0; i < n; i++)
		for (int f = 0; f < NFILES; f++)
			if (l[i].buf[f] && !l[i].bad) {
				if (ops[nops].res != (int)l[i].size[f])
					l[i].bad = true;
				else
					((char *)l[i].buf[f])[l[i].size[f]] = 0;
				nops++;
			}
	res = calloc(n, sizeof(*res));
	if (!res) {
		rc = -ENOMEM;
		goto done;
	}
	for (size_t i = 0; i < n; i++) {
		struct srv_profile *p = &l[i].p;

		if (l[i].bad || meta_parse(l[i].buf[F_META], p) < 0) {
			srv_warn("store: %s: incomplete profile, skipped",
				 p->id);
			continue;
		}
		p->scan = l[i].buf[F_SCAN];
		p->scan_len = l[i].size[F_SCAN];
		p->landmarks = l[i].buf[F_LANDMARKS];
		p->landmarks_len = l[i].size[F_LANDMARKS];
		p->model = l[i].buf[F_MODEL];
		p->model_len = l[i].size[F_MODEL];
		l[i].buf[F_SCAN] = l[i].buf[F_LANDMARKS] = NULL;
		l[i].buf[F_MODEL] = NULL;
		res[good++] = *p;
	}
done:
	for (size_t i = 0; i < n; i++) {
		for (int f = 0; f < NFILES; f++) {
			if (l[i].fd[f] >= 0)
				close(l[i].fd[f]);
			free(l[i].buf[f]);
		}
		close(l[i].dfd);
	}
	free(l);
	free(ops);
	if (rc < 0) {
		for (size_t i = 0; i < good; i++)
			srv_profile_fini(&res[i]);
		free(res);
		return rc;
	}
	*out = res;
	*count = good;
	return 0;
}

int
srv_store_load_one(struct srv_store *s, struct srv_ring *r, const char *id,
		   struct srv_profile *out)
{
	struct srv_profile *p;
	size_t n;
	int rc;

	if (!om_avatar_id_valid(id, strlen(id)))
		return -EINVAL;
	rc = load(s, r, id, &p, &n);
	if (rc < 0)
		return rc;
	if (n == 0) {
		free(p);
		return faccessat(s->avatars_fd, id, F_OK, 0) == 0 ? -EINVAL :
			-ENOENT;
	}
	*out = p[0];
	free(p);
	return 0;
}

int
srv_store_peek(struct srv_store *s, const char *id, struct srv_profile *out)
{
	struct srv_profile p = { 0 };
	char path[OM_AVATAR_ID_MAX + 8], meta[1024];
	ssize_t n;
	int fd, rc;

	if (!om_avatar_id_valid(id, strlen(id)))
		return -EINVAL;
	snprintf(path, sizeof(path), "%s/meta", id);
	fd = openat(s->avatars_fd, path, O_RDONLY | O_CLOEXEC);
	if (fd < 0)
		return -errno;
	n = read(fd, meta, sizeof(meta) - 1);
	rc = n < 0 ? -errno : 0;
	close(fd);
	if (rc < 0)
		return rc;
	meta[n] = '\0';
	snprintf(p.id, sizeof(p.id), "%s", id);
	if (meta_parse(meta, &p) < 0)
		return -EINVAL;
	*out = p;
	return 0;
}

int
srv_store_list(struct srv_store *s, struct srv_profile **out, size_t *count)
{
	int fd = dir_open(s);
	DIR *d = fd < 0 ? NULL : fdopendir(fd);
	struct srv_profile *res = NULL;
	size_t n = 0, cap = 0;
	struct dirent *e;

	if (!d) {
		if (fd >= 0)
			close(fd);
		return -errno;
	}
	rewinddir(d);
	while ((e = readdir(d))) {
		struct srv_profile p;

		if (!om_avatar_id_valid(e->d_name, strlen(e->d_name)) ||
		    srv_store_peek(s, e->d_name, &p) < 0)
			continue;
		if (om_grow(&res, &cap, n + 1, sizeof(*res), 16) < 0) {
			closedir(d);
			free(res);
			return -ENOMEM;
		}
		res[n++] = p;
	}
	closedir(d);
	*out = res;
	*count = n;
	return 0;
}
