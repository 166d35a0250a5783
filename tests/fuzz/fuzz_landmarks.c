/*
 * libFuzzer target for om_landmarks_parse (landmark files typed by people
 * and the 11 points of every enrolment). The first byte picks how many
 * points the parse insists on; the header row picks 3-D or image. Whatever
 * parses must format and parse back to the same points, bit for bit.
 */
#include "config.h"

#include <math.h>
#include <string.h>

#include "core/landmarks.h"
#include "core/scan.h"
#include "fuzz.h"

static void
round_trip(const struct om_landmarks *lm, enum om_landmarks_need need)
{
	struct om_landmarks back;
	char *text = NULL;
	size_t len = 0;

	if (om_landmarks_format(lm, "fuzz\nround trip", &text, &len) < 0)
		return;
	FUZZ_CHECK(om_landmarks_parse(text, len, "<round trip>", need, &back,
				      NULL) == 0);
	FUZZ_CHECK(back.kind == lm->kind);
	FUZZ_CHECK(!memcmp(back.present, lm->present, sizeof(lm->present)));
	for (int i = 0; i < OM_POINT_MAX; i++)
		FUZZ_CHECK(!lm->present[i] ||
			   !memcmp(back.p[i], lm->p[i], sizeof(lm->p[i])));
	free(text);
}

/*
 * What parses is within what a head can be (issue 23, finding 9): every
 * coordinate bounded, in an image file every ..._l at a larger column than
 * its ..._r;
 * om_landmarks_check_grid() on a grid picked by `pick` accepts exactly the
 * points inside it.
 */
static void
bounds_hold(const struct om_landmarks *lm, uint8_t pick)
{
	int cols = 1 + (pick >> 2) * 33, rows = 1 + (pick & 3) * 150;
	bool inside = true;
	FUZZ_LOG(log);
	int ret;

	for (int i = 0; i < OM_POINT_MAX; i++) {
		const struct om_landmark_info *info = om_landmark_info(i);
		size_t n = strlen(info->name);
		char partner[64];
		int r;

		if (!lm->present[i])
			continue;
		for (int k = 0; k < 3; k++)
			FUZZ_CHECK(lm->kind == OM_LANDMARKS_3D ?
				   fabs(lm->p[i][k]) <= OM_SCAN_MAX_MM :
				   lm->p[i][k] >= 0 &&
				   lm->p[i][k] <= OM_SCAN_MAX_COLS);
		if (lm->kind == OM_LANDMARKS_IMAGE &&
		    (lm->p[i][0] > cols - 1 || lm->p[i][1] > rows - 1))
			inside = false;
		if (lm->kind != OM_LANDMARKS_IMAGE || n < 3 ||
		    n >= sizeof(partner) || strcmp(info->name + n - 2, "_l"))
			continue;
		memcpy(partner, info->name, n + 1);
		partner[n - 1] = 'r';
		r = om_landmark_find(partner);
		FUZZ_CHECK(r < 0 || !lm->present[r] ||
			   lm->p[i][0] > lm->p[r][0]);
	}
	ret = om_landmarks_check_grid(lm, cols, rows, "<grid>", &log);
	FUZZ_CHECK_RESULT(ret, log);
	FUZZ_CHECK((ret == 0) == inside);
}

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static const enum om_landmarks_need needs[3] = {
		OM_NEED_NONE, OM_NEED_ENROLLED, OM_NEED_ALL
	};
	enum om_landmarks_need need;
	struct om_landmarks lm, untouched;
	FUZZ_LOG(log);
	int ret;

	if (size < 1)
		return 0;
	need = needs[data[0] % 3];
	memset(&lm, 0xa5, sizeof(lm));
	untouched = lm;
	/* the text is not NUL-terminated: the parser must not need it */
	ret = om_landmarks_parse((const char *)data + 1, size - 1, "<fuzz>",
				 need, &lm, &log);
	FUZZ_CHECK_RESULT(ret, log);
	if (ret < 0) {
		FUZZ_CHECK(!memcmp(&lm, &untouched, sizeof(lm)));
		return 0;
	}
	FUZZ_CHECK(lm.kind == OM_LANDMARKS_3D || lm.kind == OM_LANDMARKS_IMAGE);
	for (int i = 0; i < OM_POINT_MAX; i++) {
		if ((need == OM_NEED_ALL && i < OM_LANDMARK_COUNT) ||
		    (need == OM_NEED_ENROLLED && om_landmark_is_enrolled(i)))
			FUZZ_CHECK(lm.present[i]);
		if (lm.present[i] && lm.kind == OM_LANDMARKS_IMAGE)
			FUZZ_CHECK(lm.p[i][2] == 0);
	}
	bounds_hold(&lm, data[0]);
	round_trip(&lm, need);
	return 0;
}
