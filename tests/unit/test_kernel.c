/*
 * The kernel choice (om_synth_set_kernel, core/warp/ops.c's table): a
 * value that names no kernel is refused and leaves the last choice in
 * place, and a synth starts on AUTO, the widest the CPU runs.
 */
#include "config.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/warp.h"
#include "test.h"
#include "unit/head_test.h"

static struct om_scan *scan;
static struct om_landmarks lm;
static struct om_model model;

/* The displacement of weights w with `kernel`, copied into a new array. */
static float *
run_with(struct om_synth *synth, size_t n, enum om_kernel kernel)
{
	static const double w[OM_EXPR_COUNT] = { 0.5, 0.25, 0.75, 1.0, 0.3,
						 1.25 };
	float *d = malloc(n * 3 * sizeof(*d));

	if (kernel != OM_KERNEL_AUTO)
		CHECK_INT_EQ(om_synth_set_kernel(synth, kernel), 0);
	CHECK_INT_EQ(om_synth_run(synth, w, NULL), 0);
	if (d)
		memcpy(d, om_synth_displacement(synth), n * 3 * sizeof(*d));
	return d;
}

static void
unknown_kernel_is_refused_and_keeps_the_choice(void)
{
	struct om_warp_params params;
	struct om_warp *warp = NULL;
	struct om_synth *synth = NULL;
	float *start = NULL, *portable = NULL, *after = NULL, *autok = NULL;
	size_t n;

	om_warp_params_default(&params);
	CHECK_INT_EQ(om_warp_create(scan, &lm, &model, &params, &warp, NULL), 0);
	CHECK_INT_EQ(om_synth_create(warp, &synth), 0);
	if (!warp || !synth)
		goto out;
	n = om_warp_region_size(warp);
	start = run_with(synth, n, OM_KERNEL_AUTO);	/* as created */
	portable = run_with(synth, n, OM_KERNEL_PORTABLE);
	CHECK_INT_EQ(om_synth_set_kernel(synth, (enum om_kernel)42), -EINVAL);
	CHECK_INT_EQ(om_synth_set_kernel(synth, (enum om_kernel)-1), -EINVAL);
	after = run_with(synth, n, OM_KERNEL_AUTO);	/* still portable */
	autok = run_with(synth, n, OM_KERNEL_AUTO);
	CHECK_INT_EQ(om_synth_set_kernel(synth, OM_KERNEL_AUTO), 0);
	free(autok);
	autok = run_with(synth, n, OM_KERNEL_AUTO);
	CHECK(start && portable && after && autok);
	if (start && portable && after && autok) {
		/* with FMA, AUTO's Psi alpha rounds differently: then a
		 * refusal that fell back to AUTO would show here */
		printf("# AUTO and portable %s\n",
		       memcmp(start, portable, n * 3 * sizeof(float)) ?
			       "differ" : "agree");
		CHECK(memcmp(after, portable, n * 3 * sizeof(float)) == 0);
		CHECK(memcmp(autok, start, n * 3 * sizeof(float)) == 0);
	}
out:
	free(start);
	free(portable);
	free(after);
	free(autok);
	om_synth_destroy(synth);
	om_warp_destroy(warp);
}

static void
tests(void)
{
	RUN(unknown_kernel_is_refused_and_keeps_the_choice);
}

int
main(void)
{
	return head_fixture_main(256, 225, &scan, &lm, &model, tests);
}
