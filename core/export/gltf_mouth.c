/*
 * The glTF export's teeth (mouth.h): what the frame output draws inside
 * the parted lips (core/warp/teeth.c), as geometry a glTF viewer renders
 * behind the face mesh.
 *
 * Each row is a strip over the neutral mouth's width, OM_TEETH_CROWN_MM of
 * crown and TEETH_GUM_MM of gum, standing TEETH_BEHIND_MM behind the skin
 * at the middle and turning back with the arch towards the corners
 * (TEETH_ARCH_MM more there), in front of the cavity sheet (10 mm behind
 * the skin). The upper row's incisal edge is OM_TEETH_EDGE_MM under the
 * neutral slit and does not move; the lower row stands TEETH_LOWER_BACK_MM
 * behind it, its edge OM_TEETH_OVERBITE_MM above the upper's, and drops
 * with the chin tip (teeth.c's jaw: only the chin's fall, never a rise),
 * one morph target per expression, so the face's six weights move it.
 * The light is teeth.c's (om_teeth_shade) in the vertex colours, without
 * the lips' shadow (the lips are wherever the viewer's weights put them).
 * Everything is the avatar's own: its slit, its skin, its chin's motion.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/layout.h"
#include "core/mem.h"
#include "core/mesh.h"
#include "core/teeth.h"
#include "mouth.h"

#define TEETH_BEHIND_MM 4.0	/* the front teeth behind the skin */
#define TEETH_ARCH_MM 4.0	/* further back at the corners */
#define TEETH_LOWER_BACK_MM 1.5	/* the lower row behind the upper */
#define TEETH_GUM_MM 4.0	/* gum past each crown */
#define TEETH_DX_MM 0.5		/* column spacing */
#define MM 0.001		/* mm -> m */
#define ROWS 5			/* per column: edge, mid, crown, gum, gum */

/* TEETH_BEHIND_MM + TEETH_ARCH_MM + TEETH_LOWER_BACK_MM must stay under
 * OM_GLTF_CAVITY_MM, so the teeth stand in front of the cavity sheet: a
 * floating sum is no integer constant expression for _Static_assert (clang
 * refuses it), so test_gltf_teeth checks every tooth vertex's depth. */

/* The skin's range at (c, r), else the nearest within 4 mm in its column;
 * false when none. */
static bool
skin_at(const struct om_scan *scan, double c, double r, double *rho)
{
	int reach = (int)ceil(4.0 / scan->pitch);

	for (int d = 0; d <= reach; d++)
		if (om_scan_range_at(scan, c, r - d, rho) == 0 ||
		    om_scan_range_at(scan, c, r + d, rho) == 0)
			return true;
	return false;
}

static void
row_fini(struct om__teeth_row *t)
{
	OM_FREE_ALL(t->pos, t->nrm, t->rgb, t->index);
	for (int k = 0; k < OM_EXPR_COUNT; k++)
		free(t->target[k]);
	memset(t, 0, sizeof(*t));
}

/* The triangles of a strip of cols_n columns of rows_n vertices each
 * (column-major), two per quad between neighbouring columns and rows,
 * facing out (the normals' side), none between rows `skip` and skip + 1
 * (two copies of one row) or at a column without data (ok false). */
static void
quads(struct om__teeth_row *t, int cols_n, int rows_n, int skip,
      const bool *ok)
{
	for (int j = 0; j + 1 < cols_n; j++)
		for (int i = 0; i + 1 < rows_n; i++) {
			uint32_t a = (uint32_t)(j * rows_n + i), b = a + rows_n;
			uint32_t q[6] = { a, b, a + 1, b, b + 1, a + 1 };
			const float *pa = t->pos + a * 3, *pb = t->pos + b * 3;
			const float *pd = t->pos + (a + 1) * 3;
			double e1[3], e2[3], out;

			if (i == skip || !ok[j] || !ok[j + 1])
				continue;
			for (int d = 0; d < 3; d++) {
				e1[d] = pb[d] - pa[d];
				e2[d] = pd[d] - pa[d];
			}
			/* (e1 x e2) . the outward normal at a */
			out = (e1[1] * e2[2] - e1[2] * e2[1]) * t->nrm[a * 3] +
			      (e1[0] * e2[1] - e1[1] * e2[0]) * t->nrm[a * 3 + 2];
			if (out < 0) {
				q[1] = a + 1;
				q[2] = b;
				q[4] = a + 1;
				q[5] = b + 1;
			}
			memcpy(t->index + t->tri_n * 3, q, sizeof(q));
			t->tri_n += 2;
		}
}

/* The outward normal (radial, level) of the point p (mm) into n. */
static void
radial(const double p[3], float n[3])
{
	double len = hypot(p[0], p[2]);

	n[0] = (float)(len > 0 ? p[0] / len : 0.0);
	n[1] = 0.0f;
	n[2] = (float)(len > 0 ? p[2] / len : 1.0);
}

/* Row `lower` of the warp's teeth into *t; 0 or -ENOMEM. */
static int
row_make(const struct om_warp *warp, bool lower, struct om__teeth_row *t)
{
	static const float tooth[3] = OM_TEETH_RGB, gum[3] = OM_TEETH_GUM_RGB;
	const struct om_scan *scan = om_warp_scan(warp);
	double box[4], s_c, s_r, half, c_mid, edge, y[ROWS];
	int cols_n, J;
	bool *ok;

	if (!om_warp_slit_box(warp, box))
		return 0;
	om_warp_scales(warp, &s_c, &s_r);
	c_mid = (box[0] + box[2]) / 2.0;
	half = (box[2] - box[0]) / 2.0 * s_c;
	J = (int)ceil(half / TEETH_DX_MM);
	cols_n = 2 * J + 1;
	/* mm under the neutral slit: the edge, the crown, then the gum */
	edge = lower ? OM_TEETH_EDGE_MM - OM_TEETH_OVERBITE_MM : OM_TEETH_EDGE_MM;
	for (int i = 0; i < ROWS; i++) {
		double d = i < 3 ? OM_TEETH_CROWN_MM * i / 2.0 :
				   OM_TEETH_CROWN_MM + TEETH_GUM_MM * (i - 3);

		y[i] = lower ? edge + d : edge - d;
	}
	t->n = (size_t)cols_n * ROWS;
	t->pos = malloc(t->n * 3 * sizeof(float));
	t->nrm = malloc(t->n * 3 * sizeof(float));
	t->rgb = malloc(t->n * 3 * sizeof(float));
	t->index = malloc((size_t)(cols_n - 1) * (ROWS - 1) * 6 * sizeof(uint32_t));
	ok = malloc((size_t)cols_n * sizeof(*ok));
	if (!t->pos || !t->nrm || !t->rgb || !t->index || !ok) {
		free(ok);
		return -ENOMEM;
	}
	for (int j = 0; j < cols_n; j++) {
		double x = fmax(-half, fmin(half, (j - J) * TEETH_DX_MM));
		double c = c_mid + x / s_c, s = om_warp_slit_row(warp, c);
		double u = half > 0 ? fabs(x) / half : 1.0, slit_rho;
		double back = TEETH_BEHIND_MM + TEETH_ARCH_MM * u * u +
			      (lower ? TEETH_LOWER_BACK_MM : 0.0);
		float f = om_teeth_shade(x, half, TEETH_DX_MM, INFINITY);
		float fg = om_teeth_shade(x, half, 1e-9, INFINITY);

		if (lower) {
			f *= OM_TEETH_LOWER_SHADE;
			fg *= OM_TEETH_LOWER_SHADE;
		}
		ok[j] = skin_at(scan, c, s, &slit_rho);
		for (int i = 0; i < ROWS; i++) {
			size_t v = (size_t)j * ROWS + i;
			double r = s + y[i] / s_r, rho, p[3];

			if (!ok[j] || om_scan_range_at(scan, c, r, &rho) < 0)
				rho = ok[j] ? slit_rho : 1.0 + back;
			om_scan_point(scan, c, r, rho - back, p);
			radial(p, t->nrm + v * 3);
			for (int d = 0; d < 3; d++) {
				t->pos[v * 3 + d] = (float)(p[d] * MM);
				t->rgb[v * 3 + d] = (i < 3 ? tooth[d] * f :
							     gum[d] * fg);
			}
		}
	}
	quads(t, cols_n, ROWS, 2, ok);
	free(ok);
	if (!t->tri_n) {	/* no range at the slit */
		row_fini(t);
		return 0;
	}
	if (!lower)
		return 0;
	/* the jaw: the chin tip's fall in each expression at intensity 1 */
	for (int k = 0; k < OM_EXPR_COUNT; k++) {
		double w[OM_EXPR_COUNT] = { 0 }, src[OM_POINT_MAX][3];
		double dst[OM_POINT_MAX][3], fall;

		w[k] = 1.0;
		t->target[k] = calloc(t->n * 3, sizeof(float));
		if (!t->target[k])
			return -ENOMEM;
		if (om_warp_points(warp, w, src, dst, NULL) < 0)
			continue;	/* (w is valid) */
		fall = fmin(dst[OM_LM_CHIN_TIP][1] - src[OM_LM_CHIN_TIP][1], 0.0);
		for (size_t v = 0; v < t->n; v++)
			t->target[k][v * 3 + 1] = (float)(fall * MM);
	}
	return 0;
}

/*
 * The lips' seal: a dark strip behind each lip's edge at the neutral slit,
 * reaching SEAL_MM past the other lip's edge, SEAL_BEHIND_MM inside the skin, that
 * moves with its lip's row of the face mesh (the face's own targets there).
 * The face mesh is split along the slit (no triangle crosses it), and
 * through that one row's gap a closed mouth showed the teeth as a light
 * line; the frame output shows them only where the lips parted by 1 mm or
 * more. Behind an opened mouth the strips are the lips' shadow on the
 * teeth (teeth.c's is 1.5 mm). Per column of the mesh over the slit and
 * SEAL_SIDE_MM past its ends: the upper lip's edge, the strip's lower end,
 * the lower strip's upper end, the lower lip's edge.
 */
#define SEAL_MM 1.0
#define SEAL_BEHIND_MM 1.0
#define SEAL_SIDE_MM 3.0

static int
seal_make(const struct om_warp *warp, const struct om_mesh *mesh,
	  const float *field, struct om__teeth_row *t)
{
	static const float dark[3] = OM_TEETH_CAVITY_RGB;
	const struct om_scan *scan = om_warp_scan(warp);
	size_t nv = mesh->vertex_count;
	double box[4], s_c, s_r;
	int c0, cols_n, used = 0;
	bool *ok;

	if (!om_warp_slit_box(warp, box))
		return 0;
	om_warp_scales(warp, &s_c, &s_r);
	c0 = (int)floor(box[0] - SEAL_SIDE_MM / s_c);
	cols_n = (int)ceil(box[2] + SEAL_SIDE_MM / s_c) - c0 + 1;
	t->pos = malloc((size_t)cols_n * 4 * 3 * sizeof(float));
	t->nrm = malloc((size_t)cols_n * 4 * 3 * sizeof(float));
	t->rgb = malloc((size_t)cols_n * 4 * 3 * sizeof(float));
	t->index = malloc((size_t)cols_n * 3 * 6 * sizeof(uint32_t));
	ok = calloc((size_t)cols_n, sizeof(*ok));
	for (int k = 0; k < OM_EXPR_COUNT; k++)
		t->target[k] = malloc((size_t)cols_n * 4 * 3 * sizeof(float));
	if (!t->pos || !t->nrm || !t->rgb || !t->index || !ok ||
	    !t->target[OM_EXPR_COUNT - 1] || !t->target[0] || !t->target[1] ||
	    !t->target[2] || !t->target[3] || !t->target[4]) {
		free(ok);
		return -ENOMEM;
	}
	for (int j = 0; j < cols_n; j++) {
		int c = ((c0 + j) % scan->cols + scan->cols) % scan->cols;
		long up = -1, lo = -1;
		double r = ceil(om_warp_slit_row(warp, c)), gap, rad[2];

		if (r >= 1 && r < scan->rows) {
			up = om_mesh_vertex_of_pixel(mesh, (size_t)(r - 1) * scan->cols + c);
			lo = om_mesh_vertex_of_pixel(mesh, (size_t)r * scan->cols + c);
		}
		/* a column of the mesh's (coarse meshes keep some) */
		if (up < 0 || lo < 0)
			continue;
		/* the used columns packed: quads join neighbouring ones */
		ok[used] = true;
		gap = SEAL_MM + fabs(mesh->position[(size_t)up * 3 + 1] -
				     mesh->position[(size_t)lo * 3 + 1]);
		rad[0] = hypot(mesh->position[up * 3], mesh->position[up * 3 + 2]);
		rad[1] = hypot(mesh->position[lo * 3], mesh->position[lo * 3 + 2]);
		for (int i = 0; i < 4; i++) {
			size_t v = (size_t)used * 4 + i, m = (size_t)(i < 2 ? up : lo);
			/* the ends inside both lips */
			double to = i == 0 || i == 3 ?
					    rad[i / 2] - 0.8 * SEAL_BEHIND_MM :
					    fmin(rad[0], rad[1]) - 1.2 * SEAL_BEHIND_MM;
			double p[3];
			float n[3];

			for (int d = 0; d < 3; d++)
				p[d] = mesh->position[m * 3 + d];
			radial(p, n);
			p[0] *= to / rad[i / 2];
			p[2] *= to / rad[i / 2];
			p[1] += i == 1 ? -gap : i == 2 ? gap : 0.0;
			for (int d = 0; d < 3; d++) {
				t->pos[v * 3 + d] = (float)(p[d] * MM);
				t->nrm[v * 3 + d] = n[d];
				t->rgb[v * 3 + d] = dark[d];
				for (int k = 0; k < OM_EXPR_COUNT; k++)
					t->target[k][v * 3 + d] = (float)(
						field[((size_t)k * nv + m) * 3 + d] * MM);
			}
		}
		used++;
	}
	t->n = (size_t)used * 4;
	quads(t, used, 4, 1, ok);
	free(ok);
	if (!t->tri_n)
		row_fini(t);
	return 0;
}

int
om__teeth_rows(const struct om_warp *warp, const struct om_mesh *mesh,
	       const float *field, struct om__teeth_row row[OM__MOUTH_PARTS])
{
	int ret;

	memset(row, 0, OM__MOUTH_PARTS * sizeof(*row));
	ret = row_make(warp, false, &row[0]);
	if (ret == 0)
		ret = row_make(warp, true, &row[1]);
	if (ret == 0)
		ret = seal_make(warp, mesh, field, &row[2]);
	if (ret < 0)
		om__teeth_rows_fini(row);
	return ret;
}

void
om__teeth_rows_fini(struct om__teeth_row row[OM__MOUTH_PARTS])
{
	for (int k = 0; k < OM__MOUTH_PARTS; k++)
		row_fini(&row[k]);
}
