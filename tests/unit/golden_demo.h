/*
 * The demo avatar with the fixed models of tests/data (golden-model.tsv,
 * the 59-point model as it was when frames-golden.tsv's hashes were taken,
 * and golden-dense-model.tsv, the 100-point default's), for the tests whose
 * figures must not move when core/data's models are re-made.
 */
#ifndef OM_TEST_GOLDEN_DEMO_H
#define OM_TEST_GOLDEN_DEMO_H

#include <stdio.h>

#include "core/exr.h"
#include "core/landmarks.h"
#include "core/model.h"
#include "core/scan.h"

#define GOLDEN_MODEL OMOTE_SRC_DATADIR "/../../tests/data/golden-model.tsv"
#define GOLDEN_DENSE_MODEL \
	OMOTE_SRC_DATADIR "/../../tests/data/golden-dense-model.tsv"

/* 0, or -1 after a TAP "Bail out!" line. */
static inline int
golden_demo_read(struct om_scan **scan, struct om_landmarks *lm,
		 struct om_model *model, struct om_model *dense)
{
	if (om_exr_read_file(OMOTE_SRC_DATADIR "/demo/scan.exr", scan,
			     NULL) < 0 ||
	    om_landmarks_read_file(OMOTE_SRC_DATADIR "/demo/landmarks.tsv",
				   OM_NEED_ENROLLED, lm, NULL) < 0 ||
	    om_model_read_file(GOLDEN_MODEL, model, NULL) < 0 ||
	    om_model_read_file(GOLDEN_DENSE_MODEL, dense, NULL) < 0) {
		printf("Bail out! cannot read the demo avatar\n");
		return -1;
	}
	return 0;
}

#endif
