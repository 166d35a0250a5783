/*
 * The quantitative analysis of the six expressions (thesis 4.1). Measured
 * 3-D landmark sets go in one at a time, each tagged with its subject,
 * expression and trial; each is turned into head-frame parameters (a, b, c)
 * of all its points (the thesis's 59 and any extra standard points after
 * them, core/layout.h) by its own head frame, so pose and head size drop
 * out.
 * om_analysis_compute() then averages:
 *
 *   subject mean     m[s][e]  = mean over s's trials of expression e
 *   subject change   d[s][e]  = m[s][e] - m[s][neutral]
 *   standard neutral          = mean over subjects of m[s][neutral]
 *   standard change of e      = mean over subjects of d[s][e]
 *
 * with sample standard deviations across subjects (of m[s][neutral] and of
 * d[s][e]) and across trials (pooled within-subject). The per-trial and
 * per-subject values stay available for plots.
 */
#ifndef OM_ANALYSIS_H
#define OM_ANALYSIS_H

#include <stdbool.h>

#include "core/landmarks.h"
#include "core/log.h"
#include "core/model.h"

/* The expression argument for neutral measurements; others are OM_EXPR_*. */
#define OM_ANALYSIS_NEUTRAL (-1)

struct om_analysis;

/* An empty accumulator; caller owns *out. Returns 0 or -ENOMEM. */
int om_analysis_create(struct om_analysis **out);

/*
 * The frame the changes are measured in.
 *
 * OM_ANALYSIS_FRAME_THESIS: each measurement in its own head frame (eq. 1-2,
 * built on N, M_r, M_l, E_r, E_l), as the thesis does. When the reference
 * points move with the expression (the nose base lifts in disgust, the
 * cheeks push N back in a smile) the whole frame moves and every change
 * measured in it is off.
 *
 * OM_ANALYSIS_FRAME_RIGID (issue 20): each subject's neutral trials are
 * registered onto each other and averaged (the mean neutral); every trial
 * of the subject is brought onto that mean neutral by a robust rigid fit of
 * all the points (om_rigid_fit: the points that moved get no weight) and
 * written in the mean neutral's head frame, so a change is a motion in one
 * fixed frame per subject, scaled to the standard head as before. With
 * `ear_scale`, each trial is first scaled about its centroid so that its
 * ear-to-ear distance E_r E_l is the mean neutral's (for data whose
 * measuring scale varies from trial to trial; expressions move the ears
 * under 1 mm).
 *
 * Set it before om_analysis_compute(); after that the per-trial and
 * per-subject values (om_analysis_trial ...) are in the chosen frame.
 */
enum om_analysis_frame {
	OM_ANALYSIS_FRAME_THESIS,
	OM_ANALYSIS_FRAME_RIGID,
};

void om_analysis_set_frame(struct om_analysis *an,
			   enum om_analysis_frame frame, bool ear_scale);

/* "thesis" / "rigid" <-> enum; parse returns -EINVAL for anything else. */
const char *om_analysis_frame_name(enum om_analysis_frame frame);
int om_analysis_frame_parse(const char *name, enum om_analysis_frame *out);

void om_analysis_destroy(struct om_analysis *an);

/*
 * Adds one measurement: `lm` must be a 3-D set with all 59 points, and
 * optionally extra points 60, 61, ... in order; every measurement must have
 * the same points, and the model om_analysis_compute() makes has them.
 * `subject` and `trial` are copied; `source` (may be NULL) names the input in
 * messages. Returns 0; -EINVAL (with a message) for an image set, missing
 * points, a bad expression or a (subject, expression, trial) already added;
 * -EDOM when the reference points make a degenerate head frame; -ENOMEM.
 */
int om_analysis_add(struct om_analysis *an, const char *subject, int expr,
		    const char *trial, const struct om_landmarks *lm,
		    const char *source, const struct om_log *log);

/*
 * Computes the model (with has_sd set). Each subject needs neutral and all
 * six expressions: every missing (subject, expression) is reported, one
 * message each, and the call fails with -EINVAL, unless `allow_incomplete`:
 * then they are warnings, a subject without neutral is left out, and each
 * expression is averaged over the subjects that have it. No subject at all
 * for neutral or for some expression: -EINVAL either way.
 * *out is written only on success.
 */
int om_analysis_compute(struct om_analysis *an, bool allow_incomplete,
			struct om_model *out, const struct om_log *log);

/* Numbers of subjects (in order of first appearance) and measurements. */
int om_analysis_subject_count(const struct om_analysis *an);
int om_analysis_measurement_count(const struct om_analysis *an);

/* Name of subject s, or NULL. Lent, valid while `an` lives. */
const char *om_analysis_subject_name(const struct om_analysis *an, int s);

/* Number of trials of subject s for expr (OM_ANALYSIS_NEUTRAL or OM_EXPR_*),
 * in order of addition; 0 for bad arguments. */
int om_analysis_trial_count(const struct om_analysis *an, int s, int expr);

/*
 * Trial t of (s, expr): its name (lent) and parameters. Returns 0 or
 * -ENOENT. Outputs are written only on success.
 */
int om_analysis_trial(const struct om_analysis *an, int s, int expr, int t,
		      const char **name, double abc[OM_POINT_MAX][3]);

/* Trial-averaged parameters m[s][expr]. Returns 0 or -ENOENT. */
int om_analysis_subject_mean(const struct om_analysis *an, int s, int expr,
			     double abc[OM_POINT_MAX][3]);

/* Change d[s][expr] (expr is OM_EXPR_*). Returns 0 or -ENOENT when s lacks
 * expr or neutral. */
int om_analysis_subject_change(const struct om_analysis *an, int s, int expr,
			       double d[OM_POINT_MAX][3]);

/*
 * Spread across trials: the pooled within-subject standard deviation of
 * the trials' parameters of expr (for an expression this is also the
 * spread of its change, the neutral mean being fixed per subject), over
 * subjects with at least two trials. Returns 0 or -ENOENT when none has.
 */
int om_analysis_trial_sd(const struct om_analysis *an, int expr,
			 double sd[OM_POINT_MAX][3]);

#endif
