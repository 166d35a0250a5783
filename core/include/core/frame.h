/*
 * The object-centred head frame (thesis 3.3.2, eq. 1-2). With M the midpoint
 * of M_r and M_l, A = NM, B = NE_r, C = NE_l, every point P is written as
 * NP = a A + b B + c C. (a, b, c) do not change with the head's position and
 * orientation, and absorb the head's size.
 */
#ifndef OM_FRAME_H
#define OM_FRAME_H

#include "core/landmarks.h"
#include "core/log.h"

/*
 * Bound on the 2-norm condition number of [A B C]. Real heads give 3 to 20;
 * above this the three vectors are so nearly dependent that (a, b, c) would
 * amplify millimetre noise into nonsense, and the frame is refused.
 */
#define OM_FRAME_MAX_COND 1e4

struct om_frame {
	double origin[3];	/* N, mm */
	double axes[3][3];	/* axes[0] = A, [1] = B, [2] = C, mm */
	double inv[3][3];	/* inverse of the column matrix [A B C] */
	double cond;		/* its 2-norm condition number */
};

/*
 * Builds the frame from N, M_r, M_l, E_r, E_l (3-D, mm). Returns 0, -EINVAL
 * for non-finite input, or -EDOM (with a message giving the condition
 * number) when cond > OM_FRAME_MAX_COND.
 */
int om_frame_init(struct om_frame *frame, const double n[3],
		  const double m_r[3], const double m_l[3],
		  const double e_r[3], const double e_l[3],
		  const struct om_log *log);

/*
 * The same from a 3-D landmark set, which must hold the 5 reference points
 * (-EINVAL with a message naming the missing ones otherwise).
 */
int om_frame_init_landmarks(struct om_frame *frame,
			    const struct om_landmarks *lm,
			    const struct om_log *log);

/* (a, b, c) of point p. */
void om_frame_encode(const struct om_frame *frame, const double p[3],
		     double abc[3]);

/* The point of (a, b, c). */
void om_frame_decode(const struct om_frame *frame, const double abc[3],
		     double p[3]);

/* The vector da A + db B + dc C (a change of parameters, no origin). */
void om_frame_vector(const struct om_frame *frame, const double dabc[3],
		     double v[3]);

#endif
