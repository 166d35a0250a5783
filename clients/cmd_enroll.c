/*
 * omote enroll: uploads a neutral scan and its landmarks to a server's
 * /v1/admin endpoint with the admin token and prints the avatar's publish
 * and view tokens. On a terminal it shows the upload and precompute progress.
 * With --mesh it first makes the scan and its landmarks itself: imports the
 * mesh (holes filled), proposes the landmarks (omote landmarks) unless
 * --landmarks gives them, and can write a preview of both and of the six
 * expressions. Each run sends its own random Enroll.request_id, and the
 * same one again when it reconnects after losing the connection (the server
 * restarted, say, before its reply came): the server then answers the
 * retry with the tokens of the first, so that what is printed works.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>

#include "cli.h"
#include "commands.h"
#include "core/autolandmarks.h"
#include "core/exr.h"
#include "core/file.h"
#include "core/import.h"
#include "core/model.h"
#include "image_io.h"
#include "netutil.h"
#include "opts.h"
#include "preview.h"

#define MAX_UPLOAD (32u << 20)	/* the server's enrolment limit */

struct enroll {
	struct net_session s;
	struct net_enroll msg;
	size_t total;
	bool tty, got;
	char request_id[40];
	char stage[64];
	float fraction;
};

static void
usage(FILE *out)
{
	fprintf(out,
"usage: omote enroll --url URL --avatar ID --scan SCAN.exr --landmarks L.tsv\n"
"       omote enroll --url URL --avatar ID --mesh HEAD [--landmarks L.tsv]\n"
"                    [--texture IMG] [--flip-v] [--units MM] [--axis X,Z]\n"
"                    [--yaw DEG] [--preview PNG] [--scan-out SCAN.exr]\n"
"                    [--landmarks-out L.tsv]\n"
"       both:        [--domain image|cartesian] [--model MODEL.tsv]\n"
"                    [--admin-token-file FILE] [--timeout SEC]\n"
"\n"
"Enrols (or re-enrols) avatar ID: uploads the neutral scan and its image\n"
"landmarks, waits for the server's precomputation and prints\n"
"  avatar=ID\n  publish_token=...\n  view_token=...\n"
"The admin token is read from --admin-token-file or $OMOTE_ADMIN_TOKEN.\n"
"\n"
"--mesh HEAD (.glb, .obj, .ply or .vtk) makes the scan here: omote import's\n"
"cast (512 x 450, holes up to 40 mm filled; --texture, --flip-v, --axis and\n"
"--yaw as there; --units is guessed from the head's width when not given),\n"
"then the 11 points proposed as omote landmarks does unless --landmarks\n"
"gives them (image landmarks of this scan). --preview writes the points on\n"
"the colour image over the face in the six expressions (anger, disgust,\n"
"fear; happiness, sadness, surprise); --scan-out and --landmarks-out keep\n"
"what was uploaded.\n");
}

static void
progress(struct enroll *e)
{
	if (!e->tty)
		return;
	if (e->stage[0])
		fprintf(stderr, "\romote enroll: server %s %3.0f%%          ",
			e->stage, 100.0 * e->fraction);
	else if (wsc_queued(e->s.conn))
		fprintf(stderr, "\romote enroll: upload %3.0f%% of %.1f MB",
			100.0 * (double)wsc_sending_done(e->s.conn) /
				(double)(e->total ? e->total : 1),
			(double)e->total / 1e6);
	else if (wsc_is_open(e->s.conn))
		fprintf(stderr, "\romote enroll: uploaded, waiting for the "
			"server ");
}

/* "cli-" and 32 random hex digits: one per run, Enroll.request_id. */
static int
request_id(char *out, size_t size)
{
	unsigned char r[16];

	if (getrandom(r, sizeof(r), 0) != (ssize_t)sizeof(r)) {
		cli_error("no random bytes for the request id: %s",
			  strerror(errno));
		return -EIO;
	}
	snprintf(out, size, "cli-");
	for (size_t i = 0; i < sizeof(r); i++)
		snprintf(out + 4 + 2 * i, size - 4 - 2 * i, "%02x", r[i]);
	return 0;
}

static void
on_open(struct wsc_conn *c, void *user)
{
	struct enroll *e = user;
	uint8_t *buf;
	size_t len;

	if (net_pack_enroll(&e->msg, &buf, &len) < 0 ||
	    wsc_send(c, buf, len) < 0) {
		net_session_end(&e->s, 1);
		return;
	}
	e->total = len;
}

static void
on_envelope(struct wsc_conn *c, Omote__V1__Envelope *m, void *user)
{
	struct enroll *e = user;

	switch (m->msg_case) {
	case OMOTE__V1__ENVELOPE__MSG_PROGRESS:
		snprintf(e->stage, sizeof(e->stage), "%s", m->progress->stage);
		e->fraction = m->progress->fraction;
		progress(e);
		break;
	case OMOTE__V1__ENVELOPE__MSG_ENROLLED:
		if (e->tty)
			fprintf(stderr, "\r%60s\r", "");
		printf("avatar=%s\npublish_token=%s\nview_token=%s\n",
		       m->enrolled->avatar, m->enrolled->publish_token,
		       m->enrolled->view_token);
		if (e->tty)
			fprintf(stderr, "omote enroll: %llu view-mesh vertices can move, "
				"precomputed in %.0f ms\n",
				(unsigned long long)m->enrolled->region_vertices,
				m->enrolled->precompute_ms);
		fflush(stdout);
		e->got = true;
		net_session_end(&e->s, 0);
		break;
	case OMOTE__V1__ENVELOPE__MSG_ERROR:
		if (e->tty)
			fputc('\n', stderr);
		cli_error("server refused: %s: %s",
			  om_error_code_name(m->error->code),
			  m->error->message);
		net_session_end(&e->s, 1);
		break;
	default:
		break;
	}
}

static const struct net_ops ops = {
	.open = on_open,
	.envelope = on_envelope,
};

static void
tick(struct net_session *s)
{
	progress((struct enroll *)((char *)s - offsetof(struct enroll, s)));
}

static void
timed_out(struct net_session *s)
{
	cli_error("no answer from the server in time");
}

static double
lowest_confidence(const struct om_autolandmarks *a)
{
	double m = 1;

	for (int id = 0; id < OM_LANDMARK_COUNT; id++)
		if (om_landmark_is_enrolled(id))
			m = fmin(m, a->confidence[id]);
	return m;
}

/*
 * --mesh: the scan (EXR bytes in *scan) and its landmarks (*lm: given, or
 * proposed) made from a mesh, the preview and the copies written.
 */
static int
from_mesh(const char *mesh_path, const char *texture,
	  struct om_import_params *ip, const char *model_path,
	  const char *preview, const char *scan_out, const char *lm_out,
	  char **scan, size_t *scan_len, char **lm, size_t *lm_len)
{
	struct om_import_mesh *mesh = NULL;
	struct om_import_texture tex;
	struct cli_image img = { 0, 0, NULL };
	struct om_head h = { 0 };
	struct om_landmarks given;
	struct om_ict_model ft = { 0 };
	struct om_model *model = NULL;
	const struct om_landmarks *use;
	char *buf = NULL, comment[512];
	size_t len = 0;
	void *exr = NULL;
	int ret = -EINVAL;

	if (om_file_read(mesh_path, (size_t)1 << 30, &buf, &len,
			 &cli_log) < 0 ||
	    om_import_parse(buf, len, mesh_path, OM_IMPORT_AUTO, &mesh,
			    &cli_log) < 0)
		goto out;
	if (texture && cli_texture_read(texture, &img, &tex, ip) < 0)
		goto out;
	if (!*lm && om_ict_model_load(cli_data_path("third_party/ict-facekit"),
				      &ft, &cli_log) < 0)
		goto out;
	if (om_import_head(mesh, ip, *lm ? NULL : &ft.t, &h, &cli_log) < 0)
		goto out;
	if (*lm) {
		if (om_landmarks_parse(*lm, *lm_len, "--landmarks",
				       OM_NEED_ENROLLED, &given, &cli_log) < 0)
			goto out;
		use = &given;
	} else {
		fprintf(stderr, "omote enroll: landmarks proposed (face model "
			"residual %.2f mm; lowest confidence %.2f)\n",
			h.proposal.rms_mm, lowest_confidence(&h.proposal));
		snprintf(comment, sizeof(comment), "proposed by omote enroll "
			 "--mesh %s (face model residual %.2f mm)", mesh_path,
			 h.proposal.rms_mm);
		if (om_autolandmarks_format(&h.proposal, comment, lm,
					    lm_len) < 0)
			goto out;
		use = &h.proposal.lm;
	}
	if (preview) {
		if (!model_path)
			model_path = cli_data_path(OM_MODEL_DEFAULT_FILE);
		model = malloc(sizeof(*model));
		if (!model || om_model_read_file(model_path, model,
						 &cli_log) < 0 ||
		    cli_preview_enrolment(preview, h.scan, use, model,
					  &cli_log) < 0) {
			cli_error("%s: the preview could not be made", preview);
			goto out;
		}
	}
	if (om_exr_encode(h.scan, NULL, &exr, scan_len, &cli_log) < 0)
		goto out;
	if (*scan_len > MAX_UPLOAD) {
		cli_error("%s: the scan is %zu bytes, above the server's %u",
			  mesh_path, *scan_len, MAX_UPLOAD);
		goto out;
	}
	if ((scan_out && om_exr_write_file(scan_out, h.scan, NULL,
					   &cli_log) < 0) ||
	    (lm_out && om_file_write(lm_out, *lm, *lm_len, &cli_log) < 0))
		goto out;
	*scan = exr;
	exr = NULL;
	ret = 0;
out:
	free(exr);
	free(buf);
	free(img.rgb);
	free(model);
	om_head_fini(&h);
	om_ict_model_fini(&ft);
	om_import_mesh_destroy(mesh);
	return ret;
}

int
cmd_enroll(int argc, char **argv)
{
	const char *url = NULL, *avatar = NULL, *scan_path = NULL,
		   *lm_path = NULL, *domain = "image", *model_path = NULL,
		   *admin_file = NULL, *mesh_path = NULL, *texture = NULL,
		   *preview = NULL, *scan_out = NULL, *lm_out = NULL;
	struct om_import_params ip;
	struct wsc_conn_opts co = { .path = "/v1/admin" };
	char admin[NET_TOKEN_MAX + 1], *scan = NULL, *lm = NULL, *model = NULL;
	size_t scan_len = 0, lm_len = 0, model_len = 0;
	/* Ctrl-C stops at once: closing would wait out the upload */
	struct enroll e = { .s = { .tick_ms = 200, .interrupt_status = 1,
				   .retry_after_open = true,
				   .interrupt_stops = true, .tick_fn = tick,
				   .timed_out = timed_out } };
	struct om_scan *check;
	double timeout = 300;
	int status = 1;
	const struct opt opts[] = {
		OPT_STR("url", &url),
		OPT_STR("avatar", &avatar),
		OPT_AVATAR_FILES(&scan_path, &lm_path, &model_path),
		OPT_STR("domain", &domain),
		OPT_STR("admin-token-file", &admin_file),
		OPT_POSITIVE("timeout", &timeout, "must be positive"),
		OPT_STR("mesh", &mesh_path),
		OPT_STR("texture", &texture),
		OPT_YES("flip-v", &ip.flip_v),
		OPT_POSITIVE("units", &ip.mm_per_unit,
			     "must be a positive number"),
		OPT_AXIS(&ip),
		OPT_YAW(&ip),
		OPT_STR("preview", &preview),
		OPT_STR("scan-out", &scan_out),
		OPT_STR("landmarks-out", &lm_out),
	};

	om_import_params_init(&ip);
	ip.mm_per_unit = 0;	/* guessed unless given */
	if (OPTS_PARSE(argc, argv, opts, usage, &status))
		return status;
	if (optind < argc || !url || !avatar || !!scan_path == !!mesh_path ||
	    (scan_path && !lm_path)) {
		usage(stderr);
		return 2;
	}
	if (!mesh_path && (texture || preview || scan_out || lm_out)) {
		cli_error("--texture, --preview, --scan-out and --landmarks-out "
			  "go with --mesh");
		return 2;
	}
	if (net_check_avatar(avatar) < 0)
		return 2;
	if (strcmp(domain, "image") && strcmp(domain, "cartesian")) {
		cli_error("--domain: '%s' is not image or cartesian", domain);
		return 2;
	}
	if (net_admin_token(admin_file, admin, sizeof(admin)) < 0)
		return 2;
	if ((model_path && om_file_read(model_path, 4u << 20, &model,
					&model_len, &cli_log) < 0) ||
	    (lm_path && om_file_read(lm_path, 1u << 20, &lm, &lm_len,
				     &cli_log) < 0))
		goto out;
	if (mesh_path) {
		if (from_mesh(mesh_path, texture, &ip, model_path, preview,
			      scan_out, lm_out, &scan, &scan_len, &lm,
			      &lm_len) < 0)
			goto out;
	} else {
		if (om_file_read(scan_path, MAX_UPLOAD, &scan, &scan_len,
				 &cli_log) < 0)
			goto out;
		/* refuse a broken scan here rather than after uploading it */
		if (om_exr_decode(scan, scan_len, scan_path, &check,
				  &cli_log) < 0)
			goto out;
		om_scan_destroy(check);
	}

	if (request_id(e.request_id, sizeof(e.request_id)) < 0)
		goto out;
	e.msg = (struct net_enroll){ admin, avatar, scan, scan_len, lm, domain,
				     model, e.request_id };
	e.tty = cli_stderr_is_tty();
	co.url = url;
	co.max_queue = 4;
	co.reconnect = true;	/* within --timeout; the request id makes a
				 * retried Enroll safe */
	if (wsc_create(&e.s.ws) < 0)
		goto out;
	status = net_session_run(&e.s, &co, &ops, &e, timeout);
	if (status != 2)	/* the tokens came, deadline or not */
		status = e.got ? 0 : 1;
	wsc_destroy(e.s.ws);
out:
	free(scan);
	free(lm);
	free(model);
	return status;
}
