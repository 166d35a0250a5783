/*
 * Benchmark of the warp on a 512 x 450 synthetic head, one core: precompute,
 * region and Psi size, per-frame displacement and full frame (medians),
 * the naive per-pixel evaluation of eq. 4, and the memory read bandwidth
 * that bounds Psi alpha. Prints figures; asserts nothing about time.
 */
#include "config.h"

#include <stdio.h>
#include <stdlib.h>

#include "core/warp.h"
#include "bench/bench_util.h"
#include "unit/head_fixture.h"

int
main(void)
{
	struct om_scan *scan = head_scan(512, 450), *out;
	struct om_landmarks lm;
	struct om_model model;
	struct om_warp_params params;
	struct om_warp *warp = NULL;
	struct om_synth *synth;
	double t[64], pre, disp_t, frame_t, direct_t, bw, bound;
	float *direct;
	enum { FRAMES = 101 };
	int rect[4];
	double tf[FRAMES], td[FRAMES];

	if (!scan || om_scan_create(512, 450, &out) < 0)
		return 1;
	head_landmarks(scan, &lm, false);
	head_model(scan, &model);
	om_warp_params_default(&params);
	for (int k = 0; k < 3; k++) {
		double t0 = bench_now();

		if (warp)
			om_warp_destroy(warp);
		if (om_warp_create(scan, &lm, &model, &params, &warp, NULL) < 0)
			return 1;
		t[k] = bench_now() - t0;
	}
	pre = bench_median(t, 3);
	if (om_synth_create(warp, &synth) < 0)
		return 1;
	for (int f = 0; f < FRAMES; f++) {
		double t0 = bench_animate(synth, NULL, out, rect, f, FRAMES,
					  &td[f]);

		tf[f] = bench_now() - t0;
	}
	struct om_synth_stats st;

	om_synth_stats(synth, &st);
	disp_t = bench_median(td, FRAMES);
	frame_t = bench_median(tf, FRAMES);

	direct = malloc((size_t)512 * 450 * 3 * sizeof(float));
	{
		double w[OM_EXPR_COUNT] = { 0, 0, 0, 1, 0, 0 };
		double t0 = bench_now();

		om_synth_direct(synth, w, direct, NULL);
		direct_t = bench_now() - t0;
	}
	bw = bench_bandwidth();
	bound = om_warp_psi_bytes(warp) / bw;

	printf("scan                   512 x 450 synthetic head, domain %s, "
	       "threshold %.3g mm\n", om_domain_name(params.domain),
	       params.threshold_mm);
	printf("precompute             %.1f ms\n", pre * 1e3);
	printf("region                 %zu vertices\n", om_warp_region_size(warp));
	printf("Psi                    %.1f MB\n", om_warp_psi_bytes(warp) / 1e6);
	printf("displacement / frame   %.3f ms (median of %d)\n", disp_t * 1e3,
	       FRAMES);
	printf("full frame             %.3f ms (median of %d)\n", frame_t * 1e3,
	       FRAMES);
	printf("raster part            %.3f ms\n", (frame_t - disp_t) * 1e3);
	printf("last frame             %zu still, %zu resampled, %zu rasterised "
	       "vertices, %zu quads\n", st.still, st.resampled, st.rasterised,
	       st.quads);
	printf("direct eq. 4           %.1f ms (%.0f x the displacement, %.0f x "
	       "the full frame)\n", direct_t * 1e3, direct_t / disp_t,
	       direct_t / frame_t);
	printf("read bandwidth         %.2f GB/s (one core, streaming sum)\n",
	       bw / 1e9);
	printf("Psi / bandwidth        %.3f ms; displacement is %.2f x that\n",
	       bound * 1e3, disp_t / bound);
	free(direct);
	om_synth_destroy(synth);
	om_warp_destroy(warp);
	om_scan_destroy(out);
	om_scan_destroy(scan);
	return 0;
}
