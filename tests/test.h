/*
 * The TAP harness of every C test: RUN(fn) runs one test function, CHECK*
 * record failures without stopping it, test_done() prints the plan and
 * returns the exit status. Independent of NDEBUG, so release builds test too.
 */
#ifndef OM_TEST_H
#define OM_TEST_H

#include <math.h>
#include <stdio.h>
#include <string.h>

static int test_count, test_failed, test_cur_failed;
static const char *test_cur;

#define CHECK(cond)							\
	do {								\
		if (!(cond)) {						\
			test_cur_failed++;				\
			printf("# %s:%d: %s: CHECK(%s) failed\n",	\
			       __FILE__, __LINE__, test_cur, #cond);	\
		}							\
	} while (0)

#define CHECK_INT_EQ(a, b)						\
	do {								\
		long long a_ = (long long)(a), b_ = (long long)(b);	\
		if (a_ != b_) {						\
			test_cur_failed++;				\
			printf("# %s:%d: %s: %s == %lld, expected %s == %lld\n", \
			       __FILE__, __LINE__, test_cur, #a, a_, #b, b_); \
		}							\
	} while (0)

#define CHECK_NEAR(a, b, tol)						\
	do {								\
		double a_ = (a), b_ = (b), t_ = (tol);			\
		if (!(fabs(a_ - b_) <= t_)) {				\
			test_cur_failed++;				\
			printf("# %s:%d: %s: %s = %.12g, expected %.12g +- %g\n", \
			       __FILE__, __LINE__, test_cur, #a, a_, b_, t_); \
		}							\
	} while (0)

#define CHECK_STR_CONTAINS(hay, needle)					\
	do {								\
		const char *h_ = (hay), *n_ = (needle);			\
		if (!h_ || !strstr(h_, n_)) {				\
			test_cur_failed++;				\
			printf("# %s:%d: %s: \"%s\" does not contain \"%s\"\n", \
			       __FILE__, __LINE__, test_cur, h_ ? h_ : "(null)", n_); \
		}							\
	} while (0)

#define RUN(fn)								\
	do {								\
		test_cur = #fn;						\
		test_cur_failed = 0;					\
		fn();							\
		test_count++;						\
		if (test_cur_failed)					\
			test_failed++;					\
		printf("%sok %d - %s\n", test_cur_failed ? "not " : "",	\
		       test_count, #fn);				\
		fflush(stdout);						\
	} while (0)

static inline int
test_done(void)
{
	printf("1..%d\n", test_count);
	return test_failed ? 1 : 0;
}

#endif
