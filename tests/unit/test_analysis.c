/*
 * core/analysis.c on the synthetic dataset of clients/demo_dataset.c, whose
 * answers are known: exact recovery without noise, recovery within the
 * noise with it, precise reports of missing expressions, and refusals.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/analysis.h"
#include "demo_dataset.h"
#include "test.h"
#include "log_capture.h"

struct feed {
	struct om_analysis *an;
	const char *skip_subject;	/* with skip_expr: left out */
	int skip_expr;
	double lift_n_mm;	/* expression trials: N moved towards M */
	int extra;		/* extra points 60 .. 59 + extra: point 59 + k
				   the midpoint of points k - 1 and k */
	int added;
};

static int
add_one(void *user, const char *subject, int expr, const char *trial,
	const struct om_landmarks *lm)
{
	struct feed *f = user;

	if (f->skip_subject && !strcmp(subject, f->skip_subject) &&
	    expr == f->skip_expr)
		return 0;
	f->added++;
	if (f->extra) {
		struct om_landmarks more = *lm;

		for (int k = 1; k <= f->extra; k++) {
			int id = OM_LANDMARK_COUNT + k - 1;

			more.present[id] = true;
			for (int d = 0; d < 3; d++)
				more.p[id][d] = (lm->p[k - 1][d] +
						 lm->p[k][d]) / 2;
		}
		return om_analysis_add(f->an, subject, expr, trial, &more,
				       NULL, NULL);
	}
	if (f->lift_n_mm != 0 && expr >= 0) {
		struct om_landmarks moved = *lm;
		double d[3], n = 0;

		for (int k = 0; k < 3; k++) {
			d[k] = (lm->p[OM_LM_M_R][k] + lm->p[OM_LM_M_L][k]) / 2 -
			       lm->p[OM_LM_N][k];
			n += d[k] * d[k];
		}
		for (int k = 0; k < 3; k++)
			moved.p[OM_LM_N][k] += f->lift_n_mm * d[k] / sqrt(n);
		return om_analysis_add(f->an, subject, expr, trial, &moved,
				       NULL, NULL);
	}
	return om_analysis_add(f->an, subject, expr, trial, lm, NULL, NULL);
}

/* Largest |x - y| over 59 x 3 values. */
static double
max_diff(const double x[OM_LANDMARK_COUNT][3],
	 const double y[OM_LANDMARK_COUNT][3])
{
	double m = 0;

	for (int i = 0; i < OM_LANDMARK_COUNT; i++)
		for (int j = 0; j < 3; j++)
			m = fmax(m, fabs(x[i][j] - y[i][j]));
	return m;
}

/* Mean over subjects of the generator's per-subject values. */
static void
truth_means(const struct demo_truth *t, double neutral[OM_LANDMARK_COUNT][3],
	    double change[OM_EXPR_COUNT][OM_LANDMARK_COUNT][3])
{
	memset(neutral, 0, sizeof(double) * OM_LANDMARK_COUNT * 3);
	memset(change, 0, sizeof(double) * OM_EXPR_COUNT *
	       OM_LANDMARK_COUNT * 3);
	for (int s = 0; s < t->subjects; s++)
		for (int i = 0; i < OM_LANDMARK_COUNT; i++)
			for (int j = 0; j < 3; j++) {
				neutral[i][j] += t->subject_neutral[s][i][j] /
						 t->subjects;
				for (int e = 0; e < OM_EXPR_COUNT; e++)
					change[e][i][j] +=
						t->subject_change[s][e][i][j] /
						t->subjects;
			}
}

/* A demo dataset analysed, with the generator's answers. */
struct run {
	struct demo_truth truth;
	struct feed f;
	struct om_model m;
	double neutral[OM_LANDMARK_COUNT][3];	/* truth's subject means */
	double change[OM_EXPR_COUNT][OM_LANDMARK_COUNT][3];
};

static struct run *
run_demo_in(const struct demo_config *cfg, enum om_analysis_frame frame,
	    double lift_n_mm)
{
	struct run *r = calloc(1, sizeof(*r));

	r->f.lift_n_mm = lift_n_mm;
	CHECK_INT_EQ(om_analysis_create(&r->f.an), 0);
	om_analysis_set_frame(r->f.an, frame, true);
	CHECK_INT_EQ(demo_generate(cfg, &r->truth, add_one, &r->f), 0);
	CHECK_INT_EQ(om_analysis_compute(r->f.an, false, &r->m, NULL), 0);
	truth_means(&r->truth, r->neutral, r->change);
	return r;
}

static struct run *
run_demo(const struct demo_config *cfg)
{
	return run_demo_in(cfg, OM_ANALYSIS_FRAME_THESIS, 0);
}

static void
run_free(struct run *r)
{
	demo_truth_fini(&r->truth);
	om_analysis_destroy(r->f.an);
	free(r);
}

static void
exact_without_noise(void)
{
	struct demo_config cfg;
	struct run *r;
	double sub[OM_POINT_MAX][3], worst = 0, sd_err = 0;

	demo_config_default(&cfg);
	cfg.noise_mm = 0;
	cfg.trial_sd = 0;
	r = run_demo(&cfg);
	CHECK_INT_EQ(om_analysis_measurement_count(r->f.an), 9 * 7 * 3);
	CHECK_INT_EQ(om_analysis_subject_count(r->f.an), 9);
	CHECK(!strcmp(om_analysis_subject_name(r->f.an, 1), "s02"));
	CHECK(r->m.has_sd);
	/* pose and scale drop out exactly: only rounding is left */
	CHECK_NEAR(max_diff(r->m.neutral, r->neutral), 0, 1e-9);
	for (int e = 0; e < OM_EXPR_COUNT; e++)
		worst = fmax(worst, max_diff(r->m.change[e], r->change[e]));
	CHECK_NEAR(worst, 0, 1e-9);
	/* per-subject accessors and the spread across subjects */
	CHECK_INT_EQ(om_analysis_subject_change(r->f.an, 4, OM_EXPR_FEAR,
						sub), 0);
	CHECK_NEAR(max_diff(sub, r->truth.subject_change[4][OM_EXPR_FEAR]), 0,
		   1e-9);
	for (int i = 0; i < OM_LANDMARK_COUNT; i++)
		for (int j = 0; j < 3; j++) {
			double ss = 0;

			for (int s = 0; s < 9; s++) {
				double d = r->truth.subject_neutral[s][i][j] -
					   r->neutral[i][j];

				ss += d * d;
			}
			sd_err = fmax(sd_err, fabs(sqrt(ss / 8) -
						   r->m.sd_neutral[i][j]));
		}
	CHECK_NEAR(sd_err, 0, 1e-9);
	/* the reference points never move */
	CHECK_NEAR(r->m.change[OM_EXPR_SURPRISE][OM_LM_E_L][0], 0, 1e-12);
	/* repeated measurements differ only by rounding */
	CHECK_INT_EQ(om_analysis_trial_sd(r->f.an, OM_ANALYSIS_NEUTRAL, sub),
		     0);
	CHECK(sub[19][0] < 1e-9);
	run_free(r);
}

/*
 * Largest error of a mean of n measurements in units of its own standard
 * error, estimated from the spread across trials (sd_a, and sd_b for a
 * difference of two means; sd_b may be NULL).
 */
static double
worst_sigma(const double x[OM_LANDMARK_COUNT][3],
	    const double truth[OM_LANDMARK_COUNT][3],
	    const double sd_a[OM_LANDMARK_COUNT][3],
	    const double sd_b[OM_LANDMARK_COUNT][3], int n)
{
	double w = 0;

	for (int i = 0; i < OM_LANDMARK_COUNT; i++)
		for (int j = 0; j < 3; j++) {
			double v = sd_a[i][j] * sd_a[i][j] +
				   (sd_b ? sd_b[i][j] * sd_b[i][j] : 0);
			double se = sqrt(v / n) + 1e-12;

			w = fmax(w, fabs(x[i][j] - truth[i][j]) / se);
		}
	return w;
}

/*
 * With measurement noise (0.3 mm per coordinate, after a random scale of
 * 0.5 .. 2, and amplified through the noisy reference points) and trial
 * jitter, each mean over 9 subjects x 3 trials must land within a few of
 * its standard errors of the mean of the generator's exact per-subject
 * values: 1239 numbers, so 5 sigma.
 */
static void
within_noise(void)
{
	struct demo_config cfg;
	struct run *r;
	double sd_n[OM_POINT_MAX][3], sd[OM_POINT_MAX][3];
	double worst = 0, biggest = 0, sigma;
	const char *name;

	demo_config_default(&cfg);
	r = run_demo(&cfg);
	CHECK_INT_EQ(om_analysis_trial_sd(r->f.an, OM_ANALYSIS_NEUTRAL, sd_n),
		     0);
	sigma = worst_sigma(r->m.neutral, r->neutral, sd_n, NULL, 27);
	printf("# neutral: worst error %.3g standard errors\n", sigma);
	CHECK(sigma < 5);
	for (int e = 0; e < OM_EXPR_COUNT; e++) {
		CHECK_INT_EQ(om_analysis_trial_sd(r->f.an, e, sd), 0);
		worst = fmax(worst, worst_sigma(r->m.change[e], r->change[e],
						sd, sd_n, 27));
		for (int i = 0; i < OM_LANDMARK_COUNT; i++)
			biggest = fmax(biggest, fabs(r->change[e][i][0]));
	}
	printf("# change: worst error %.3g standard errors\n", worst);
	CHECK(worst < 5);
	/* the noise is real, and much smaller than what is measured */
	CHECK(sd_n[19][0] > 1e-3);
	CHECK(sd_n[19][0] < biggest / 10);
	/* the standard change of the chin in surprise is clearly down */
	CHECK(r->m.change[OM_EXPR_SURPRISE][28][0] < -0.2);
	/* and near the population's own value, subject variation included */
	CHECK(max_diff(r->m.change[OM_EXPR_HAPPINESS],
		       r->truth.change[OM_EXPR_HAPPINESS]) < 0.1);
	CHECK_INT_EQ(om_analysis_trial_count(r->f.an, 0, OM_EXPR_ANGER), 3);
	CHECK_INT_EQ(om_analysis_trial(r->f.an, 0, OM_EXPR_ANGER, 2, &name,
				       sd), 0);
	CHECK(!strcmp(name, "3"));
	CHECK_INT_EQ(om_analysis_trial(r->f.an, 0, OM_EXPR_ANGER, 3, &name,
				       sd), -ENOENT);
	run_free(r);
}

/* Largest change error over the points but N, all expressions. */
static double
worst_but_n(const struct run *r)
{
	double w = 0;

	for (int e = 0; e < OM_EXPR_COUNT; e++)
		for (int i = 0; i < OM_LANDMARK_COUNT; i++)
			for (int j = 0; j < 3 && i != OM_LM_N; j++)
				w = fmax(w, fabs(r->m.change[e][i][j] -
						 r->change[e][i][j]));
	return w;
}

/*
 * The rigid frame (issue 20). Without noise: where the reference points
 * stay (the demo dataset) it is near the thesis frame's exact answer (a
 * robust fit is pulled a little by the points that move less than its
 * biweight is wide); where N moves with every expression (3 mm towards the
 * eyes, as the nose base lifts in disgust) the thesis frame turns with it
 * and every change is off, the rigid frame is not. The demo scales every
 * trial by 0.5 .. 2: the ear distance takes that out.
 */
static void
rigid_frame_where_reference_points_move(void)
{
	struct demo_config cfg;
	struct run *r;
	double still, thesis, rigid;
	enum om_analysis_frame f;

	demo_config_default(&cfg);
	cfg.noise_mm = 0;
	cfg.trial_sd = 0;
	r = run_demo_in(&cfg, OM_ANALYSIS_FRAME_RIGID, 0);
	CHECK_NEAR(max_diff(r->m.neutral, r->neutral), 0, 1e-9);
	still = worst_but_n(r);
	run_free(r);
	r = run_demo_in(&cfg, OM_ANALYSIS_FRAME_THESIS, 3.0);
	thesis = worst_but_n(r);
	run_free(r);
	r = run_demo_in(&cfg, OM_ANALYSIS_FRAME_RIGID, 3.0);
	rigid = worst_but_n(r);
	printf("# worst change error (a, b, c) but N: rigid %.4f with the "
	       "reference points still; N lifted 3 mm: thesis %.4f, rigid "
	       "%.4f\n", still, thesis, rigid);
	CHECK(still < 0.01);
	CHECK(thesis > 0.05);
	CHECK(rigid < 0.02);
	CHECK(rigid < thesis / 10);
	/* back to the thesis frame: its own answer again */
	om_analysis_set_frame(r->f.an, OM_ANALYSIS_FRAME_THESIS, false);
	CHECK_INT_EQ(om_analysis_compute(r->f.an, false, &r->m, NULL), 0);
	CHECK_NEAR(worst_but_n(r), thesis, 1e-12);
	CHECK_INT_EQ(om_analysis_frame_parse("rigid", &f), 0);
	CHECK_INT_EQ(f, OM_ANALYSIS_FRAME_RIGID);
	CHECK_INT_EQ(om_analysis_frame_parse("similarity", &f), -EINVAL);
	CHECK(!strcmp(om_analysis_frame_name(OM_ANALYSIS_FRAME_THESIS),
		      "thesis"));
	run_free(r);
}

static void
missing_expression_is_reported(void)
{
	LOG_CAPTURE(log);
	struct demo_config cfg;
	struct feed f = { .skip_subject = "s03", .skip_expr = OM_EXPR_FEAR };
	struct om_model *m = calloc(1, sizeof(*m));
	double d[OM_POINT_MAX][3];

	demo_config_default(&cfg);
	cfg.subjects = 4;
	cfg.trials = 2;
	CHECK_INT_EQ(om_analysis_create(&f.an), 0);
	CHECK_INT_EQ(demo_generate(&cfg, NULL, add_one, &f), 0);
	m->neutral[0][0] = 42;
	CHECK_INT_EQ(om_analysis_compute(f.an, false, m, &log), -EINVAL);
	CHECK_INT_EQ(log_cap.count, 2);
	CHECK_STR_CONTAINS(log_cap.last, "1 missing (subject, expression)");
	CHECK(m->neutral[0][0] == 42);
	log_cap.count = 0;
	CHECK_INT_EQ(om_analysis_compute(f.an, true, m, &log), 0);
	CHECK_INT_EQ(log_cap.count, 1);
	CHECK_STR_CONTAINS(log_cap.last, "subject s03: no fear measurements "
			   "(left out of that mean)");
	CHECK_INT_EQ(om_analysis_subject_change(f.an, 2, OM_EXPR_FEAR, d),
		     -ENOENT);
	CHECK_INT_EQ(om_analysis_subject_change(f.an, 2, OM_EXPR_ANGER, d), 0);
	om_analysis_destroy(f.an);
	free(m);
}

static struct om_landmarks
face_points(void)
{
	struct om_landmarks lm = { .kind = OM_LANDMARKS_3D };

	for (int i = 0; i < OM_LANDMARK_COUNT; i++) {
		lm.present[i] = true;
		lm.p[i][0] = (i % 7) * 10.0 - 30;
		lm.p[i][1] = (i / 7) * 10.0 - 40;
		lm.p[i][2] = 90;
	}
	memcpy(lm.p[OM_LM_N], (double[3]){ 0, 0, 100 }, sizeof(double[3]));
	memcpy(lm.p[OM_LM_M_R], (double[3]){ -15, 30, 90 }, sizeof(double[3]));
	memcpy(lm.p[OM_LM_M_L], (double[3]){ 15, 30, 90 }, sizeof(double[3]));
	memcpy(lm.p[OM_LM_E_R], (double[3]){ -75, 15, -5 }, sizeof(double[3]));
	memcpy(lm.p[OM_LM_E_L], (double[3]){ 75, 15, -5 }, sizeof(double[3]));
	return lm;
}

/* A dataset with extra points makes a model with them: in the thesis
 * frame (affine) a midpoint's change is the mean of its two points'. And
 * the extras come in order, the same in every measurement. */
static void
extra_points_are_analysed(void)
{
	LOG_CAPTURE(log);
	struct demo_config cfg;
	struct run *r = calloc(1, sizeof(*r));
	struct om_landmarks lm = { .kind = OM_LANDMARKS_3D };
	double worst = 0;

	demo_config_default(&cfg);
	cfg.noise_mm = 0;
	r->f.extra = 41;
	CHECK_INT_EQ(om_analysis_create(&r->f.an), 0);
	CHECK_INT_EQ(demo_generate(&cfg, &r->truth, add_one, &r->f), 0);
	CHECK_INT_EQ(om_analysis_compute(r->f.an, false, &r->m, NULL), 0);
	CHECK_INT_EQ(r->m.points, 100);
	for (int e = 0; e < OM_EXPR_COUNT; e++)
		for (int k = 1; k <= 41; k++)
			for (int d = 0; d < 3; d++)
				worst = fmax(worst, fabs(
					r->m.change[e][58 + k][d] -
					(r->m.change[e][k - 1][d] +
					 r->m.change[e][k][d]) / 2));
	CHECK_NEAR(worst, 0, 1e-9);
	/* a gap before an extra point, and another count of them */
	for (int i = 0; i < OM_LANDMARK_COUNT; i++) {
		lm.present[i] = true;
		memcpy(lm.p[i], r->truth.neutral[i], sizeof(lm.p[i]));
	}
	lm.present[61] = true;
	CHECK_INT_EQ(om_analysis_add(r->f.an, "x", OM_ANALYSIS_NEUTRAL, "1",
				     &lm, "gap.tsv", &log), -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "gap.tsv: extra point 62 "
			   "forehead_1 without point 60 chin_1_r");
	lm.present[61] = false;
	CHECK_INT_EQ(om_analysis_add(r->f.an, "x", OM_ANALYSIS_NEUTRAL, "1",
				     &lm, "few.tsv", &log), -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "few.tsv: 59 points, where the "
			   "measurements before have 100");
	run_free(r);
}

static void
bad_measurements_are_refused(void)
{
	LOG_CAPTURE(log);
	struct om_analysis *an;
	struct om_landmarks lm = face_points(), bad;
	struct om_model m;

	CHECK_INT_EQ(om_analysis_create(&an), 0);
	CHECK_INT_EQ(om_analysis_compute(an, true, &m, &log), -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "no measurements");
	CHECK_INT_EQ(om_analysis_add(an, "s", -1, "1", &lm, "a.tsv", &log), 0);
	CHECK_INT_EQ(om_analysis_add(an, "s", -1, "1", &lm, "b.tsv", &log),
		     -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "b.tsv: subject s, neutral, trial 1 "
			   "was already added");
	CHECK_INT_EQ(om_analysis_add(an, "s", 6, "1", &lm, "c.tsv", &log),
		     -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "c.tsv: expression 6");
	bad = lm;
	bad.kind = OM_LANDMARKS_IMAGE;
	CHECK_INT_EQ(om_analysis_add(an, "s", 0, "1", &bad, "d.tsv", &log),
		     -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "d.tsv: image landmarks");
	bad = lm;
	bad.present[19] = bad.present[30] = false;
	CHECK_INT_EQ(om_analysis_add(an, "s", 0, "1", &bad, "e.tsv", &log),
		     -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "e.tsv: 2 of the 59 points missing "
			   "(first: 20 nose_tip)");
	bad = lm;	/* ears on the nose-eye line: no frame */
	memcpy(bad.p[OM_LM_E_R], (double[3]){ 0, 60, 80 }, sizeof(double[3]));
	memcpy(bad.p[OM_LM_E_L], (double[3]){ 0, 90, 70 }, sizeof(double[3]));
	CHECK_INT_EQ(om_analysis_add(an, "s", 0, "1", &bad, "f.tsv", &log),
		     -EDOM);
	CHECK_STR_CONTAINS(log_cap.last, "f.tsv: no usable head frame");
	CHECK_INT_EQ(om_analysis_measurement_count(an), 1);
	CHECK_INT_EQ(om_analysis_compute(an, true, &m, &log), -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "no subject has both neutral and "
			   "anger measurements");
	om_analysis_destroy(an);
}

int
main(void)
{
	RUN(exact_without_noise);
	RUN(within_noise);
	RUN(rigid_frame_where_reference_points_move);
	RUN(missing_expression_is_reported);
	RUN(bad_measurements_are_refused);
	RUN(extra_points_are_analysed);
	return test_done();
}
