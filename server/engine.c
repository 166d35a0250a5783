/*
 * Profile bytes -> core objects (scan, landmarks, model, the view mesh and
 * its subset warp, and on demand the full-grid warp for FRAME) -> the
 * quantised outputs of the wire: range in SRV_RANGE_UNIT_MM steps, sRGB
 * 8-bit colour, mesh displacements in SRV_MESH_UNIT_MM steps.
 */
#include "config.h"

#include <errno.h>
#include <immintrin.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/basis.h"
#include "core/color.h"
#include "core/crease.h"
#include "core/eyeball.h"
#include "core/exr.h"
#include "core/folds.h"
#include "core/holes.h"
#include "core/landmarks.h"
#include "core/mem.h"
#include "core/mesh.h"
#include "core/model.h"
#include "core/warp.h"

#include "engine.h"
#include "log.h"
#include "omote.pb-c.h"

struct srv_engine {
	struct om_scan *scan;		/* decoded; freed once the view warp
					   holds its copy */
	const struct om_scan *neutral;	/* the view warp's copy */
	struct om_landmarks lm;		/* for the full warp, built later */
	struct om_model model;
	struct om_warp *warp;		/* subset warp at the view mesh */
	struct om_warp *full;		/* full grid for FRAME, or NULL */
	unsigned full_gen;		/* bumped by each srv_engine_full_set */
	enum om_domain domain;
	struct om_mesh *core_mesh;	/* view mesh; fields below point in */
	size_t nv, nt;
	uint32_t *pixel;		/* V: pixel index of each vertex */
	float *position, *uv;		/* V x 3, V x 2 */
	uint32_t *index;		/* T x 3 */
	size_t region_n;
	int32_t *region_vertex;		/* region i -> mesh vertex, -1 none */
	uint8_t *texture;		/* cols x rows x 3 sRGB */
	float *basis;			/* 6 x V x 3 */
	float *psi;			/* V x points, COEFFS */
	double s_c, s_r;
	/* the closed eyes FRAME opens (core/eyeball.h) and their lift rows,
	 * n_eyes x OM_EYE_LIFTS x points, for COEFFS */
	struct om_eye eyes[2];
	int n_eyes;
	float *eye_rows;
	/* the neutral slit's row and the lip's colour (3, -1 for none) per
	 * column slit_c0 .. + slit_n - 1 (slit_n 0: no slit), MeshInit.slit */
	int slit_c0, slit_n;
	float *slit_row, *slit_rgb;
	struct om_crease crease;	/* MeshInit.crease (n_eyes 0: none) */
	/* MeshInit.chin: the chin tip's neutral pixel and drop at weight 1
	 * of each expression (chin_on false: none) */
	bool chin_on;
	float chin_px[2], chin_drop[OM_EXPR_COUNT];
};

struct srv_synth {
	const struct srv_engine *e;
	int points;			/* e->warp's: read per frame, kept here
					 * (e and its warp are cold by then) */
	struct om_synth *synth;		/* of the view warp */
	struct om_synth *full;		/* of e->full, or NULL */
	unsigned full_gen;		/* e->full_gen it was made for */
	struct om_scan *out;
	bool folds_on;			/* srv_synth_set_folds */
	struct om_folds *folds;		/* of e->full, made with full */
};

/* --- sRGB ---------------------------------------------------------- */

#define SRGB_LUT 4096
static uint8_t srgb_lut[SRGB_LUT + 1];
static int32_t srgb_lut32[SRGB_LUT + 1];	/* the same, for AVX2 gathers */
static pthread_once_t srgb_once = PTHREAD_ONCE_INIT;

static void
srgb_init(void)
{
	for (int i = 0; i <= SRGB_LUT; i++) {
		srgb_lut[i] = om_srgb8((double)i / SRGB_LUT);
		srgb_lut32[i] = srgb_lut[i];
	}
}

static uint8_t
to_srgb(float l)
{
	if (!(l > 0))	/* also NaN */
		return 0;
	if (l >= 1)
		return 255;
	return srgb_lut[(int)(l * SRGB_LUT + 0.5f)];
}

static uint16_t
quant_range(float rho)
{
	float q;

	if (!om_range_valid(rho))
		return 0;
	q = rho / SRV_RANGE_UNIT_MM + 0.5f;
	return q >= 65535 ? 65535 : q < 1 ? 1 : (uint16_t)q;
}

static int16_t
quant_mesh(float d)
{
	float q = d / SRV_MESH_UNIT_MM;

	if (!(q == q))
		return 0;
	q = q < 0 ? q - 0.5f : q + 0.5f;
	return q >= 32767 ? 32767 : q <= -32767 ? -32767 : (int16_t)q;
}

/*
 * quant_range and to_srgb, 16 range and 32 colour values a step: the same
 * float operations (a division, not a multiplication by the reciprocal;
 * no FMA), so the same bytes. MAXPS gives its second operand for NaN, as
 * the portable comparisons do.
 */
__attribute__((target("avx2"))) static void
quantise_avx2(const float *rho, const float *lin, size_t n, uint16_t *range,
	      uint8_t *rgb)
{
	const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1);
	const __m256 unit = _mm256_set1_ps(SRV_RANGE_UNIT_MM);
	const __m256 half = _mm256_set1_ps(0.5f), big = _mm256_set1_ps(1e30f);
	const __m256 top = _mm256_set1_ps(65535);
	const __m256 lut = _mm256_set1_ps(SRGB_LUT);
	const __m256i order = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);
	size_t i = 0;

	for (; i + 16 <= n; i += 16) {
		__m256i q[2];

		for (int h = 0; h < 2; h++) {
			__m256 r = _mm256_loadu_ps(rho + i + 8 * h);
			__m256 ok = _mm256_and_ps(
				_mm256_cmp_ps(r, zero, _CMP_GT_OQ),
				_mm256_cmp_ps(r, big, _CMP_LT_OQ));
			__m256 v = _mm256_add_ps(_mm256_div_ps(r, unit), half);

			v = _mm256_max_ps(_mm256_min_ps(v, top), one);
			q[h] = _mm256_and_si256(_mm256_cvttps_epi32(v),
						_mm256_castps_si256(ok));
		}
		/* packus works per 128-bit lane: 0xd8 puts the quads back */
		_mm256_storeu_si256((__m256i *)(range + i),
				    _mm256_permute4x64_epi64(
					_mm256_packus_epi32(q[0], q[1]), 0xd8));
	}
	for (; i < n; i++)
		range[i] = quant_range(rho[i]);
	n *= 3;
	for (i = 0; i + 32 <= n; i += 32) {
		__m256i g[4], p;

		for (int k = 0; k < 4; k++) {
			__m256 l = _mm256_loadu_ps(lin + i + 8 * k);

			l = _mm256_min_ps(_mm256_max_ps(l, zero), one);
			g[k] = _mm256_i32gather_epi32(srgb_lut32,
				_mm256_cvttps_epi32(_mm256_add_ps(
					_mm256_mul_ps(l, lut), half)), 4);
		}
		/* per lane again: `order` puts the dwords back */
		p = _mm256_packus_epi16(_mm256_packs_epi32(g[0], g[1]),
					_mm256_packs_epi32(g[2], g[3]));
		_mm256_storeu_si256((__m256i *)(rgb + i),
				    _mm256_permutevar8x32_epi32(p, order));
	}
	for (; i < n; i++)
		rgb[i] = to_srgb(lin[i]);
}

void
srv_engine_quantise(const float *rho, const float *lin, size_t n,
		    uint16_t *range, uint8_t *rgb, bool simd)
{
	pthread_once(&srgb_once, srgb_init);
	if (simd && __builtin_cpu_supports("avx2")) {
		quantise_avx2(rho, lin, n, range, rgb);
		return;
	}
	for (size_t i = 0; i < n; i++)
		range[i] = quant_range(rho[i]);
	for (size_t i = 0; i < 3 * n; i++)
		rgb[i] = to_srgb(lin[i]);
}

/* Once a frame for FRAME: 1.4 ms portable, 0.3 with AVX2 (demo avatar). */
static void
quantise_frame(const struct om_scan *s, uint16_t *range, uint8_t *rgb)
{
	srv_engine_quantise(s->range, s->rgb, (size_t)s->cols * (size_t)s->rows,
			    range, rgb, true);
}

/* --- creation ---------------------------------------------------------- */

static int
fail(int rc, int code, int *codep, char *msg, size_t len,
     const char *first, const char *what)
{
	size_t n = strlen(what);

	*codep = code;
	/* core's message may already start with the source, "scan: ..." */
	if (!strncmp(first, what, n) && first[n] == ':')
		snprintf(msg, len, "%s", first);
	else
		snprintf(msg, len, "%s%s%s", what, first[0] ? ": " : "",
			 first);
	return rc < 0 ? rc : -EINVAL;
}

static int
copy_core_mesh(struct srv_engine *e)
{
	const struct om_mesh *m = e->core_mesh;
	const uint32_t *reg = om_warp_region(e->warp);
	size_t nreg = om_warp_region_size(e->warp), j = 0;

	e->nv = m->vertex_count;
	e->nt = m->triangle_count;
	e->pixel = m->pixel;
	e->position = m->position;
	e->uv = m->uv;
	e->index = m->index;
	e->region_n = nreg;
	e->region_vertex = malloc(nreg * sizeof(*e->region_vertex) + 1);
	if (!e->region_vertex)
		return -ENOMEM;
	/* Both lists ascend by pixel index: one merge. */
	for (size_t i = 0; i < nreg; i++) {
		while (j < e->nv && m->pixel[j] < reg[i])
			j++;
		e->region_vertex[i] = j < e->nv && m->pixel[j] == reg[i] ?
			(int32_t)j : -1;
	}
	return 0;
}

/* COEFFS: the view warp's Psi rows put at their mesh vertices. */
static int
copy_psi(struct srv_engine *e)
{
	const size_t n = (size_t)om_warp_point_count(e->warp);
	float *reg = malloc(e->region_n * n * sizeof(*reg) + 1);
	int rc;

	e->psi = calloc(e->nv * n + 1, sizeof(*e->psi));
	if (!reg || !e->psi) {
		free(reg);
		return -ENOMEM;
	}
	rc = om_warp_psi_rows(e->warp, reg);
	for (size_t i = 0; rc == 0 && i < e->region_n; i++)
		if (e->region_vertex[i] >= 0)
			memcpy(e->psi + (size_t)e->region_vertex[i] * n,
			       reg + i * n, n * sizeof(*reg));
	free(reg);
	om_warp_scales(e->warp, &e->s_c, &e->s_r);
	if (rc < 0)
		return rc;
	/* the closed eyes: a COEFFS viewer computes their lifts from alpha */
	e->n_eyes = om_warp_closed_eyes(e->warp, e->eyes);
	e->eye_rows = calloc((size_t)OM_EYE_LIFTS * 2 * n + 1,
			     sizeof(*e->eye_rows));
	if (!e->eye_rows)
		return -ENOMEM;
	for (int k = 0; k < e->n_eyes; k++)
		if (om_eye_lift_rows(e->warp, &e->eyes[k], e->eye_rows +
				     (size_t)k * OM_EYE_LIFTS * n) < 0) {
			/* no range at its lash line: FRAME paints none */
			memmove(&e->eyes[k], &e->eyes[k + 1],
				(size_t)(e->n_eyes - k - 1) *
					sizeof(e->eyes[0]));
			e->n_eyes--;
			k--;
		}
	return 0;
}

/* MeshInit.slit: the view warp's neutral slit and lip colour at each
 * column of its bounding box (core/warp.h, FRAME's). */
static int
copy_slit(struct srv_engine *e)
{
	double box[4];
	int c0, c1;

	if (!om_warp_slit_box(e->warp, box))
		return 0;
	c0 = (int)fmax(floor(box[0]), 0.0);
	c1 = (int)fmin(ceil(box[2]), om_warp_scan(e->warp)->cols - 1.0);
	if (c1 <= c0)
		return 0;
	e->slit_row = malloc((size_t)(c1 - c0 + 1) * sizeof(float));
	e->slit_rgb = malloc((size_t)(c1 - c0 + 1) * 3 * sizeof(float));
	if (!e->slit_row || !e->slit_rgb)
		return -ENOMEM;
	e->slit_c0 = c0;
	e->slit_n = c1 - c0 + 1;
	for (int k = 0; k < e->slit_n; k++) {
		float *rgb = e->slit_rgb + k * 3;

		e->slit_row[k] = (float)om_warp_slit_row(e->warp, c0 + k);
		if (!om_warp_lip_rgb(e->warp, c0 + k, rgb))
			rgb[0] = rgb[1] = rgb[2] = -1.0f;
	}
	return 0;
}

/* MeshInit.chin: the chin tip's neutral pixel and its drop at weight 1
 * of each expression (FRAME's jaw_mm, core/warp/teeth.c: the target's row
 * move times s_r, linear in the weights). Only with a slit: FRAME draws
 * teeth only there. */
static int
copy_chin(struct srv_engine *e, const struct om_log *log)
{
	const struct om_scan *scan = om_warp_scan(e->warp);
	double src[OM_POINT_MAX][3], dst[OM_POINT_MAX][3], img[OM_POINT_MAX][2];
	double s_c, s_r;
	bool image = om_warp_params(e->warp)->domain == OM_DOMAIN_IMAGE;
	int i = OM_LM_CHIN_TIP;

	if (e->slit_n <= 0)
		return 0;
	om_warp_scales(e->warp, &s_c, &s_r);
	for (int k = 0; k < OM_EXPR_COUNT; k++) {
		double w[OM_EXPR_COUNT] = { 0 };
		int rc;

		w[k] = 1;
		rc = om_warp_points(e->warp, w, src, dst, log);
		if (rc < 0)
			return rc;
		/* image: (c s_c, r s_r, rho); cartesian: xyz, rows down y */
		e->chin_drop[k] = (float)(image ? dst[i][1] - src[i][1] :
					  (src[i][1] - dst[i][1]) * s_r /
						  scan->pitch);
	}
	om_warp_source_pixels(e->warp, img);
	e->chin_px[0] = (float)img[i][0];
	e->chin_px[1] = (float)img[i][1];
	e->chin_on = true;
	return 0;
}

/*
 * The view mesh and its subset warp: a warp of no pixels gives the grid's
 * slit and quads to build the mesh from (some 20 ms: no kernel is
 * evaluated), then the warp of the mesh's vertices only.
 */
static int
build_view(struct srv_engine *e, size_t view_vertices,
	   const struct om_log *log)
{
	static const uint32_t none[1];
	struct om_warp_params params;
	struct om_warp *geo = NULL;
	int rc;

	om_warp_params_default(&params);
	params.domain = e->domain;
	params.pixels = none;
	params.pixel_count = 0;
	rc = om_warp_create(e->scan, &e->lm, &e->model, &params, &geo, log);
	if (rc == 0)
		rc = om_basis_view_mesh_create(geo, view_vertices,
					       &e->core_mesh, log);
	om_warp_destroy(geo);
	if (rc < 0)
		return rc;
	params.pixels = e->core_mesh->pixel;
	params.pixel_count = e->core_mesh->vertex_count;
	return om_warp_create(e->scan, &e->lm, &e->model, &params, &e->warp,
			      log);
}

int
srv_engine_create(const struct srv_profile *p, const struct om_model *model,
		  size_t view_vertices, srv_progress_fn progress, void *user,
		  struct srv_engine **out, int *code, char *msg,
		  size_t msg_len)
{
	struct srv_engine *e = calloc(1, sizeof(*e));
	struct srv_core_log cl;
	struct om_model own;
	struct srv_synth *sy = NULL;
	uint16_t *range;
	size_t n;
	int rc;

	pthread_once(&srgb_once, srgb_init);
	srv_core_log_init(&cl, p->id);
	if (!e)
		return fail(-ENOMEM, OMOTE__V1__ERROR_CODE__INTERNAL, code,
			    msg, msg_len, "", "out of memory");
	if (progress)
		progress(user, "decode", 0.05f);
	rc = om_exr_decode(p->scan, p->scan_len, "scan", &e->scan, &cl.log);
	/* Small holes (eye sockets, a lip gap) filled, a large one in the
	 * face refused: the points are then placed on skin (issue 21). */
	if (rc == 0)
		rc = om_holes_fill(e->scan, 0, NULL, NULL, &cl.log);
	if (rc < 0) {
		rc = fail(rc, OMOTE__V1__ERROR_CODE__BAD_SCAN, code, msg,
			  msg_len, cl.first_error, "scan");
		goto err;
	}
	rc = om_landmarks_parse(p->landmarks, p->landmarks_len, "landmarks",
				OM_NEED_ENROLLED, &e->lm, &cl.log);
	if (rc == 0 && e->lm.kind != OM_LANDMARKS_IMAGE) {
		snprintf(cl.first_error, sizeof(cl.first_error),
			 "expected image landmarks (index name col row)");
		rc = -EINVAL;
	}
	if (rc == 0)
		rc = om_landmarks_check_grid(&e->lm, e->scan->cols,
					     e->scan->rows, "landmarks",
					     &cl.log);
	if (rc < 0) {
		rc = fail(rc, OMOTE__V1__ERROR_CODE__BAD_LANDMARKS, code, msg,
			  msg_len, cl.first_error, "landmarks");
		goto err;
	}
	if (p->model && p->model_len) {
		rc = om_model_parse(p->model, p->model_len, "model", &own,
				    &cl.log);
		if (rc < 0) {
			rc = fail(rc, OMOTE__V1__ERROR_CODE__ENROLL_FAILED,
				  code, msg, msg_len, cl.first_error, "model");
			goto err;
		}
		model = &own;
	}
	e->domain = strcmp(p->domain, "cartesian") ? OM_DOMAIN_IMAGE :
		OM_DOMAIN_CARTESIAN;

	n = (size_t)e->scan->cols * (size_t)e->scan->rows;
	e->texture = malloc(3 * n);
	range = malloc(n * sizeof(*range));	/* the quantiser writes both */
	if (!e->texture || !range) {
		free(range);
		rc = fail(-ENOMEM, OMOTE__V1__ERROR_CODE__INTERNAL, code, msg,
			  msg_len, "", "out of memory");
		goto err;
	}
	quantise_frame(e->scan, range, e->texture);
	free(range);

	if (!model) {
		rc = fail(-ENOENT, OMOTE__V1__ERROR_CODE__ENROLL_FAILED, code,
			  msg, msg_len, "", "no expression model: the server "
			  "has no default model and Enroll.model is empty");
		goto err;
	}
	e->model = *model;
	if (progress)
		progress(user, "precompute", 0.1f);
	rc = build_view(e, view_vertices, &cl.log);
	if (rc == 0)
		rc = copy_core_mesh(e);
	if (rc == 0)
		rc = copy_psi(e);
	if (rc == 0)
		rc = copy_slit(e);
	if (rc == 0)
		om_folds_crease_lines(e->warp, &e->crease);
	if (rc == 0)
		rc = copy_chin(e, &cl.log);
	if (rc == 0) {
		/* One copy of the neutral scan per avatar, not two. */
		e->neutral = om_warp_scan(e->warp);
		om_scan_destroy(e->scan);
		e->scan = NULL;
	}
	if (rc < 0) {
		rc = fail(rc, OMOTE__V1__ERROR_CODE__ENROLL_FAILED, code, msg,
			  msg_len, cl.first_error, "precompute");
		goto err;
	}

	/* Six basis fields: one synthesis per expression at weight 1. */
	if (progress)
		progress(user, "basis", 0.7f);
	e->basis = calloc(OM_EXPR_COUNT * e->nv * 3 + 1, sizeof(float));
	rc = e->basis ? srv_synth_create(e, &sy) : -ENOMEM;
	for (int k = 0; rc == 0 && k < OM_EXPR_COUNT; k++) {
		double w[OM_EXPR_COUNT] = { 0 };
		int16_t *tmp = malloc(e->nv * 3 * sizeof(*tmp) + 1);

		w[k] = 1;
		rc = tmp ? srv_synth_run(sy, w, NULL, NULL, tmp) : -ENOMEM;
		/* The exact floats, not the quantised ones. */
		if (rc == 0) {
			const float *d = om_synth_displacement_xyz(sy->synth);
			float *b = e->basis + (size_t)k * e->nv * 3;

			for (size_t i = 0; i < e->region_n; i++) {
				int32_t v = e->region_vertex[i];

				if (v >= 0)
					memcpy(&b[3 * v], &d[3 * i],
					       3 * sizeof(float));
			}
		}
		free(tmp);
	}
	srv_synth_destroy(sy);
	if (rc < 0) {
		rc = fail(rc, OMOTE__V1__ERROR_CODE__ENROLL_FAILED, code, msg,
			  msg_len, cl.first_error, "basis");
		goto err;
	}
	*out = e;
	return 0;
err:
	srv_engine_destroy(e);
	return rc;
}

void
srv_engine_destroy(struct srv_engine *e)
{
	if (!e)
		return;
	om_mesh_destroy(e->core_mesh);
	om_warp_destroy(e->warp);
	om_warp_destroy(e->full);
	om_scan_destroy(e->scan);
	OM_FREE_ALL(e->region_vertex, e->texture, e->basis, e->psi,
		    e->eye_rows, e->slit_row, e->slit_rgb, e);
}

void
srv_engine_geometry(const struct srv_engine *e, struct srv_geometry *g)
{
	memset(g, 0, sizeof(*g));
	g->cols = e->neutral->cols;
	g->rows = e->neutral->rows;
	g->pitch_mm = (float)e->neutral->pitch;
	g->top_y_mm = (float)e->neutral->top_y;
	g->vertex_count = e->nv;
	g->triangle_count = e->nt;
	g->region_vertices = e->region_n;
	g->psi_bytes = om_warp_psi_bytes(e->warp);
	g->basis_exact = e->domain == OM_DOMAIN_CARTESIAN;
	g->domain = e->domain == OM_DOMAIN_CARTESIAN ? "cartesian" : "image";
}

void
srv_engine_drop_crease(struct srv_engine *e)
{
	e->crease.n_eyes = 0;
}

void
srv_engine_mesh(const struct srv_engine *e, struct srv_mesh_view *m)
{
	m->vertex_count = e->nv;
	m->triangle_count = e->nt;
	m->position = e->position;
	m->uv = e->uv;
	m->index = e->index;
	m->tex_w = e->neutral->cols;
	m->tex_h = e->neutral->rows;
	m->texture = e->texture;
	m->basis = e->basis;
	m->psi = e->psi;
	m->points = (size_t)om_warp_point_count(e->warp);
	m->pixel = e->pixel;
	m->s_c = e->s_c;
	m->s_r = e->s_r;
	m->eyes = e->eyes;
	m->n_eyes = e->n_eyes;
	m->eye_rows = e->eye_rows;
	m->slit_c0 = e->slit_c0;
	m->slit_n = e->slit_n;
	m->slit_row = e->slit_row;
	m->slit_rgb = e->slit_rgb;
	m->crease = &e->crease;
	m->chin_px = e->chin_on ? e->chin_px : NULL;
	m->chin_drop = e->chin_drop;
}

int
srv_engine_full_build(const struct srv_engine *e, struct om_warp **out,
		      char *msg, size_t msg_len)
{
	struct srv_core_log cl;
	struct om_warp_params params;
	int rc;

	srv_core_log_init(&cl, "full warp");
	om_warp_params_default(&params);
	params.domain = e->domain;
	/* Half-precision Psi: its error (0.0077 mm on the demo avatar) is
	 * far below the frame's range quantum, SRV_RANGE_UNIT_MM; so is the
	 * coarse lattice's (0.013 mm), which cuts Psi to 0.39 of its bytes
	 * and the displacement's time per FRAME to a half or less. */
	params.half = true;
	params.coarse = true;
	rc = om_warp_create(e->neutral, &e->lm, &e->model, &params, out,
			    &cl.log);
	if (rc == -ENOTSUP) {
		params.half = false;
		rc = om_warp_create(e->neutral, &e->lm, &e->model, &params, out,
				    &cl.log);
	}
	if (rc < 0)
		snprintf(msg, msg_len, "%s", cl.first_error[0] ?
			 cl.first_error : strerror(-rc));
	return rc;
}

void
srv_engine_full_set(struct srv_engine *e, struct om_warp *full)
{
	om_warp_destroy(e->full);
	e->full = full;
	e->full_gen++;
}

bool
srv_engine_has_full(const struct srv_engine *e)
{
	return e->full != NULL;
}

/* Bytes of a scan's planes. */
static size_t
scan_bytes(const struct om_scan *s)
{
	return (size_t)s->cols * (size_t)s->rows * 4 * sizeof(float);
}

size_t
srv_engine_bytes(const struct srv_engine *e, bool with_full)
{
	size_t npx = (size_t)e->neutral->cols * (size_t)e->neutral->rows;
	/* Per pixel in a warp: its scan copy, region_of (4), quad (1). */
	size_t warp_px = scan_bytes(e->neutral) + 5 * npx;
	/* The engine's own: texture (3). */
	size_t b = sizeof(*e) + 3 * npx;

	b += warp_px + om_warp_psi_bytes(e->warp) +
		om_warp_region_size(e->warp) * 25;
	b += npx * sizeof(int32_t) + e->nv * (4 + 12 + 8) + e->nt * 12;
	b += e->region_n * 4 + OM_EXPR_COUNT * e->nv * 12;
	b += e->nv * (size_t)om_warp_point_count(e->warp) * sizeof(*e->psi);
	if (with_full && e->full)
		b += warp_px + om_warp_psi_bytes(e->full) +
			om_warp_lattice_bytes(e->full) +
			om_warp_region_size(e->full) * 25;
	return b;
}

int
srv_synth_create(const struct srv_engine *e, struct srv_synth **out)
{
	struct srv_synth *s = calloc(1, sizeof(*s));
	int rc;

	if (!s)
		return -ENOMEM;
	s->e = e;
	s->points = om_warp_point_count(e->warp);
	rc = om_synth_create(e->warp, &s->synth);
	if (rc < 0) {
		srv_synth_destroy(s);
		return rc;
	}
	*out = s;
	return 0;
}

void
srv_synth_set_folds(struct srv_synth *s, bool on)
{
	s->folds_on = on;
}

void
srv_synth_destroy(struct srv_synth *s)
{
	if (!s)
		return;
	om_synth_destroy(s->synth);
	om_synth_destroy(s->full);
	om_folds_destroy(s->folds);
	om_scan_destroy(s->out);
	free(s);
}

int
srv_synth_run(struct srv_synth *s, const double w[OM_EXPR_COUNT],
	      uint16_t *range, uint8_t *rgb, int16_t *mesh)
{
	const struct srv_engine *e = s->e;
	struct srv_core_log cl;
	const float *d;
	int rc = 0;

	srv_core_log_init(&cl, "synth");
	if (range && rgb) {
		if (!e->full)
			return -EAGAIN;
		if (s->full && s->full_gen != e->full_gen) {
			om_synth_destroy(s->full);
			om_folds_destroy(s->folds);
			s->full = NULL;
			s->folds = NULL;
		}
		if (!s->full) {
			rc = om_synth_create(e->full, &s->full);
			if (rc < 0)
				return rc;
			s->full_gen = e->full_gen;
		}
		/* The frame's scan only for FRAME: 3.7 MB on the demo. */
		if (!s->out && (rc = om_scan_dup(e->neutral, &s->out)) < 0)
			return rc;
		if (s->folds_on && !s->folds) {
			struct om_folds_params fp;

			om_folds_params_default(&fp);
			rc = om_folds_create(e->full, &fp, &s->folds, &cl.log);
			if (rc < 0)
				return rc;
		}
		rc = om_synth_run(s->full, w, &cl.log);
		if (rc == 0)	/* the folds draw the frame they shade */
			rc = s->folds_on ?
				     om_folds_apply(s->folds, s->full, s->out,
						    NULL) :
				     om_synth_frame(s->full, s->out, NULL);
		if (rc < 0)
			return rc;
		quantise_frame(s->out, range, rgb);
	}
	if (!mesh)
		return 0;
	/* The view mesh from its own subset warp: Psi of a few thousand
	 * vertices, microseconds. */
	rc = om_synth_run(s->synth, w, &cl.log);
	if (rc < 0)
		return rc;
	d = om_synth_displacement_xyz(s->synth);
	memset(mesh, 0, e->nv * 3 * sizeof(*mesh));
	for (size_t i = 0; i < e->region_n; i++) {
		int32_t v = e->region_vertex[i];

		if (v < 0)
			continue;
		for (int k = 0; k < 3; k++)
			mesh[3 * v + k] = quant_mesh(d[3 * i + k]);
	}
	return 0;
}

int
srv_synth_eye_lifts(const struct srv_synth *s, float *lifts)
{
	const struct srv_engine *e = s->e;
	double l[OM_EYE_LIFTS];
	bool any = false;

	for (int k = 0; k < e->n_eyes; k++) {
		if (!om_synth_eye_lifts(s->synth, &e->eyes[k], l))
			memset(l, 0, sizeof(l));
		any = any || om_eye_open(&e->eyes[k], l[0]) > 0;
		for (int j = 0; j < OM_EYE_LIFTS; j++)
			lifts[k * OM_EYE_LIFTS + j] = (float)l[j];
	}
	return any ? e->n_eyes * OM_EYE_LIFTS : 0;
}

int
srv_engine_points(const struct srv_engine *e)
{
	return om_warp_point_count(e->warp);
}

int
srv_synth_alpha(struct srv_synth *s, const double w[OM_EXPR_COUNT],
		bool solve, float *alpha)
{
	const int n = s->points;
	struct srv_core_log cl;
	const double *a;
	int rc;

	srv_core_log_init(&cl, "synth");
	if (solve && (rc = om_synth_solve(s->synth, w, &cl.log)) < 0)
		return rc;
	a = om_synth_alpha(s->synth);	/* column-major n x 3 */
	for (int i = 0; i < n; i++)
		for (int k = 0; k < 3; k++)
			alpha[i * 3 + k] = (float)a[i + k * n];
	return 0;
}

int
srv_domain_check(const char *name)
{
	if (!name[0] || !strcmp(name, "image") || !strcmp(name, "cartesian"))
		return 0;
	return -EINVAL;
}
