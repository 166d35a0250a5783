/*
 * The analysis of thesis 4.1 (core/analysis.h): measurements are kept as
 * head-frame parameters, one record each, and every mean or spread is
 * computed from those records when asked for. Datasets are small (the
 * thesis has 9 subjects x 7 expressions x 3 trials), so linear scans win
 * over index structures.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/analysis.h"
#include "core/frame.h"

#define NSLOT (OM_EXPR_COUNT + 1)	/* slot 0 neutral, 1 + OM_EXPR_* */

struct meas {
	int subject;
	int slot;
	char *trial;
	double abc[OM_POINT_MAX][3];
	double own[OM_POINT_MAX][3];	/* abc in its own frame */
	double xyz[OM_POINT_MAX][3];	/* as measured, mm */
};

struct om_analysis {
	struct meas *m;		/* in order of addition */
	int n, cap;
	char **subjects;	/* in order of first appearance */
	int nsubj, subjcap;
	enum om_analysis_frame frame;
	bool ear_scale;
	bool registered;	/* abc are in the rigid frame */
	int points;		/* of every measurement: the first one's (0
				   before it), the thesis's 59 and the extra
				   points it carries (core/layout.h) */
};

void
om_analysis_set_frame(struct om_analysis *an, enum om_analysis_frame frame,
		      bool ear_scale)
{
	an->frame = frame;
	an->ear_scale = ear_scale;
	an->registered = false;
	for (int i = 0; i < an->n; i++)
		memcpy(an->m[i].abc, an->m[i].own, sizeof(an->m[i].abc));
}

const char *
om_analysis_frame_name(enum om_analysis_frame frame)
{
	return frame == OM_ANALYSIS_FRAME_RIGID ? "rigid" : "thesis";
}

int
om_analysis_frame_parse(const char *name, enum om_analysis_frame *out)
{
	if (!strcmp(name, "thesis"))
		*out = OM_ANALYSIS_FRAME_THESIS;
	else if (!strcmp(name, "rigid"))
		*out = OM_ANALYSIS_FRAME_RIGID;
	else
		return -EINVAL;
	return 0;
}

static const char *
slot_name(int slot)
{
	return slot == 0 ? "neutral" : om_expr_name(slot - 1);
}

static bool
slot_of(int expr, int *slot)
{
	if (expr < OM_ANALYSIS_NEUTRAL || expr >= OM_EXPR_COUNT)
		return false;
	*slot = expr + 1;
	return true;
}

int
om_analysis_create(struct om_analysis **out)
{
	struct om_analysis *an = calloc(1, sizeof(*an));

	if (!an)
		return -ENOMEM;
	*out = an;
	return 0;
}

void
om_analysis_destroy(struct om_analysis *an)
{
	if (!an)
		return;
	for (int i = 0; i < an->n; i++)
		free(an->m[i].trial);
	for (int s = 0; s < an->nsubj; s++)
		free(an->subjects[s]);
	free(an->m);
	free(an->subjects);
	free(an);
}

/* Index of a subject, added if new; -ENOMEM. */
static int
subject_index(struct om_analysis *an, const char *name)
{
	for (int s = 0; s < an->nsubj; s++)
		if (!strcmp(an->subjects[s], name))
			return s;
	if (an->nsubj == an->subjcap) {
		int cap = an->subjcap ? an->subjcap * 2 : 16;
		char **p = realloc(an->subjects, (size_t)cap * sizeof(*p));

		if (!p)
			return -ENOMEM;
		an->subjects = p;
		an->subjcap = cap;
	}
	an->subjects[an->nsubj] = strdup(name);
	if (!an->subjects[an->nsubj])
		return -ENOMEM;
	return an->nsubj++;
}

static const struct meas *
find(const struct om_analysis *an, const char *subject, int slot,
     const char *trial)
{
	for (int i = 0; i < an->n; i++)
		if (an->m[i].slot == slot &&
		    !strcmp(an->subjects[an->m[i].subject], subject) &&
		    !strcmp(an->m[i].trial, trial))
			return &an->m[i];
	return NULL;
}

int
om_analysis_add(struct om_analysis *an, const char *subject, int expr,
		const char *trial, const struct om_landmarks *lm,
		const char *source, const struct om_log *log)
{
	struct om_frame frame;
	struct meas *m;
	int slot, s, ret, missing = 0, first = -1, points = 0;

	if (!source)
		source = trial;
	if (!slot_of(expr, &slot)) {
		om_log_error(log, "%s: expression %d is not one of the six or "
			     "neutral", source, expr);
		return -EINVAL;
	}
	if (lm->kind != OM_LANDMARKS_3D) {
		om_log_error(log, "%s: image landmarks (col row); the analysis "
			     "needs measured 3-D points (x y z)", source);
		return -EINVAL;
	}
	/* the thesis's 59 and the extras from point 60 on, in order */
	while (points < OM_POINT_MAX && lm->present[points])
		points++;
	if (points < OM_LANDMARK_COUNT)
		points = OM_LANDMARK_COUNT;
	for (int i = 0; i < OM_POINT_MAX; i++)
		if (!lm->present[i] != (i >= points)) {
			missing++;
			if (first < 0)
				first = i;
		}
	if (missing && first < OM_LANDMARK_COUNT) {
		om_log_error(log, "%s: %d of the 59 points missing (first: "
			     "%d %s); the analysis needs all of them", source,
			     missing, first + 1, om_landmark_info(first)->name);
		return -EINVAL;
	}
	if (missing) {
		om_log_error(log, "%s: extra point %d %s without point %d %s "
			     "before it: the extra points come in order",
			     source, first + 1, om_landmark_info(first)->name,
			     points + 1, om_landmark_info(points)->name);
		return -EINVAL;
	}
	if (an->n && points != an->points) {
		om_log_error(log, "%s: %d points, where the measurements "
			     "before have %d: every measurement needs the "
			     "same points", source, points, an->points);
		return -EINVAL;
	}
	if (find(an, subject, slot, trial)) {
		om_log_error(log, "%s: subject %s, %s, trial %s was already "
			     "added", source, subject, slot_name(slot), trial);
		return -EINVAL;
	}
	ret = om_frame_init_landmarks(&frame, lm, log);
	if (ret < 0) {
		om_log_error(log, "%s: no usable head frame (see above)",
			     source);
		return ret;
	}
	if (an->n == an->cap) {
		int cap = an->cap ? an->cap * 2 : 64;
		struct meas *p = realloc(an->m, (size_t)cap * sizeof(*p));

		if (!p)
			return -ENOMEM;
		an->m = p;
		an->cap = cap;
	}
	s = subject_index(an, subject);
	if (s < 0)
		return s;
	m = &an->m[an->n];
	memset(m, 0, sizeof(*m));
	m->trial = strdup(trial);
	if (!m->trial)
		return -ENOMEM;
	m->subject = s;
	m->slot = slot;
	for (int i = 0; i < points; i++)
		om_frame_encode(&frame, lm->p[i], m->abc[i]);
	memcpy(m->own, m->abc, sizeof(m->own));
	memcpy(m->xyz, lm->p, sizeof(m->xyz));
	an->points = points;
	an->n++;
	an->registered = false;
	return 0;
}

int
om_analysis_subject_count(const struct om_analysis *an)
{
	return an->nsubj;
}

int
om_analysis_measurement_count(const struct om_analysis *an)
{
	return an->n;
}

const char *
om_analysis_subject_name(const struct om_analysis *an, int s)
{
	return s >= 0 && s < an->nsubj ? an->subjects[s] : NULL;
}

/* The t-th measurement of (s, slot), or NULL. */
static const struct meas *
nth(const struct om_analysis *an, int s, int slot, int t)
{
	for (int i = 0; i < an->n; i++)
		if (an->m[i].subject == s && an->m[i].slot == slot && t-- == 0)
			return &an->m[i];
	return NULL;
}

static int
count(const struct om_analysis *an, int s, int slot)
{
	int k = 0;

	for (int i = 0; i < an->n; i++)
		k += an->m[i].subject == s && an->m[i].slot == slot;
	return k;
}

int
om_analysis_trial_count(const struct om_analysis *an, int s, int expr)
{
	int slot;

	if (!slot_of(expr, &slot))
		return 0;
	return count(an, s, slot);
}

int
om_analysis_trial(const struct om_analysis *an, int s, int expr, int t,
		  const char **name, double abc[OM_POINT_MAX][3])
{
	const struct meas *m;
	int slot;

	if (!slot_of(expr, &slot) || !(m = nth(an, s, slot, t)))
		return -ENOENT;
	if (name)
		*name = m->trial;
	if (abc)
		memcpy(abc, m->abc, sizeof(m->abc));
	return 0;
}

static int
mean_of(const struct om_analysis *an, int s, int slot,
	double abc[OM_POINT_MAX][3])
{
	double sum[OM_POINT_MAX][3] = { { 0 } };
	int k = 0;

	for (int i = 0; i < an->n; i++) {
		if (an->m[i].subject != s || an->m[i].slot != slot)
			continue;
		for (int p = 0; p < OM_POINT_MAX; p++)
			for (int j = 0; j < 3; j++)
				sum[p][j] += an->m[i].abc[p][j];
		k++;
	}
	if (!k)
		return -ENOENT;
	for (int p = 0; p < OM_POINT_MAX; p++)
		for (int j = 0; j < 3; j++)
			abc[p][j] = sum[p][j] / k;
	return 0;
}

int
om_analysis_subject_mean(const struct om_analysis *an, int s, int expr,
			 double abc[OM_POINT_MAX][3])
{
	int slot;

	if (!slot_of(expr, &slot))
		return -ENOENT;
	return mean_of(an, s, slot, abc);
}

int
om_analysis_subject_change(const struct om_analysis *an, int s, int expr,
			   double d[OM_POINT_MAX][3])
{
	double neutral[OM_POINT_MAX][3], e[OM_POINT_MAX][3];

	if (expr < 0 || expr >= OM_EXPR_COUNT ||
	    mean_of(an, s, 0, neutral) < 0 || mean_of(an, s, expr + 1, e) < 0)
		return -ENOENT;
	for (int p = 0; p < OM_POINT_MAX; p++)
		for (int j = 0; j < 3; j++)
			d[p][j] = e[p][j] - neutral[p][j];
	return 0;
}

int
om_analysis_trial_sd(const struct om_analysis *an, int expr,
		     double sd[OM_POINT_MAX][3])
{
	double ss[OM_POINT_MAX][3] = { { 0 } };
	double mean[OM_POINT_MAX][3];
	int slot, dof = 0;

	if (!slot_of(expr, &slot))
		return -ENOENT;
	/* pooled variance: sum of squared deviations from each subject's
	 * own mean over sum of (trials - 1) */
	for (int s = 0; s < an->nsubj; s++) {
		int k = count(an, s, slot);

		if (k < 2)
			continue;
		mean_of(an, s, slot, mean);
		for (int i = 0; i < an->n; i++) {
			const struct meas *m = &an->m[i];

			if (m->subject != s || m->slot != slot)
				continue;
			for (int p = 0; p < OM_POINT_MAX; p++)
				for (int j = 0; j < 3; j++) {
					double dv = m->abc[p][j] - mean[p][j];

					ss[p][j] += dv * dv;
				}
		}
		dof += k - 1;
	}
	if (!dof)
		return -ENOENT;
	for (int p = 0; p < OM_POINT_MAX; p++)
		for (int j = 0; j < 3; j++)
			sd[p][j] = sqrt(ss[p][j] / dof);
	return 0;
}

/*
 * Mean and sample standard deviation (n - 1; 0 for one value) over the
 * subjects with use[s] of v[s] (npts x 3 each); the rows past npts, which
 * no measurement has, are zero.
 */
static void
mean_sd(double (*v)[OM_POINT_MAX][3], const bool *use, int nsubj, int npts,
	double mean[OM_POINT_MAX][3], double sd[OM_POINT_MAX][3])
{
	int n = 0;

	for (int s = 0; s < nsubj; s++)
		n += use[s];
	for (int p = npts; p < OM_POINT_MAX; p++)
		for (int j = 0; j < 3; j++)
			mean[p][j] = sd[p][j] = 0.0;
	for (int p = 0; p < npts; p++)
		for (int j = 0; j < 3; j++) {
			double sum = 0, ss = 0, mu;

			for (int s = 0; s < nsubj; s++)
				if (use[s])
					sum += v[s][p][j];
			mu = sum / n;
			for (int s = 0; s < nsubj; s++)
				if (use[s])
					ss += (v[s][p][j] - mu) *
					      (v[s][p][j] - mu);
			mean[p][j] = mu;
			sd[p][j] = n > 1 ? sqrt(ss / (n - 1)) : 0.0;
		}
}

static double
ear_distance(const double (*x)[3])
{
	double d = 0;

	for (int k = 0; k < 3; k++)
		d += (x[OM_LM_E_R][k] - x[OM_LM_E_L][k]) *
		     (x[OM_LM_E_R][k] - x[OM_LM_E_L][k]);
	return sqrt(d);
}

/*
 * Trial x brought onto `ref` (n points each): scaled about its centroid to
 * ref's ear distance when `scale` is given, then rigidly (om_rigid_fit).
 */
static int
register_onto(const double (*x)[3], const double (*ref)[3], int n,
	      bool scale, const double *init, double width_mm,
	      double out[OM_POINT_MAX][3], double *residual)
{
	double y[OM_POINT_MAX][3], c[3] = { 0 }, s = 1;
	struct om_rigid fit;
	int ret;

	if (scale)
		s = ear_distance(ref) / ear_distance(x);
	for (int i = 0; i < n; i++)
		for (int k = 0; k < 3; k++)
			c[k] += x[i][k] / n;
	for (int i = 0; i < n; i++)
		for (int k = 0; k < 3; k++)
			y[i][k] = c[k] + s * (x[i][k] - c[k]);
	if (!init) {
		ret = om_rigid_fit((const double (*)[3])y, ref,
				   n, NULL, width_mm, &fit,
				   NULL);
	} else {
		/* from the points of init, and from each set of them with
		 * one left out (any one of them may be the one that moved):
		 * the fit with the least cost; when every start loses all
		 * but two points, again twice as wide */
		double start[OM_POINT_MAX];
		struct om_rigid best = { .cost = INFINITY };

		ret = -EDOM;
		for (int tries = 0; tries < 4 && ret < 0; tries++) {
			for (int drop = -1; drop < n; drop++) {
				if (drop >= 0 && !(init[drop] > 0))
					continue;
				memcpy(start, init, sizeof(start));
				if (drop >= 0)
					start[drop] = 0;
				if (om_rigid_fit((const double (*)[3])y, ref,
						 n, start,
						 width_mm, &fit, NULL) == 0 &&
				    fit.cost < best.cost) {
					best = fit;
					ret = 0;
				}
			}
			width_mm *= 2;
		}
		fit = best;
	}
	if (ret < 0)
		return ret;
	if (residual)
		*residual = fit.residual_mm;
	for (int i = 0; i < n; i++)
		om_rigid_apply(&fit, y[i], out[i]);
	return 0;
}

/*
 * OM_ANALYSIS_FRAME_RIGID: every trial of a subject with neutral trials
 * written in the head frame of the subject's mean neutral (see
 * analysis.h). The mean neutral: the neutral trials registered onto the
 * first and averaged, then registered onto that average and averaged again
 * (all points start with weight 1, the width follows the residuals: between
 * neutral trials nothing moves but the noise). An expression trial starts
 * from the five reference points alone (most of the 59 move in most
 * expressions: in the ICT shapes 51 move over 1 mm in anger, only the ears
 * and the eye corners stay), and its biweight is RIGID_NOISE_WIDTHS times
 * the neutral trials' median residual wide (the measuring noise), but at
 * least OM_RIGID_MIN_WIDTH_MM.
 */
#define RIGID_NOISE_WIDTHS 2.0

static int
register_rigid(struct om_analysis *an, const struct om_log *log)
{
	double ref[OM_POINT_MAX][3], sum[OM_POINT_MAX][3];
	double y[OM_POINT_MAX][3], init[OM_POINT_MAX] = { 0 };
	struct om_frame frame;
	int ret;

	init[OM_LM_N] = init[OM_LM_M_R] = init[OM_LM_M_L] = 1;
	init[OM_LM_E_R] = init[OM_LM_E_L] = 1;
	for (int s = 0; s < an->nsubj; s++) {
		const struct meas *first = nth(an, s, 0, 0);
		double resid = 0, width, r;
		int k;

		if (!first)
			continue;	/* no neutral: compute reports it */
		memcpy(ref, first->xyz, sizeof(ref));
		for (int pass = 0; pass < 2; pass++) {
			memset(sum, 0, sizeof(sum));
			k = 0;
			resid = 0;
			for (int i = 0; i < an->n; i++) {
				const struct meas *m = &an->m[i];

				if (m->subject != s || m->slot != 0)
					continue;
				ret = register_onto((const double (*)[3])m->xyz,
						    (const double (*)[3])ref,
						    an->points, an->ear_scale,
						    NULL, 0, y, &r);
				if (ret < 0)
					goto degenerate;
				resid += r;
				for (int p = 0; p < OM_POINT_MAX; p++)
					for (int j = 0; j < 3; j++)
						sum[p][j] += y[p][j];
				k++;
			}
			for (int p = 0; p < OM_POINT_MAX; p++)
				for (int j = 0; j < 3; j++)
					ref[p][j] = sum[p][j] / k;
		}
		/* one trial: its residual onto itself says nothing */
		width = fmax(k > 1 ? RIGID_NOISE_WIDTHS * resid / k : 0,
			     OM_RIGID_MIN_WIDTH_MM);
		ret = om_frame_init(&frame, ref[OM_LM_N], ref[OM_LM_M_R],
				    ref[OM_LM_M_L], ref[OM_LM_E_R],
				    ref[OM_LM_E_L], log);
		if (ret < 0) {
			om_log_error(log, "subject %s: the mean neutral has no "
				     "usable head frame", an->subjects[s]);
			return ret;
		}
		for (int i = 0; i < an->n; i++) {
			struct meas *m = &an->m[i];

			if (m->subject != s)
				continue;
			ret = register_onto((const double (*)[3])m->xyz,
					    (const double (*)[3])ref,
					    an->points, an->ear_scale,
					    m->slot == 0 ? NULL : init,
					    m->slot == 0 ? 0 : width, y, NULL);
			if (ret < 0)
				goto degenerate;
			for (int p = 0; p < OM_POINT_MAX; p++)
				om_frame_encode(&frame, y[p], m->abc[p]);
		}
		continue;
degenerate:
		om_log_error(log, "subject %s: no rigid fit of a trial onto "
			     "the mean neutral (degenerate points)",
			     an->subjects[s]);
		return ret;
	}
	an->registered = true;
	return 0;
}

int
om_analysis_compute(struct om_analysis *an, bool allow_incomplete,
		    struct om_model *out, const struct om_log *log)
{
	enum om_log_level level = allow_incomplete ? OM_LOG_WARN : OM_LOG_ERROR;
	double (*v)[OM_POINT_MAX][3] = NULL, (*per)[OM_POINT_MAX][3];
	bool *has = NULL, *use = NULL;
	struct om_model *m = NULL;
	int nsubj = an->nsubj, gaps = 0, ret = -ENOMEM;

	if (nsubj == 0) {
		om_log_error(log, "no measurements to analyse");
		return -EINVAL;
	}
	if (an->frame == OM_ANALYSIS_FRAME_RIGID && !an->registered) {
		ret = register_rigid(an, log);
		if (ret < 0)
			return ret;
	}
	/* v[s * NSLOT + slot]: subject means, has[] says which exist; then
	 * per[s]: the values one slot averages over subjects */
	v = calloc((size_t)nsubj * (NSLOT + 1), sizeof(*v));
	has = calloc((size_t)nsubj * NSLOT, sizeof(*has));
	use = calloc((size_t)nsubj, sizeof(*use));
	m = calloc(1, sizeof(*m));
	if (!v || !has || !use || !m)
		goto out;
	per = v + (size_t)nsubj * NSLOT;
	for (int s = 0; s < nsubj; s++)
		for (int slot = 0; slot < NSLOT; slot++) {
			int k = s * NSLOT + slot;

			has[k] = mean_of(an, s, slot, v[k]) == 0;
			if (has[k])
				continue;
			om_log(log, level, "subject %s: no %s measurements%s",
			       an->subjects[s], slot_name(slot),
			       !allow_incomplete ? "" : slot == 0 ?
			       " (subject left out)" :
			       " (left out of that mean)");
			gaps++;
		}
	ret = -EINVAL;
	if (gaps && !allow_incomplete) {
		om_log_error(log, "%d missing (subject, expression) pairs; "
			     "each subject needs neutral and all six "
			     "expressions", gaps);
		goto out;
	}
	for (int slot = 0; slot < NSLOT; slot++) {
		int n = 0;

		for (int s = 0; s < nsubj; s++) {
			double (*e)[3] = v[s * NSLOT + slot];
			double (*neutral)[3] = v[s * NSLOT];

			use[s] = has[s * NSLOT] && has[s * NSLOT + slot];
			n += use[s];
			for (int p = 0; p < OM_POINT_MAX; p++)
				for (int j = 0; j < 3; j++)
					per[s][p][j] = slot == 0 ? e[p][j] :
						e[p][j] - neutral[p][j];
		}
		if (!n) {
			om_log_error(log, "no subject has both neutral and %s "
				     "measurements", slot_name(slot));
			goto out;
		}
		if (slot == 0)
			mean_sd(per, use, nsubj, an->points, m->neutral,
				m->sd_neutral);
		else
			mean_sd(per, use, nsubj, an->points, m->change[slot - 1],
				m->sd_change[slot - 1]);
	}
	m->has_sd = true;
	m->points = an->points;
	*out = *m;
	ret = 0;
out:
	free(v);
	free(has);
	free(use);
	free(m);
	return ret;
}
