/*
 * core/landmarks.c and the built-in layout: exact format/parse round trips
 * of both kinds, the layout against spec/landmarks.tsv, and every refusal
 * with its "source:line: field: what" message.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/landmarks.h"
#include "test.h"
#include "log_capture.h"

static struct om_landmarks
all_points(enum om_landmarks_kind kind)
{
	struct om_landmarks lm = { .kind = kind };

	for (int i = 0; i < OM_LANDMARK_COUNT; i++) {
		lm.present[i] = true;
		/* not short in binary; ..._l (after ..._r) at larger x */
		lm.p[i][0] = 0.1 * i + 0.2;
		lm.p[i][1] = (kind == OM_LANDMARKS_3D ? -1.0 : 1.0) / (i + 3);
		lm.p[i][2] = kind == OM_LANDMARKS_3D ? 1e-300 * i + 1e2 : 0;
	}
	return lm;
}

static void
round_trip_3d_is_exact(void)
{
	struct om_landmarks lm = all_points(OM_LANDMARKS_3D), back;
	char *text = NULL;
	size_t len = 0;

	lm.p[8][0] = -0.0;	/* glabella: no partner on the other side */
	CHECK_INT_EQ(om_landmarks_format(&lm, "made by a test\nsecond line",
					 &text, &len), 0);
	CHECK(text && strlen(text) == len);
	CHECK(text && !strncmp(text, "# made by a test\n# second line\n"
			       "index\tname\tx\ty\tz\n1\tbrow_inner_r\t", 48));
	CHECK_INT_EQ(om_landmarks_parse(text, len, "rt", OM_NEED_ALL, &back,
					NULL), 0);
	CHECK_INT_EQ(back.kind, OM_LANDMARKS_3D);
	CHECK(memcmp(lm.p, back.p, sizeof(lm.p)) == 0);
	CHECK(memcmp(lm.present, back.present, sizeof(lm.present)) == 0);
	free(text);
}

static void
round_trip_image_subset(void)
{
	struct om_landmarks lm = all_points(OM_LANDMARKS_IMAGE), back;
	char *text = NULL;
	size_t len = 0;

	for (int i = 0; i < OM_LANDMARK_COUNT; i++)
		lm.present[i] = om_landmark_is_enrolled(i);
	CHECK_INT_EQ(om_landmarks_format(&lm, NULL, &text, &len), 0);
	CHECK(text && !strncmp(text, "index\tname\tcol\trow\n43\t", 22));
	CHECK_INT_EQ(om_landmarks_parse(text, len, "img", OM_NEED_ENROLLED,
					&back, NULL), 0);
	CHECK_INT_EQ(back.kind, OM_LANDMARKS_IMAGE);
	for (int i = 0; i < OM_LANDMARK_COUNT; i++) {
		CHECK(back.present[i] == lm.present[i]);
		if (lm.present[i])
			CHECK(back.p[i][0] == lm.p[i][0] &&
			      back.p[i][1] == lm.p[i][1] && back.p[i][2] == 0);
	}
	free(text);
}

static void
file_round_trip(void)
{
	char dir[] = "/tmp/omote-test-lm-XXXXXX", path[64];
	struct om_landmarks lm = all_points(OM_LANDMARKS_3D), back;
	LOG_CAPTURE(log);

	CHECK(mkdtemp(dir) != NULL);
	snprintf(path, sizeof(path), "%s/lm.tsv", dir);
	CHECK_INT_EQ(om_landmarks_write_file(path, &lm, "c", NULL), 0);
	CHECK_INT_EQ(om_landmarks_read_file(path, OM_NEED_ALL, &back, NULL),
		     0);
	CHECK(memcmp(lm.p, back.p, sizeof(lm.p)) == 0);
	unlink(path);
	CHECK_INT_EQ(om_landmarks_read_file(path, OM_NEED_ALL, &back, &log),
		     -ENOENT);
	CHECK_STR_CONTAINS(log_cap.last, "lm.tsv");
	rmdir(dir);
}

/* Rows of a spec file (index name group enroll ...) that om_landmark_info
 * does not hold as they are; *rows gets how many there were. */
static int
spec_mismatches(const char *file, int *rows)
{
	char path[512], line[512];
	FILE *f;
	int bad = 0;

	*rows = 0;
	snprintf(path, sizeof(path), "%s/spec/%s", OMOTE_SRC_DATADIR, file);
	f = fopen(path, "r");
	if (!f)
		return -1;
	while (fgets(line, sizeof(line), f)) {
		const struct om_landmark_info *info;
		int index;
		char name[64], group[64], enroll[64];

		if (line[0] == '#' || !strncmp(line, "index", 5))
			continue;
		if (sscanf(line, "%d\t%63s\t%63s\t%63s", &index, name, group,
			   enroll) != 4) {
			bad++;
			continue;
		}
		(*rows)++;
		info = om_landmark_info(index - 1);
		if (!info || strcmp(info->name, name) ||
		    strcmp(info->group, group) || info->index != index ||
		    om_landmark_find(name) != index - 1 ||
		    (info->enroll == OM_ENROLL_YES) != !strcmp(enroll, "yes"))
			bad++;
	}
	fclose(f);
	return bad;
}

/* The built-in table is the spec files, row for row. */
static void
layout_matches_spec(void)
{
	int rows;

	/* the thesis's 59, then the extra standard points */
	CHECK_INT_EQ(spec_mismatches("landmarks.tsv", &rows), 0);
	CHECK_INT_EQ(rows, OM_LANDMARK_COUNT);
	CHECK_INT_EQ(spec_mismatches("extra-points.tsv", &rows), 0);
	CHECK_INT_EQ(rows, OM_POINT_MAX - OM_LANDMARK_COUNT);
	for (int i = OM_LANDMARK_COUNT; i < OM_POINT_MAX; i++)
		CHECK(!om_landmark_is_enrolled(i));
	CHECK(om_landmark_info(-1) == NULL &&
	      om_landmark_info(OM_POINT_MAX) == NULL);
	CHECK_INT_EQ(om_landmark_find("nope"), -ENOENT);
}

static void
comments_crlf_and_extra_columns_are_accepted(void)
{
	const char text[] = "# a comment\r\n\r\nindex\tname\tx\ty\tz\tnote\r\n"
			    "# another\n55\tN\t1\t2\t3\tsubnasale\r\n"
			    "56\tM_r\t4\t5\t6";
	struct om_landmarks lm;

	CHECK_INT_EQ(om_landmarks_parse(text, sizeof(text) - 1, "t",
					OM_NEED_NONE, &lm, NULL), 0);
	CHECK(lm.present[OM_LM_N] && lm.present[OM_LM_M_R]);
	CHECK(lm.p[OM_LM_M_R][2] == 6 && lm.p[OM_LM_N][0] == 1);
	CHECK(!lm.present[0]);
}

/* Parses `text` and expects -EINVAL with `msg` in the message, and the
 * output untouched. */
static void
refused(const char *text, enum om_landmarks_need need, const char *msg)
{
	LOG_CAPTURE(log);
	struct om_landmarks lm, orig;

	memset(&lm, 0x5a, sizeof(lm));
	orig = lm;
	CHECK_INT_EQ(om_landmarks_parse(text, strlen(text), "f.tsv", need,
					&lm, &log), -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, msg);
	CHECK(memcmp(&lm, &orig, sizeof(lm)) == 0);
}

#define H3 "index\tname\tx\ty\tz\n"

static void
bad_files_are_refused(void)
{
	refused("", OM_NEED_NONE, "f.tsv:1: header: missing");
	refused("# only comments\n", OM_NEED_NONE, "header: missing");
	refused("index\tname\tu\tv\n", OM_NEED_NONE,
		"f.tsv:1: header: 'index\tname...' is neither");
	refused(H3 "20\tnose_tipp\t1\t2\t3\n", OM_NEED_NONE,
		"f.tsv:2: name: unknown point 'nose_tipp'");
	refused(H3 "21\tnose_tip\t1\t2\t3\n", OM_NEED_NONE,
		"f.tsv:2: index: 21 does not match name 'nose_tip' (point 20)");
	refused(H3 "x\tnose_tip\t1\t2\t3\n", OM_NEED_NONE,
		"f.tsv:2: index: 'x' is not a whole number");
	refused(H3 "161\tnose_tip\t1\t2\t3\n", OM_NEED_NONE,
		"f.tsv:2: index: 161 is outside 1 .. 160");
	refused(H3 "20\tnose_tip\t1\t2\t3\n# c\n20\tnose_tip\t1\t2\t3\n",
		OM_NEED_NONE,
		"f.tsv:4: name: nose_tip: duplicate (first on line 2)");
	refused(H3 "20\tnose_tip\t1\tabc\t3\n", OM_NEED_NONE,
		"f.tsv:2: y: 'abc' is not a number");
	refused(H3 "20\tnose_tip\t1\t2\tnan\n", OM_NEED_NONE,
		"f.tsv:2: z: 'nan' is not finite");
	refused(H3 "20\tnose_tip\t1\t2\t1e999\n", OM_NEED_NONE,
		"f.tsv:2: z: '1e999' is not finite");
	refused(H3 "20\tnose_tip\t1\t2\n", OM_NEED_NONE,
		"f.tsv:2: z: missing");
	refused("index\tname\tcol\trow\n20\tnose_tip\t1\n", OM_NEED_NONE,
		"f.tsv:2: row: missing");
	refused(H3 "20\tnose_tip\t1\t2\t3\n", OM_NEED_ENROLLED,
		"f.tsv:2: points: 11 required points missing: 43 "
		"mouth_corner_r, 44 mouth_corner_l, 45 slit_upper_20");
	refused(H3 "55\tN\t1\t2\t3\n", OM_NEED_ALL,
		"58 required points missing: 1 brow_inner_r, 2 brow_mid_r");
	refused(H3 "55\tN\t1\t2\t3\n", OM_NEED_ALL, "and 46 more");
}

/* Issue 23, finding 9: numbers no head can have, and swapped sides. */
static void
implausible_points_are_refused(void)
{
	refused(H3 "20\tnose_tip\t1\t2\t1e9\n", OM_NEED_NONE,
		"f.tsv:2: z: 1e+09 is outside -1000 .. 1000 (mm from the "
		"origin: a head)");
	refused("index\tname\tcol\trow\n20\tnose_tip\t-1e9\t2\n",
		OM_NEED_NONE, "f.tsv:2: col: -1e+09 is outside 0 .. 8192");
	refused("index\tname\tcol\trow\n20\tnose_tip\t1\t1e308\n",
		OM_NEED_NONE, "f.tsv:2: row: 1e+308 is outside 0 .. 8192");
	refused("index\tname\tcol\trow\n43\tmouth_corner_r\t280\t200\n"
		"44\tmouth_corner_l\t230\t200\n", OM_NEED_NONE,
		"f.tsv:3: points: mouth_corner_l (col 230) is not to the left "
		"of mouth_corner_r (280)");
	/* 3-D files are in any pose: a head turned round has its left at -x */
	{
		static const char turned[] = H3 "56\tM_r\t5\t0\t0\n"
					     "57\tM_l\t-5\t0\t0\n";
		struct om_landmarks lm;

		CHECK_INT_EQ(om_landmarks_parse(turned, strlen(turned), "f.tsv",
						OM_NEED_NONE, &lm, NULL), 0);
	}
	/* a long non-number is quoted in part, not in full */
	{
		char text[3000];
		LOG_CAPTURE(log);
		struct om_landmarks lm;

		snprintf(text, sizeof(text), H3 "20\tnose_tip\t1\t2\t%02000d"
			 "x\n", 1);
		CHECK_INT_EQ(om_landmarks_parse(text, strlen(text), "f.tsv",
						OM_NEED_NONE, &lm, &log),
			     -EINVAL);
		CHECK_STR_CONTAINS(log_cap.last, "...' is not a number");
		CHECK(strlen(log_cap.last) < 200);
	}
}

/* Points off the scan's own grid: refused naming the point and the grid. */
static void
points_off_the_grid_are_refused(void)
{
	struct om_landmarks lm = all_points(OM_LANDMARKS_IMAGE);
	LOG_CAPTURE(log);

	CHECK_INT_EQ(om_landmarks_check_grid(&lm, 512, 450, "lm", &log), 0);
	lm.p[OM_LM_M_L][0] = 512;
	CHECK_INT_EQ(om_landmarks_check_grid(&lm, 512, 450, "lm", &log),
		     -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "lm: point 57 M_l: (col 512, row "
			   "0.0169492) is outside the scan's 512 x 450 pixels");
	lm.kind = OM_LANDMARKS_3D;
	CHECK_INT_EQ(om_landmarks_check_grid(&lm, 512, 450, "lm", &log), 0);
}

/* A UTF-8 byte order mark (Windows editors) starts the file, not the
 * header's first name. */
static void
byte_order_mark_is_skipped(void)
{
	const char text[] = "\xef\xbb\xbf" H3 "55\tN\t1\t2\t3\n";
	struct om_landmarks lm;

	CHECK_INT_EQ(om_landmarks_parse(text, sizeof(text) - 1, "bom",
					OM_NEED_NONE, &lm, NULL), 0);
	CHECK(lm.present[OM_LM_N] && lm.p[OM_LM_N][2] == 3);
	/* only at the start */
	refused(H3 "\xef\xbb\xbf" "55\tN\t1\t2\t3\n", OM_NEED_NONE,
		"f.tsv:2: index:");
}

static void
one_missing_point_is_named(void)
{
	struct om_landmarks lm = all_points(OM_LANDMARKS_3D);
	char *text = NULL;
	size_t len = 0;

	lm.present[OM_LM_E_L] = false;
	CHECK_INT_EQ(om_landmarks_format(&lm, NULL, &text, &len), 0);
	refused(text, OM_NEED_ALL,
		"f.tsv:59: points: 1 required point missing: 59 E_l");
	free(text);
}

static void
nul_byte_is_refused(void)
{
	LOG_CAPTURE(log);
	const char text[] = H3 "20\tnose_tip\t1\0\t2\t3\n";
	struct om_landmarks lm;

	CHECK_INT_EQ(om_landmarks_parse(text, sizeof(text) - 1, "bin",
					OM_NEED_NONE, &lm, &log), -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "bin:2: line: contains a NUL byte");
}

/* Found by fuzz_landmarks: a blank last line without a NUL after it. */
static void
unterminated_input_is_read_in_bounds(void)
{
	LOG_CAPTURE(log);
	char *text = malloc(2);
	struct om_landmarks lm;

	memcpy(text, " \t", 2);	/* exactly 2 bytes, no NUL */
	CHECK_INT_EQ(om_landmarks_parse(text, 2, "u", OM_NEED_NONE, &lm,
					&log), -EINVAL);
	CHECK_STR_CONTAINS(log_cap.last, "u:1: header: missing");
	free(text);
}

int
main(void)
{
	RUN(round_trip_3d_is_exact);
	RUN(round_trip_image_subset);
	RUN(file_round_trip);
	RUN(layout_matches_spec);
	RUN(comments_crlf_and_extra_columns_are_accepted);
	RUN(bad_files_are_refused);
	RUN(one_missing_point_is_named);
	RUN(implausible_points_are_refused);
	RUN(points_off_the_grid_are_refused);
	RUN(byte_order_mark_is_skipped);
	RUN(nul_byte_is_refused);
	RUN(unterminated_input_is_read_in_bounds);
	return test_done();
}
