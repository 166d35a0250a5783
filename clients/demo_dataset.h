/*
 * A synthetic analysis dataset with known answers, for `omote analyze
 * --demo` and the tests: subjects are a hand-made canonical face varied in
 * shape, expressions are known displacements of its points, every
 * measurement gets a random pose, scale and measurement noise.
 */
#ifndef OM_DEMO_DATASET_H
#define OM_DEMO_DATASET_H

#include <stdint.h>

#include "core/landmarks.h"
#include "core/log.h"
#include "core/model.h"

struct demo_config {
	int subjects;		/* >= 1 */
	int trials;		/* per subject and expression, >= 1 */
	double noise_mm;	/* measurement noise, sd per coordinate, mm */
	double shape_mm;	/* per-subject shape jitter of each point, mm */
	double subject_sd;	/* per-subject jitter of each change, (a,b,c) */
	double trial_sd;	/* per-trial jitter of each change, (a,b,c) */
	uint64_t seed;
};

/* 9 subjects x 3 trials as in the thesis, realistic noise, a fixed seed. */
void demo_config_default(struct demo_config *cfg);

/* What the data was built from. */
struct demo_truth {
	double neutral[OM_LANDMARK_COUNT][3];	/* the canonical face's (a,b,c) */
	double change[OM_EXPR_COUNT][OM_LANDMARK_COUNT][3];	/* population */
	int subjects;
	/* per subject, before any pose or noise; malloc'd */
	double (*subject_neutral)[OM_LANDMARK_COUNT][3];
	double (*subject_change)[OM_EXPR_COUNT][OM_LANDMARK_COUNT][3];
};

void demo_truth_fini(struct demo_truth *truth);

/* Receives one measurement; expr is -1 for neutral. Nonzero stops. */
typedef int (*demo_emit_fn)(void *user, const char *subject, int expr,
			    const char *trial, const struct om_landmarks *lm);

/*
 * Generates every measurement (subject "s01" .., trial "1" ..) and hands it
 * to emit. Fills *truth when not NULL (release with demo_truth_fini).
 * Returns 0, emit's nonzero value, -EINVAL for a bad config or -ENOMEM.
 */
int demo_generate(const struct demo_config *cfg, struct demo_truth *truth,
		  demo_emit_fn emit, void *user);

/*
 * Writes the dataset as DIR/<subject>/<expression>/<trial>.tsv, making the
 * directories. Returns 0 or a negative errno with a message.
 */
int demo_write_dataset(const char *dir, const struct demo_config *cfg,
		       const struct om_log *log);

#endif
