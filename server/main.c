/*
 * omote-server: options, the admin token, the store and the demo avatar,
 * the lws context (one service thread: Debian's lws is built with
 * LWS_MAX_SMP 1), the worker pool, signals and a clean shutdown.
 */
#include "config.h"

#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <ev.h>
#include <libwebsockets.h>

#include "auth.h"
#include "front.h"
#include "conffile.h"
#include "core/file.h"
#include "core/model.h"
#include "envelope.h"
#include "fanout.h"
#include "log.h"
#include "room.h"
#include "server.h"
#include "session.h"
#include "share.h"
#include "store.h"
#include "worker.h"
#include "ws.h"
#include "ws_write.h"

static volatile sig_atomic_t stop;

static void
on_signal(int sig)
{
	stop = sig;
}

static void
tick_cb(struct ev_loop *loop, ev_timer *w, int revents)
{
	(void)loop;
	(void)w;
	(void)revents;
}

static void
usage(FILE *f)
{
	fprintf(f,
"usage: omote-server [options]\n"
"Streams warped faces of enrolled avatars over WebSocket (omote.v1).\n"
"\n"
"  --config FILE          \"key = value\" lines, keys as the flags below;\n"
"                         flags on the command line override the file\n"
"  --listen ADDR          address to bind (default 127.0.0.1)\n"
"  --port N               port, 0 = any free one (default 8080)\n"
"  --store DIR            avatar store (default $XDG_STATE_HOME/omote,\n"
"                         else ~/.local/state/omote, else ./omote-store)\n"
"  --web-root DIR         web client files served at / (default: the\n"
"                         source tree's clients/web, else the installed copy)\n"
"  --data-dir DIR         " OM_MODEL_DEFAULT_FILE ", demo/ and ict/ (default: core/data)\n"
"  --admin-token-file F   admin token (else $OMOTE_ADMIN_TOKEN, else one is\n"
"                         generated into STORE/admin-token); never on argv\n"
"  --tls-cert F --tls-key F   serve https/wss\n"
"  --workers N            compute threads (default: one per core)\n"
"  --max-message BYTES    per message on /v1/avatars (default 65536)\n"
"  --max-enroll BYTES     per message on /v1/admin (default 33554432)\n"
"  --max-enroll-total BYTES  enrolments in flight, received and queued\n"
"                         (default 4 x --max-enroll)\n"
"  --max-connections N    WebSocket sessions (default 8192; lowered to\n"
"                         what the open-file limit allows, with a warning)\n"
"  --max-publish-rate R   Emotion messages per second per publisher (120)\n"
"  --max-viewers N        viewers per avatar (default 4096)\n"
"  --idle-timeout S       ping after S idle seconds, close S later (30)\n"
"  --write-timeout MS     close a viewer unwritable this long (10000)\n"
"  --max-pending N        connections whose request head has not arrived\n"
"                         (default 1024; beyond, a newcomer closes the\n"
"                         oldest silent one)\n"
"  --handshake-timeout S  close a connection whose head is not in (10)\n"
"  --hello-timeout S      close a session that sent no Hello, or no admin\n"
"                         token on /v1/admin, within S seconds (5)\n"
"  --send-buffer BYTES    kernel send buffer per connection, bounding the\n"
"                         stale data a slow viewer can have queued\n"
"                         (default 1048576; 0 = the kernel's autotuning)\n"
"  --fps N                animation rate of transitions (default 30)\n"
"  --deflate              offer permessage-deflate (RFC 7692) to clients\n"
"                         that ask for it (default off: it costs more CPU\n"
"                         than the bytes it saves, see BENCHMARKS.md)\n"
"  --view-vertices N      vertex budget of the MESH/BASIS view mesh, finer\n"
"                         on the face (default 2900: a MeshDelta <= 30 KB;\n"
"                         0 = the finest view mesh)\n"
"  --frame-idle S         keep an avatar's full-grid FRAME warp S seconds\n"
"                         after its last FRAME viewer left (default 60)\n"
"  --no-folds             no fold shading (default on: the colour darkens\n"
"                         where the warp compresses the skin): FRAME's, and\n"
"                         the mesh modes' lid crease (MeshInit.crease)\n"
"  --no-demo              do not serve the built-in avatars (demo, ict)\n"
"  --load-on-demand       do not preload the store; load an avatar when a\n"
"                         Hello asks for it (instances sharing a store)\n"
"  --unload-idle S        unload avatars without sessions for S seconds\n"
"                         (default 0: never)\n"
"  --verbose              debug logging\n"
"  --help, --version\n"
"Environment: OMOTE_ADMIN_TOKEN (admin token), OMOTE_IO_URING=0 (plain\n"
"syscalls instead of io_uring for the store and the fan-out).\n");
}

enum {
	O_LISTEN = 256, O_PORT, O_STORE, O_WEB, O_DATA, O_ADMIN, O_CERT, O_KEY,
	O_WORKERS, O_MAXMSG, O_MAXENROLL, O_MAXCONN, O_RATE, O_VIEWERS,
	O_IDLE, O_WTIMEOUT, O_SNDBUF, O_FPS, O_NODEMO, O_VERBOSE, O_HELP, O_VERSION,
	O_ONDEMAND, O_UNLOAD, O_VIEWVERTS, O_FRAMEIDLE, O_DEFLATE, O_PENDING,
	O_HSTIMEOUT, O_HELLOTIMEOUT, O_ENROLLTOTAL, O_NOFOLDS,
};

static const struct option longopts[] = {
	{ "listen", required_argument, NULL, O_LISTEN },
	{ "port", required_argument, NULL, O_PORT },
	{ "store", required_argument, NULL, O_STORE },
	{ "web-root", required_argument, NULL, O_WEB },
	{ "data-dir", required_argument, NULL, O_DATA },
	{ "admin-token-file", required_argument, NULL, O_ADMIN },
	{ "tls-cert", required_argument, NULL, O_CERT },
	{ "tls-key", required_argument, NULL, O_KEY },
	{ "workers", required_argument, NULL, O_WORKERS },
	{ "max-message", required_argument, NULL, O_MAXMSG },
	{ "max-enroll", required_argument, NULL, O_MAXENROLL },
	{ "max-connections", required_argument, NULL, O_MAXCONN },
	{ "max-publish-rate", required_argument, NULL, O_RATE },
	{ "max-viewers", required_argument, NULL, O_VIEWERS },
	{ "idle-timeout", required_argument, NULL, O_IDLE },
	{ "write-timeout", required_argument, NULL, O_WTIMEOUT },
	{ "send-buffer", required_argument, NULL, O_SNDBUF },
	{ "fps", required_argument, NULL, O_FPS },
	{ "deflate", no_argument, NULL, O_DEFLATE },
	{ "no-demo", no_argument, NULL, O_NODEMO },
	{ "load-on-demand", no_argument, NULL, O_ONDEMAND },
	{ "unload-idle", required_argument, NULL, O_UNLOAD },
	{ "view-vertices", required_argument, NULL, O_VIEWVERTS },
	{ "frame-idle", required_argument, NULL, O_FRAMEIDLE },
	{ "max-pending", required_argument, NULL, O_PENDING },
	{ "handshake-timeout", required_argument, NULL, O_HSTIMEOUT },
	{ "hello-timeout", required_argument, NULL, O_HELLOTIMEOUT },
	{ "max-enroll-total", required_argument, NULL, O_ENROLLTOTAL },
	{ "no-folds", no_argument, NULL, O_NOFOLDS },
	{ "verbose", no_argument, NULL, O_VERBOSE },
	{ "help", no_argument, NULL, O_HELP },
	{ "version", no_argument, NULL, O_VERSION },
	{ NULL, 0, NULL, 0 },
};

/* A number in [lo, hi] or exit with a message naming the option. */
static double
number(const char *opt, const char *arg, double lo, double hi)
{
	char *end;
	double v = strtod(arg, &end);

	if (end == arg || *end || !(v >= lo && v <= hi)) {
		fprintf(stderr, "omote-server: --%s %s: expected a number in "
			"[%g, %g]\n", opt, arg, lo, hi);
		exit(2);
	}
	return v;
}

static bool
is_dir(const char *path)
{
	struct stat st;

	return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

static char *
join(const char *a, const char *b)
{
	char *p;

	if (asprintf(&p, "%s/%s", a, b) < 0)
		abort();
	return p;
}

static char *
default_store(void)
{
	const char *x = getenv("XDG_STATE_HOME"), *home = getenv("HOME");

	if (x && x[0] == '/')
		return join(x, "omote");
	if (home && home[0] == '/') {
		char *p;

		if (asprintf(&p, "%s/.local/state/omote", home) < 0)
			abort();
		return p;
	}
	return strdup("omote-store");
}

/* Admin token: file, environment, or made and kept in the store. */
static int
admin_token(struct srv *s)
{
	/* one more than the longest token, so that a longer one is seen
	 * and refused rather than cut */
	char token[SRV_ADMIN_TOKEN_MAX + 2], *path = NULL;
	const char *env = getenv("OMOTE_ADMIN_TOKEN");
	size_t n;

	token[0] = '\0';
	if (s->opt.admin_token_file) {
		FILE *f = fopen(s->opt.admin_token_file, "r");

		if (!f || !fgets(token, sizeof(token), f)) {
			srv_err("--admin-token-file %s: %s",
				s->opt.admin_token_file,
				f ? "empty" : strerror(errno));
			if (f)
				fclose(f);
			return -EINVAL;
		}
		fclose(f);
	} else if (env && env[0]) {
		snprintf(token, sizeof(token), "%.*s",
			 SRV_ADMIN_TOKEN_MAX + 1, env);
	} else {
		FILE *f;
		int fd;

		path = join(srv_store_dir(s->store), "admin-token");
		f = fopen(path, "r");
		if (f) {
			if (!fgets(token, sizeof(token), f))
				token[0] = '\0';
			fclose(f);
		}
		token[strcspn(token, "\r\n")] = '\0';
		if (!token[0]) {
			if (srv_token_new(token) < 0)
				return -EIO;
			fd = open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC,
				  0600);
			if (fd < 0 || dprintf(fd, "%s\n", token) < 0 ||
			    fsync(fd) < 0) {
				srv_err("%s: %s", path, strerror(errno));
				if (fd >= 0)
					close(fd);
				free(path);
				return -EIO;
			}
			close(fd);
		}
		printf("omote-server: admin token in %s\n", path);
	}
	token[strcspn(token, "\r\n")] = '\0';
	n = strlen(token);
	if (n == 0 || n > SRV_ADMIN_TOKEN_MAX) {
		if (n)
			srv_err("the admin token is longer than %d characters",
				SRV_ADMIN_TOKEN_MAX);
		explicit_bzero(token, sizeof(token));
		free(path);
		return -EINVAL;
	}
	if (n < 16)
		srv_warn("the admin token is only %zu characters long", n);
	srv_token_hash(token, s->admin_hash);
	explicit_bzero(token, sizeof(token));
	free(path);
	return 0;
}

static void
load_model(struct srv *s)
{
	char *path = join(s->opt.data_dir, OM_MODEL_DEFAULT_FILE);
	struct srv_core_log cl;

	srv_core_log_init(&cl, "default model");
	if (om_model_read_file(path, &s->model, &cl.log) == 0) {
		s->have_model = true;
		srv_info("model: %s", path);
	} else {
		srv_warn("%s: no default model; enrolments must bring one",
			 path);
	}
	free(path);
}

/*
 * A token kept in the store as the file `name` (one line of 32 lowercase
 * hex digits), made on first use: the demo's tokens outlive a restart, so
 * pages opened from the printed links keep working. Returns 0 or -EIO.
 */
static int
kept_token(struct srv *s, const char *name, char token[SRV_TOKEN_LEN + 1])
{
	char line[SRV_TOKEN_LEN + 3] = "", *path = join(srv_store_dir(s->store),
							name);
	FILE *f = fopen(path, "r");
	size_t n;
	int fd, rc = 0;

	if (f) {
		if (!fgets(line, sizeof(line), f))
			line[0] = '\0';
		fclose(f);
		line[strcspn(line, "\r\n")] = '\0';
		n = strspn(line, "0123456789abcdef");
		if (n != SRV_TOKEN_LEN || line[n]) {
			srv_err("%s: line 1 is not a token (%d lowercase hex "
				"digits); remove the file for a new one", path,
				SRV_TOKEN_LEN);
			rc = -EIO;
			goto out;
		}
		memcpy(token, line, SRV_TOKEN_LEN + 1);
		goto out;
	}
	if (errno != ENOENT || srv_token_new(token) < 0) {
		srv_err("%s: %s", path, strerror(errno));
		rc = -EIO;
		goto out;
	}
	fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
	if (fd < 0 || dprintf(fd, "%s\n", token) < 0 || fsync(fd) < 0) {
		srv_err("%s: %s", path, strerror(errno));
		rc = -EIO;
	}
	if (fd >= 0)
		close(fd);
out:
	free(path);
	return rc;
}

/*
 * A built-in avatar NAME from DATA_DIR/NAME/ (scan.exr, landmarks.tsv) with
 * tokens kept in the store as NAME-publish-token and NAME-view-token: the
 * closed-eyed scan `demo` and the open-eyed synthetic head `ict`.
 */
static void
load_builtin(struct srv *s, const char *name, char *publish, char *view)
{
	char dir[64];
	struct srv_profile p = { .domain = "image" };
	struct srv_core_log cl;
	struct srv_avatar *a;
	char *exr = NULL, *scan, *lm;
	char pub_name[80], view_name[80], what[96];

	snprintf(dir, sizeof(dir), "%s/scan.exr", name);
	scan = join(s->opt.data_dir, dir);
	snprintf(dir, sizeof(dir), "%s/landmarks.tsv", name);
	lm = join(s->opt.data_dir, dir);
	snprintf(pub_name, sizeof(pub_name), "%s-publish-token", name);
	snprintf(view_name, sizeof(view_name), "%s-view-token", name);
	snprintf(what, sizeof(what), "%s avatar unavailable", name);
	snprintf(p.id, sizeof(p.id), "%s", name);
	srv_core_log_init(&cl, what);
	if (om_file_read(scan, 64u << 20, &exr, &p.scan_len, &cl.log) < 0 ||
	    om_file_read(lm, 1u << 20, &p.landmarks, &p.landmarks_len,
			 &cl.log) < 0) {
		free(exr);
		srv_profile_fini(&p);
		goto out;
	}
	p.scan = exr;
	if (kept_token(s, pub_name, publish) < 0 ||
	    kept_token(s, view_name, view) < 0) {
		srv_warn("%s avatar unavailable: no tokens", name);
		publish[0] = view[0] = '\0';
		srv_profile_fini(&p);
		goto out;
	}
	srv_token_hash(publish, p.publish_hash);
	srv_token_hash(view, p.view_hash);
	a = srv_avatar_new(s, name);
	a->demo = true;
	srv_avatar_load(a, &p);
out:
	free(scan);
	free(lm);
}

/*
 * Only the metas here (some 0.1 ms per avatar): each avatar's load job
 * reads its scan in a worker, so the server answers from the first moment
 * whatever the store holds (reading every scan first took 1.5 s with 100).
 */
static int
load_store(struct srv *s)
{
	struct srv_profile *p;
	size_t n;
	int rc = srv_store_list(s->store, &p, &n);

	if (rc < 0) {
		srv_err("store %s: %s", srv_store_dir(s->store), strerror(-rc));
		return rc;
	}
	for (size_t i = 0; i < n; i++) {
		if (srv_avatar_find(s, p[i].id)) {
			srv_profile_fini(&p[i]);
			continue;
		}
		srv_avatar_load(srv_avatar_new(s, p[i].id), &p[i]);
	}
	free(p);
	srv_info("store %s: %zu avatar(s), precomputing on %d worker(s)",
		 srv_store_dir(s->store), n, s->opt.workers);
	return 0;
}

static void
lws_emit(int level, const char *line)
{
	size_t n = strlen(line);

	while (n && (line[n - 1] == '\n' || line[n - 1] == '\r'))
		n--;
	/* Debian's lws 4.1.6 reports each adoption with bytes (front.c) as
	 * an error; it is not one */
	if (strstr(line, "adopt_socket_readbuf: calling service"))
		return;
	srv_log(level == LLL_ERR ? OM_LOG_ERROR : OM_LOG_WARN, "lws: %.*s",
		(int)n, line);
}

/*
 * rx_buffer_size is allocated per connection by lws: clients send small
 * messages (an enrolment is assembled in the session's own buffer anyway),
 * so 8 KiB, not 64, per viewer. tx_packet_size lets one send() take a whole
 * SRV_WRITE_CHUNK fragment; by default lws would cap it at rx_buffer_size
 * and keep a private copy of the rest per session.
 */
static const struct lws_protocols protocols[] = {
	{ OM_PROTO_NAME, srv_ws_callback, sizeof(struct srv_session), 8192,
	  0, NULL, SRV_WRITE_CHUNK },
	{ NULL, NULL, 0, 0, 0, NULL, 0 },
};

static const struct lws_http_mount mount_metrics = {
	.mountpoint = "/metrics",
	.mountpoint_len = 8,
	.origin = OM_PROTO_NAME,
	.origin_protocol = LWSMPRO_CALLBACK,
};

/* lws knows .js, .json, .png...; the camera switch's face models are .bin */
static const struct lws_protocol_vhost_options mime_bin = {
	NULL, NULL, ".bin", "application/octet-stream"
};

static const struct lws_http_mount mount_healthz = {
	.mount_next = &mount_metrics,
	.mountpoint = "/healthz",
	.mountpoint_len = 8,
	.origin = OM_PROTO_NAME,
	.origin_protocol = LWSMPRO_CALLBACK,
};

/* permessage-deflate through lws's own extension, when --deflate. */
static const struct lws_extension extensions[] = {
	{ "permessage-deflate", lws_extension_callback_pm_deflate,
	  "permessage-deflate; client_no_context_takeover; "
	  "client_max_window_bits" },
	{ NULL, NULL, NULL },
};

/*
 * Every session is a socket: raise the soft open-file limit to the hard one
 * (often 1024 against 512 K) before lws sizes its fd table from it, and keep
 * --max-connections below what is left, so that connections above the limit
 * get TOO_MANY_CONNECTIONS instead of failed accepts.
 */
static void
raise_nofile(struct srv_options *o)
{
	struct rlimit rl;
	long room;

	if (getrlimit(RLIMIT_NOFILE, &rl) < 0)
		return;
	if (rl.rlim_cur < rl.rlim_max) {
		rlim_t was = rl.rlim_cur;

		rl.rlim_cur = rl.rlim_max;
		if (setrlimit(RLIMIT_NOFILE, &rl) < 0)
			rl.rlim_cur = was;
	}
	/* the store, the listener, workers' wake-ups, log files: 64 spare */
	room = rl.rlim_cur == RLIM_INFINITY || rl.rlim_cur > (1u << 20) ?
	       1 << 20 : (long)rl.rlim_cur - 64;
	if (o->tls_cert)
		room /= 3;	/* TLS: the socket and a relay's socketpair */
	if (room < 1)
		room = 1;
	if (o->max_connections > room) {
		srv_warn("--max-connections %d: the open-file limit is %ld%s; "
			 "using %ld", o->max_connections, (long)rl.rlim_cur,
			 o->tls_cert ? " (3 a TLS connection)" : "", room);
		o->max_connections = (int)room;
	}
}

/* All zero: lws's validity timers off (srv_ws_keepalive pings instead). */
static lws_retry_bo_t retry;

static void
parse_args(struct srv_options *o, int argc, char **argv)
{
	int c;

	while ((c = getopt_long(argc, argv, "", longopts, NULL)) != -1) {
		switch (c) {
		case O_LISTEN: o->listen = optarg; break;
		case O_PORT: o->port = (int)number("port", optarg, 0, 65535);
			break;
		case O_STORE: o->store_dir = optarg; break;
		case O_WEB: o->web_root = optarg; break;
		case O_DATA: o->data_dir = optarg; break;
		case O_ADMIN: o->admin_token_file = optarg; break;
		case O_CERT: o->tls_cert = optarg; break;
		case O_KEY: o->tls_key = optarg; break;
		case O_WORKERS:
			o->workers = (int)number("workers", optarg, 1, 256);
			break;
		case O_MAXMSG:
			o->max_message = (size_t)number("max-message", optarg,
							64, 1 << 30);
			break;
		case O_MAXENROLL:
			o->max_enroll = (size_t)number("max-enroll", optarg,
						       64, 1u << 31);
			break;
		case O_MAXCONN:
			o->max_connections = (int)number("max-connections",
							 optarg, 1, 1 << 20);
			break;
		case O_RATE:
			o->max_publish_rate = number("max-publish-rate",
						     optarg, 1, 1e6);
			break;
		case O_VIEWERS:
			o->max_viewers = (int)number("max-viewers", optarg, 1,
						     1 << 20);
			break;
		case O_IDLE:
			o->idle_timeout_s = (int)number("idle-timeout", optarg,
							1, 3600);
			break;
		case O_WTIMEOUT:
			o->write_timeout_ms = (int)number("write-timeout",
							  optarg, 10, 3600000);
			break;
		case O_SNDBUF:
			o->send_buffer = (int)number("send-buffer", optarg, 0,
						     1 << 28);
			break;
		case O_FPS: o->fps = (int)number("fps", optarg, 1, 240); break;
		case O_NODEMO: o->demo = false; break;
		case O_DEFLATE: o->deflate = true; break;
		case O_ONDEMAND: o->load_on_demand = true; break;
		case O_UNLOAD:
			o->unload_idle_s = (int)number("unload-idle", optarg, 0,
						       86400);
			break;
		case O_VIEWVERTS:
			o->view_vertices = (size_t)number("view-vertices",
							  optarg, 0, 1 << 24);
			break;
		case O_FRAMEIDLE:
			o->frame_idle_s = (int)number("frame-idle", optarg, 0,
						      86400);
			break;
		case O_PENDING:
			o->max_pending = (int)number("max-pending", optarg, 1,
						     1 << 20);
			break;
		case O_HSTIMEOUT:
			o->handshake_timeout_s = (int)number("handshake-timeout",
							     optarg, 1, 3600);
			break;
		case O_ENROLLTOTAL:
			o->max_enroll_total = (size_t)number("max-enroll-total",
							     optarg, 1024,
							     1ll << 40);
			break;
		case O_HELLOTIMEOUT:
			o->hello_timeout_s = (int)number("hello-timeout",
							 optarg, 1, 3600);
			break;
		case O_NOFOLDS: o->folds = false; break;
		case O_VERBOSE: o->verbose = true; break;
		case O_HELP: usage(stdout); exit(0);
		case O_VERSION:
			printf("omote-server %s (protocol omote.v%d)\n",
			       OMOTE_VERSION, OM_PROTO_VERSION);
			exit(0);
		default: usage(stderr); exit(2);
		}
	}
	if (optind < argc) {
		fprintf(stderr, "omote-server: unexpected argument '%s'\n",
			argv[optind]);
		exit(2);
	}
	if (!o->tls_cert != !o->tls_key) {
		fprintf(stderr, "omote-server: --tls-cert and --tls-key go "
			"together\n");
		exit(2);
	}
}

static char *
default_dir(const char *src, const char *installed)
{
	return strdup(is_dir(src) ? src : installed);
}

int
main(int argc, char **argv)
{
	static struct srv srv;
	struct srv *s = &srv;
	struct srv_options *o = &s->opt;
	struct lws_context_creation_info info;
	struct lws_http_mount mount_root;
	char *store_dir = NULL, *web = NULL, *data = NULL, host[64];
	char **args = NULL, err[512];
	struct sigaction sa = { .sa_handler = on_signal };
	long cores = sysconf(_SC_NPROCESSORS_ONLN);
	int rc = 1, port;
	lws_usec_t deadline;
	struct ev_loop *loop = NULL;
	void *loops[1];
	ev_timer tick;
	struct srv_front_options fo;

	*o = (struct srv_options){
		.listen = "127.0.0.1", .port = 8080,
		.workers = cores > 0 ? (int)cores : 1,
		.max_message = 64 << 10, .max_enroll = 32 << 20,
		.max_connections = 8192, .max_publish_rate = 120,
		.max_viewers = 4096, .idle_timeout_s = 30,
		.write_timeout_ms = 10000, .send_buffer = 1 << 20,
		.fps = 30, .demo = true,
		/* 2,776 vertices on the demo avatar: 28 KB per MeshDelta
		 * when every vertex moves (10 bytes each). */
		.view_vertices = 2900, .frame_idle_s = 60,
		.max_pending = 1024, .handshake_timeout_s = 10,
		.hello_timeout_s = 5, .folds = true,
	};
	/* The file's flags go first: getopt keeps the last value given. */
	if (srv_conffile_expand(argc, argv, longopts, &argc, &args, err,
				sizeof(err)) < 0) {
		fprintf(stderr, "omote-server: %s\n", err);
		return 2;
	}
	parse_args(o, argc, args);
	if (!o->max_enroll_total)
		o->max_enroll_total = 4 * o->max_enroll;
	/* the store holds faces and landmarks: nothing we create is for
	 * other users (files 0600, directories 0700) */
	umask(077);
	srv_log_set_level(o->verbose ? OM_LOG_DEBUG : OM_LOG_INFO);
	setvbuf(stdout, NULL, _IOLBF, 0);
	signal(SIGPIPE, SIG_IGN);
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);

	if (!o->store_dir)
		o->store_dir = store_dir = default_store();
	if (!o->web_root)
		o->web_root = web = default_dir(OMOTE_SRC_DATADIR
						"/../../clients/web",
						OMOTE_DATADIR "/web");
	if (!o->data_dir)
		o->data_dir = data = default_dir(OMOTE_SRC_DATADIR,
						 OMOTE_DATADIR);
	gethostname(host, sizeof(host));
	host[sizeof(host) - 1] = '\0';
	snprintf(s->server_id, sizeof(s->server_id), "%.40s-%d", host,
		 (int)getpid());

	if (srv_store_open(o->store_dir, &s->store) < 0 || admin_token(s) < 0)
		goto out;
	load_model(s);

	lws_set_log_level(LLL_ERR | LLL_WARN, lws_emit);
	raise_nofile(o);
	memset(&info, 0, sizeof(info));
	/* The listening socket is front.c's: it answers what lws would drop
	 * (414, 431, HEAD, a wrong subprotocol), bounds the connections
	 * that have not sent their head, and pauses on EMFILE. */
	info.port = CONTEXT_PORT_NO_LISTEN_SERVER;
	info.max_http_header_data = SRV_FRONT_HEAD_MAX;
	info.protocols = protocols;
	memset(&mount_root, 0, sizeof(mount_root));
	mount_root.mount_next = &mount_healthz;
	mount_root.mountpoint = "/";
	mount_root.mountpoint_len = 1;
	mount_root.origin = o->web_root;
	mount_root.def = "index.html";
	mount_root.origin_protocol = LWSMPRO_FILE;
	mount_root.extra_mimetypes = &mime_bin;
	info.mounts = is_dir(o->web_root) ? &mount_root : &mount_healthz;
	if (!is_dir(o->web_root))
		srv_warn("web root %s: not a directory; / is not served",
			 o->web_root);
	/* No validity timers of lws's (0, 0): the sweep pings idle peers
	 * (srv_ws_keepalive says why) */
	info.retry_and_idle_policy = &retry;
	info.user = s;
	info.count_threads = 1;
	if (o->deflate)
		info.extensions = extensions;
	/* no TLS in lws: front.c terminates it (front_tls.h), so that the
	 * request head is read and judged there with TLS too */
	/*
	 * lws on a libev epoll loop, not its poll(): with thousands of
	 * viewers every wake-up of poll() scanned all their descriptors.
	 * The loop is ours (foreign) so that the loop below keeps checking
	 * `stop`; our handlers are put back after lws, which may watch SIGINT.
	 */
	loop = ev_loop_new(EVBACKEND_EPOLL | EVFLAG_NOSIGMASK);
	if (!loop) {
		srv_err("libev: no epoll loop");
		goto out;
	}
	fo = (struct srv_front_options){
		.listen = o->listen, .port = o->port,
		.tls_cert = o->tls_cert, .tls_key = o->tls_key,
		.send_buffer = o->send_buffer, .max_pending = o->max_pending,
		.handshake_timeout_s = o->handshake_timeout_s,
	};
	if (srv_front_create(&fo, loop, &s->front) < 0)
		goto out;
	loops[0] = loop;
	info.foreign_loops = loops;
	info.options |= LWS_SERVER_OPTION_LIBEV;
	s->ctx = lws_create_context(&info);
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	if (!s->ctx) {
		srv_err("cannot start libwebsockets (or its libev plugin, "
			"libwebsockets-evlib-ev, is missing)");
		goto out;
	}
	s->vhost = lws_get_vhost_by_name(s->ctx, "default");
	port = srv_front_port(s->front);
	s->tls = srv_front_tls(s->front);
	if (srv_pool_create(o->workers, s->ctx, &s->pool) < 0)
		goto out;
	/* the sends on fan-out threads (OMOTE_FANOUT_THREADS) */
	s->fanout = srv_fanout_new(srv_ws_fanout_done, -1, srv_ws_fanout_wake,
				   s);
	s->flush_at = (unsigned)srv_env_int("OMOTE_FLUSH_AT", 0, 1 << 20,
						 SRV_FLUSH_AT);
	if (o->demo) {
		load_builtin(s, "demo", s->demo_publish, s->demo_view);
		load_builtin(s, "ict", s->ict_publish, s->ict_view);
	}
	if (!o->load_on_demand && load_store(s) < 0)
		goto out;
	srv_ws_start(s);
	srv_share_start(s);
	srv_front_start(s->front, s->vhost);

	printf("omote-server: listening on %s://%s:%d/\n",
	       o->tls_cert ? "https" : "http", o->listen, port);
	if (s->demo_publish[0]) {
		const char *sch = o->tls_cert ? "https" : "http";

		printf("omote-server: web client %s://%s:%d/?avatar=demo&"
		       "token=%s&view=%s\n", sch, o->listen, port,
		       s->demo_publish, s->demo_view);
		printf("omote-server: view-only link %s://%s:%d/?avatar=demo&"
		       "view=%s\n", sch, o->listen, port, s->demo_view);
	}
	if (s->ict_publish[0])
		printf("omote-server: open-eyed synthetic avatar %s://%s:%d/"
		       "?avatar=ict&token=%s&view=%s\n",
		       o->tls_cert ? "https" : "http", o->listen, port,
		       s->ict_publish, s->ict_view);
	srv_info("omote-server %s listening on %s:%d (%d workers)",
		 OMOTE_VERSION, o->listen, port, o->workers);

	/* A signal interrupts epoll_wait(): one iteration, then `stop`.
	 * After each iteration the COEFFS and BASIS frames it made due. */
	while (!stop) {
		ev_run(loop, EVRUN_ONCE);
		srv_avatar_flush(s);
	}

	srv_info("shutting down (signal %d)", (int)stop);
	srv_front_stop(s->front);	/* no new connections; TLS relays
					 * carry the goodbyes below */
	srv_ws_shutdown(s);
	deadline = lws_now_usecs() + 500 * LWS_US_PER_MS;
	/* A tick, so that the deadline is seen with no traffic either. */
	ev_timer_init(&tick, tick_cb, 0.01, 0.01);
	ev_timer_start(loop, &tick);
	while (s->sessions && lws_now_usecs() < deadline) {
		ev_run(loop, EVRUN_ONCE);
		srv_avatar_flush(s);
	}
	ev_timer_stop(loop, &tick);
	rc = 0;
out:
	srv_pool_destroy(s->pool);
	s->pool = NULL;
	while (s->avatars)
		srv_avatar_unlist(s->avatars);
	srv_front_destroy(s->front);
	if (s->ctx)
		lws_context_destroy(s->ctx);
	srv_fanout_free(s->fanout);
	if (loop)
		ev_loop_destroy(loop);
	srv_store_close(s->store);
	free(store_dir);
	free(web);
	free(data);
	srv_conffile_free(args);
	if (rc == 0)
		srv_info("stopped");
	return rc;
}
