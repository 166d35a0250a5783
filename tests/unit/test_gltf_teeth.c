/*
 * core/gltf's mouth interior (gltf.h, gltf_mouth.c), read back with the
 * independent reader (glb_read.h): the teeth's and the seal's nodes and
 * meshes, their accessors' counts and bounds, the lower teeth falling with
 * the chin's morph while the upper ones stay, every tooth behind the lips
 * (inside the head's skin at the slit, in front of the cavity sheet), the
 * edges where core/teeth.h puts them, the colours teeth.c's.
 */
#include "config.h"

#include <math.h>
#include <stdlib.h>

#include "core/basis.h"
#include "core/gltf.h"
#include "core/teeth.h"
#include "test.h"
#include "unit/glb_read.h"
#include "unit/head_fixture.h"

#define COLS 192
#define ROWS 160

static struct om_scan *scan;
static struct om_landmarks lm;
static struct om_model model;
static struct om_warp *cart;
static struct glb_file glb;
static void *buf;

static const char *const part[4] = { "avatar", "teeth_upper", "teeth_lower",
				       "lip_seal" };

static long
attr(json_t *obj, const char *name)
{
	json_t *v = json_object_get(obj, name);

	return v ? (long)json_integer_value(v) : -1;
}

static json_t *
prim_of(int mesh)
{
	return json_array_get(json_object_get(glb_get(&glb, "meshes", (size_t)mesh),
					      "primitives"), 0);
}

/* Accessor `name` of mesh `mesh`'s primitive (target `t` >= 0: of that
 * morph target), dense; NULL when it is not there. */
static double *
read_attr(int mesh, int t, const char *name, size_t *count)
{
	json_t *prim = prim_of(mesh), *from;
	size_t k;

	from = t < 0 ? json_object_get(prim, "attributes") :
		       json_array_get(json_object_get(prim, "targets"), (size_t)t);
	if (!json_object_get(from, name))
		return NULL;
	return glb_accessor(&glb, attr(from, name), count, &k);
}

/* Its nodes and meshes: the face first, then the three parts. */
static void
nodes_and_meshes(void)
{
	json_t *scene = json_object_get(json_array_get(json_object_get(glb.json,
						"scenes"), 0), "nodes");
	json_t *mat = glb_get(&glb, "materials", 1);

	CHECK_INT_EQ(json_array_size(json_object_get(glb.json, "nodes")), 4);
	CHECK_INT_EQ(json_array_size(json_object_get(glb.json, "meshes")), 4);
	CHECK_INT_EQ(json_array_size(scene), 4);
	for (int k = 0; k < 4; k++) {
		json_t *node = glb_get(&glb, "nodes", (size_t)k);
		json_t *mesh = glb_get(&glb, "meshes", (size_t)k);

		CHECK(!strcmp(json_string_value(json_object_get(node, "name")) ?: "",
			      part[k]));
		CHECK(!strcmp(json_string_value(json_object_get(mesh, "name")) ?: "",
			      part[k]));
		CHECK_INT_EQ(attr(node, "mesh"), k);
		CHECK_INT_EQ(json_integer_value(json_array_get(scene, (size_t)k)), k);
		CHECK_INT_EQ(attr(prim_of(k), "material"), k ? 1 : 0);
		CHECK_INT_EQ(attr(prim_of(k), "mode"), 4);
	}
	CHECK(!strcmp(json_string_value(json_object_get(mat, "name")) ?: "",
		      "mouth"));
	/* the upper row has no targets; the others the face's six, named */
	CHECK(json_object_get(prim_of(1), "targets") == NULL);
	for (int m = 2; m < 4; m++) {
		json_t *names = json_object_get(json_object_get(
			glb_get(&glb, "meshes", (size_t)m), "extras"), "targetNames");

		CHECK_INT_EQ(json_array_size(json_object_get(prim_of(m), "targets")),
			     OM_EXPR_COUNT);
		CHECK_INT_EQ(json_array_size(json_object_get(
			glb_get(&glb, "meshes", (size_t)m), "weights")), OM_EXPR_COUNT);
		for (int e = 0; e < OM_EXPR_COUNT; e++)
			CHECK(!strcmp(json_string_value(json_array_get(names, (size_t)e)) ?: "",
				      om_expr_name(e)));
	}
}

/* Each part's accessors: one count for its attributes and targets, indices
 * in range and whole triangles, POSITION min and max the stored values'. */
static void
accessors_hold(void)
{
	for (int m = 1; m < 4; m++) {
		json_t *prim = prim_of(m);
		json_t *pa = glb_get(&glb, "accessors",
				     (size_t)attr(json_object_get(prim, "attributes"),
						  "POSITION"));
		size_t n = 0, c = 0, ni = 0, bad = 0;
		double *pos = read_attr(m, -1, "POSITION", &n);
		double *nrm = read_attr(m, -1, "NORMAL", &c);
		double *rgb = NULL, *idx = NULL;
		size_t k;

		CHECK(pos && nrm && c == n && n > 20);
		free(nrm);
		rgb = read_attr(m, -1, "COLOR_0", &c);
		CHECK(rgb && c == n);
		idx = glb_accessor(&glb, attr(prim, "indices"), &ni, &k);
		CHECK(idx && ni % 3 == 0 && ni >= 3 * 20);
		for (size_t i = 0; idx && i < ni; i++)
			bad += idx[i] >= n;
		for (int j = 0; pos && j < 3; j++) {
			double lo = INFINITY, hi = -INFINITY;

			for (size_t v = 0; v < n; v++) {
				lo = fmin(lo, pos[v * 3 + j]);
				hi = fmax(hi, pos[v * 3 + j]);
			}
			bad += json_real_value(json_array_get(json_object_get(pa, "min"),
							      (size_t)j)) != lo;
			bad += json_real_value(json_array_get(json_object_get(pa, "max"),
							      (size_t)j)) != hi;
		}
		for (int e = 0; m > 1 && e < OM_EXPR_COUNT; e++) {
			double *d = read_attr(m, e, "POSITION", &c);

			bad += !d || c != n;
			free(d);
		}
		CHECK_INT_EQ(bad, 0);
		printf("# %s: %zu vertices, %zu triangles\n", part[m], n, ni / 3);
		free(pos);
		free(rgb);
		free(idx);
	}
}

/* mm under the neutral slit and mm inside the skin of a point (metres). */
static bool
under_and_inside(const double *p, double *under, double *inside)
{
	double x[3] = { p[0] * 1000.0, p[1] * 1000.0, p[2] * 1000.0 };
	double c, r, rho, skin;

	om_scan_cylinder(scan, x, &c, &r, &rho);
	*under = (r - om_warp_slit_row(cart, c)) * scan->pitch;
	if (om_scan_range_at(scan, c, r, &skin) < 0)
		return false;
	*inside = skin - rho;
	return true;
}

/* Behind the lips: every tooth inside the skin by 4 mm or more and in front
 * of the cavity sheet (10 mm); the upper incisal edge OM_TEETH_EDGE_MM under
 * the neutral slit, the lower one OM_TEETH_OVERBITE_MM above it; each row a
 * crown and a gum tall. */
static void
teeth_sit_behind_the_lips(void)
{
	for (int m = 1; m <= 2; m++) {
		size_t n = 0, bad = 0, nodata = 0;
		double *pos = read_attr(m, -1, "POSITION", &n);
		double lo = INFINITY, hi = -INFINITY, in_lo = INFINITY, in_hi = 0;
		double edge = m == 1 ? OM_TEETH_EDGE_MM :
				       OM_TEETH_EDGE_MM - OM_TEETH_OVERBITE_MM;

		for (size_t v = 0; pos && v < n; v++) {
			double under, inside;

			if (!under_and_inside(pos + v * 3, &under, &inside)) {
				nodata++;
				continue;
			}
			lo = fmin(lo, under);
			hi = fmax(hi, under);
			in_lo = fmin(in_lo, inside);
			in_hi = fmax(in_hi, inside);
			bad += inside < 4.0 - 1e-3 || inside > 10.0 - 1e-3;
		}
		printf("# %s: %.2f .. %.2f mm under the neutral slit, %.2f .. "
		       "%.2f mm inside the skin\n", part[m], lo, hi, in_lo, in_hi);
		CHECK(pos != NULL);
		CHECK_INT_EQ(bad, 0);
		CHECK_INT_EQ(nodata, 0);
		/* (the edge row's points at the slit: the fixture's slit is
		 * level, the scan's rows straight) */
		CHECK_NEAR(m == 1 ? hi : lo, edge, 0.01);
		CHECK_NEAR(hi - lo, OM_TEETH_CROWN_MM + 4.0, 0.01);
		free(pos);
	}
}

/* The lower row falls with the chin's morph: each target moves every
 * vertex by the same (0, fall, 0), fall the face's target at its vertex
 * nearest the chin tip (never a rise); the upper row has no target. */
static void
lower_teeth_follow_the_chin(void)
{
	double img[OM_POINT_MAX][2], best = INFINITY;
	size_t n = 0, nf = 0, chin = 0, bad = 0;
	double *face = read_attr(0, -1, "POSITION", &nf), *chin_xyz;
	double tip[3];

	om_warp_source_pixels(cart, img);
	om_scan_point(scan, img[OM_LM_CHIN_TIP][0], img[OM_LM_CHIN_TIP][1],
		      (double)scan->range[(size_t)lround(img[OM_LM_CHIN_TIP][1]) *
					  COLS + (size_t)lround(img[OM_LM_CHIN_TIP][0])],
		      tip);
	for (size_t v = 0; face && v < nf; v++) {
		double d = hypot(hypot(face[v * 3] * 1000 - tip[0],
				       face[v * 3 + 1] * 1000 - tip[1]),
				 face[v * 3 + 2] * 1000 - tip[2]);

		if (d < best) {
			best = d;
			chin = v;
		}
	}
	CHECK(face && best < 2.0);
	for (int e = 0; e < OM_EXPR_COUNT; e++) {
		double *dt = read_attr(2, e, "POSITION", &n);
		double *df = read_attr(0, e, "POSITION", &nf);
		double fall;

		CHECK(dt && df);
		if (!dt || !df) {
			free(dt);
			free(df);
			continue;
		}
		chin_xyz = df + chin * 3;
		fall = fmin(chin_xyz[1], 0.0);
		for (size_t v = 0; v < n; v++)
			bad += dt[v * 3] != 0 || dt[v * 3 + 2] != 0 ||
			       dt[v * 3 + 1] != dt[1];
		printf("# %s: lower teeth %+.2f mm, the face's chin (%+.2f, "
		       "%+.2f, %+.2f) mm\n", om_expr_name(e), dt[1] * 1000,
		       chin_xyz[0] * 1000, chin_xyz[1] * 1000, chin_xyz[2] * 1000);
		CHECK(dt[1] <= 0.0);
		CHECK_NEAR(dt[1] * 1000, fall * 1000, 0.3);
		if (e == OM_EXPR_SURPRISE)	/* the fixture's jaw drops */
			CHECK(dt[1] * 1000 < -4.0);
		free(dt);
		free(df);
	}
	CHECK_INT_EQ(bad, 0);
	free(face);
}

/* The seal moves with the lips: each vertex's delta is the face's at one of
 * its vertices (copied), and it stays behind the skin. */
static void
seal_moves_with_the_lips(void)
{
	size_t n = 0, nf = 0, bad = 0, moving = 0;
	double *pos = read_attr(3, -1, "POSITION", &n);
	double *dt = read_attr(3, OM_EXPR_SURPRISE, "POSITION", &n);
	double *df = read_attr(0, OM_EXPR_SURPRISE, "POSITION", &nf);

	CHECK(pos && dt && df);
	for (size_t v = 0; dt && df && v < n; v++) {
		bool found = false;

		for (size_t f = 0; f < nf && !found; f++)
			found = dt[v * 3] == df[f * 3] &&
				dt[v * 3 + 1] == df[f * 3 + 1] &&
				dt[v * 3 + 2] == df[f * 3 + 2];
		bad += !found;
		moving += fabs(dt[v * 3 + 1]) > 1e-3;
	}
	for (size_t v = 0; pos && v < n; v++) {
		double under, inside;

		bad += under_and_inside(pos + v * 3, &under, &inside) &&
		       (inside < 0.5 || fabs(under) > 4.0);
	}
	CHECK_INT_EQ(bad, 0);
	CHECK(moving > n / 4);	/* the lower lip's half, with the jaw */
	free(pos);
	free(dt);
	free(df);
}

/* The colours: crowns ivory (OM_TEETH_RGB times a shade), the gum
 * OM_TEETH_GUM_RGB's, the lower row darker, the seal the cavity's. */
static void
colours_are_teeth_c_s(void)
{
	static const float tooth[3] = OM_TEETH_RGB, gum[3] = OM_TEETH_GUM_RGB;
	static const float dark[3] = OM_TEETH_CAVITY_RGB;
	double top[3] = { 0 };

	for (int m = 1; m <= 3; m++) {
		size_t n = 0, crowns = 0, gums = 0, other = 0;
		double *rgb = read_attr(m, -1, "COLOR_0", &n);

		for (size_t v = 0; rgb && v < n; v++) {
			const double *c = rgb + v * 3;
			double f = c[0] / tooth[0], g = c[0] / gum[0];

			if (m == 3) {
				other += fabs(c[0] - dark[0]) > 1e-6 ||
					 fabs(c[1] - dark[1]) > 1e-6 ||
					 fabs(c[2] - dark[2]) > 1e-6;
			} else if (fabs(c[1] - f * tooth[1]) < 1e-4 &&
				   fabs(c[2] - f * tooth[2]) < 1e-4) {
				crowns++;
				other += f > 1.0 + 1e-6 || f < 0.1;
				top[m] = fmax(top[m], f);
			} else if (fabs(c[1] - g * gum[1]) < 1e-4 &&
				   fabs(c[2] - g * gum[2]) < 1e-4) {
				gums++;
			} else {
				other++;
			}
		}
		CHECK(rgb != NULL);
		CHECK_INT_EQ(other, 0);
		if (m < 3)
			CHECK(2 * crowns == 3 * gums && gums > 0);	/* 3 rows, 2 */
		free(rgb);
	}
	CHECK_NEAR(top[1], 1.0, 1e-6);	/* the middle's light */
	CHECK_NEAR(top[2], OM_TEETH_LOWER_SHADE, 1e-6);
}

int
main(void)
{
	struct om_warp_params params;
	struct om_gltf_params gp;
	struct om_gltf_info info;
	uint8_t png[40] = { 0x89, 'P', 'N', 'G' };	/* bytes, not checked */
	size_t len = 0;

	scan = head_fixture(COLS, ROWS, &lm, &model);
	if (!scan)
		return 1;
	om_warp_params_default(&params);
	params.domain = OM_DOMAIN_CARTESIAN;
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &params, &cart, NULL), 0);
	if (!cart)
		return 1;
	om_gltf_params_default(&gp);
	gp.png = png;
	gp.png_len = sizeof(png);
	CHECK_INT_EQ(om_gltf_encode(cart, &gp, &buf, &len, &info, NULL), 0);
	CHECK_INT_EQ(glb_open(buf, len, &glb), 0);
	if (!glb.json)
		return test_done();
	CHECK(info.mouth_vertex_count > 100 && info.mouth_triangle_count > 100);
	RUN(nodes_and_meshes);
	RUN(accessors_hold);
	RUN(teeth_sit_behind_the_lips);
	RUN(lower_teeth_follow_the_chin);
	RUN(seal_moves_with_the_lips);
	RUN(colours_are_teeth_c_s);
	glb_close(&glb);
	free(buf);
	om_warp_destroy(cart);
	om_scan_destroy(scan);
	return test_done();
}
