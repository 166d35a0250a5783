/*
 * Propose on /v1/admin (see propose.h): a head mesh or a scan made ready to
 * enrol, its landmarks proposed (core/autolandmarks.h through
 * om_import_head) or given ones checked, the six expressions previewed
 * (core/preview.h). The work runs on the worker pool as bulk work; the
 * service thread only validates the fields, copies the bytes and sends the
 * packed Proposal.
 */
#include "config.h"

#include <errno.h>
#include <malloc.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/color.h"
#include "core/exr.h"
#include "core/import.h"
#include "core/layout.h"
#include "core/mem.h"
#include "core/preview.h"
#include "envelope.h"
#include "fcodec.h"
#include "log.h"
#include "propose.h"
#include "session.h"
#include "worker.h"

#define NAME_MAX_LEN 128
#define TEXTURE_MAX 8192
#define UNITS_MAX_MM 10000.0
#define PREVIEW_WIDTH 160	/* pixels across each expression picture */
#define JPEG_QUALITY 90

/*
 * The face model the proposals fit, loaded by the first Propose that needs
 * it (tens of MB of xz read once; servers that never propose skip it) and
 * then shared read-only by every worker.
 */
static pthread_mutex_t ict_lock = PTHREAD_MUTEX_INITIALIZER;
static struct om_ict_model ict;
static int ict_rc = 1;		/* 1: not tried yet */
static char ict_error[256];

static int
face_model(const char *data_dir, const struct om_face_template **t,
	   char *msg, size_t msg_len)
{
	struct srv_core_log cl;
	char dir[4096];
	int rc;

	pthread_mutex_lock(&ict_lock);
	if (ict_rc == 1) {
		srv_core_log_init(&cl, "face model");
		snprintf(dir, sizeof(dir), "%s/third_party/ict-facekit",
			 data_dir);
		ict_rc = om_ict_model_load(dir, &ict, &cl.log);
		snprintf(ict_error, sizeof(ict_error), "%s", cl.first_error);
	}
	rc = ict_rc;
	if (rc < 0)
		snprintf(msg, msg_len, "the server's face model could not be "
			 "loaded: %s", ict_error);
	pthread_mutex_unlock(&ict_lock);
	*t = &ict.t;
	return rc;
}

struct propose_job {
	struct srv_job job;
	struct srv *srv;
	uint64_t session;
	uint8_t *file, *texture;	/* one allocation: texture follows */
	size_t file_len;
	char name[NAME_MAX_LEN + 1];
	char *landmarks;
	bool previews, flip_v;
	uint32_t tw, th;
	double units;
	size_t held;		/* bytes counted in srv.enroll_bytes */
	/* the answer, made on the worker */
	struct srv_msg *reply;
	int code;
	char msg[512];
};

/* An OpenEXR file starts with its magic number, 76 2f 31 01. */
static bool
is_exr(const uint8_t *b, size_t n)
{
	return n >= 4 && b[0] == 0x76 && b[1] == 0x2f && b[2] == 0x31 &&
	       b[3] == 0x01;
}

static int
refuse(struct propose_job *j, int code, const char *why)
{
	j->code = code;
	snprintf(j->msg, sizeof(j->msg), "%s: %s", j->name,
		 why[0] ? why : "refused");
	return -EINVAL;
}

/* A baseline JPEG of w x h sRGB pixels. */
static int
jpeg(const uint8_t *rgb, int w, int h, ProtobufCBinaryData *out)
{
	struct om_fcodec_image img = { (uint32_t)w, (uint32_t)h, NULL,
				       (uint8_t *)rgb };
	struct om_fcodec_rect r = { 0, 0, (uint32_t)w, (uint32_t)h };

	return om_fcodec_rgb_pack(&img, &r, JPEG_QUALITY, &out->data,
				  &out->len, NULL);
}

/* What Proposal.scan, image and range carry: the scan as made. */
static int
pack_scan(const struct om_scan *s, Omote__V1__Proposal *p)
{
	size_t n = (size_t)s->cols * (size_t)s->rows;
	uint8_t *rgb = malloc(3 * n);
	int rc;

	if (!rgb)
		return -ENOMEM;
	for (size_t i = 0; i < 3 * n; i++)
		rgb[i] = om_srgb8(s->rgb[i]);
	rc = jpeg(rgb, s->cols, s->rows, &p->image);
	free(rgb);
	if (rc < 0)
		return rc;
	p->range.data = malloc(n * sizeof(float));
	if (!p->range.data)
		return -ENOMEM;
	memcpy(p->range.data, s->range, n * sizeof(float));
	p->range.len = n * sizeof(float);
	p->cols = (uint32_t)s->cols;
	p->rows = (uint32_t)s->rows;
	p->pitch_mm = (float)s->pitch;
	p->top_y_mm = (float)s->top_y;
	return om_exr_encode(s, NULL, (void **)&p->scan.data, &p->scan.len,
			     NULL);
}

/* The 11 enrolled points as ProposedPoints and as a landmark TSV. */
static int
pack_points(const struct om_landmarks *lm, const double *confidence,
	    const struct om_autolandmarks *a, Omote__V1__Proposal *p,
	    Omote__V1__ProposedPoint *pts, Omote__V1__ProposedPoint **ptr)
{
	size_t n = 0;

	for (int id = 0; id < OM_LANDMARK_COUNT; id++) {
		if (!om_landmark_is_enrolled(id))
			continue;
		omote__v1__proposed_point__init(&pts[n]);
		pts[n].index = (uint32_t)id + 1;
		pts[n].name = (char *)om_landmark_info(id)->name;
		pts[n].col = lm->p[id][0];
		pts[n].row = lm->p[id][1];
		pts[n].confidence = confidence ? (float)confidence[id] : 1.0f;
		ptr[n] = &pts[n];
		n++;
	}
	p->n_points = n;
	p->points = ptr;
	if (a) {
		size_t len;

		return om_autolandmarks_format(a, "proposed by omote-server",
					       &p->landmarks, &len);
	}
	return 0;
}

static double
now_ms(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

static int
work(struct propose_job *j, Omote__V1__Proposal *p,
     Omote__V1__ProposedPoint *pts, Omote__V1__ProposedPoint **ptr,
     struct om_preview *pv)
{
	const struct om_face_template *t = NULL;
	struct srv_core_log cl;
	struct om_import_mesh *mesh = NULL;
	struct om_head h = { 0 };
	struct om_scan *scan = NULL;
	struct om_landmarks given;
	const struct om_landmarks *lm;
	int rc;

	srv_core_log_init(&cl, "propose");
	if (!j->landmarks && face_model(j->srv->opt.data_dir, &t, j->msg,
					sizeof(j->msg)) < 0) {
		j->code = OMOTE__V1__ERROR_CODE__INTERNAL;
		return -ENOENT;
	}
	if (is_exr(j->file, j->file_len)) {
		rc = om_exr_decode(j->file, j->file_len, j->name, &scan,
				   &cl.log);
		if (rc == 0)
			rc = om_holes_fill(scan, 0, NULL, &h.holes, &cl.log);
		if (rc == 0 && t)
			rc = om_autolandmarks_propose(scan, t, &h.proposal,
						      &cl.log);
		h.scan = scan;
		h.proposed = t != NULL;
	} else {
		struct om_import_params ip;
		struct om_import_texture tex = { (int)j->tw, (int)j->th,
						 j->texture };

		om_import_params_init(&ip);
		ip.mm_per_unit = j->units;
		ip.flip_v = j->flip_v;
		ip.texture = j->texture ? &tex : NULL;
		rc = om_import_parse(j->file, j->file_len, j->name,
				     OM_IMPORT_AUTO, &mesh, &cl.log);
		if (rc == 0)
			rc = om_import_head(mesh, &ip, t, &h, &cl.log);
		om_import_mesh_destroy(mesh);
	}
	if (rc < 0) {
		rc = refuse(j, rc == -ENOMEM ? OMOTE__V1__ERROR_CODE__INTERNAL :
			    OMOTE__V1__ERROR_CODE__BAD_SCAN, rc == -ENOMEM ?
			    "out of memory" : cl.first_error);
		goto out;
	}
	if (j->landmarks) {
		rc = om_landmarks_parse(j->landmarks, strlen(j->landmarks),
					"Propose.landmarks", OM_NEED_ENROLLED,
					&given, &cl.log);
		if (rc == 0 && given.kind != OM_LANDMARKS_IMAGE) {
			snprintf(cl.first_error, sizeof(cl.first_error),
				 "Propose.landmarks: expected image landmarks "
				 "(index name col row)");
			rc = -EINVAL;
		}
		if (rc == 0)
			rc = om_landmarks_check_grid(&given, h.scan->cols,
						     h.scan->rows,
						     "Propose.landmarks",
						     &cl.log);
		if (rc < 0) {
			j->code = OMOTE__V1__ERROR_CODE__BAD_LANDMARKS;
			snprintf(j->msg, sizeof(j->msg), "%s",
				 cl.first_error);
			goto out;
		}
		lm = &given;
		p->landmarks = strdup(j->landmarks);
		rc = p->landmarks ? pack_points(lm, NULL, NULL, p, pts, ptr) :
			-ENOMEM;
	} else {
		lm = &h.proposal.lm;
		p->rms_mm = h.proposal.rms_mm;
		p->coverage = h.proposal.coverage;
		p->holes_filled = (uint32_t)h.holes.filled;
		p->mm_per_unit = h.mm_per_unit;
		rc = pack_points(lm, h.proposal.confidence, &h.proposal, p,
				 pts, ptr);
		if (rc == 0)
			rc = pack_scan(h.scan, p);
	}
	if (rc == 0 && j->previews) {
		const struct om_model *model = j->srv->have_model ?
			&j->srv->model : NULL;

		if (!model) {
			rc = -ENOENT;
			j->code = OMOTE__V1__ERROR_CODE__INTERNAL;
			snprintf(j->msg, sizeof(j->msg), "no previews: the "
				 "server has no default expression model");
			goto out;
		}
		rc = om_preview_expressions(h.scan, lm, model, PREVIEW_WIDTH,
					    pv, &cl.log);
		if (rc < 0 && rc != -ENOMEM) {
			refuse(j, OMOTE__V1__ERROR_CODE__BAD_LANDMARKS,
			       cl.first_error);
			goto out;
		}
		p->previews = calloc(OM_EXPR_COUNT, sizeof(*p->previews));
		if (!p->previews)
			rc = -ENOMEM;
		for (int e = 0; rc == 0 && e < OM_EXPR_COUNT; e++) {
			rc = jpeg(pv->rgb[e], pv->width, pv->height,
				  &p->previews[e]);
			if (rc == 0)
				p->n_previews++;
		}
	}
	if (rc < 0) {
		j->code = OMOTE__V1__ERROR_CODE__INTERNAL;
		snprintf(j->msg, sizeof(j->msg), "out of memory");
	}
out:
	om_head_fini(&h);
	return rc;
}

static void
propose_run(struct srv_job *job, struct srv_ring *ring)
{
	struct propose_job *j = (struct propose_job *)job;
	Omote__V1__Envelope env = OMOTE__V1__ENVELOPE__INIT;
	Omote__V1__Proposal p = OMOTE__V1__PROPOSAL__INIT;
	Omote__V1__ProposedPoint pts[OM_LANDMARK_COUNT],
		*ptr[OM_LANDMARK_COUNT];
	struct om_preview pv = { 0 };
	double t0 = now_ms();

	(void)ring;
	if (work(j, &p, pts, ptr, &pv) == 0) {
		p.propose_ms = now_ms() - t0;
		env.msg_case = OMOTE__V1__ENVELOPE__MSG_PROPOSAL;
		env.proposal = &p;
		j->reply = srv_codec_pack(&env);
		if (!j->reply) {
			j->code = OMOTE__V1__ERROR_CODE__INTERNAL;
			snprintf(j->msg, sizeof(j->msg), "out of memory");
		}
	}
	om_preview_fini(&pv);
	if (p.landmarks != protobuf_c_empty_string)
		free(p.landmarks);
	OM_FREE_ALL(p.scan.data, p.image.data, p.range.data);
	for (size_t e = 0; e < p.n_previews; e++)
		free(p.previews[e].data);
	free(p.previews);
	malloc_trim(0);		/* hundreds of MB of warp go back */
}

static void
job_free(struct propose_job *j)
{
	srv_msg_unref(j->reply);
	OM_FREE_ALL(j->file, j->landmarks, j);
}

static void
propose_done(struct srv_job *job)
{
	struct propose_job *j = (struct propose_job *)job;
	struct srv_session *ss = srv_session_find(j->srv, j->session);

	if (ss) {
		ss->state = SRV_SESSION_ACTIVE;
		if (job->cancelled)
			srv_session_error(ss,
					  OMOTE__V1__ERROR_CODE__SHUTTING_DOWN,
					  true, "shutting down");
		else if (j->reply) {
			srv_info("session %llu: proposal for %s in %.0f ms "
				 "(%zu bytes)", (unsigned long long)ss->id,
				 j->name, job->seconds * 1e3, j->reply->len);
			srv_session_send(ss, j->reply);
			j->reply = NULL;
		} else
			srv_session_error(ss, j->code, false, "%s", j->msg);
	}
	j->srv->enroll_bytes -= j->held;
	job_free(j);
}

/* The fields, checked before anything is copied; false after an Error. */
static bool
fields_ok(struct srv_session *ss, const Omote__V1__Propose *m)
{
	const char *e = NULL;
	int code = OMOTE__V1__ERROR_CODE__BAD_MESSAGE;
	char why[200];

	if (!m->file.len) {
		e = "Propose.file is empty: expected a head mesh (glb, OBJ, "
		    "PLY, VTK) or an OpenEXR scan";
		code = OMOTE__V1__ERROR_CODE__BAD_SCAN;
	} else if (strlen(m->name) > NAME_MAX_LEN) {
		snprintf(why, sizeof(why), "Propose.name is %zu bytes; at "
			 "most %d", strlen(m->name), NAME_MAX_LEN);
		e = why;
	} else if (!isfinite(m->units_mm) || m->units_mm < 0 ||
		   m->units_mm > UNITS_MAX_MM) {
		snprintf(why, sizeof(why), "Propose.units_mm %g: expected 0 "
			 "(found from the head) or mm per unit up to %g",
			 m->units_mm, UNITS_MAX_MM);
		e = why;
	} else if ((m->texture_rgb.len || m->texture_width ||
		    m->texture_height) &&
		   (m->texture_width < 1 || m->texture_width > TEXTURE_MAX ||
		    m->texture_height < 1 || m->texture_height > TEXTURE_MAX ||
		    m->texture_rgb.len != (size_t)m->texture_width *
		    m->texture_height * 3)) {
		snprintf(why, sizeof(why), "Propose.texture_rgb is %zu bytes "
			 "for texture_width %u x texture_height %u: expected "
			 "width x height x 3, each 1 .. %d", m->texture_rgb.len,
			 m->texture_width, m->texture_height, TEXTURE_MAX);
		e = why;
	} else if (m->texture_rgb.len && is_exr(m->file.data, m->file.len)) {
		e = "Propose.texture_rgb goes with a mesh; Propose.file is an "
		    "OpenEXR scan, which has its colour";
	}
	if (e)
		srv_session_error(ss, code, false, "%s", e);
	return !e;
}

void
srv_propose(struct srv_session *ss, const Omote__V1__Propose *m)
{
	struct srv *s = ss->srv;
	struct propose_job *j;

	if (!fields_ok(ss, m))
		return;
	j = calloc(1, sizeof(*j));
	if (!j)
		abort();
	j->file = malloc(m->file.len + m->texture_rgb.len);
	j->landmarks = m->landmarks[0] ? strdup(m->landmarks) : NULL;
	if (!j->file || (m->landmarks[0] && !j->landmarks)) {
		job_free(j);
		srv_session_error(ss, OMOTE__V1__ERROR_CODE__INTERNAL, false,
				  "out of memory");
		return;
	}
	memcpy(j->file, m->file.data, m->file.len);
	j->file_len = m->file.len;
	if (m->texture_rgb.len) {
		j->texture = j->file + m->file.len;
		memcpy(j->texture, m->texture_rgb.data, m->texture_rgb.len);
	}
	j->tw = m->texture_width;
	j->th = m->texture_height;
	snprintf(j->name, sizeof(j->name), "%s",
		 m->name[0] ? m->name : "Propose.file");
	j->previews = m->previews;
	j->flip_v = m->flip_v;
	j->units = m->units_mm;
	/* with the receive buffers, bounded by --max-enroll-total */
	j->held = m->file.len + m->texture_rgb.len + strlen(m->landmarks);
	s->enroll_bytes += j->held;
	j->srv = s;
	j->session = ss->id;
	j->job.run = propose_run;
	j->job.done = propose_done;
	j->job.bulk = true;	/* running avatars keep a worker */
	ss->state = SRV_SESSION_BUSY;
	ss->path_id[0] = '\0';	/* no avatar: busy() matches none */
	srv_info("session %llu: proposing for %s (%zu bytes%s)",
		 (unsigned long long)ss->id, j->name, j->file_len,
		 j->previews ? ", previews" : "");
	srv_pool_submit(s->pool, &j->job);
}
