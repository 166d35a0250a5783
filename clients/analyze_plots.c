/*
 * The plots of `omote analyze --plots` (analyze_plots.h): per point, the
 * head-frame parameters a, b, c in three stacked panels, as the thesis
 * draws them: neutral per subject (fig. 15) and per trial (fig. 14), each
 * expression's change per subject with the mean (figs 18-23), and the
 * standard change of expression pairs with their spread (figs 24-26).
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "analyze_plots.h"
#include "cli.h"
#include "core/mem.h"
#include "plot_svg.h"

/* the thesis's points are plotted, not a denser model's extra points */
#define NP OM_LANDMARK_COUNT
#define XLABEL "feature point (spec/landmarks.tsv: 1-9 brows, forehead; " \
	       "10-17 eyes; 18-28 nose, cheeks; 29-54 jaw, mouth; " \
	       "55-59 reference)"

/* Series values: y[s][j][k] = parameter j of point k for series s. */
struct lines {
	int n;
	double (*y)[3][NP];
	double (*band)[3][NP];	/* NULL or like y */
	char (*label)[96];
	bool *emphasis;
	const char **color;
};

static int
lines_init(struct lines *l, int n, bool bands)
{
	memset(l, 0, sizeof(*l));
	l->n = n;
	l->y = calloc((size_t)n, sizeof(*l->y));
	l->band = bands ? calloc((size_t)n, sizeof(*l->band)) : NULL;
	l->label = calloc((size_t)n, sizeof(*l->label));
	l->emphasis = calloc((size_t)n, sizeof(*l->emphasis));
	l->color = calloc((size_t)n, sizeof(*l->color));
	if (!l->y || (bands && !l->band) || !l->label || !l->emphasis ||
	    !l->color)
		return -ENOMEM;
	return 0;
}

static void
lines_fini(struct lines *l)
{
	OM_FREE_ALL(l->y, l->band, l->label, l->emphasis, l->color);
}

/* Series s from a 59 x 3 array. */
static void
lines_set(struct lines *l, int s, const double v[NP][3],
	  const double band[NP][3])
{
	for (int j = 0; j < 3; j++)
		for (int k = 0; k < NP; k++) {
			l->y[s][j][k] = v[k][j];
			if (band && l->band)
				l->band[s][j][k] = band[k][j];
		}
}

static int
write_lines(const char *path, const char *title, const char *yword,
	    const struct lines *l)
{
	static const char *const pname[3] = { "a", "b", "c" };
	struct plot_series *ser = calloc((size_t)(3 * l->n), sizeof(*ser));
	struct plot_panel panels[3];
	char titles[3][64], ylabels[3][64];
	int ret;

	if (!ser)
		return -ENOMEM;
	for (int j = 0; j < 3; j++) {
		snprintf(titles[j], sizeof(titles[j]), "parameter %s",
			 pname[j]);
		snprintf(ylabels[j], sizeof(ylabels[j]), "%s%s", yword,
			 pname[j]);
		for (int s = 0; s < l->n; s++)
			ser[j * l->n + s] = (struct plot_series){
				.label = l->label[s],
				.y = l->y[s][j],
				.band = l->band ? l->band[s][j] : NULL,
				.emphasis = l->emphasis[s],
				.color = l->color[s],
			};
		panels[j] = (struct plot_panel){ titles[j], ylabels[j],
						 ser + j * l->n, l->n };
	}
	ret = plot_svg_write(path, title, XLABEL, NP, panels, 3);
	if (ret < 0)
		cli_error("%s: cannot write: %s", path, strerror(-ret));
	free(ser);
	return ret;
}

static const char *
expr_label(int expr)
{
	return expr < 0 ? "neutral" : om_expr_name(expr);
}

/* Fig. 15 (neutral) or figs 18-23 (an expression): one line per subject's
 * trial mean, plus the mean over subjects. */
static int
per_subject(const char *dir, const struct om_analysis *an,
	    const struct om_model *model, int expr)
{
	int ns = om_analysis_subject_count(an), n = 0, ret;
	double v[OM_POINT_MAX][3];
	struct lines l;
	char path[4096], title[160];

	ret = lines_init(&l, ns + 1, false);
	for (int s = 0; ret == 0 && s < ns; s++) {
		ret = expr < 0 ? om_analysis_subject_mean(an, s, expr, v) :
				 om_analysis_subject_change(an, s, expr, v);
		if (ret == -ENOENT) {	/* left out: --skip-bad */
			ret = 0;
			continue;
		}
		lines_set(&l, n, v, NULL);
		snprintf(l.label[n], sizeof(l.label[n]), "%s",
			 om_analysis_subject_name(an, s));
		n++;
	}
	if (ret < 0)
		goto out;
	lines_set(&l, n, expr < 0 ? model->neutral : model->change[expr],
		  NULL);
	snprintf(l.label[n], sizeof(l.label[n]), "mean of %d", n);
	l.emphasis[n] = true;
	l.color[n] = "#000000";
	l.n = n + 1;
	if (expr < 0) {
		snprintf(path, sizeof(path), "%s/neutral_subjects.svg", dir);
		snprintf(title, sizeof(title), "Neutral parameters per subject "
			 "(mean of its trials), cf. thesis fig. 15");
	} else {
		snprintf(path, sizeof(path), "%s/change_%s.svg", dir,
			 om_expr_name(expr));
		snprintf(title, sizeof(title), "\"%s\": change from neutral per "
			 "subject (mean of its trials), cf. thesis figs 18-23",
			 om_expr_name(expr));
	}
	ret = write_lines(path, title, expr < 0 ? "value of " : "change in ",
			  &l);
out:
	lines_fini(&l);
	return ret;
}

/* Fig. 14: one subject's neutral trials. */
static int
per_trial(const char *dir, const struct om_analysis *an, int s)
{
	int nt = om_analysis_trial_count(an, s, OM_ANALYSIS_NEUTRAL), ret;
	const char *subject = om_analysis_subject_name(an, s);
	double v[OM_POINT_MAX][3];
	struct lines l;
	char path[4096], title[160];

	if (nt == 0)
		return 0;
	ret = lines_init(&l, nt, false);
	for (int t = 0; ret == 0 && t < nt; t++) {
		const char *name;

		ret = om_analysis_trial(an, s, OM_ANALYSIS_NEUTRAL, t, &name,
					v);
		lines_set(&l, t, v, NULL);
		snprintf(l.label[t], sizeof(l.label[t]), "trial %s", name);
	}
	if (ret == 0) {
		snprintf(path, sizeof(path), "%s/neutral_trials_%s.svg", dir,
			 subject);
		snprintf(title, sizeof(title), "Neutral parameters of subject "
			 "%s, each trial, cf. thesis fig. 14", subject);
		ret = write_lines(path, title, "value of ", &l);
	}
	lines_fini(&l);
	return ret;
}

/* Figs 24-26: the standard change of two expressions, +- sd across
 * subjects. */
static int
pair(const char *dir, const struct om_model *model, int e1, int e2, int fig)
{
	static const char *const colors[2] = { "#d62728", "#1f77b4" };
	const int e[2] = { e1, e2 };
	struct lines l;
	char path[4096], title[160];
	int ret;

	ret = lines_init(&l, 2, true);
	for (int i = 0; ret == 0 && i < 2; i++) {
		lines_set(&l, i, model->change[e[i]],
			  model->sd_change[e[i]]);
		snprintf(l.label[i], sizeof(l.label[i]), "%s (± sd across subjects)",
			 expr_label(e[i]));
		l.emphasis[i] = true;
		l.color[i] = colors[i];
	}
	if (ret == 0) {
		snprintf(path, sizeof(path), "%s/mean_%s_%s.svg", dir,
			 om_expr_name(e1), om_expr_name(e2));
		snprintf(title, sizeof(title), "Standard change, \"%s\" and "
			 "\"%s\" (mean over subjects), cf. thesis fig. %d",
			 om_expr_name(e1), om_expr_name(e2), fig);
		ret = write_lines(path, title, "change in ", &l);
	}
	lines_fini(&l);
	return ret;
}

int
analyze_write_plots(const char *dir, const struct om_analysis *an,
		    const struct om_model *model)
{
	int files = 0, ret;

	if (mkdir(dir, 0777) < 0 && errno != EEXIST) {
		ret = -errno;
		cli_error("%s: cannot create: %s", dir, strerror(errno));
		return ret;
	}
	for (int expr = -1; expr < OM_EXPR_COUNT; expr++) {
		if ((ret = per_subject(dir, an, model, expr)) < 0)
			return ret;
		files++;
	}
	for (int s = 0; s < om_analysis_subject_count(an); s++) {
		if ((ret = per_trial(dir, an, s)) < 0)
			return ret;
		files += om_analysis_trial_count(an, s, OM_ANALYSIS_NEUTRAL) > 0;
	}
	if ((ret = pair(dir, model, OM_EXPR_ANGER, OM_EXPR_DISGUST, 24)) < 0 ||
	    (ret = pair(dir, model, OM_EXPR_FEAR, OM_EXPR_SURPRISE, 25)) < 0 ||
	    (ret = pair(dir, model, OM_EXPR_HAPPINESS, OM_EXPR_SADNESS,
			26)) < 0)
		return ret;
	return files + 3;
}
