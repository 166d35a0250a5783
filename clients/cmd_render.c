/*
 * omote render: what a person looks at. The scan's grid as a textured,
 * Lambert-shaded triangle mesh, drawn by a small software rasteriser with a
 * z-buffer from any yaw and pitch, optionally with the feature points as
 * coloured dots (and their indices), written as PNG.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "core/color.h"
#include "core/exr.h"
#include "core/landmarks.h"
#include "core/scan.h"
#include "opts.h"
#include "png_io.h"

static void
usage(FILE *out)
{
	fprintf(out,
		"usage: omote render SCAN.exr -o VIEW.png [--yaw DEG] [--pitch DEG]\n"
		"                    [--size N] [--ortho] [--landmarks L.tsv] [--labels]\n"
		"\n"
		"Draws a shaded, textured 3-D view of a cylindrical scan.\n"
		"  --yaw DEG        turn the view around the head; positive shows the\n"
		"                   subject's left side (default 0: the face)\n"
		"  --pitch DEG      look from above (positive) or below (default 0)\n"
		"  --size N         image width and height in pixels (default 512)\n"
		"  --ortho          orthographic instead of perspective projection\n"
		"  --landmarks L    draw the points of a landmark file (image or 3-D):\n"
		"                   reference points red, mouth slit yellow, others cyan\n"
		"  --labels         write each drawn point's index beside it\n");
}

struct view {
	int size;
	bool ortho;
	double rot[3][3];	/* world -> view, row-major */
	double dist;		/* camera distance from the centre, mm */
	double centre[3];
	double scale, off[2];	/* projected -> pixel */
	float *depth;		/* size * size, distance from the camera */
	float *rgb;		/* size * size * 3, linear */
};

/* View-space point (camera looks down -z from +dist) of world point x. */
static void
to_view(const struct view *v, const double x[3], double out[3])
{
	double d[3] = { x[0] - v->centre[0], x[1] - v->centre[1],
			x[2] - v->centre[2] };

	for (int i = 0; i < 3; i++)
		out[i] = v->rot[i][0] * d[0] + v->rot[i][1] * d[1] +
			 v->rot[i][2] * d[2];
}

/* Projected (unscaled) position and depth of a view-space point. */
static void
project(const struct view *v, const double p[3], double *sx, double *sy,
	double *depth)
{
	double z = v->dist - p[2];	/* distance in front of the camera */
	double f = v->ortho ? 1.0 : v->dist / (z > 1e-3 ? z : 1e-3);

	*sx = p[0] * f;
	*sy = -p[1] * f;
	*depth = z;
}

struct rv {
	double x, y, z;		/* pixel position, depth */
	float c[3];		/* shaded linear colour */
};

static void
raster_tri(struct view *v, const struct rv *a, const struct rv *b,
	   const struct rv *c)
{
	double area = (b->x - a->x) * (c->y - a->y) - (b->y - a->y) * (c->x - a->x);
	int x0, x1, y0, y1, n = v->size;

	if (fabs(area) < 1e-12)
		return;
	x0 = (int)floor(fmin(a->x, fmin(b->x, c->x)));
	x1 = (int)ceil(fmax(a->x, fmax(b->x, c->x)));
	y0 = (int)floor(fmin(a->y, fmin(b->y, c->y)));
	y1 = (int)ceil(fmax(a->y, fmax(b->y, c->y)));
	x0 = x0 < 0 ? 0 : x0;
	y0 = y0 < 0 ? 0 : y0;
	x1 = x1 > n - 1 ? n - 1 : x1;
	y1 = y1 > n - 1 ? n - 1 : y1;
	for (int y = y0; y <= y1; y++)
		for (int x = x0; x <= x1; x++) {
			double px = x + 0.5, py = y + 0.5;
			double wa = ((b->x - px) * (c->y - py) -
				     (b->y - py) * (c->x - px)) / area;
			double wb = ((c->x - px) * (a->y - py) -
				     (c->y - py) * (a->x - px)) / area;
			double wc = 1 - wa - wb, z;
			size_t i = (size_t)y * n + x;

			if (wa < 0 || wb < 0 || wc < 0)
				continue;
			z = wa * a->z + wb * b->z + wc * c->z;
			if (!(z < v->depth[i]))
				continue;
			v->depth[i] = (float)z;
			for (int k = 0; k < 3; k++)
				v->rgb[i * 3 + k] = (float)(wa * a->c[k] +
							    wb * b->c[k] +
							    wc * c->c[k]);
		}
}

/* Outward normal at pixel (c, r) from its grid neighbours. */
static void
grid_normal(const struct om_scan *s, const double *pts, const bool *ok, int c,
	    int r, double n[3])
{
	int cols = s->cols;
	int cl = (c + cols - 1) % cols, cr = (c + 1) % cols;
	int ru = r > 0 ? r - 1 : r, rd = r + 1 < s->rows ? r + 1 : r;
	size_t me = (size_t)r * cols + c;
	size_t il = (size_t)r * cols + cl, ir = (size_t)r * cols + cr;
	size_t iu = (size_t)ru * cols + c, id = (size_t)rd * cols + c;
	double u[3], w[3], len;

	if (!ok[il])
		il = me;
	if (!ok[ir])
		ir = me;
	if (!ok[iu])
		iu = me;
	if (!ok[id])
		id = me;
	for (int k = 0; k < 3; k++) {
		u[k] = pts[ir * 3 + k] - pts[il * 3 + k];	/* along columns */
		w[k] = pts[iu * 3 + k] - pts[id * 3 + k];	/* upwards */
	}
	/* columns run to the subject's left (+x at the face), rows down:
	 * (left) x (up) points out of the face */
	n[0] = u[1] * w[2] - u[2] * w[1];
	n[1] = u[2] * w[0] - u[0] * w[2];
	n[2] = u[0] * w[1] - u[1] * w[0];
	len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
	if (len == 0) {
		n[0] = pts[me * 3];	/* no neighbours: the radial direction */
		n[1] = 0;
		n[2] = pts[me * 3 + 2];
		len = hypot(n[0], n[2]);
	}
	for (int k = 0; k < 3; k++)
		n[k] /= len > 0 ? len : 1;
}

/* A 3 x 5 pixel font of the ten digits, one row of three bits per entry. */
static const uint8_t digits[10][5] = {
	{ 7, 5, 5, 5, 7 }, { 2, 6, 2, 2, 7 }, { 7, 1, 7, 4, 7 },
	{ 7, 1, 7, 1, 7 }, { 5, 5, 7, 1, 1 }, { 7, 4, 7, 1, 7 },
	{ 7, 4, 7, 5, 7 }, { 7, 1, 1, 1, 1 }, { 7, 5, 7, 5, 7 },
	{ 7, 5, 7, 1, 7 },
};

static void
put(struct view *v, int x, int y, const float c[3])
{
	if (x < 0 || y < 0 || x >= v->size || y >= v->size)
		return;
	memcpy(v->rgb + ((size_t)y * v->size + x) * 3, c, 3 * sizeof(float));
}

static void
draw_number(struct view *v, int x, int y, int num, int px)
{
	static const float white[3] = { 1, 1, 1 };
	char text[8];

	snprintf(text, sizeof(text), "%d", num);
	for (int k = 0; text[k]; k++)
		for (int row = 0; row < 5; row++)
			for (int col = 0; col < 3; col++)
				if (digits[text[k] - '0'][row] & (4 >> col))
					for (int a = 0; a < px; a++)
						for (int b = 0; b < px; b++)
							put(v, x + (k * 4 + col) * px + a,
							    y + row * px + b, white);
}

static void
draw_landmarks(struct view *v, const struct om_scan *scan,
	       const struct om_landmarks *lm, bool labels)
{
	static const float red[3] = { 1, 0.05f, 0.05f };
	static const float yellow[3] = { 1, 0.85f, 0.05f };
	static const float cyan[3] = { 0.05f, 0.85f, 1 };
	int rad = v->size / 170 > 2 ? v->size / 170 : 2;
	int font = v->size / 400 > 1 ? v->size / 400 : 1;

	for (int i = 0; i < OM_POINT_MAX; i++) {
		const struct om_landmark_info *info = om_landmark_info(i);
		double x[3], p[3], sx, sy, z, rho;
		const float *col;
		int cx, cy;

		if (!lm->present[i])
			continue;
		if (lm->kind == OM_LANDMARKS_IMAGE) {
			if (om_scan_range_at(scan, lm->p[i][0], lm->p[i][1],
					     &rho) < 0)
				continue;	/* no surface to put it on */
			om_scan_point(scan, lm->p[i][0], lm->p[i][1], rho, x);
		} else {
			memcpy(x, lm->p[i], sizeof(x));
		}
		to_view(v, x, p);
		project(v, p, &sx, &sy, &z);
		cx = (int)floor(sx * v->scale + v->off[0]);
		cy = (int)floor(sy * v->scale + v->off[1]);
		if (cx < 0 || cy < 0 || cx >= v->size || cy >= v->size)
			continue;
		/* hidden behind the surface: more than 3 mm deeper */
		if (z > v->depth[(size_t)cy * v->size + cx] + 3.0)
			continue;
		col = !strcmp(info->group, "ref") ? red :
		      !strcmp(info->group, "mouth-slit") ? yellow : cyan;
		for (int dy = -rad; dy <= rad; dy++)
			for (int dx = -rad; dx <= rad; dx++)
				if (dx * dx + dy * dy <= rad * rad)
					put(v, cx + dx, cy + dy, col);
		if (labels)
			draw_number(v, cx + rad + 1, cy - rad - 5 * font,
				    info->index, font);
	}
}

static int
render(const struct om_scan *scan, struct view *v)
{
	size_t npx = (size_t)scan->cols * scan->rows, nvis = 0;
	double *pts = malloc(npx * 3 * sizeof(double));
	bool *ok = malloc(npx * sizeof(bool));
	struct rv *rv = malloc(npx * sizeof(*rv));
	double lo[2] = { INFINITY, INFINITY }, hi[2] = { -INFINITY, -INFINITY };
	double ext = 0, light[3] = { -0.35, 0.45, 0.82 };
	int ret = -ENOMEM;

	if (!pts || !ok || !rv)
		goto err;
	v->centre[0] = v->centre[1] = v->centre[2] = 0;
	for (size_t i = 0; i < npx; i++) {
		ok[i] = om_range_valid(scan->range[i]);
		if (!ok[i])
			continue;
		om_scan_point(scan, (double)(i % scan->cols),
			      (double)(i / scan->cols), scan->range[i], pts + i * 3);
		for (int k = 0; k < 3; k++)
			v->centre[k] += pts[i * 3 + k];
		nvis++;
	}
	if (nvis == 0) {
		cli_error("the scan has no range data");
		ret = -EINVAL;
		goto err;
	}
	for (int k = 0; k < 3; k++)
		v->centre[k] /= nvis;
	for (size_t i = 0; i < npx; i++)
		if (ok[i])
			for (int k = 0; k < 3; k++)
				ext = fmax(ext, fabs(pts[i * 3 + k] - v->centre[k]));
	v->dist = 4.0 * ext;
	double ln = sqrt(light[0] * light[0] + light[1] * light[1] +
			 light[2] * light[2]);

	for (int k = 0; k < 3; k++)
		light[k] /= ln;
	for (size_t i = 0; i < npx; i++) {
		double p[3], n[3], nv[3], sx, sy, z, lam;

		if (!ok[i])
			continue;
		to_view(v, pts + i * 3, p);
		project(v, p, &sx, &sy, &z);
		grid_normal(scan, pts, ok, (int)(i % scan->cols),
			    (int)(i / scan->cols), n);
		for (int k = 0; k < 3; k++)
			nv[k] = v->rot[k][0] * n[0] + v->rot[k][1] * n[1] +
				v->rot[k][2] * n[2];
		lam = 0.18 + 0.82 * fmax(0.0, nv[0] * light[0] + nv[1] * light[1] +
						     nv[2] * light[2]);
		rv[i].x = sx;
		rv[i].y = sy;
		rv[i].z = z;
		for (int k = 0; k < 3; k++)
			rv[i].c[k] = (float)(scan->rgb[i * 3 + k] * lam);
		lo[0] = fmin(lo[0], sx);
		lo[1] = fmin(lo[1], sy);
		hi[0] = fmax(hi[0], sx);
		hi[1] = fmax(hi[1], sy);
	}
	/* fit the drawing into the image with a 4% margin */
	v->scale = 0.92 * v->size / fmax(hi[0] - lo[0], hi[1] - lo[1]);
	v->off[0] = v->size / 2.0 - v->scale * (lo[0] + hi[0]) / 2;
	v->off[1] = v->size / 2.0 - v->scale * (lo[1] + hi[1]) / 2;
	for (size_t i = 0; i < npx; i++)
		if (ok[i]) {
			rv[i].x = rv[i].x * v->scale + v->off[0];
			rv[i].y = rv[i].y * v->scale + v->off[1];
		}
	for (int r = 0; r + 1 < scan->rows; r++)
		for (int c = 0; c < scan->cols; c++) {
			int c1 = (c + 1) % scan->cols;
			size_t a = (size_t)r * scan->cols + c;
			size_t b = (size_t)r * scan->cols + c1;
			size_t d = a + scan->cols, e = b + scan->cols;

			if (ok[a] && ok[e] && ok[b])
				raster_tri(v, &rv[a], &rv[e], &rv[b]);
			if (ok[a] && ok[d] && ok[e])
				raster_tri(v, &rv[a], &rv[d], &rv[e]);
		}
	ret = 0;
err:
	if (ret == -ENOMEM)
		cli_error("out of memory");
	free(pts);
	free(ok);
	free(rv);
	return ret;
}

static void
rotation(double yaw_deg, double pitch_deg, double r[3][3])
{
	double y = yaw_deg * M_PI / 180, p = pitch_deg * M_PI / 180;
	/* yaw: turn the head by -yaw about y, so +yaw brings its left side
	 * (+x) towards the camera; pitch: tip it by +pitch about x */
	double ry[3][3] = { { cos(y), 0, -sin(y) }, { 0, 1, 0 },
			    { sin(y), 0, cos(y) } };
	double rx[3][3] = { { 1, 0, 0 }, { 0, cos(p), -sin(p) },
			    { 0, sin(p), cos(p) } };

	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++) {
			r[i][j] = 0;
			for (int k = 0; k < 3; k++)
				r[i][j] += rx[i][k] * ry[k][j];
		}
}

int
cmd_render(int argc, char **argv)
{
	const char *out_path = NULL, *lm_path = NULL;
	double yaw = 0, pitch = 0;
	long size = 512;
	bool labels = false;
	struct view v = { 0 };
	struct om_scan *scan = NULL;
	struct om_landmarks lm;
	uint8_t *img = NULL;
	int status = 1;
	const struct opt opts[] = {
		OPT_OUTPUT(&out_path),
		OPT_NUM("yaw", &yaw),
		OPT_NUM("pitch", &pitch),
		OPT_WHOLE("size", OPT_LONG, &size, 16, 8192),
		OPT_YES("ortho", &v.ortho),
		OPT_STR("landmarks", &lm_path),
		OPT_YES("labels", &labels),
	};

	if (OPTS_PARSE(argc, argv, opts, usage, &status))
		return status;
	if (optind + 1 != argc || !out_path) {
		cli_error("need one SCAN.exr and -o VIEW.png (see --help)");
		return 2;
	}
	v.size = (int)size;
	rotation(yaw, pitch, v.rot);
	if (om_exr_read_file(argv[optind], &scan, &cli_log) < 0)
		goto out;
	if (lm_path && om_landmarks_read_file(lm_path, OM_NEED_NONE, &lm,
					      &cli_log) < 0)
		goto out;
	v.depth = malloc((size_t)v.size * v.size * sizeof(float));
	v.rgb = malloc((size_t)v.size * v.size * 3 * sizeof(float));
	img = malloc((size_t)v.size * v.size * 3);
	if (!v.depth || !v.rgb || !img) {
		cli_error("out of memory");
		goto out;
	}
	for (size_t i = 0; i < (size_t)v.size * v.size; i++) {
		v.depth[i] = INFINITY;
		v.rgb[i * 3] = v.rgb[i * 3 + 1] = v.rgb[i * 3 + 2] = 0.02f;
	}
	if (render(scan, &v) < 0)
		goto out;
	if (lm_path)
		draw_landmarks(&v, scan, &lm, labels);
	for (size_t i = 0; i < (size_t)v.size * v.size * 3; i++)
		img[i] = om_srgb8(v.rgb[i]);
	if (png_write_rgb(out_path, v.size, v.size, img) < 0)
		goto out;
	status = 0;
out:
	free(v.depth);
	free(v.rgb);
	free(img);
	om_scan_destroy(scan);
	return status;
}
