/*
 * omote analyze: thesis 4.1 from the command line. Reads DATASET/<subject>/
 * <expression>/<trial>.tsv (3-D landmark files of all 59 points, and any
 * extra standard points after them, any pose
 * and scale), writes the expression model every later step reads, and
 * optionally the thesis-style plots. --demo analyses a generated dataset.
 */
#include "config.h"

#include <dirent.h>
#include <errno.h>
#include <ftw.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "analyze_plots.h"
#include "cli.h"
#include "commands.h"
#include "core/analysis.h"
#include "core/landmarks.h"
#include "core/mem.h"
#include "core/model.h"
#include "demo_dataset.h"
#include "opts.h"

static void
usage(FILE *f)
{
	fprintf(f,
"usage: omote analyze DATASET -o MODEL.tsv [--plots DIR] [--skip-bad]\n"
"                     [--frame rigid|thesis] [--no-ear-scale]\n"
"       omote analyze --demo[=DIR] -o MODEL.tsv [--plots DIR] [--frame ...]\n"
"\n"
"Measures the six expressions (thesis 4.1): every landmark set is written\n"
"in a head frame as parameters (a, b, c); trials are averaged per\n"
"subject; the model holds the mean over subjects of the neutral parameters\n"
"and of each expression's change from neutral, with their spread.\n"
"\n"
"DATASET layout: DATASET/<subject>/<expression>/<trial>.tsv with\n"
"<expression> one of neutral anger disgust fear happiness sadness surprise;\n"
"each file a 3-D landmark file (index name x y z) of all 59 points (and\n"
"optionally extra standard points 60, 61, ...: then the model has them).\n"
"\n"
"  -o, --output FILE  the model (TSV: index name a b c anger_da ... and the\n"
"                     standard deviations across subjects)\n"
"  --plots DIR        also write SVG plots like the thesis's figures 14,\n"
"                     15 and 18-26 into DIR\n"
"  --frame rigid      (default) every trial registered onto the subject's\n"
"                     mean neutral by a robust rigid fit (Tukey-weighted,\n"
"                     so the points that move do not pull) and written in\n"
"                     that neutral's head frame: the reference points N, M,\n"
"                     E may move with the expression\n"
"  --frame thesis     every trial in its own head frame (thesis eq. 1-2)\n"
"  --no-ear-scale     with --frame rigid: do not scale each trial to its\n"
"                     mean neutral's ear-to-ear distance E_r E_l first\n"
"                     (the scaling is for data whose measuring scale\n"
"                     varies between trials; expressions move the ears\n"
"                     under 1 mm)\n"
"  --skip-bad         leave out bad files and incomplete subjects (with a\n"
"                     warning each) instead of failing\n"
"  --demo[=DIR]       generate a synthetic dataset with known answers (9\n"
"                     subjects x 7 expressions x 3 trials, random poses and\n"
"                     noise) and analyse it; kept in DIR if given\n"
"  -h, --help         this text\n");
}

/* One file to read. */
struct job {
	char *path;
	char *subject, *trial;
	int expr;		/* OM_ANALYSIS_NEUTRAL or OM_EXPR_* */
};

struct scan {
	struct job *jobs;
	int n;
	size_t cap;
	int bad;		/* problems found while listing */
};

static int
name_cmp(const void *a, const void *b)
{
	return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Sorted entry names of a directory, without dot files. -errno. */
static int
list_dir(const char *path, char ***names, int *count)
{
	DIR *d = opendir(path);
	struct dirent *de;
	char **v = NULL;
	size_t cap = 0;
	int n = 0;

	if (!d)
		return -errno;
	while ((de = readdir(d))) {
		if (de->d_name[0] == '.')
			continue;
		if (om_grow(&v, &cap, (size_t)n + 1, sizeof(*v), 32) < 0)
			goto nomem;
		if (!(v[n] = strdup(de->d_name)))
			goto nomem;
		n++;
	}
	closedir(d);
	if (n)
		qsort(v, (size_t)n, sizeof(*v), name_cmp);
	*names = v;
	*count = n;
	return 0;
nomem:
	closedir(d);
	while (n--)
		free(v[n]);
	free(v);
	return -ENOMEM;
}

static void
free_names(char **v, int n)
{
	for (int i = 0; i < n; i++)
		free(v[i]);
	free(v);
}

/* out = a/b; false (after a message) when it does not fit. */
static bool
join(char out[PATH_MAX], const char *a, const char *b)
{
	int n = snprintf(out, PATH_MAX, "%s/%s", a, b);

	if (n < 0 || n >= PATH_MAX) {
		cli_error("%s/%s: path too long", a, b);
		return false;
	}
	return true;
}

static bool
is_dir(const char *path)
{
	struct stat st;

	return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

/* parent/name into out when it is a directory ("WHAT directory"); else
 * false, counting a name too long as bad and saying that others are
 * ignored. */
static bool
subdir(struct scan *sc, char out[PATH_MAX], const char *parent,
       const char *name, const char *what)
{
	if (!join(out, parent, name)) {
		sc->bad++;
		return false;
	}
	if (!is_dir(out)) {
		om_log_warn(&cli_log, "%s: ignored (not %s directory)", out,
			    what);
		return false;
	}
	return true;
}

static int
add_job(struct scan *sc, const char *path, const char *subject,
	const char *file, int expr)
{
	struct job *j;

	if (om_grow(&sc->jobs, &sc->cap, (size_t)sc->n + 1, sizeof(*sc->jobs),
		    256) < 0)
		return -ENOMEM;
	j = &sc->jobs[sc->n];
	j->path = strdup(path);
	j->subject = strdup(subject);
	j->trial = strndup(file, strlen(file) - 4);	/* without .tsv */
	j->expr = expr;
	if (!j->path || !j->subject || !j->trial) {
		free(j->path);
		free(j->subject);
		free(j->trial);
		return -ENOMEM;
	}
	sc->n++;
	return 0;
}

static bool
ends_with_tsv(const char *name)
{
	size_t n = strlen(name);

	return n > 4 && !strcmp(name + n - 4, ".tsv");
}

/* The files of one expression directory. */
static int
scan_expression(struct scan *sc, const char *dir, const char *subject,
		int expr)
{
	char **files, path[PATH_MAX];
	int nf, ret;

	if ((ret = list_dir(dir, &files, &nf)) < 0) {
		cli_error("%s: %s", dir, strerror(-ret));
		sc->bad++;
		return ret == -ENOMEM ? ret : 0;
	}
	for (int f = 0; f < nf && ret == 0; f++) {
		if (!join(path, dir, files[f])) {
			sc->bad++;
			continue;
		}
		if (!ends_with_tsv(files[f]) || is_dir(path)) {
			om_log_warn(&cli_log, "%s: ignored (trials are "
				    "<trial>.tsv files)", path);
			continue;
		}
		ret = add_job(sc, path, subject, files[f], expr);
	}
	free_names(files, nf);
	return ret;
}

/* Lists every measurement file; reports what does not fit the layout. */
static int
scan_dataset(const char *root, struct scan *sc)
{
	char **subjects, **exprs, dir[PATH_MAX], edir[PATH_MAX];
	int ns, ne, ret;

	if ((ret = list_dir(root, &subjects, &ns)) < 0) {
		cli_error("%s: %s", root, strerror(-ret));
		return ret;
	}
	for (int s = 0; s < ns && ret == 0; s++) {
		if (!subdir(sc, dir, root, subjects[s], "a subject"))
			continue;
		if ((ret = list_dir(dir, &exprs, &ne)) < 0) {
			cli_error("%s: %s", dir, strerror(-ret));
			sc->bad++;
			ret = ret == -ENOMEM ? ret : 0;
			continue;
		}
		for (int e = 0; e < ne && ret == 0; e++) {
			int expr = strcmp(exprs[e], "neutral") ?
				   om_expr_find(exprs[e]) : OM_ANALYSIS_NEUTRAL;

			if (!subdir(sc, edir, dir, exprs[e], "an expression"))
				continue;
			if (expr == -ENOENT) {
				om_log_error(&cli_log, "%s: '%s' is not an "
					     "expression (expected neutral, "
					     "anger, disgust, fear, happiness, "
					     "sadness or surprise)", edir,
					     exprs[e]);
				sc->bad++;
				continue;
			}
			ret = scan_expression(sc, edir, subjects[s], expr);
		}
		free_names(exprs, ne);
	}
	free_names(subjects, ns);
	if (ret == 0 && sc->n == 0 && sc->bad == 0) {
		cli_error("%s: no measurements (expected DATASET/<subject>/"
			  "<expression>/<trial>.tsv)", root);
		ret = -ENOENT;
	}
	return ret;
}

static void
scan_fini(struct scan *sc)
{
	for (int i = 0; i < sc->n; i++) {
		free(sc->jobs[i].path);
		free(sc->jobs[i].subject);
		free(sc->jobs[i].trial);
	}
	free(sc->jobs);
}

/* Reads every file into the analysis; returns the number of bad ones. */
static int
read_all(const struct scan *sc, struct om_analysis *an, int *bad)
{
	bool tty = cli_stderr_is_tty();

	for (int i = 0; i < sc->n; i++) {
		const struct job *j = &sc->jobs[i];
		struct om_landmarks lm;
		int ret;

		/* ends in CR so that an error message about this file
		 * overwrites the progress line instead of trailing it */
		if (tty && (i % 16 == 0 || i + 1 == sc->n))
			fprintf(stderr, "\033[Komote analyze: reading %d/%d\r",
				i + 1, sc->n);
		ret = om_landmarks_read_file(j->path, OM_NEED_ALL, &lm,
					     &cli_log);
		if (ret == 0)
			ret = om_analysis_add(an, j->subject, j->expr, j->trial,
					      &lm, j->path, &cli_log);
		if (ret == -ENOMEM)
			return ret;
		if (ret < 0)
			(*bad)++;
	}
	if (tty)
		fputs("\033[K", stderr);
	return 0;
}

/* How the measurements are framed (--frame, --ear-scale). */
struct frame_opts {
	enum om_analysis_frame frame;
	bool ear_scale;
};

static char *
model_comment(const char *source, const struct om_analysis *an,
	      const struct scan *sc, int bad, const struct frame_opts *fo)
{
	int counts[OM_EXPR_COUNT + 1] = { 0 };
	int ns = om_analysis_subject_count(an);
	char *buf = NULL, date[32];
	size_t len = 0;
	time_t now = time(NULL);
	struct tm tm;
	FILE *f = open_memstream(&buf, &len);

	if (!f)
		return NULL;
	for (int s = 0; s < ns; s++)
		for (int e = -1; e < OM_EXPR_COUNT; e++)
			counts[e + 1] += om_analysis_trial_count(an, s, e);
	gmtime_r(&now, &tm);
	strftime(date, sizeof(date), "%Y-%m-%dT%H:%M:%SZ", &tm);
	fprintf(f, "omote expression model (thesis 4.1): standard neutral "
		"parameters (a, b, c) and the standard change of six "
		"expressions\nsource: %s\nsubjects: %d (", source, ns);
	for (int s = 0; s < ns; s++)
		fprintf(f, "%s%s", s ? " " : "", om_analysis_subject_name(an, s));
	fprintf(f, ")\ntrials: %d measurements: neutral %d",
		om_analysis_measurement_count(an), counts[0]);
	for (int e = 0; e < OM_EXPR_COUNT; e++)
		fprintf(f, ", %s %d", om_expr_name(e), counts[e + 1]);
	fprintf(f, "\nframe: %s%s", om_analysis_frame_name(fo->frame),
		fo->frame == OM_ANALYSIS_FRAME_RIGID ?
		(fo->ear_scale ? " (each trial registered onto its subject's "
		 "mean neutral, scaled to its ear distance)" :
		 " (each trial registered onto its subject's mean neutral)") :
		" (each trial in its own head frame)");
	fprintf(f, "\nskipped: %d of %d files\ndate: %s\nwritten by: omote %s "
		"analyze\nsd_* columns: standard deviation across subjects",
		bad, sc->n, date, OMOTE_VERSION);
	if (fclose(f) != 0) {
		free(buf);
		return NULL;
	}
	return buf;
}

static int
analyze(const char *dataset, const char *source, const char *output,
	const char *plots, bool skip_bad, const struct frame_opts *fo)
{
	struct scan sc = { 0 };
	struct om_analysis *an = NULL;
	struct om_model *model = calloc(1, sizeof(*model));
	char *comment = NULL;
	int bad = 0, ret, status = 1;

	if (!model || om_analysis_create(&an) < 0) {
		cli_error("out of memory");
		goto out;
	}
	om_analysis_set_frame(an, fo->frame, fo->ear_scale);
	ret = scan_dataset(dataset, &sc);
	if (ret == 0)
		ret = read_all(&sc, an, &bad);
	if (ret < 0)
		goto out;
	bad += sc.bad;
	if (bad && !skip_bad) {
		cli_error("%d bad file%s or director%s (reported above); fix "
			  "them or pass --skip-bad to leave them out", bad,
			  bad == 1 ? "" : "s", bad == 1 ? "y" : "ies");
		goto out;
	}
	if (bad)
		om_log_warn(&cli_log, "left out %d bad file%s or "
			    "director%s", bad, bad == 1 ? "" : "s",
			    bad == 1 ? "y" : "ies");
	if (om_analysis_compute(an, skip_bad, model, &cli_log) < 0)
		goto out;
	comment = model_comment(source, an, &sc, bad, fo);
	if (!comment || om_model_write_file(output, model, comment,
					    &cli_log) < 0)
		goto out;
	printf("wrote %s: %d points, %d subjects, %d measurements\n", output,
	       om_model_points(model), om_analysis_subject_count(an),
	       om_analysis_measurement_count(an));
	if (plots) {
		ret = analyze_write_plots(plots, an, model);
		if (ret < 0)
			goto out;
		printf("wrote %d SVG plots in %s\n", ret, plots);
	}
	status = 0;
out:
	free(comment);
	scan_fini(&sc);
	om_analysis_destroy(an);
	free(model);
	return status;
}

static int
remove_entry(const char *path, const struct stat *st, int flag,
	     struct FTW *ftw)
{
	return remove(path);
}

/* --demo: generate into dir (a temporary one, removed, if NULL). */
static int
demo(const char *keep_dir, const char *output, const char *plots,
     const struct frame_opts *fo)
{
	char tmp[] = "/tmp/omote-demo-XXXXXX", source[PATH_MAX + 64];
	const char *dir = keep_dir;
	struct demo_config cfg;
	int status;

	if (!dir) {
		if (!mkdtemp(tmp)) {
			cli_error("cannot make a temporary directory: %s",
				  strerror(errno));
			return 1;
		}
		dir = tmp;
	}
	demo_config_default(&cfg);
	if (demo_write_dataset(dir, &cfg, &cli_log) < 0) {
		status = 1;
		goto out;
	}
	snprintf(source, sizeof(source), "synthetic demo dataset (seed %llu; "
		 "%d subjects x 7 expressions x %d trials)%s%s",
		 (unsigned long long)cfg.seed, cfg.subjects, cfg.trials,
		 keep_dir ? " in " : "", keep_dir ? keep_dir : "");
	status = analyze(dir, source, output, plots, false, fo);
	if (keep_dir && status == 0)
		printf("demo dataset kept in %s\n", keep_dir);
out:
	if (!keep_dir)
		nftw(tmp, remove_entry, 16, FTW_DEPTH | FTW_PHYS);
	return status;
}

static int
analysis_frame(const char *value, void *frame)
{
	return om_analysis_frame_parse(value, frame);
}

int
cmd_analyze(int argc, char **argv)
{
	const char *output = NULL, *plots = NULL, *demo_dir = NULL;
	bool skip_bad = false, is_demo = false;
	struct frame_opts fo = { OM_ANALYSIS_FRAME_RIGID, true };
	char source[PATH_MAX];
	int status;
	const struct opt opts[] = {
		OPT_OUTPUT(&output),
		OPT_STR("plots", &plots),
		OPT_YES("skip-bad", &skip_bad),
		{ .name = "demo", .kind = OPT_MAYBE, .dest = &demo_dir,
		  .seen = &is_demo },
		OPT_FN("frame", analysis_frame, &fo.frame,
		       "is not rigid or thesis"),
		OPT_NO("no-ear-scale", &fo.ear_scale),
	};

	if (OPTS_PARSE(argc, argv, opts, usage, &status))
		return status;
	if (!output || (is_demo ? optind != argc : optind != argc - 1)) {
		cli_error(!output ? "-o MODEL.tsv is required" :
			  is_demo ? "--demo takes no DATASET" :
			  "expected one DATASET directory");
		usage(stderr);
		return 2;
	}
	if (fo.frame != OM_ANALYSIS_FRAME_RIGID)
		fo.ear_scale = false;
	if (is_demo)
		return demo(demo_dir, output, plots, &fo);
	if (!realpath(argv[optind], source))
		snprintf(source, sizeof(source), "%s", argv[optind]);
	return analyze(argv[optind], source, output, plots, skip_bad, &fo);
}
