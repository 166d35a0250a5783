/*
 * The 59 facial feature points of core/data/spec/landmarks.tsv (thesis
 * figure 11): their 0-based ids, names, groups and which are enrolled. A
 * file's 1-based index k is id k - 1.
 *
 * After them, the extra standard points of issue 20 (ids 59 ..
 * OM_POINT_MAX - 1, core/data/spec/extra-points.tsv): over the forehead,
 * brows, nose, cheeks, around the mouth, chin and jaw, every one placed
 * from the model's neutral like the thesis's standard points, none
 * enrolled. A model uses the thesis's 59 and the first n - 59 of them
 * (struct om_model.n): their order is a farthest-point order, so that
 * every prefix is spread over the face.
 */
#ifndef OM_LAYOUT_H
#define OM_LAYOUT_H

#include <stdbool.h>

#define OM_LANDMARK_COUNT 59	/* the thesis's points */
#define OM_POINT_MAX 160	/* and the extra standard points after them */

enum om_landmark_id {
	OM_LM_EYE_OUTER_R = 9,		/* 10 */
	OM_LM_LID_UPPER_R = 10,
	OM_LM_LID_LOWER_R = 11,
	OM_LM_EYE_OUTER_L = 12,
	OM_LM_LID_UPPER_L = 13,
	OM_LM_LID_LOWER_L = 14,
	OM_LM_CHIN_TIP = 28,		/* 29, menton */
	OM_LM_MOUTH_CORNER_R = 42,	/* 43 */
	OM_LM_MOUTH_CORNER_L = 43,	/* 44 */
	OM_LM_SLIT_UPPER_20 = 44,	/* 45; lower partner 46 */
	OM_LM_SLIT_LOWER_20 = 45,
	OM_LM_SLIT_UPPER_40 = 46,
	OM_LM_SLIT_LOWER_40 = 47,
	OM_LM_SLIT_UPPER_60 = 48,
	OM_LM_SLIT_LOWER_60 = 49,
	OM_LM_SLIT_UPPER_80 = 50,
	OM_LM_SLIT_LOWER_80 = 51,
	OM_LM_N = 54,			/* 55 */
	OM_LM_M_R = 55,
	OM_LM_M_L = 56,
	OM_LM_E_R = 57,
	OM_LM_E_L = 58,
};

enum om_landmark_enroll {
	OM_ENROLL_STD,		/* placed from the standard neutral parameters */
	OM_ENROLL_YES,		/* picked on the neutral scan */
	OM_ENROLL_DERIVED,	/* one row below its upper-lip partner */
};

struct om_landmark_info {
	int index;		/* 1-based, as in files */
	const char *name;
	const char *group;	/* "brow", ..., "mouth-slit", "ref" */
	enum om_landmark_enroll enroll;
	const char *note;
};

/* Info for 0-based id 0 .. OM_POINT_MAX - 1, or NULL. Static storage. */
const struct om_landmark_info *om_landmark_info(int id);

/* 0-based id of a point name, or -ENOENT. */
int om_landmark_find(const char *name);

/* The 11 points picked on a subject (5 reference + 43, 44, 45, 47, 49, 51). */
bool om_landmark_is_enrolled(int id);

#endif
