/*
 * The synthetic analysis dataset (demo_dataset.h). A canonical face (mm,
 * +y up, +z out of the face, +x the subject's left) gives the standard
 * neutral parameters; each expression is a table of point displacements on
 * it, whose parameters are the standard change. A subject is the face
 * stretched and jittered, with each change scaled and jittered; a trial
 * adds repeat-to-repeat jitter; a measurement is a random rigid pose and
 * uniform scale plus noise. So the analysis has exact answers to recover.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/frame.h"
#include "demo_dataset.h"

/* The canonical face, points 1 .. 59 (spec/landmarks.tsv), mm. */
static const double face[OM_LANDMARK_COUNT][3] = {
	{ -15, 45, 92 }, { -32, 48, 86 }, { -48, 42, 72 },	/* brows */
	{ 15, 45, 92 }, { 32, 48, 86 }, { 48, 42, 72 },
	{ -32, 68, 84 }, { 32, 68, 84 }, { 0, 40, 96 },	/* forehead */
	{ -45, 30, 75 }, { -32, 35, 84 }, { -32, 25, 84 },	/* eyes */
	{ 45, 30, 75 }, { 32, 35, 84 }, { 32, 25, 84 },
	{ -32, 10, 86 }, { 32, 10, 86 },			/* infraorbital */
	{ -16, 3, 95 }, { 16, 3, 95 }, { 0, 10, 118 },		/* nose */
	{ -50, 15, 72 }, { 50, 15, 72 },			/* cheekbones */
	{ -42, 0, 80 }, { 42, 0, 80 },				/* mid cheeks */
	{ -52, -25, 65 }, { 52, -25, 65 },			/* low cheeks */
	{ -25, -10, 90 }, { 25, -10, 90 },			/* nasolabial */
	{ 0, -65, 85 }, { -50, -45, 55 }, { 50, -45, 55 },	/* jaw */
	{ 0, -52, 95 }, { 0, -8, 102 }, { 0, -16, 104 },	/* chin boss .. */
	{ -12, -17, 100 }, { 12, -17, 100 },			/* upper lip */
	{ 0, -32, 100 }, { -12, -30, 97 }, { 12, -30, 97 },	/* lower lip */
	{ 0, -40, 96 }, { -33, -24, 85 }, { 33, -24, 85 },	/* 40 .. 42 */
	{ -24, -23, 90 }, { 24, -23, 90 },			/* corners */
	{ -14.4, -23.5, 98 }, { -14.4, -24.5, 98 },		/* slit 45, 46 */
	{ -4.8, -24, 101 }, { -4.8, -25, 101 },
	{ 4.8, -24, 101 }, { 4.8, -25, 101 },
	{ 14.4, -23.5, 98 }, { 14.4, -24.5, 98 },
	{ -24, -38, 86 }, { 24, -38, 86 },			/* depressors */
	{ 0, 0, 100 }, { -15, 30, 90 }, { 15, 30, 90 },	/* N, M_r, M_l */
	{ -75, 15, -5 }, { 75, 15, -5 },			/* E_r, E_l */
};

/*
 * One displacement: point r (1-based) and its mirror image l (0: r is on
 * the midline). `out` moves away from the midline (-x for r, +x for l).
 */
struct move {
	int r, l;
	double out, dy, dz;
};

#define END { 0, 0, 0, 0, 0 }

static const struct move anger[] = {
	{ 1, 4, -3, -4, 0 }, { 2, 5, -1, -3, 0 }, { 3, 6, 0, -1.5, 0 },
	{ 9, 0, 0, -2, -1 }, { 7, 8, -1, -1.5, 0 }, { 11, 14, 0, -1.5, 0 },
	{ 12, 15, 0, 1.5, 0 }, { 18, 19, 1, 1, 0 }, { 27, 28, 0, 1, 0 },
	{ 37, 0, 0, -9, -1 }, { 38, 39, 0, -8, -1 }, { 46, 52, 0, -8, -1 },
	{ 48, 50, 0, -9, -1 }, { 40, 0, 0, -9, -1 }, { 32, 0, 0, -10, -1 },
	{ 29, 0, 0, -11, -2 }, { 53, 54, 0, -6, -1 }, { 30, 31, 0, -5, -1 },
	{ 43, 44, -1, -3, 0 }, { 41, 42, 0, -2, 0 }, { 34, 0, 0, 1, 0 },
	{ 35, 36, 0, 1, 0 }, { 45, 51, 0, 0.5, 0 }, { 47, 49, 0, 0.5, 0 },
	{ 25, 26, 0, -3, 0 }, END
};

static const struct move disgust[] = {
	{ 1, 4, -2.5, -3.5, 0 }, { 2, 5, -1, -2.5, 0 }, { 3, 6, 0, -1, 0 },
	{ 9, 0, 0, -2, -1 }, { 7, 8, -1, -1, 0 }, { 12, 15, 0, 2, 0 },
	{ 11, 14, 0, -1, 0 }, { 18, 19, 0, 2.5, 0.5 }, { 27, 28, -1, 3, 1 },
	{ 16, 17, 0, 2, 0.5 }, { 23, 24, 0, 2, 1 }, { 33, 0, 0, 3, 0 },
	{ 34, 0, 0, 4, 0.5 }, { 35, 36, 0, 4, 0 }, { 45, 51, 0, 3, 0 },
	{ 47, 49, 0, 3.5, 0 }, { 46, 52, 0, 3, 0 }, { 48, 50, 0, 3.5, 0 },
	{ 37, 0, 0, 3, 1 }, { 38, 39, 0, 3, 0.5 }, { 43, 44, -1, 2, 0 },
	{ 40, 0, 0, 3, 1 }, { 32, 0, 0, 3, 1.5 }, { 29, 0, 0, 2, 0.5 },
	{ 53, 54, 0, 1.5, 0 }, END
};

static const struct move fear[] = {
	{ 1, 4, -1.5, 6, 0 }, { 2, 5, 0, 5, 0 }, { 3, 6, 0, 3, 0 },
	{ 7, 8, 0, 3, 0 }, { 9, 0, 0, 3, 0 }, { 11, 14, 0, 3, 0 },
	{ 12, 15, 0, 0.5, 0 }, { 43, 44, 5, -1, -2 }, { 41, 42, 3, -1, -1 },
	{ 45, 51, 2, 0, -0.5 }, { 47, 49, 0.5, 0, 0 }, { 46, 52, 2, -2, -0.5 },
	{ 48, 50, 0.5, -2.5, 0 }, { 37, 0, 0, -3, 0 }, { 38, 39, 1.5, -3, 0 },
	{ 40, 0, 0, -3, 0 }, { 32, 0, 0, -3, 0 }, { 29, 0, 0, -3, 0 },
	{ 53, 54, 2, -2, 0 }, { 23, 24, 0, 2, 0 }, { 25, 26, 1, 1.5, 0 },
	{ 16, 17, 0, 1, 0 }, END
};

static const struct move happiness[] = {
	{ 43, 44, 6, 5, -3 }, { 41, 42, 4, 5, -2 }, { 45, 51, 3, 2, -1 },
	{ 47, 49, 1, 1.5, 0 }, { 46, 52, 3, 1, -1 }, { 48, 50, 1, 0.5, 0 },
	{ 35, 36, 2, 2, 0 }, { 34, 0, 0, 1.5, 0 }, { 38, 39, 2, 0, 0 },
	{ 37, 0, 0, -1, 0 }, { 53, 54, 3, 2, 0 }, { 16, 17, 0, 3, 1 },
	{ 21, 22, 0, 3, 1 }, { 23, 24, 1, 4, 2 }, { 25, 26, 1, 3, 1 },
	{ 27, 28, 1.5, 3, 1.5 }, { 12, 15, 0, 2, 0.5 }, { 10, 13, 0, 1, 0 },
	{ 18, 19, 1, 0.5, 0 }, END
};

static const struct move sadness[] = {
	{ 1, 4, -1, 3, 0 }, { 2, 5, 0, 0.5, 0 }, { 3, 6, 0, -2, 0 },
	{ 9, 0, 0, 1, 0 }, { 7, 8, -0.5, 1, 0 }, { 11, 14, 0, -1.5, 0 },
	{ 43, 44, -0.5, -4, 0 }, { 53, 54, 0, -2, 0 }, { 41, 42, 0, -2, 0 },
	{ 45, 51, 0, -1, 0 }, { 46, 52, 0, -0.5, 0 }, { 29, 0, 0, 2, 0.5 },
	{ 32, 0, 0, 3, 1.5 }, { 40, 0, 0, 2, 1 }, { 37, 0, 0, 1.5, 1 },
	{ 38, 39, 0, 1, 0.5 }, { 23, 24, 0, 1, 0 }, { 48, 50, 0, 0.5, 0.5 },
	END
};

static const struct move surprise[] = {
	{ 1, 4, 0, 8, 0 }, { 2, 5, 0, 8, 0 }, { 3, 6, 0, 6, 0 },
	{ 7, 8, 0, 5, -0.5 }, { 9, 0, 0, 5, 0 }, { 11, 14, 0, 4, 0.5 },
	{ 12, 15, 0, -1, 0 }, { 37, 0, 0, -15, -3 }, { 38, 39, -1, -14, -3 },
	{ 46, 52, -1, -14, -2 }, { 48, 50, 0, -15, -3 }, { 40, 0, 0, -15, -4 },
	{ 32, 0, 0, -16, -5 }, { 29, 0, 0, -17, -6 }, { 53, 54, -1, -12, -3 },
	{ 30, 31, -1, -8, -3 }, { 43, 44, -2, -5, -1 }, { 45, 51, -1, 0, 0 },
	{ 25, 26, -1, -5, -1 }, { 41, 42, -1, -3, 0 }, END
};

static const struct move *const moves[OM_EXPR_COUNT] = {
	anger, disgust, fear, happiness, sadness, surprise,
};

/* splitmix64: small, seedable, good enough for test data. */
struct rng {
	uint64_t s;
};

static double
uniform(struct rng *r)
{
	uint64_t z = (r->s += 0x9e3779b97f4a7c15ull);

	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
	z ^= z >> 31;
	return ((double)(z >> 11) + 0.5) / 9007199254740992.0; /* (0, 1) */
}

static double
gauss(struct rng *r)
{
	double u = uniform(r), v = uniform(r);

	return sqrt(-2 * log(u)) * cos(2 * M_PI * v);
}

void
demo_config_default(struct demo_config *cfg)
{
	*cfg = (struct demo_config){
		.subjects = 9,
		.trials = 3,
		.noise_mm = 0.3,
		.shape_mm = 2.0,
		.subject_sd = 0.01,
		.trial_sd = 0.004,
		.seed = 19960301,
	};
}

void
demo_truth_fini(struct demo_truth *truth)
{
	if (!truth)
		return;
	free(truth->subject_neutral);
	free(truth->subject_change);
	truth->subject_neutral = NULL;
	truth->subject_change = NULL;
}

static bool
is_reference(int id)
{
	return id >= OM_LM_N;	/* 55 .. 59 */
}

static int
frame_of(const double pts[OM_LANDMARK_COUNT][3], struct om_frame *frame)
{
	return om_frame_init(frame, pts[OM_LM_N], pts[OM_LM_M_R],
			     pts[OM_LM_M_L], pts[OM_LM_E_R], pts[OM_LM_E_L],
			     NULL);
}

/* The population's standard change of expression e: its displacement
 * table in the canonical face's frame. */
static void
standard_change(const struct om_frame *canon, int e,
		double d[OM_LANDMARK_COUNT][3])
{
	memset(d, 0, sizeof(double) * OM_LANDMARK_COUNT * 3);
	for (const struct move *mv = moves[e]; mv->r; mv++)
		for (int side = 0; side < 2; side++) {
			int pt = side ? mv->l : mv->r;
			double v[3], p[3];

			if (!pt)
				continue;
			v[0] = side ? mv->out : -mv->out;
			v[1] = mv->dy;
			v[2] = mv->dz;
			for (int j = 0; j < 3; j++)
				p[j] = canon->origin[j] + v[j];
			om_frame_encode(canon, p, d[pt - 1]);
		}
}

/* A uniformly random rotation (from a random unit quaternion). */
static void
random_rotation(struct rng *r, double m[3][3])
{
	double q[4], n = 0;

	for (int k = 0; k < 4; k++) {
		q[k] = gauss(r);
		n += q[k] * q[k];
	}
	n = sqrt(n);
	for (int k = 0; k < 4; k++)
		q[k] /= n;
	m[0][0] = 1 - 2 * (q[2] * q[2] + q[3] * q[3]);
	m[0][1] = 2 * (q[1] * q[2] - q[0] * q[3]);
	m[0][2] = 2 * (q[1] * q[3] + q[0] * q[2]);
	m[1][0] = 2 * (q[1] * q[2] + q[0] * q[3]);
	m[1][1] = 1 - 2 * (q[1] * q[1] + q[3] * q[3]);
	m[1][2] = 2 * (q[2] * q[3] - q[0] * q[1]);
	m[2][0] = 2 * (q[1] * q[3] - q[0] * q[2]);
	m[2][1] = 2 * (q[2] * q[3] + q[0] * q[1]);
	m[2][2] = 1 - 2 * (q[1] * q[1] + q[2] * q[2]);
}

/*
 * One measurement of the parameters `abc` on a subject with frame `frame`:
 * the points, then a random pose and scale, then noise.
 */
static void
measure(struct rng *r, const struct demo_config *cfg,
	const struct om_frame *frame, const double abc[OM_LANDMARK_COUNT][3],
	struct om_landmarks *lm)
{
	double rot[3][3], t[3], s = 0.5 + 1.5 * uniform(r);

	random_rotation(r, rot);
	for (int j = 0; j < 3; j++)
		t[j] = 1000 * (uniform(r) - 0.5);
	memset(lm, 0, sizeof(*lm));
	lm->kind = OM_LANDMARKS_3D;
	for (int i = 0; i < OM_LANDMARK_COUNT; i++) {
		double p[3];

		om_frame_decode(frame, abc[i], p);
		for (int j = 0; j < 3; j++)
			lm->p[i][j] = s * (rot[j][0] * p[0] + rot[j][1] * p[1] +
					   rot[j][2] * p[2]) + t[j] +
				      cfg->noise_mm * gauss(r);
		lm->present[i] = true;
	}
}

int
demo_generate(const struct demo_config *cfg, struct demo_truth *truth,
	      demo_emit_fn emit, void *user)
{
	struct rng rng = { cfg->seed };
	struct om_frame canon;
	double (*sn)[OM_LANDMARK_COUNT][3] = NULL;
	double (*sc)[OM_EXPR_COUNT][OM_LANDMARK_COUNT][3] = NULL;
	double std_change[OM_EXPR_COUNT][OM_LANDMARK_COUNT][3];
	struct om_landmarks lm;
	int ret = 0;

	if (cfg->subjects < 1 || cfg->subjects > 999 || cfg->trials < 1 ||
	    cfg->trials > 999 || !(cfg->noise_mm >= 0))
		return -EINVAL;
	sn = calloc((size_t)cfg->subjects, sizeof(*sn));
	sc = calloc((size_t)cfg->subjects, sizeof(*sc));
	if (!sn || !sc) {
		ret = -ENOMEM;
		goto out;
	}
	if (frame_of(face, &canon) < 0) {
		ret = -EDOM;	/* the table above is wrong */
		goto out;
	}
	for (int e = 0; e < OM_EXPR_COUNT; e++)
		standard_change(&canon, e, std_change[e]);

	for (int s = 0; s < cfg->subjects && !ret; s++) {
		double pts[OM_LANDMARK_COUNT][3], stretch[3];
		struct om_frame frame;
		char subject[16];

		snprintf(subject, sizeof(subject), "s%02d", s + 1);
		for (int j = 0; j < 3; j++)
			stretch[j] = 0.9 + 0.2 * uniform(&rng);
		for (int i = 0; i < OM_LANDMARK_COUNT; i++)
			for (int j = 0; j < 3; j++)
				pts[i][j] = face[i][j] * stretch[j] +
					    cfg->shape_mm * gauss(&rng);
		if (frame_of(pts, &frame) < 0) {
			ret = -EDOM;
			break;
		}
		for (int i = 0; i < OM_LANDMARK_COUNT; i++)
			om_frame_encode(&frame, pts[i], sn[s][i]);
		for (int e = 0; e < OM_EXPR_COUNT; e++) {
			double k = 0.7 + 0.6 * uniform(&rng);

			for (int i = 0; i < OM_LANDMARK_COUNT; i++)
				for (int j = 0; j < 3; j++)
					sc[s][e][i][j] = is_reference(i) ? 0 :
						k * std_change[e][i][j] +
						cfg->subject_sd * gauss(&rng);
		}
		for (int expr = -1; expr < OM_EXPR_COUNT && !ret; expr++)
			for (int t = 0; t < cfg->trials && !ret; t++) {
				double abc[OM_LANDMARK_COUNT][3];
				char trial[16];

				memcpy(abc, sn[s], sizeof(abc));
				for (int i = 0; expr >= 0 &&
				     i < OM_LANDMARK_COUNT; i++)
					for (int j = 0; j < 3; j++)
						abc[i][j] += is_reference(i) ?
							0 : sc[s][expr][i][j] +
							cfg->trial_sd *
							gauss(&rng);
				snprintf(trial, sizeof(trial), "%d", t + 1);
				measure(&rng, cfg, &frame, abc, &lm);
				ret = emit(user, subject, expr, trial, &lm);
			}
	}
	if (ret == 0 && truth) {
		for (int i = 0; i < OM_LANDMARK_COUNT; i++)
			om_frame_encode(&canon, face[i], truth->neutral[i]);
		memcpy(truth->change, std_change, sizeof(std_change));
		truth->subjects = cfg->subjects;
		truth->subject_neutral = sn;
		truth->subject_change = sc;
		sn = NULL;
		sc = NULL;
	}
out:
	free(sn);
	free(sc);
	return ret;
}

struct writer {
	const char *dir;
	const struct om_log *log;
	uint64_t seed;
};

static int
make_dir(const char *path, const struct om_log *log)
{
	int err;

	if (mkdir(path, 0777) == 0 || errno == EEXIST)
		return 0;
	err = errno;
	om_log_error(log, "%s: cannot create: %s", path, strerror(err));
	return -err;
}

static int
write_one(void *user, const char *subject, int expr, const char *trial,
	  const struct om_landmarks *lm)
{
	const struct writer *w = user;
	const char *ename = expr < 0 ? "neutral" : om_expr_name(expr);
	char path[4096], comment[256];
	int ret;

	snprintf(path, sizeof(path), "%s/%s", w->dir, subject);
	if ((ret = make_dir(path, w->log)) < 0)
		return ret;
	snprintf(path, sizeof(path), "%s/%s/%s", w->dir, subject, ename);
	if ((ret = make_dir(path, w->log)) < 0)
		return ret;
	snprintf(path, sizeof(path), "%s/%s/%s/%s.tsv", w->dir, subject, ename,
		 trial);
	snprintf(comment, sizeof(comment), "synthetic measurement (omote "
		 "demo dataset, seed %llu): subject %s, %s, trial %s\n"
		 "random head pose and scale; mm",
		 (unsigned long long)w->seed, subject, ename, trial);
	return om_landmarks_write_file(path, lm, comment, w->log);
}

int
demo_write_dataset(const char *dir, const struct demo_config *cfg,
		   const struct om_log *log)
{
	struct writer w = { dir, log, cfg->seed };
	int ret;

	if ((ret = make_dir(dir, log)) < 0)
		return ret;
	ret = demo_generate(cfg, NULL, write_one, &w);
	if (ret == -EINVAL || ret == -EDOM)
		om_log_error(log, "demo dataset: bad configuration");
	return ret;
}
