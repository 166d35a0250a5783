/*
 * A statistical face model as the automatic landmarks fit it (a template
 * mesh with identity modes, e.g. the ICT Face Model's 20, which
 * om_ict_model_load reads). The template's arrays are borrowed.
 */
#ifndef OM_FACE_TEMPLATE_H
#define OM_FACE_TEMPLATE_H

#include <stddef.h>
#include <stdint.h>

#include "core/layout.h"
#include "core/log.h"

#define OM_TEMPLATE_NO_VERTEX UINT32_MAX

/* A face model: borrowed arrays, in the model's own units; +y up, +z the
 * way the face looks, +x the subject's left (the scan's convention). */
struct om_face_template {
	size_t vertex_count;
	const float *mean;	/* vertex_count x 3 */
	int mode_count;		/* 0 .. OM_TEMPLATE_MAX_MODES */
	const float *mode;	/* mode_count x vertex_count x 3, each a
				 * standard deviation of the population */
	const uint8_t *fit;	/* vertex_count: 1 = fitted, NULL = all */
	double mm_per_unit;	/* the model's scale, the fit's start */
	uint32_t nose_tip;	/* vertex of the nose tip */
	uint32_t point[OM_LANDMARK_COUNT];	/* vertex of each point, or
						 * OM_TEMPLATE_NO_VERTEX */
};

#define OM_TEMPLATE_MAX_MODES 40

/*
 * The ICT Face Model as a template (core/scan/ict_model.c): its generic
 * neutral head (the first 11248 vertices of generic_neutral_mesh.obj, cm)
 * and its 20 identity modes, read from `dir` (the data directory's
 * third_party/ict-facekit; the .xz copies are read as they are), with the
 * ICT vertex of each of the 59 points (core/data/gen/README.md). `t`
 * borrows the arrays below.
 */
struct om_ict_model {
	struct om_face_template t;
	float *mean, *mode;
	uint8_t *fit;
};

/* Returns 0, -ENOENT (a file missing), -EINVAL (a bad file) or -ENOMEM,
 * with a message naming the file. */
int om_ict_model_load(const char *dir, struct om_ict_model *m,
		      const struct om_log *log);

void om_ict_model_fini(struct om_ict_model *m);

#endif
