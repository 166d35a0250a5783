/*
 * The main() of a unit test whose tests share the synthetic head
 * (head_fixture.h), in the TAP harness (test.h). A header of its own: the
 * benchmarks and fixture tools that make the head have no harness.
 */
#ifndef OM_TEST_HEAD_TEST_H
#define OM_TEST_HEAD_TEST_H

#include "test.h"
#include "unit/head_fixture.h"

/*
 * The main() of a test file whose tests share one head: makes it into
 * *scan, *lm and *model (head_fixture), runs `tests` (its RUN()s) and
 * destroys the scan. Returns the exit status: 1 when the head cannot be
 * made, else test_done()'s.
 */
static inline int
head_fixture_main(int cols, int rows, struct om_scan **scan,
		  struct om_landmarks *lm, struct om_model *model,
		  void (*tests)(void))
{
	*scan = head_fixture(cols, rows, lm, model);
	if (!*scan)
		return 1;
	tests();
	om_scan_destroy(*scan);
	return test_done();
}

#endif
