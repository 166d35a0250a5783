/*
 * The fidelity harness's evaluator: how close the warp's motion of every
 * face vertex of a held-out person is to the true FACS displacement.
 *
 * usage: fidelity --model M.tsv [--domain image|cartesian] [--json OUT]
 *                 [--mu MU] [--r-fixed R] [--no-slit] [--slit-fade F]
 *                 [--dump OUT.tsv] [--oracle-out OUT.tsv]
 *                 [--gauge-out OUT.tsv]
 *                 [--max-shape X] [--max-mean Z]
 *                 [--max-ceiling-ratio Y] DIR...
 *
 * Each DIR is one person made by tests/fidelity/people.py: scan.exr (the
 * imported head), lm.tsv (its image landmarks: the 59 and the extra
 * standard points), truth.tsv (every face vertex in the scan's frame, the
 * point it is, and its true displacement per expression). The model's n
 * points are used (om_model_points: 59, or the denser sets with extra
 * points). For each person and expression at intensity 1.0 three warps of
 * eq. 4-6:
 *
 *   omote      the product: the 11 enrolled points, the others placed from
 *              the model's neutral, targets from the model (omote synth)
 *   omote-all  the same model with all n points where they truly are
 *   ceiling    all n points where they are, moved by their true motion
 *
 * and, as "points", the model's motion at its n points themselves (in the
 * scan's head frame) against theirs: the model's error without the warp's.
 *
 * --oracle-out writes the model a faithful analysis would give: the
 * people's mean true motion at the points in their scan frames (the
 * model's neutral kept); evaluated like any model it says what is left
 * when the analysis loses nothing. --gauge-out writes the model with each
 * expression's change moved by the rigid motion that brings it closest to
 * these people's true motion at the points (core/data/make-model.sh, on
 * calibration people).
 *
 * Each is evaluated with om_warp_eval at every face vertex the scan sees
 * (the cast's range within 1 mm of the vertex), and compared with the truth
 * over all of them at once: the fitted scale s = <m, t> / <m, m> (what the
 * warp's motion m must be multiplied by to match the truth t), the raw
 * error |m - t| / |t| and the shape error |s m - t| / |t| (1.0 = no warp).
 * Figures are means over the people. Exit 1 when a threshold is missed.
 */
#include "config.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lapacke.h>

#include "core/exr.h"
#include "core/frame.h"
#include "core/landmarks.h"
#include "core/mem.h"
#include "core/model.h"
#include "core/scan.h"
#include "core/warp.h"
#include "log_stderr.h"

#define NE OM_EXPR_COUNT
#define NV_MAX 20000
#define VISIBLE_MM 1.0

enum { W_OMOTE, W_OMOTE_ALL, W_CEILING, W_POINTS, NW };
static const char *const wname[NW] = { "omote", "omote-all", "ceiling",
				       "points" };

struct person {
	struct om_scan *scan;
	struct om_landmarks lm;
	int n;			/* visible vertices */
	double (*xyz)[3];	/* n: scan frame, mm */
	double (*img)[3];	/* n: column, row, range of the vertex */
	double (*truth)[NE][3];	/* n: true displacement, mm */
	int *vertex;		/* n: its ICT vertex */
	double point_truth[OM_POINT_MAX][NE][3];
	bool has_point[OM_POINT_MAX];
	int total;		/* face vertices in truth.tsv */
};

struct figures {
	double scale, raw, shape;
};

LOG_STDERR(logger, "fidelity");

static void
person_free(struct person *p)
{
	om_scan_destroy(p->scan);
	OM_FREE_ALL(p->xyz, p->img, p->truth, p->vertex);
}

/* Reads DIR/truth.tsv, keeping the vertices the scan sees. */
static int
read_truth(const char *dir, int points, struct person *p)
{
	char path[4096], line[4096];
	FILE *f;
	int lineno = 0, header = 0;

	snprintf(path, sizeof(path), "%s/truth.tsv", dir);
	f = fopen(path, "r");
	if (!f) {
		fprintf(stderr, "fidelity: %s: %s\n", path, strerror(errno));
		return -1;
	}
	p->xyz = calloc(NV_MAX, sizeof(*p->xyz));
	p->img = calloc(NV_MAX, sizeof(*p->img));
	p->truth = calloc(NV_MAX, sizeof(*p->truth));
	p->vertex = calloc(NV_MAX, sizeof(*p->vertex));
	if (!p->xyz || !p->img || !p->truth || !p->vertex) {
		fclose(f);
		return -1;
	}
	while (fgets(line, sizeof(line), f)) {
		double v[3 + 3 * NE], c, r, rho, have;
		char *s = line, *end;
		long id, point;

		lineno++;
		if (line[0] == '#')
			continue;
		if (!header) {
			header = strncmp(line, "vertex\tpoint\tx\ty\tz", 18) == 0;
			if (!header)
				goto bad;
			continue;
		}
		id = strtol(s, &end, 10);
		if (end == s)
			goto bad;
		s = end;
		point = strtol(s, &end, 10);
		if (end == s || point < 0 || point > OM_POINT_MAX)
			goto bad;
		s = end;
		for (int k = 0; k < 3 + 3 * NE; k++) {
			v[k] = strtod(s, &end);
			if (end == s || !isfinite(v[k]))
				goto bad;
			s = end;
		}
		p->total++;
		if (point > 0) {
			p->has_point[point - 1] = true;
			memcpy(p->point_truth[point - 1], v + 3,
			       sizeof(p->point_truth[0]));
		}
		om_scan_cylinder(p->scan, v, &c, &r, &rho);
		if (om_scan_range_at(p->scan, c, r, &have) < 0 ||
		    fabs(have - rho) > VISIBLE_MM)
			continue;
		if (p->n == NV_MAX) {
			fprintf(stderr, "fidelity: %s: over %d vertices\n",
				path, NV_MAX);
			fclose(f);
			return -1;
		}
		p->vertex[p->n] = (int)id;
		memcpy(p->xyz[p->n], v, sizeof(p->xyz[0]));
		p->img[p->n][0] = c;
		p->img[p->n][1] = r;
		p->img[p->n][2] = rho;
		memcpy(p->truth[p->n], v + 3, sizeof(p->truth[0]));
		p->n++;
	}
	fclose(f);
	for (int i = 0; i < points; i++)
		if (!p->has_point[i] || !p->lm.present[i]) {
			fprintf(stderr, "fidelity: %s: no vertex or landmark of "
				"point %d %s (the model has %d points)\n", path,
				i + 1, om_landmark_info(i)->name, points);
			return -1;
		}
	if (p->n < 100) {
		fprintf(stderr, "fidelity: %s: the scan sees %d of %d face "
			"vertices\n", path, p->n, p->total);
		return -1;
	}
	return 0;
bad:
	fprintf(stderr, "fidelity: %s:%d: not a truth row (vertex point x y z "
		"and %d displacements)\n", path, lineno, 3 * NE);
	fclose(f);
	return -1;
}

static int
person_read(const char *dir, int points, struct person *p)
{
	char path[4096];

	memset(p, 0, sizeof(*p));
	snprintf(path, sizeof(path), "%s/scan.exr", dir);
	if (om_exr_read_file(path, &p->scan, &logger) < 0)
		return -1;
	snprintf(path, sizeof(path), "%s/lm.tsv", dir);
	if (om_landmarks_read_file(path, OM_NEED_ALL, &p->lm, &logger) < 0)
		return -1;
	return read_truth(dir, points, p);
}

/*
 * The model whose motion is the truth: each point's change is its true
 * displacement in the head frame the warp builds from the scan's reference
 * points (warp.c: om_frame_init on the surface points under the landmarks).
 */
static int
scan_frame(const struct person *p, struct om_frame *frame)
{
	static const int ref[5] = { OM_LM_N, OM_LM_M_R, OM_LM_M_L, OM_LM_E_R,
				    OM_LM_E_L };
	double x[5][3];

	for (int k = 0; k < 5; k++) {
		double rho;

		if (om_scan_range_at(p->scan, p->lm.p[ref[k]][0],
				     p->lm.p[ref[k]][1], &rho) < 0)
			return -1;
		om_scan_point(p->scan, p->lm.p[ref[k]][0], p->lm.p[ref[k]][1],
			      rho, x[k]);
	}
	return om_frame_init(frame, x[0], x[1], x[2], x[3], x[4], &logger);
}

static int
oracle_model(const struct person *p, const struct om_model *base,
	     struct om_model *out)
{
	struct om_frame frame;

	if (scan_frame(p, &frame) < 0)
		return -1;
	*out = *base;
	for (int e = 0; e < NE; e++)
		for (int i = 0; i < om_model_points(base); i++) {
			double zero[3] = { 0, 0, 0 }, a0[3], a1[3];

			om_frame_encode(&frame, zero, a0);
			om_frame_encode(&frame, p->point_truth[i][e], a1);
			for (int d = 0; d < 3; d++)
				out->change[e][i][d] = a1[d] - a0[d];
		}
	return 0;
}

/* Adds one vector pair to the sums of a comparison. */
struct sums {
	double mt, mm, tt, raw;
};

static void
sums_add(struct sums *s, const double m[3], const double t[3])
{
	for (int k = 0; k < 3; k++) {
		s->mt += m[k] * t[k];
		s->mm += m[k] * m[k];
		s->tt += t[k] * t[k];
		s->raw += (m[k] - t[k]) * (m[k] - t[k]);
	}
}

static struct figures
sums_figures(const struct sums *s)
{
	struct figures f;

	f.scale = s->mm > 0 ? s->mt / s->mm : 0;
	f.raw = sqrt(s->raw / s->tt);
	/* |s m - t|^2 = tt - mt^2 / mm at the best s */
	f.shape = s->mm > 0 ? sqrt(fmax(0, 1 - s->mt * s->mt /
					     (s->mm * s->tt))) : 1.0;
	return f;
}

/* The model's motion at its points (decoded in the scan's head frame,
 * as the warp does) against their true motion. */
static int
points(const struct person *p, const struct om_model *model,
       struct figures fig[NE])
{
	struct om_frame frame;

	if (scan_frame(p, &frame) < 0)
		return -1;
	for (int e = 0; e < NE; e++) {
		struct sums s = { 0 };

		for (int i = 0; i < om_model_points(model); i++) {
			double m[3];

			om_frame_vector(&frame, model->change[e][i], m);
			sums_add(&s, m, p->point_truth[i][e]);
		}
		fig[e] = sums_figures(&s);
	}
	return 0;
}

/*
 * --gauge-out: per expression, the rigid motion (a small rotation about
 * the points' centroid and a translation, mm, least squares) that brings
 * the model's motion at its points, decoded in this person's head frame,
 * closest to their true motion; added to sum[e][i] (abc) divided by
 * `share`. It is the head frame's gauge that the analysis's registration
 * cannot know (tests/fidelity/README.md).
 */
static int
gauge(const struct person *p, const struct om_model *model, double share,
      double (*sum)[OM_POINT_MAX][3])
{
	int n = om_model_points(model);
	double x[OM_POINT_MAX][3], c[3] = { 0 };
	struct om_frame frame;

	if (scan_frame(p, &frame) < 0)
		return -1;
	for (int i = 0; i < n; i++) {
		double rho;

		if (om_scan_range_at(p->scan, p->lm.p[i][0], p->lm.p[i][1],
				     &rho) < 0)
			return -1;
		om_scan_point(p->scan, p->lm.p[i][0], p->lm.p[i][1], rho,
			      x[i]);
		for (int k = 0; k < 3; k++)
			c[k] += x[i][k] / n;
	}
	for (int e = 0; e < NE; e++) {
		/* rows 3i + k: (w x (x_i - c))_k + t_k = (truth - model)_k */
		double a[3 * OM_POINT_MAX][6] = { { 0 } }, b[3 * OM_POINT_MAX];

		for (int i = 0; i < n; i++) {
			double m[3], u[3];

			om_frame_vector(&frame, model->change[e][i], m);
			for (int k = 0; k < 3; k++)
				u[k] = x[i][k] - c[k];
			a[3 * i][1] = u[2], a[3 * i][2] = -u[1];
			a[3 * i + 1][2] = u[0], a[3 * i + 1][0] = -u[2];
			a[3 * i + 2][0] = u[1], a[3 * i + 2][1] = -u[0];
			for (int k = 0; k < 3; k++) {
				a[3 * i + k][3 + k] = 1;
				b[3 * i + k] = p->point_truth[i][e][k] - m[k];
			}
		}
		if (LAPACKE_dgels(LAPACK_ROW_MAJOR, 'N', 3 * n, 6, 1, &a[0][0],
				  6, b, 1) != 0)
			return -1;
		for (int i = 0; i < n; i++) {
			const double *w = b, *t = b + 3;
			double u[3], d[3], zero[3] = { 0, 0, 0 }, a0[3], a1[3];

			for (int k = 0; k < 3; k++)
				u[k] = x[i][k] - c[k];
			d[0] = w[1] * u[2] - w[2] * u[1] + t[0];
			d[1] = w[2] * u[0] - w[0] * u[2] + t[1];
			d[2] = w[0] * u[1] - w[1] * u[0] + t[2];
			om_frame_encode(&frame, zero, a0);
			om_frame_encode(&frame, d, a1);
			for (int k = 0; k < 3; k++)
				sum[e][i][k] += (a1[k] - a0[k]) / share;
		}
	}
	return 0;
}

/* The figures of one warp on one person, per expression. */
/* The warp's options the command line can change (--mu, --r-fixed,
 * --no-slit), and where --dump writes every vertex's motion. */
static struct om_warp_params base_params;
static FILE *dump;

/*
 * One --dump row: person, warp, expression, vertex, its position (mm), the
 * truth t and the warp's motion m (mm), and both as domain moves (the
 * image domain: column and row times s_c, s_r, and range; cm).
 */
static void
dump_row(const struct person *p, int person, int w, int e, int i,
	 const double m[3], const double d[3], double s_c, double s_r)
{
	double y[3], c, r, rho;

	for (int k = 0; k < 3; k++)
		y[k] = p->xyz[i][k] + p->truth[i][e][k];
	om_scan_cylinder(p->scan, y, &c, &r, &rho);
	fprintf(dump, "%d\t%s\t%s\t%d", person, wname[w], om_expr_name(e),
		p->vertex[i]);
	for (int k = 0; k < 3; k++)
		fprintf(dump, "\t%.4f", p->xyz[i][k]);
	for (int k = 0; k < 3; k++)
		fprintf(dump, "\t%.4f", p->truth[i][e][k]);
	for (int k = 0; k < 3; k++)
		fprintf(dump, "\t%.4f", m[k]);
	fprintf(dump, "\t%.5f\t%.5f\t%.5f", (c - p->img[i][0]) * s_c,
		(r - p->img[i][1]) * s_r, rho - p->img[i][2]);
	for (int k = 0; k < 3; k++)
		fprintf(dump, "\t%.5f", d[k]);
	fputc('\n', dump);
}

static int
evaluate(const struct person *p, int person, int which,
	 const struct om_model *model, bool measured, enum om_domain domain,
	 struct figures fig[NE])
{
	struct om_warp_params params;
	struct om_warp *warp = NULL;
	struct om_synth *synth = NULL;
	double s_c, s_r;
	uint32_t px;
	int ret = -1;

	params = base_params;
	params.domain = domain;
	params.measured = measured;
	/* a subset warp of one pixel: Psi is not needed, only alpha */
	px = (uint32_t)(lround(p->lm.p[OM_LM_N][1]) * p->scan->cols +
			lround(p->lm.p[OM_LM_N][0]));
	params.pixels = &px;
	params.pixel_count = 1;
	if (om_warp_create(p->scan, &p->lm, model, &params, &warp,
			   &logger) < 0 ||
	    om_synth_create(warp, &synth) < 0)
		goto out;
	om_warp_scales(warp, &s_c, &s_r);
	for (int e = 0; e < NE; e++) {
		double w[NE] = { 0 };
		struct sums sum = { 0 };
		const double *alpha;

		w[e] = 1.0;
		if (om_synth_run(synth, w, &logger) < 0)
			goto out;
		alpha = om_synth_alpha(synth);
		for (int i = 0; i < p->n; i++) {
			const double *c = p->img[i];
			double q[3], d[3], m[3], y[3];

			if (domain == OM_DOMAIN_IMAGE) {
				q[0] = c[0] * s_c;
				q[1] = c[1] * s_r;
				q[2] = c[2];
			} else {
				memcpy(q, p->xyz[i], sizeof(q));
			}
			om_warp_eval(warp, alpha, c, q, d);
			if (domain == OM_DOMAIN_IMAGE) {
				om_scan_point(p->scan, (q[0] + d[0]) / s_c,
					      (q[1] + d[1]) / s_r, q[2] + d[2],
					      y);
				for (int k = 0; k < 3; k++)
					m[k] = y[k] - p->xyz[i][k];
			} else {
				memcpy(m, d, sizeof(m));
			}
			sums_add(&sum, m, p->truth[i][e]);
			if (dump)
				dump_row(p, person, which, e, i, m, d,
					 s_c, s_r);
		}
		fig[e] = sums_figures(&sum);
	}
	ret = 0;
out:
	om_synth_destroy(synth);
	om_warp_destroy(warp);
	return ret;
}

/* fopen(path, "w"), or NULL with a message naming it. */
static FILE *
open_out(const char *path)
{
	FILE *f = fopen(path, "w");

	if (!f)
		fprintf(stderr, "fidelity: %s: %s\n", path, strerror(errno));
	return f;
}

static void
usage(FILE *out)
{
	fprintf(out, "usage: fidelity --model M.tsv [--domain image|cartesian] "
		"[--json OUT]\n"
		"                [--max-shape X] [--max-mean Z] "
		"[--max-ceiling-ratio Y]\n"
		"                [--scale-range LO,HI]\n"
		"                [--mu MU] [--r-fixed R] [--no-slit] "
		"[--slit-fade F]\n                [--dump OUT.tsv] "
		"[--oracle-out OUT.tsv] [--gauge-out OUT.tsv] DIR...\n"
		"  --mu, --r-fixed, --no-slit: the warp's kernel exponent "
		"(default -1),\n"
		"      one kernel width for every point (domain units, mm; "
		"default the rule\n"
		"      of core/warp/rbf.c), no mouth slit, its fade "
		"(om_warp_params)\n"
		"  --dump: every vertex's truth and motion per warp and "
		"expression (header\n"
		"      in the file), for finding where the error lies\n"
		"  --oracle-out: the people's mean true motion at the points "
		"as a model\n"
		"      (what a faithful analysis would give)\n"
		"  --gauge-out: the model, each expression's change moved by "
		"the mean rigid\n"
		"      motion that brings it onto these people's true motion\n");
}

int
main(int argc, char **argv)
{
	static const struct option opts[] = {
		{ "model", required_argument, NULL, 'm' },
		{ "domain", required_argument, NULL, 'd' },
		{ "json", required_argument, NULL, 'j' },
		{ "max-shape", required_argument, NULL, 's' },
		{ "max-ceiling-ratio", required_argument, NULL, 'c' },
		{ "max-mean", required_argument, NULL, 'M' },
		{ "scale-range", required_argument, NULL, 'r' },
		{ "mu", required_argument, NULL, 'u' },
		{ "r-fixed", required_argument, NULL, 'f' },
		{ "no-slit", no_argument, NULL, 'n' },
		{ "slit-fade", required_argument, NULL, 'F' },
		{ "dump", required_argument, NULL, 'D' },
		{ "oracle-out", required_argument, NULL, 'O' },
		{ "gauge-out", required_argument, NULL, 'G' },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	const char *model_path = NULL, *json = NULL;
	enum om_domain domain = OM_DOMAIN_IMAGE;
	double max_shape = INFINITY, max_ratio = INFINITY, max_mean = INFINITY;
	double scale_lo = -INFINITY, scale_hi = INFINITY;
	struct figures sum[NW][NE] = { { { 0 } } };
	struct om_model model, oracle;
	int opt, np, status = 0, seen = 0, total = 0;
	const char *dump_path = NULL, *oracle_path = NULL, *gauge_path = NULL;
	static double gauge_sum[NE][OM_POINT_MAX][3];
	static double oracle_sum[NE][OM_POINT_MAX][3];
	char *end;

	om_warp_params_default(&base_params);
	while ((opt = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (opt) {
		case 'm':
			model_path = optarg;
			break;
		case 'd':
			if (om_domain_parse(optarg, &domain) < 0) {
				fprintf(stderr, "fidelity: --domain: %s is "
					"not image or cartesian\n", optarg);
				return 2;
			}
			break;
		case 'j':
			json = optarg;
			break;
		case 's':
		case 'c':
		case 'M':
			*(opt == 's' ? &max_shape : opt == 'c' ? &max_ratio :
				       &max_mean) = strtod(optarg, &end);
			if (end == optarg || *end) {
				fprintf(stderr, "fidelity: --%s: %s is not a "
					"number\n", opt == 's' ? "max-shape" :
					opt == 'c' ? "max-ceiling-ratio" :
					"max-mean", optarg);
				return 2;
			}
			break;
		case 'u':
		case 'f':
			*(opt == 'u' ? &base_params.mu :
				       &base_params.r_fixed) =
				strtod(optarg, &end);
			if (end == optarg || *end ||
			    (opt == 'f' && !(base_params.r_fixed > 0))) {
				fprintf(stderr, "fidelity: --%s: %s is not %s\n",
					opt == 'u' ? "mu" : "r-fixed", optarg,
					opt == 'u' ? "a number" :
						     "a positive number");
				return 2;
			}
			break;
		case 'n':
			base_params.slit = false;
			break;
		case 'F':
			base_params.slit_fade = strtod(optarg, &end);
			if (end == optarg || *end ||
			    !(base_params.slit_fade >= 0 &&
			      base_params.slit_fade <= 0.5)) {
				fprintf(stderr, "fidelity: --slit-fade: %s is "
					"not in 0 .. 0.5\n", optarg);
				return 2;
			}
			break;
		case 'D':
			dump_path = optarg;
			break;
		case 'O':
			oracle_path = optarg;
			break;
		case 'G':
			gauge_path = optarg;
			break;
		case 'r':
			if (sscanf(optarg, "%lf,%lf", &scale_lo,
				   &scale_hi) != 2 || !(scale_lo < scale_hi)) {
				fprintf(stderr, "fidelity: --scale-range: %s "
					"is not LO,HI\n", optarg);
				return 2;
			}
			break;
		case 'h':
			usage(stdout);
			return 0;
		default:
			usage(stderr);
			return 2;
		}
	}
	np = argc - optind;
	if (!model_path || np < 1) {
		usage(stderr);
		return 2;
	}
	if (om_model_read_file(model_path, &model, &logger) < 0)
		return 2;
	if (dump_path) {
		dump = open_out(dump_path);
		if (!dump)
			return 2;
		fprintf(dump, "person\twarp\texpr\tvertex\tx\ty\tz\t"
			"tx\tty\ttz\tmx\tmy\tmz\t"
			"dtc\tdtr\tdtrho\tdmc\tdmr\tdmrho\n");
	}
	for (int k = 0; k < np; k++) {
		struct person p;
		struct figures fig[NE];
		bool ok = person_read(argv[optind + k],
				      om_model_points(&model), &p) == 0 &&
			  oracle_model(&p, &model, &oracle) == 0;

		if (ok && gauge_path)
			ok = gauge(&p, &model, np, gauge_sum) == 0;
		for (int e = 0; ok && e < NE; e++)
			for (int i = 0; i < om_model_points(&model); i++)
				for (int d = 0; d < 3; d++)
					oracle_sum[e][i][d] +=
						oracle.change[e][i][d] / np;

		for (int w = 0; ok && w < NW; w++) {
			ok = (w == W_POINTS ? points(&p, &model, fig) :
			      evaluate(&p, k + 1, w,
				       w == W_CEILING ? &oracle : &model,
				       w != W_OMOTE, domain, fig)) == 0;
			for (int e = 0; ok && e < NE; e++) {
				sum[w][e].scale += fig[e].scale;
				sum[w][e].raw += fig[e].raw;
				sum[w][e].shape += fig[e].shape;
			}
		}
		seen += p.n;
		total += p.total;
		person_free(&p);
		if (!ok) {
			fprintf(stderr, "fidelity: %s: cannot evaluate\n",
				argv[optind + k]);
			return 2;
		}
	}
	if (dump && fclose(dump) != 0) {
		fprintf(stderr, "fidelity: %s: write failed\n", dump_path);
		return 2;
	}
	if (oracle_path) {
		/* the model a faithful analysis would give: the people's mean
		 * true motion at the points, in their scan frames */
		static struct om_model om;

		om = model;
		memcpy(om.change, oracle_sum, sizeof(om.change));
		if (om_model_write_file(oracle_path, &om, "the held-out "
					"people's mean true motion (fidelity "
					"--oracle-out)", &logger) < 0)
			return 2;
	}
	if (gauge_path) {
		static struct om_model gm;

		gm = model;
		for (int e = 0; e < NE; e++)
			for (int i = 0; i < om_model_points(&model); i++)
				for (int d = 0; d < 3; d++)
					gm.change[e][i][d] += gauge_sum[e][i][d];
		if (om_model_write_file(gauge_path, &gm, "each expression's "
					"change moved by the mean rigid motion "
					"that brings it onto these people's "
					"true motion (fidelity --gauge-out)",
					&logger) < 0)
			return 2;
	}
	/* the table: means over the people */
	double mean[NW][3] = { { 0 } };

	printf("fidelity: %d held-out people, %s domain, model %s (%d points); "
	       "%d of %d face vertices seen by the scans\n", np,
	       om_domain_name(domain), model_path, om_model_points(&model),
	       seen, total);
	printf("%-28s", "");
	for (int e = 0; e < NE; e++)
		printf(" %9s", om_expr_name(e));
	printf(" %9s\n", "mean");
	for (int w = 0; w < NW; w++)
		for (int f = 0; f < 3; f++) {
			static const char *const fn[3] = { "shape error",
				"raw error", "fitted scale" };
			double m = 0;
			char label[64];

			snprintf(label, sizeof(label), "%s %s", wname[w], fn[f]);
			printf("%-28s", label);
			for (int e = 0; e < NE; e++) {
				double v = (f == 0 ? sum[w][e].shape :
					    f == 1 ? sum[w][e].raw :
						     sum[w][e].scale) / np;

				m += v / NE;
				printf(" %9.3f", v);
			}
			printf(" %9.3f\n", m);
			mean[w][f] = m;
		}
	printf("omote / ceiling (shape)     %9.3f\n",
	       mean[W_OMOTE][0] / mean[W_CEILING][0]);
	if (json) {
		FILE *f = open_out(json);

		if (!f)
			return 2;
		fprintf(f, "{\n  \"people\": %d,\n  \"domain\": \"%s\",\n"
			"  \"model\": \"%s\",\n  \"points\": %d,\n"
			"  \"vertices_seen\": %d,\n  \"vertices\": %d,\n", np,
			om_domain_name(domain), model_path,
			om_model_points(&model), seen, total);
		for (int w = 0; w < NW; w++) {
			fprintf(f, "  \"%s\": {\n", wname[w]);
			for (int e = 0; e < NE; e++)
				fprintf(f, "    \"%s\": {\"shape\": %.4f, "
					"\"raw\": %.4f, \"scale\": %.4f},\n",
					om_expr_name(e), sum[w][e].shape / np,
					sum[w][e].raw / np,
					sum[w][e].scale / np);
			fprintf(f, "    \"mean\": {\"shape\": %.4f, \"raw\": "
				"%.4f, \"scale\": %.4f}\n  }%s\n",
				mean[w][0], mean[w][1], mean[w][2],
				w + 1 < NW ? "," : "");
		}
		fprintf(f, "}\n");
		if (fclose(f) != 0) {
			fprintf(stderr, "fidelity: %s: write failed\n", json);
			return 2;
		}
	}
	/* thresholds */
	for (int e = 0; e < NE; e++) {
		double shape = sum[W_OMOTE][e].shape / np;
		double scale = sum[W_OMOTE][e].scale / np;

		if (shape > max_shape) {
			printf("FAIL: %s shape error %.3f > %.3f\n",
			       om_expr_name(e), shape, max_shape);
			status = 1;
		}
		if (scale < scale_lo || scale > scale_hi) {
			printf("FAIL: %s fitted scale %.3f outside %.2f .. "
			       "%.2f\n", om_expr_name(e), scale, scale_lo,
			       scale_hi);
			status = 1;
		}
	}
	if (mean[W_OMOTE][0] > max_mean) {
		printf("FAIL: mean shape error %.3f > %.3f\n",
		       mean[W_OMOTE][0], max_mean);
		status = 1;
	}
	if (mean[W_OMOTE][0] > max_ratio * mean[W_CEILING][0]) {
		printf("FAIL: mean shape error %.3f > %.2f x the ceiling's "
		       "%.3f\n", mean[W_OMOTE][0], max_ratio,
		       mean[W_CEILING][0]);
		status = 1;
	}
	return status;
}
