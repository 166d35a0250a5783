/*
 * core/model.c: exact round trips with and without the sd block, the
 * column layout other steps depend on, and each refusal with its message.
 */
#include "config.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/model.h"
#include "test.h"
#include "log_capture.h"

/* A model of n points (0: the thesis's 59, points left 0). */
static struct om_model *
make_model_n(bool sd, int n)
{
	struct om_model *m = calloc(1, sizeof(*m));

	m->has_sd = sd;
	m->points = n;
	for (int i = 0; i < om_model_points(m); i++)
		for (int j = 0; j < 3; j++) {
			m->neutral[i][j] = 0.1 * (i + 1) / (j + 3);
			m->sd_neutral[i][j] = sd ? 0.01 / (i + j + 1) : 0;
			for (int e = 0; e < OM_EXPR_COUNT; e++) {
				m->change[e][i][j] = (e - 2.5) * 1e-3 * i / 7.0;
				m->sd_change[e][i][j] =
					sd ? 1e-4 * (e + 1) * (j + 1) : 0;
			}
		}
	return m;
}

static struct om_model *
make_model(bool sd)
{
	return make_model_n(sd, 0);
}

static void
round_trip(bool sd)
{
	struct om_model *m = make_model(sd), *back = calloc(1, sizeof(*back));
	char *text = NULL;
	size_t len = 0;

	CHECK_INT_EQ(om_model_format(m, "source: test\nsubjects: 0", &text,
				     &len), 0);
	CHECK_INT_EQ(om_model_parse(text, len, "m.tsv", back, NULL), 0);
	CHECK(back->has_sd == sd);
	CHECK(memcmp(m->neutral, back->neutral, sizeof(m->neutral)) == 0);
	CHECK(memcmp(m->change, back->change, sizeof(m->change)) == 0);
	CHECK(memcmp(m->sd_neutral, back->sd_neutral,
		     sizeof(m->sd_neutral)) == 0);
	CHECK(memcmp(m->sd_change, back->sd_change,
		     sizeof(m->sd_change)) == 0);
	free(text);
	free(m);
	free(back);
}

static void
round_trip_without_sd(void)
{
	round_trip(false);
}

static void
round_trip_with_sd(void)
{
	round_trip(true);
}

static void
columns_are_in_the_documented_order(void)
{
	struct om_model *m = make_model(true);
	char *text = NULL;
	size_t len = 0;
	const char *hdr =
		"# one\n# two\n"
		"index\tname\ta\tb\tc\tanger_da\tanger_db\tanger_dc\t"
		"disgust_da\tdisgust_db\tdisgust_dc\tfear_da\tfear_db\t"
		"fear_dc\thappiness_da\thappiness_db\thappiness_dc\t"
		"sadness_da\tsadness_db\tsadness_dc\tsurprise_da\t"
		"surprise_db\tsurprise_dc\tsd_a\tsd_b\tsd_c\tanger_sd_da\t";

	CHECK_INT_EQ(om_model_format(m, "one\ntwo", &text, &len), 0);
	CHECK(text && !strncmp(text, hdr, strlen(hdr)));
	CHECK_STR_CONTAINS(text, "surprise_sd_dc\n1\tbrow_inner_r\t");
	CHECK_STR_CONTAINS(text, "\n59\tE_l\t");
	free(text);
	free(m);
}

static void
file_round_trip_and_extra_columns(void)
{
	char dir[] = "/tmp/omote-test-model-XXXXXX", path[80];
	struct om_model *m = make_model(false), *back = calloc(1, sizeof(*back));
	char *text = NULL, *mod;
	size_t len = 0;
	FILE *f;

	CHECK(mkdtemp(dir) != NULL);
	snprintf(path, sizeof(path), "%s/model.tsv", dir);
	CHECK_INT_EQ(om_model_write_file(path, m, NULL, NULL), 0);
	CHECK_INT_EQ(om_model_read_file(path, back, NULL), 0);
	CHECK(memcmp(m->change, back->change, sizeof(m->change)) == 0);

	/* a tool's own trailing column is ignored */
	CHECK_INT_EQ(om_model_format(m, NULL, &text, &len), 0);
	mod = malloc(len * 2);
	{
		char *o = mod;

		for (const char *p = text; *p; p++) {
			if (*p == '\n')
				o += sprintf(o, "\textra");
			*o++ = *p;
		}
		*o = '\0';
	}
	f = fopen(path, "w");
	fputs(mod, f);
	fclose(f);
	memset(back, 0, sizeof(*back));
	CHECK_INT_EQ(om_model_read_file(path, back, NULL), 0);
	CHECK(!back->has_sd);
	CHECK(memcmp(m->neutral, back->neutral, sizeof(m->neutral)) == 0);
	unlink(path);
	rmdir(dir);
	free(mod);
	free(text);
	free(m);
	free(back);
}

/* Applies `edit` to a formatted model (one substring replaced) and expects
 * -EINVAL with `msg`. */
static void
refused_edit(bool sd, const char *from, const char *to, const char *msg)
{
	LOG_CAPTURE(log);
	struct om_model *m = make_model(sd), *back = calloc(1, sizeof(*back));
	char *text = NULL, *edited, *at;
	size_t len = 0;

	CHECK_INT_EQ(om_model_format(m, "c", &text, &len), 0);
	edited = malloc(len + strlen(to) + 1);
	at = strstr(text, from);
	CHECK(at != NULL);
	if (!at)
		goto out;
	memcpy(edited, text, (size_t)(at - text));
	strcpy(edited + (at - text), to);
	strcat(edited, at + strlen(from));
	memset(back, 0x33, sizeof(*back));
	CHECK_INT_EQ(om_model_parse(edited, strlen(edited), "m.tsv", back,
				    &log), -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, msg);
	CHECK(((unsigned char *)back)[0] == 0x33);
out:
	free(edited);
	free(text);
	free(m);
	free(back);
}

static void
bad_models_are_refused(void)
{
	refused_edit(false, "anger_db", "anger_dy",
		     "m.tsv:2: header: column 7: 'anger_dy', expected "
		     "'anger_db'");
	refused_edit(false, "\tsurprise_dc\n", "\n",
		     "m.tsv:2: header: column 23: missing, expected "
		     "'surprise_dc'");
	refused_edit(true, "sd_b", "sd_x",
		     "header: column 25: 'sd_x', expected 'sd_b'");
	refused_edit(false, "\n3\tbrow_outer_r\t", "\n4\tbrow_outer_r\t",
		     "m.tsv:5: index: 4, expected 3 (rows are in index order");
	refused_edit(false, "\n3\tbrow_outer_r\t", "\n3\tbrow_outer\t",
		     "m.tsv:5: name: 'brow_outer' is not point 3's name "
		     "'brow_outer_r'");
	refused_edit(false, "\n20\tnose_tip\t", "\n20\tnose_tip\tx\t",
		     "m.tsv:22: a: 'x' is not a number");
	refused_edit(false, "\n20\tnose_tip\t", "\n20\tnose_tip\tinf\t",
		     "m.tsv:22: a: 'inf' is not finite");
	/* issue 23, finding 9: no head changes by 1e30 of its size */
	refused_edit(false, "\n20\tnose_tip\t",
		     "\n20\tnose_tip\t0.1\t0.1\t0.1\t1e30\t",
		     "m.tsv:22: anger_da: 1e+30 is outside -2 .. 2 "
		     "(head-frame units");
	refused_edit(false, "\n20\tnose_tip\t", "\n20\tnose_tip\t-50\t",
		     "m.tsv:22: a: -50 is outside -10 .. 10");
}

static void
missing_and_extra_rows_are_refused(void)
{
	refused_edit(false, "\n59\tE_l\t", "\n#59\tE_l\t",
		     "m.tsv:61: rows: 58 of 59 points; point 59 (E_l) and "
		     "later are missing");
}

static void
row_after_the_last_is_refused(void)
{
	LOG_CAPTURE(log);
	struct om_model *m = make_model(false), *back = calloc(1, sizeof(*back));
	char *text = NULL, *more;
	size_t len = 0;

	CHECK_INT_EQ(om_model_format(m, "c", &text, &len), 0);
	more = malloc(len + 32);
	snprintf(more, len + 32, "%s1\tbrow_inner_r\n", text);
	CHECK_INT_EQ(om_model_parse(more, strlen(more), "m.tsv", back, &log),
		     -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last,
			   "m.tsv:62: index: 1, expected 60 (rows are in index "
			   "order");
	free(more);
	free(text);
	free(m);
	free(back);
}

/* Denser models: the 59 rows, then extra points' rows; beyond the last
 * there can be, refused. */
static void
extra_points_round_trip(void)
{
	LOG_CAPTURE(log);
	static const int counts[] = { 60, 100, OM_POINT_MAX };

	for (size_t k = 0; k < sizeof(counts) / sizeof(counts[0]); k++) {
		struct om_model *m = make_model_n(true, counts[k]);
		struct om_model *back = calloc(1, sizeof(*back));
		char *text = NULL, *more;
		size_t len = 0;

		CHECK_INT_EQ(om_model_format(m, NULL, &text, &len), 0);
		CHECK_INT_EQ(om_model_parse(text, len, "m.tsv", back, &log), 0);
		CHECK_INT_EQ(back->points, counts[k]);
		CHECK(memcmp(m->change, back->change, sizeof(m->change)) == 0);
		CHECK(memcmp(m->sd_change, back->sd_change,
			     sizeof(m->sd_change)) == 0);
		CHECK(strstr(text, "\n60\tchin_1_r\t") != NULL);
		if (counts[k] == OM_POINT_MAX) {
			more = malloc(len + 32);
			snprintf(more, len + 32, "%s161\tx\n", text);
			CHECK_INT_EQ(om_model_parse(more, strlen(more), "m.tsv",
						    back, &log), -EINVAL);
			CHECK_STR_CONTAINS(log_cap.last, "a row after point "
					   "160, the last there can be");
			free(more);
		}
		free(text);
		free(m);
		free(back);
	}
}

static void
negative_sd_is_refused(void)
{
	LOG_CAPTURE(log);
	struct om_model *m = make_model(true), *back = calloc(1, sizeof(*back));
	char *text = NULL;
	size_t len = 0;

	m->sd_change[OM_EXPR_FEAR][4][1] = -0.5;
	CHECK_INT_EQ(om_model_format(m, NULL, &text, &len), 0);
	CHECK_INT_EQ(om_model_parse(text, len, "neg", back, &log), -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "neg:6: fear_sd_db: -0.5: a standard "
			   "deviation cannot be negative");
	free(text);
	free(m);
	free(back);
}

static void
empty_and_missing_file(void)
{
	LOG_CAPTURE(log);
	struct om_model *back = calloc(1, sizeof(*back));

	CHECK_INT_EQ(om_model_parse("# only\n", 7, "e", back, &log), -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "e:1: header: missing");
	CHECK_INT_EQ(om_model_read_file("/nonexistent/m.tsv", back, &log),
		     -ENOENT);
	CHECK_STR_CONTAINS(log_cap.last, "/nonexistent/m.tsv");
	free(back);
}

int
main(void)
{
	RUN(round_trip_without_sd);
	RUN(round_trip_with_sd);
	RUN(columns_are_in_the_documented_order);
	RUN(file_round_trip_and_extra_columns);
	RUN(bad_models_are_refused);
	RUN(missing_and_extra_rows_are_refused);
	RUN(row_after_the_last_is_refused);
	RUN(extra_points_round_trip);
	RUN(negative_sd_is_refused);
	RUN(empty_and_missing_file);
	return test_done();
}
