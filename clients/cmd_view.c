/*
 * omote view: connects to an avatar as a viewer, rebuilds what the server
 * sends (frame rectangles onto the cylinder grid; mesh deltas or basis
 * weights onto the neutral mesh) and saves each output: FRAME as an EXR scan,
 * MESH and BASIS as binary PLY meshes; --png adds a picture of each
 * (MESH and COEFFS: with the closed eyes FRAME opens, MeshInit.eyes).
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "commands.h"
#include "core/color.h"
#include "core/exr.h"
#include "core/eyeball.h"
#include "core/mem.h"
#include "core/scan.h"
#include "fcodec.h"
#include "netutil.h"
#include "opts.h"
#include "png_io.h"

struct view {
	const char *dir, *avatar;
	Omote__V1__Mode mode;
	long count, saved;
	bool png, reconnect;
	char token[NET_TOKEN_MAX + 1];
	unsigned max_fps;
	struct net_session s;
	struct {		/* of Welcome (mesh_unit_mm: or MeshInit) */
		uint32_t cols, rows;
		float pitch_mm, top_y_mm, range_unit_mm, mesh_unit_mm;
	} wel;
	/* FRAME */
	uint16_t *range;	/* cols * rows */
	uint8_t *rgb;		/* cols * rows * 3 */
	bool have_key;
	uint64_t frame_no;	/* the last Frame applied */
	bool raw;		/* --raw: ask for FRAME_RAW */
	/* MESH, BASIS */
	uint32_t vc, nidx;
	float *pos, *uv, *basis;	/* basis: 6 * vc * 3 */
	uint32_t *idx;
	int16_t *disp;			/* vc * 3 */
	uint8_t *tex;
	uint32_t tw, th;
	float weights[OM_PROTO_WEIGHTS];
	/* COEFFS: MeshInit's Psi (vc * np) and mapping, and the positions
	 * the last Coeffs gives (vc * 3, NULL before the first) */
	float *psi, *cpos;
	uint32_t *pix, np;
	bool image;
	double s_c, s_r;
	uint32_t c_cols;
	float c_pitch, c_top;
	/* MESH, COEFFS: MeshInit's closed eyes, their lift rows (COEFFS)
	 * and the last output's lifts */
	struct om_eye eyes[2];
	int n_eyes;
	float *eye_rows[2];
	double lifts[2][OM_EYE_LIFTS];
};

static void
usage(FILE *out)
{
	fprintf(out,
"usage: omote view --url URL --avatar ID (--token T | --token-file F)\n"
"                  --mode frame|mesh|basis|coeffs -o DIR [--count N]\n"
"                  [--png]\n"
"                  [--max-fps N] [--timeout SEC] [--no-reconnect] [--raw]\n"
"\n"
"Receives an avatar's outputs and saves each one in DIR:\n"
"  frame: frame-NNNNNN.exr, the warped range + colour scan (OpenEXR)\n"
"  mesh, basis, coeffs: mesh-NNNNNN.ply, the displaced mesh (binary PLY;\n"
"                coeffs: evaluated here from the RBF coefficients, exact)\n"
"  --png         also NNNNNN.png: the colour image (frame) or a front view\n"
"                (mesh, coeffs: with the closed eyes the lids open, as frame)\n"
"  --raw         frame: ask for FRAME_RAW (default FRAME_PACKED: range\n"
"                lossless, colour JPEG within its error; a fraction of the bytes)\n"
"  --count N     stop after N outputs (default: until interrupted)\n"
"  --timeout SEC give up after SEC seconds (exit status 1)\n"
"Prints one line per saved output: \"saved FRAME_NO seq SEQ PATH\".\n"
"Reconnects with backoff when the connection drops.\n");
}

static void
reset(struct view *v)
{
	OM_FREE_ALL(v->range, v->rgb, v->pos, v->uv, v->basis, v->idx, v->disp,
		    v->tex, v->psi, v->cpos, v->pix, v->eye_rows[0],
		    v->eye_rows[1]);
	v->eye_rows[0] = v->eye_rows[1] = NULL;
	v->n_eyes = 0;
	memset(v->lifts, 0, sizeof(v->lifts));
	v->psi = v->cpos = NULL;
	v->pix = NULL;
	v->range = NULL;
	v->rgb = NULL;
	v->pos = v->uv = v->basis = NULL;
	v->idx = NULL;
	v->disp = NULL;
	v->tex = NULL;
	v->vc = v->nidx = 0;
	v->have_key = false;
	v->frame_no = 0;
}

static int
save_frame(struct view *v, uint64_t frame_no, char *path, size_t cap)
{
	int cols = (int)v->wel.cols, rows = (int)v->wel.rows, ret;
	struct om_scan *scan;

	ret = om_scan_create(cols, rows, &scan);
	if (ret < 0)
		return ret;
	scan->pitch = v->wel.pitch_mm > 0 ? v->wel.pitch_mm : 1;
	scan->top_y = v->wel.top_y_mm;
	for (size_t i = 0; i < (size_t)cols * rows; i++) {
		scan->range[i] = v->range[i] ? v->range[i] *
					       v->wel.range_unit_mm : 0;
		for (int k = 0; k < 3; k++)
			scan->rgb[i * 3 + k] = (float)om_srgb8_decode(
					v->rgb[i * 3 + k]);
	}
	snprintf(path, cap, "%s/frame-%06llu.exr", v->dir,
		 (unsigned long long)frame_no);
	ret = om_exr_write_file(path, scan, NULL, &cli_log);
	om_scan_destroy(scan);
	if (ret == 0 && v->png) {
		char p[4096];

		snprintf(p, sizeof(p), "%s/frame-%06llu.png", v->dir,
			 (unsigned long long)frame_no);
		ret = png_write_rgb(p, cols, rows, v->rgb);
	}
	return ret;
}

/* Vertex positions for the current state, mm. */
static void
current_positions(const struct view *v, float *out)
{
	if (v->psi) {
		memcpy(out, v->cpos ? v->cpos : v->pos,
		       (size_t)v->vc * 3 * sizeof(float));
		return;
	}
	for (size_t i = 0; i < (size_t)v->vc * 3; i++) {
		float p = v->pos[i];

		if (v->basis)
			for (int k = 0; k < OM_PROTO_WEIGHTS; k++)
				p += v->weights[k] *
				     v->basis[(size_t)k * v->vc * 3 + i];
		else
			p += v->disp[i] * v->wel.mesh_unit_mm;
		out[i] = p;
	}
}

/* The closed eyes over texel rgb (sRGB 8-bit, in place) at grid place
 * (c, r) of the displaced surface, as FRAME paints them. */
static void
shade_eyes(const struct view *v, double c, double r, uint8_t *rgb)
{
	float lin[3];
	bool any = false;

	for (int k = 0; k < 3; k++)
		lin[k] = (float)om_srgb8_decode(rgb[k]);
	for (int k = 0; k < v->n_eyes; k++) {
		const struct om_eye *e = &v->eyes[k];

		any |= om_eye_shade(e, v->lifts[k], c * e->s_c, r * e->s_r,
				    1.5 * fmax(e->s_c, e->s_r), lin) != 0;
	}
	for (int k = 0; any && k < 3; k++)
		rgb[k] = om_srgb8(lin[k]);
}

/* One textured triangle of the front view (screen x, y, depth z, uv in
 * texture pixels, grid column and row per corner), nearest-z wins. */
static void
draw_tri(const struct view *v, const float (*q)[7], int W, int H,
	 uint8_t *img, float *z)
{
	float x0 = fminf(q[0][0], fminf(q[1][0], q[2][0]));
	float x1 = fmaxf(q[0][0], fmaxf(q[1][0], q[2][0]));
	float y0 = fminf(q[0][1], fminf(q[1][1], q[2][1]));
	float y1 = fmaxf(q[0][1], fmaxf(q[1][1], q[2][1]));
	float area = (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) -
		     (q[2][0] - q[0][0]) * (q[1][1] - q[0][1]);

	if (!(fabsf(area) > 1e-9f))
		return;
	for (int Y = (int)fmaxf(0, floorf(y0)); Y <= (int)fminf(H - 1, y1); Y++)
		for (int X = (int)fmaxf(0, floorf(x0));
		     X <= (int)fminf(W - 1, x1); X++) {
			float px = X + 0.5f, py = Y + 0.5f, b[3], d = 0, u = 0,
			      t = 0, gc = 0, gr = 0;
			int tx, ty;

			for (int k = 0; k < 3; k++) {
				const float *a = q[(k + 1) % 3], *c = q[(k + 2) % 3];

				b[k] = ((c[0] - a[0]) * (py - a[1]) -
					(px - a[0]) * (c[1] - a[1])) / area;
			}
			if (b[0] < 0 || b[1] < 0 || b[2] < 0)
				continue;
			for (int k = 0; k < 3; k++) {
				d += b[k] * q[k][2];
				u += b[k] * q[k][3];
				t += b[k] * q[k][4];
				gc += b[k] * q[k][5];
				gr += b[k] * q[k][6];
			}
			if (z[Y * W + X] >= d)
				continue;
			tx = (int)(u + 0.5f);
			ty = (int)(t + 0.5f);
			if (tx < 0 || ty < 0 || tx >= (int)v->tw ||
			    ty >= (int)v->th)
				continue;
			z[Y * W + X] = d;
			memcpy(img + ((size_t)Y * W + X) * 3,
			       v->tex + ((size_t)ty * v->tw + (size_t)tx) * 3, 3);
			if (v->n_eyes)
				shade_eyes(v, gc, gr,
					   img + ((size_t)Y * W + X) * 3);
		}
}

/* An orthographic front view of the mesh's textured triangles with a
 * z-buffer (the view mesh is a few thousand vertices: splatting them
 * would leave holes): a check picture, not a renderer. */
static int
render_png(const struct view *v, const float *p, const char *path)
{
	const int W = 400, H = 400;
	float xmin = 1e30f, xmax = -1e30f, ymin = 1e30f, ymax = -1e30f, s;
	uint8_t *img = calloc((size_t)W * H, 3);
	float *z = malloc((size_t)W * H * sizeof(float));
	int ret;

	if (!img || !z) {
		free(img);
		free(z);
		return -ENOMEM;
	}
	for (int i = 0; i < W * H; i++)
		z[i] = -1e30f;
	for (uint32_t i = 0; i < v->vc; i++) {
		xmin = fminf(xmin, p[i * 3]);
		xmax = fmaxf(xmax, p[i * 3]);
		ymin = fminf(ymin, p[i * 3 + 1]);
		ymax = fmaxf(ymax, p[i * 3 + 1]);
	}
	s = 0.9f * W / fmaxf(fmaxf(xmax - xmin, ymax - ymin), 1e-3f);
	for (uint32_t t = 0; v->tw && t + 2 < v->nidx; t += 3) {
		float q[3][7];

		for (int k = 0; k < 3; k++) {
			uint32_t i = v->idx[t + k];
			const float *P = p + i * 3;

			q[k][0] = W / 2 + (p[i * 3] - (xmin + xmax) / 2) * s;
			q[k][1] = H / 2 - (p[i * 3 + 1] - (ymin + ymax) / 2) * s;
			q[k][2] = p[i * 3 + 2];
			q[k][3] = v->uv[i * 2] * (float)(v->tw - 1);
			q[k][4] = v->uv[i * 2 + 1] * (float)(v->th - 1);
			/* the surface's place on the cylinder grid */
			q[k][5] = (float)(v->wel.cols / 2.0 + atan2(P[0], P[2]) *
					  v->wel.cols / (2 * M_PI));
			q[k][6] = (P[1] - v->wel.top_y_mm) / -v->wel.pitch_mm;
		}
		draw_tri(v, q, W, H, img, z);
	}
	ret = png_write_rgb(path, W, H, img);
	free(img);
	free(z);
	return ret;
}

static int
save_mesh(struct view *v, uint64_t frame_no, char *path, size_t cap)
{
	float *p = malloc((size_t)v->vc * 3 * sizeof(float) + 1);
	FILE *f;
	int ret = 0;

	if (!p)
		return -ENOMEM;
	current_positions(v, p);
	snprintf(path, cap, "%s/mesh-%06llu.ply", v->dir,
		 (unsigned long long)frame_no);
	f = fopen(path, "wb");
	if (!f) {
		ret = -errno;
		cli_error("%s: %s", path, strerror(errno));
		goto out;
	}
	fprintf(f, "ply\nformat binary_little_endian 1.0\n"
		"comment omote view: avatar %s frame %llu, mm\n"
		"element vertex %u\nproperty float x\nproperty float y\n"
		"property float z\nproperty float s\nproperty float t\n"
		"element face %u\nproperty list uchar uint vertex_indices\n"
		"end_header\n", v->avatar,
		(unsigned long long)frame_no, v->vc, v->nidx / 3);
	for (uint32_t i = 0; i < v->vc; i++) {
		float rec[5] = { p[i * 3], p[i * 3 + 1], p[i * 3 + 2],
				 v->uv[i * 2], 1 - v->uv[i * 2 + 1] };

		fwrite(rec, sizeof(rec), 1, f);
	}
	for (uint32_t t = 0; t < v->nidx / 3; t++) {
		uint8_t three = 3;

		fwrite(&three, 1, 1, f);
		fwrite(v->idx + t * 3, 4, 3, f);
	}
	if (fclose(f)) {
		ret = -EIO;
		cli_error("%s: write failed", path);
	}
	if (ret == 0 && v->png) {
		char pp[4096];

		snprintf(pp, sizeof(pp), "%s/mesh-%06llu.png", v->dir,
			 (unsigned long long)frame_no);
		ret = render_png(v, p, pp);
	}
out:
	free(p);
	return ret;
}

/* Saves output frame_no (a Frame's picture, else the mesh) and says so. */
static void
save(struct view *v, uint64_t frame_no, uint64_t seq, bool picture)
{
	char path[4096];
	int ret = picture ?
		  save_frame(v, frame_no, path, sizeof(path)) :
		  save_mesh(v, frame_no, path, sizeof(path));

	if (ret < 0) {
		net_session_end(&v->s, 1);
		return;
	}
	printf("saved %llu seq %llu %s\n", (unsigned long long)frame_no,
	       (unsigned long long)seq, path);
	fflush(stdout);
	if (v->count && ++v->saved >= v->count)
		net_session_end(&v->s, 0);
}

static void *
dup_bytes(ProtobufCBinaryData b)
{
	void *p = malloc(b.len + 1);

	if (p)
		memcpy(p, b.data, b.len);
	return p;
}

static int
on_mesh_init(struct view *v, const Omote__V1__MeshInit *m)
{
	size_t n3 = (size_t)m->vertex_count * 3;

	reset(v);
	v->vc = m->vertex_count;
	v->nidx = (uint32_t)(m->indices.len / 4);
	v->pos = dup_bytes(m->positions);
	v->uv = dup_bytes(m->uvs);
	v->idx = dup_bytes(m->indices);
	v->tex = dup_bytes(m->texture);
	v->tw = m->texture_width;
	v->th = m->texture_height;
	v->disp = calloc(n3 + 1, sizeof(int16_t));
	if (m->mesh_unit_mm > 0)
		v->wel.mesh_unit_mm = m->mesh_unit_mm;
	if (v->mode == OMOTE__V1__MODE__BASIS) {
		if (m->n_basis != OM_PROTO_WEIGHTS) {
			cli_error("MeshInit for BASIS without six fields");
			return -EBADMSG;
		}
		v->basis = malloc(OM_PROTO_WEIGHTS * n3 * sizeof(float) + 1);
		if (v->basis)
			for (int k = 0; k < OM_PROTO_WEIGHTS; k++)
				memcpy(v->basis + k * n3, m->basis[k].data,
				       n3 * sizeof(float));
	}
	if (v->mode == OMOTE__V1__MODE__COEFFS) {
		/* lengths and the grid: om_envelope_check_output */
		if (!m->point_count) {
			cli_error("MeshInit for COEFFS without Psi");
			return -EBADMSG;
		}
		v->np = m->point_count;
		v->psi = dup_bytes(m->psi);
		v->pix = dup_bytes(m->pixels);
		v->image = strcmp(m->domain, "cartesian") != 0;
		v->s_c = m->s_c;
		v->s_r = m->s_r;
		v->c_cols = m->cols;
		v->c_pitch = m->pitch_mm;
		v->c_top = m->top_y_mm;
		if (!v->psi || !v->pix)
			return -ENOMEM;
	}
	for (size_t k = 0; v->mode != OMOTE__V1__MODE__BASIS &&
			   k < m->n_eyes && v->wel.pitch_mm > 0; k++) {
		const Omote__V1__MeshEye *e = m->eyes[k];	/* checked */

		v->eyes[k] = (struct om_eye){
			.side = (int)e->side, .a = { e->inner_x, e->inner_y },
			.u = { e->u_x, e->u_y }, .up = { e->up_x, e->up_y },
			.len = e->length_mm, .kc = e->lid_bulge_mm,
			.a0 = e->neutral_gap_mm, .tc = e->iris_t,
			.iris_r = e->iris_radius_mm, .s_c = e->s_c,
			.s_r = e->s_r, .upper = (int)e->upper_point,
			.lower = (int)e->lower_point,
			.iris_rgb = { e->iris_rgb[0], e->iris_rgb[1],
				      e->iris_rgb[2] } };
		if (e->lift_psi.len &&
		    !(v->eye_rows[k] = dup_bytes(e->lift_psi)))
			return -ENOMEM;
		v->n_eyes = (int)k + 1;
	}
	for (uint32_t i = 0; v->idx && i < v->nidx; i++)
		if (v->idx[i] >= v->vc) {
			cli_error("MeshInit: index %u out of range", v->idx[i]);
			return -EBADMSG;
		}
	if (!v->pos || !v->uv || !v->idx || !v->tex || !v->disp ||
	    (v->mode == OMOTE__V1__MODE__BASIS && !v->basis))
		return -ENOMEM;
	return 0;
}

/*
 * COEFFS: every vertex from alpha, as omote.proto's MeshInit describes:
 * d = Psi(v) alpha (domain units), then the displaced domain point back
 * to 3-D (cartesian: added; image: pixel (c + d0 / s_c, r + d1 / s_r) at
 * range rho + d2 on the cylinder).
 */
static int
on_coeffs(struct view *v, const Omote__V1__Coeffs *c)
{
	const float *alpha = (const float *)c->alpha.data;
	size_t np = c->alpha.len / 12;

	if (!v->psi) {
		cli_error("Coeffs before MeshInit");
		return -EBADMSG;
	}
	if (np != v->np) {
		cli_error("Coeffs: %zu points, MeshInit has %u", np, v->np);
		return -EBADMSG;
	}
	if (!v->cpos && !(v->cpos = malloc((size_t)v->vc * 3 * sizeof(float))))
		return -ENOMEM;
	/* the closed eyes' lifts: omote.proto's MeshEye */
	for (int k = 0; k < v->n_eyes; k++)
		for (int j = 0; v->eye_rows[k] && j < OM_EYE_LIFTS; j++) {
			const float *row = v->eye_rows[k] + (size_t)j * np;
			const double *up = v->eyes[k].up;

			v->lifts[k][j] = 0;
			for (size_t i = 0; i < np; i++)
				v->lifts[k][j] += (double)row[i] *
					(up[0] * alpha[i * 3] +
					 up[1] * alpha[i * 3 + 1]);
		}
	for (size_t i = 0; i < v->vc; i++) {
		const float *row = v->psi + i * np, *x = v->pos + i * 3;
		double d[3] = { 0, 0, 0 }, cc, rr, rho, t;
		float *o = v->cpos + i * 3;

		for (size_t j = 0; j < np; j++)
			for (int k = 0; k < 3; k++)
				d[k] += (double)row[j] * alpha[j * 3 + k];
		if (!v->image) {
			for (int k = 0; k < 3; k++)
				o[k] = (float)(x[k] + d[k]);
			continue;
		}
		cc = v->pix[i] % v->c_cols + d[0] / v->s_c;
		rr = v->pix[i] / v->c_cols + d[1] / v->s_r;
		rho = hypot(x[0], x[2]) + d[2];
		t = (cc - v->c_cols / 2.0) * 2 * M_PI / v->c_cols;
		o[0] = (float)(rho * sin(t));
		o[1] = (float)(v->c_top - rr * v->c_pitch);
		o[2] = (float)(rho * cos(t));
	}
	return 0;
}

static void
log_to_cli(void *user, enum om_log_level level, const char *msg)
{
	cli_error("%s", msg);
}

static int
on_frame(struct view *v, const Omote__V1__Frame *f)
{
	size_t cols = v->wel.cols, rows = v->wel.rows;
	struct om_log log = { log_to_cli, NULL };
	struct om_fcodec_image img;
	struct om_fcodec_frame ff = {
		.codec = (enum om_fcodec)f->codec, .key = f->key,
		.rect = { f->x, f->y, f->width, f->height },
		.range = f->range.data, .range_len = f->range.len,
		.rgb = f->rgb.data, .rgb_len = f->rgb.len,
	};
	int ret;

	/* A PACKED delta is relative to the picture it was made against. */
	if (!f->key && f->base_frame_no && f->base_frame_no != v->frame_no) {
		cli_error("Frame %llu: delta against frame %llu, but this "
			  "viewer has %llu", (unsigned long long)f->frame_no,
			  (unsigned long long)f->base_frame_no,
			  (unsigned long long)v->frame_no);
		return -EBADMSG;
	}
	if (!v->range) {
		v->range = calloc(cols * rows + 1, 2);
		v->rgb = calloc(cols * rows + 1, 3);
		if (!v->range || !v->rgb)
			return -ENOMEM;
	}
	img = (struct om_fcodec_image){ (uint32_t)cols, (uint32_t)rows,
					v->range, v->rgb };
	ret = om_fcodec_apply(&img, &ff, &log);
	if (ret < 0)
		return ret == -ENOMEM ? ret : -EBADMSG;
	if (f->key)
		v->have_key = true;
	v->frame_no = f->frame_no;
	return 0;
}

static int
on_delta(struct view *v, const Omote__V1__MeshDelta *d)
{
	if (!v->disp) {
		cli_error("MeshDelta before MeshInit");
		return -EBADMSG;
	}
	if (d->key)
		memset(v->disp, 0, (size_t)v->vc * 3 * sizeof(int16_t));
	/* the closed eyes' lifts (none: no lid rose) */
	memset(v->lifts, 0, sizeof(v->lifts));
	for (size_t k = 0; d->n_eye_lifts == (size_t)v->n_eyes * OM_EYE_LIFTS &&
			   k < d->n_eye_lifts; k++)
		v->lifts[k / OM_EYE_LIFTS][k % OM_EYE_LIFTS] = d->eye_lifts[k];
	for (size_t i = 0; i < d->vertices.len / 4; i++) {
		const uint8_t *q = d->vertices.data + i * 4;
		uint32_t vi = (uint32_t)q[0] | (uint32_t)q[1] << 8 |
			      (uint32_t)q[2] << 16 | (uint32_t)q[3] << 24;

		if (vi >= v->vc) {
			cli_error("MeshDelta: vertex %u out of range", vi);
			return -EBADMSG;
		}
		for (int k = 0; k < 3; k++) {
			const uint8_t *s = d->values.data + (i * 3 + k) * 2;

			v->disp[vi * 3 + k] = (int16_t)(s[0] | s[1] << 8);
		}
	}
	return 0;
}

static void
on_open(struct wsc_conn *c, void *user)
{
	struct view *v = user;

	if (net_send_hello_codec(c, OMOTE__V1__ROLE__VIEWER, v->token,
				 v->mode, v->max_fps, v->raw ?
				 OMOTE__V1__FRAME_CODEC__FRAME_RAW :
				 OMOTE__V1__FRAME_CODEC__FRAME_PACKED) < 0)
		wsc_close(c);
}

static void
on_welcome(struct view *v, struct wsc_conn *c, const Omote__V1__Welcome *w)
{
	if (wsc_counters(c)->connects > 1)
		cli_error("reconnected");
	wsc_session_ok(c);
	reset(v);
	v->wel.cols = w->cols;
	v->wel.rows = w->rows;
	v->wel.pitch_mm = w->pitch_mm;
	v->wel.top_y_mm = w->top_y_mm;
	v->wel.range_unit_mm = w->range_unit_mm;
	v->wel.mesh_unit_mm = w->mesh_unit_mm;
}

static void
on_envelope(struct wsc_conn *c, Omote__V1__Envelope *m, void *user)
{
	struct view *v = user;
	int ret = 0;

	if (v->s.ending)
		return;
	switch (m->msg_case) {
	case OMOTE__V1__ENVELOPE__MSG_WELCOME:
		on_welcome(v, c, m->welcome);
		if (v->wel.cols > OM_SCAN_MAX_COLS ||
		    v->wel.rows > OM_SCAN_MAX_ROWS) {
			cli_error("Welcome: absurd grid %ux%u", v->wel.cols,
				  v->wel.rows);
			ret = -EBADMSG;
		}
		break;
	case OMOTE__V1__ENVELOPE__MSG_MESH_INIT:
		ret = on_mesh_init(v, m->mesh_init);
		break;
	case OMOTE__V1__ENVELOPE__MSG_FRAME:
		ret = on_frame(v, m->frame);
		if (ret == 0 && v->have_key)
			save(v, m->frame->frame_no, m->frame->seq, true);
		break;
	case OMOTE__V1__ENVELOPE__MSG_MESH_DELTA:
		ret = on_delta(v, m->mesh_delta);
		if (ret == 0)
			save(v, m->mesh_delta->frame_no, m->mesh_delta->seq,
			     false);
		break;
	case OMOTE__V1__ENVELOPE__MSG_BASIS_WEIGHTS:
		if (!v->basis) {
			cli_error("BasisWeights before MeshInit");
			ret = -EBADMSG;
			break;
		}
		/* six of them: om_envelope_check_output */
		memcpy(v->weights, m->basis_weights->weights,
		       sizeof(v->weights));
		save(v, m->basis_weights->frame_no, m->basis_weights->seq,
		     false);
		break;
	case OMOTE__V1__ENVELOPE__MSG_COEFFS:
		ret = on_coeffs(v, m->coeffs);
		if (ret == 0)
			save(v, m->coeffs->frame_no, m->coeffs->seq, false);
		break;
	case OMOTE__V1__ENVELOPE__MSG_ERROR:
		cli_error("server: %s: %s", om_error_code_name(m->error->code),
			  m->error->message);
		if (m->error->fatal && v->reconnect &&
		    net_error_is_transient(m->error->code)) {
			/* the server closes; the backoff retries */
		} else if (m->error->fatal) {
			net_session_end(&v->s, 1);
		}
		break;
	default:
		break;
	}
	if (ret < 0) {
		/* our picture is no longer trustworthy: ask for a key frame */
		if (ret == -ENOMEM)
			net_session_end(&v->s, 1);
		else
			net_send_key_frame_request(c);
	}
}

static const struct net_ops ops = {
	.open = on_open,
	.envelope = on_envelope,
};

static void
timed_out(struct net_session *s)
{
	struct view *v = (struct view *)((char *)s - offsetof(struct view, s));

	cli_error("timed out after %ld of %ld outputs", v->saved, v->count);
}

/* mkdir -p */
static int
make_dirs(const char *dir)
{
	char p[4096];

	snprintf(p, sizeof(p), "%s", dir);
	for (char *s = p + 1; *s; s++)
		if (*s == '/') {
			*s = '\0';
			mkdir(p, 0777);
			*s = '/';
		}
	if (mkdir(p, 0777) < 0 && errno != EEXIST) {
		cli_error("%s: %s", dir, strerror(errno));
		return -errno;
	}
	return 0;
}

int
cmd_view(int argc, char **argv)
{
	struct view v = { .mode = OMOTE__V1__MODE__MESH,
			  .s = { .tick_ms = 100, .timed_out = timed_out } };
	struct wsc_conn_opts co = { .reconnect = true };
	struct net_conn_args a = { 0 };
	char path[128];
	double timeout = 0;
	int status;
	const struct opt opts[] = {
		NET_CONN_OPTS(&a),
		OPT_MODE(&v.mode),
		OPT_OUTPUT(&v.dir),
		OPT_WHOLE("count", OPT_LONG, &v.count, 1, 1000000),
		OPT_YES("png", &v.png),
		OPT_WHOLE("max-fps", OPT_UINT, &v.max_fps, 0, 1000),
		OPT_NUM_IN("timeout", &timeout, 0, INFINITY, 0,
			   "must be 0 or more"),
		OPT_NO("no-reconnect", &co.reconnect),
		OPT_YES("raw", &v.raw),
	};

	if (OPTS_PARSE(argc, argv, opts, usage, &status))
		return status;
	if (optind < argc || !a.url || !a.avatar || !v.dir) {
		usage(stderr);
		return 2;
	}
	if (net_check_avatar(a.avatar) < 0)
		return 2;
	v.avatar = a.avatar;
	if (net_token(a.token, a.token_file, v.token, sizeof(v.token)) < 0)
		return 2;
	if (make_dirs(v.dir) < 0)
		return 1;
	v.reconnect = co.reconnect;
	if (wsc_create(&v.s.ws) < 0)
		return 1;
	net_avatar_path(a.avatar, path, sizeof(path));
	co.url = a.url;
	co.path = path;
	status = net_session_run(&v.s, &co, &ops, &v, timeout);
	wsc_destroy(v.s.ws);
	reset(&v);
	return status;
}
