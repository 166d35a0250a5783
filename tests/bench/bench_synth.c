/*
 * Per-frame synthesis of a real avatar (default: the demo avatar with the
 * default model) on one core, as JSON for tests/bench/side_by_side.py and
 * the benchmark table: precompute, region, Psi bytes, displacement (and its
 * split: Psi alpha, the lattice's means) and full frame medians, read
 * bandwidth, the Psi / bandwidth bound of the displacement and the bytes a
 * frame must move / bandwidth bound of the frame.
 *   bench_synth [--scan S.exr --landmarks L.tsv --model M.tsv]
 *               [--no-slit] [--half] [--coarse] [--r-fixed R] [--threshold MM]
 *               [--kernel auto|portable|avx2] [--frames N] [--repeat R]
 *               [--creates N] [--dump DIR] [--folds]
 * --repeat R plays the frames R times and takes each frame's figures
 * at their least over the R (1: once; on a shared machine the medians of
 * those minima, old build against new, are the figure to compare),
 * --dump writes DIR/points.tsv (59 source and target points, radii; domain
 * coordinates), --folds shades each frame with folds (core/folds.h, as
 * the server's FRAME does; folds_ms is their part of frame_ms: the
 * frame with them less the same frame drawn again without),
 * DIR/grid.f32 (region vertices' domain points, n x 3) and
 * DIR/disp.f32 (omote's displacement of the same frame, n x 3).
 */
#include "config.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/exr.h"
#include "core/folds.h"
#include "core/warp.h"
#include "bench_util.h"

static int
dump(const char *dir, struct om_warp *warp, struct om_synth *synth,
     const double w[OM_EXPR_COUNT])
{
	const struct om_scan *scan = om_warp_scan(warp);
	const uint32_t *reg = om_warp_region(warp);
	size_t n = om_warp_region_size(warp);
	double src[OM_POINT_MAX][3], dst[OM_POINT_MAX][3];
	double r[OM_POINT_MAX], s_c, s_r;
	char path[4096];
	float *p = malloc(n * 3 * sizeof(*p));
	FILE *f;

	if (!p || om_warp_points(warp, w, src, dst, NULL) < 0)
		return -1;
	om_warp_radii(warp, r);
	om_warp_scales(warp, &s_c, &s_r);
	snprintf(path, sizeof(path), "%s/points.tsv", dir);
	if (!(f = fopen(path, "w")))
		return -1;
	fprintf(f, "sx\tsy\tsz\ttx\tty\ttz\tr\n");
	for (int i = 0; i < om_warp_point_count(warp); i++)
		fprintf(f, "%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\n",
			src[i][0], src[i][1], src[i][2], dst[i][0], dst[i][1],
			dst[i][2], r[i]);
	fclose(f);
	/* the image domain: (c s_c, r s_r, rho) */
	for (size_t v = 0; v < n; v++) {
		size_t c = reg[v] % (size_t)scan->cols;
		size_t row = reg[v] / (size_t)scan->cols;

		p[v * 3] = (float)(c * s_c);
		p[v * 3 + 1] = (float)(row * s_r);
		p[v * 3 + 2] = scan->range[reg[v]];
	}
	snprintf(path, sizeof(path), "%s/grid.f32", dir);
	if (!(f = fopen(path, "wb")) || fwrite(p, sizeof(*p) * 3, n, f) != n)
		return -1;
	fclose(f);
	snprintf(path, sizeof(path), "%s/disp.f32", dir);
	if (!(f = fopen(path, "wb")) ||
	    fwrite(om_synth_displacement(synth), sizeof(float) * 3, n, f) != n)
		return -1;
	fclose(f);
	free(p);
	return 0;
}

static int
cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

/*
 * Error of the coarse lattice (--coarse) against the exact field of the
 * same Psi precision, over six blends (mouth open in several): out gets the
 * max and p99 of |d_coarse - d_exact| over region vertices and blends, in
 * mm (3-D norm in the domain) and in pixels (the column and row part).
 */
static int
coarse_error(const struct om_scan *scan, const struct om_landmarks *lm,
	     const struct om_model *model, const struct om_warp_params *params,
	     struct om_synth *synth, double out[4])
{
	static const double blends[][OM_EXPR_COUNT] = {
		{ 0.5, 0.25, 0.75, 1.0, 0.3, 1.25 },
		{ 1, 0, 0, 0, 0, 0 }, { 0, 1, 0, 0, 0, 0 },
		{ 0, 0, 0, 0, 0, 1.5 }, { 0, 0, 2, 0, 0, 0 },
		{ -0.5, 0.5, 0, 1, 0, 2 },
	};
	size_t nb = sizeof(blends) / sizeof(blends[0]);
	struct om_warp_params pe = *params;
	struct om_warp *we = NULL;
	struct om_synth *se = NULL;
	double s_c, s_r, *mm = NULL, *px = NULL;
	size_t n, m = 0;
	int ret = -1;

	pe.coarse = false;
	if (om_warp_create(scan, lm, model, &pe, &we, NULL) < 0 ||
	    om_synth_create(we, &se) < 0)
		goto err;
	n = om_warp_region_size(we);
	om_warp_scales(we, &s_c, &s_r);
	mm = malloc(n * nb * sizeof(*mm));
	px = malloc(n * nb * sizeof(*px));
	if (!mm || !px)
		goto err;
	for (size_t b = 0; b < nb; b++) {
		const float *dc, *de;

		if (om_synth_run(se, blends[b], NULL) < 0 ||
		    om_synth_run(synth, blends[b], NULL) < 0)
			goto err;
		dc = om_synth_displacement(synth);
		de = om_synth_displacement(se);
		for (size_t v = 0; v < n; v++, m++) {
			double e[3];

			for (int d = 0; d < 3; d++)
				e[d] = (double)dc[v * 3 + d] - de[v * 3 + d];
			mm[m] = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
			px[m] = params->domain == OM_DOMAIN_IMAGE ?
				hypot(e[0] / s_c, e[1] / s_r) : 0;
		}
	}
	qsort(mm, m, sizeof(*mm), cmp_double);
	qsort(px, m, sizeof(*px), cmp_double);
	out[0] = mm[m - 1];
	out[1] = mm[m * 99 / 100];
	out[2] = px[m - 1];
	out[3] = px[m * 99 / 100];
	ret = 0;
err:
	free(mm);
	free(px);
	om_synth_destroy(se);
	om_warp_destroy(we);
	return ret;
}

int
main(int argc, char **argv)
{
	const char *scan_path = OMOTE_SRC_DATADIR "/demo/scan.exr";
	const char *lm_path = OMOTE_SRC_DATADIR "/demo/landmarks.tsv";
	const char *model_path = OMOTE_SRC_DATADIR "/" OM_MODEL_DEFAULT_FILE;
	const char *dump_dir = NULL;
	enum om_kernel kernel = OM_KERNEL_AUTO;
	struct om_warp_params params;
	struct om_scan *scan = NULL, *out = NULL, *ref = NULL, *plain = NULL;
	struct om_landmarks lm;
	static struct om_model model;
	struct om_warp *warp = NULL;
	struct om_synth *synth = NULL;
	struct om_synth_stats st;
	struct om_folds *folds = NULL;
	bool want_folds = false;
	int frames = 101, creates = 3, repeat = 1, rect[4];
	double *ts[6];	/* copy, resample, triangles, Psi alpha, means, folds */
	size_t valid = 0, mismatch = 0, npx;
	double half_err = 0, coarse_err[4] = { 0, 0, 0, 0 };
	double tp[3], *td, *tf, pre, disp_t, frame_t, bw, frame_bytes;

	om_warp_params_default(&params);
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;

		if (!strcmp(a, "--folds")) {
			want_folds = true;
			continue;
		}
		if (!strcmp(a, "--coarse")) {
			params.coarse = true;
			continue;
		}
		if (!strcmp(a, "--no-slit") || !strcmp(a, "--half")) {
			params.slit = a[2] == 'h' ? params.slit : false;
			params.half = a[2] == 'h' || params.half;
			continue;
		}
		if (!v)
			goto usage;
		i++;
		if (!strcmp(a, "--scan"))
			scan_path = v;
		else if (!strcmp(a, "--landmarks"))
			lm_path = v;
		else if (!strcmp(a, "--model"))
			model_path = v;
		else if (!strcmp(a, "--r-fixed"))
			params.r_fixed = atof(v);
		else if (!strcmp(a, "--threshold"))
			params.threshold_mm = atof(v);
		else if (!strcmp(a, "--frames"))
			frames = atoi(v) > 0 ? atoi(v) : 1;
		else if (!strcmp(a, "--repeat"))
			repeat = atoi(v) > 0 ? atoi(v) : 1;
		else if (!strcmp(a, "--creates"))	/* 1 under callgrind */
			creates = atoi(v) > 0 && atoi(v) <= 3 ? atoi(v) : 3;
		else if (!strcmp(a, "--dump"))
			dump_dir = v;
		else if (!strcmp(a, "--kernel") && !strcmp(v, "portable"))
			kernel = OM_KERNEL_PORTABLE;
		else if (!strcmp(a, "--kernel") && !strcmp(v, "avx2"))
			kernel = OM_KERNEL_AVX2;
		else if (!strcmp(a, "--kernel") && !strcmp(v, "avx512"))
			kernel = OM_KERNEL_AVX512;
		else if (!strcmp(a, "--kernel") && !strcmp(v, "auto"))
			kernel = OM_KERNEL_AUTO;
		else
			goto usage;
	}
	if (om_exr_read_file(scan_path, &scan, NULL) < 0 ||
	    om_landmarks_read_file(lm_path, OM_NEED_ENROLLED, &lm, NULL) < 0 ||
	    om_model_read_file(model_path, &model, NULL) < 0) {
		fprintf(stderr, "bench_synth: cannot read the avatar\n");
		return 1;
	}
	for (int k = 0; k < creates; k++) {
		double t0 = bench_now();

		om_warp_destroy(warp);
		if (om_warp_create(scan, &lm, &model, &params, &warp, NULL) < 0)
			return 1;
		tp[k] = bench_now() - t0;
	}
	pre = bench_median(tp, creates);
	td = calloc(frames, sizeof(*td));
	tf = calloc(frames, sizeof(*tf));
	for (int k = 0; k < 6; k++)
		ts[k] = calloc(frames, sizeof(*ts[k]));
	if (want_folds) {
		struct om_folds_params fp;

		om_folds_params_default(&fp);
		if (om_folds_create(warp, &fp, &folds, NULL) < 0 ||
		    om_folds_set_kernel(folds, kernel) < 0)
			return 1;
	}
	if (!td || !tf || !ts[0] || !ts[1] || !ts[2] || !ts[3] || !ts[4] ||
	    !ts[5] ||
	    om_synth_create(warp, &synth) < 0 ||
	    om_synth_set_kernel(synth, kernel) < 0 ||
	    om_scan_create(scan->cols, scan->rows, &out) < 0 ||
	    om_scan_create(scan->cols, scan->rows, &plain) < 0)
		return 1;
	for (int k = 0; k < repeat; k++)
		for (int f = 0; f < frames; f++) {
			double x[8], t0 = bench_animate(synth, folds, out, rect,
							f, frames, &x[6]);

			x[7] = bench_now() - t0;
			om_synth_stats(synth, &st);
			x[5] = 0;
			if (folds) {
				/* the folds draw the frame: their part is
				 * what the same frame takes more than one
				 * drawn without them (into plain, right
				 * after) */
				double t1 = bench_now();

				om_synth_frame(synth, plain, NULL);
				x[5] = x[7] - x[6] - (bench_now() - t1);
			}
			x[0] = st.copy_s;
			x[1] = st.resample_s;
			x[2] = st.triangles_s;
			x[3] = st.psi_s;
			x[4] = st.means_s;
			/* --repeat: each figure of frame f its least over
			 * the passes (what the frame takes when no other
			 * process took the core meanwhile) */
			for (int j = 0; j < 6; j++)
				ts[j][f] = k && ts[j][f] < x[j] ? ts[j][f] : x[j];
			td[f] = k && td[f] < x[6] ? td[f] : x[6];
			tf[f] = k && tf[f] < x[7] ? tf[f] : x[7];
		}
	om_synth_stats(synth, &st);
	/* the last frame again with the portable rasteriser (and strain,
	 * with --folds): pixels that differ from the SIMD one (0: it is bit
	 * for bit the same) */
	if (om_scan_create(scan->cols, scan->rows, &ref) == 0 &&
	    om_synth_set_kernel(synth, OM_KERNEL_PORTABLE) == 0 &&
	    (folds ? om_folds_set_kernel(folds, OM_KERNEL_PORTABLE) == 0 &&
			     om_folds_apply(folds, synth, ref, NULL) == 0 :
		     om_synth_frame(synth, ref, NULL) == 0)) {
		for (size_t i = 0; i < (size_t)scan->cols * scan->rows; i++)
			mismatch += ref->range[i] != out->range[i] ||
				    memcmp(ref->rgb + i * 3, out->rgb + i * 3,
					   3 * sizeof(float)) != 0;
		om_synth_set_kernel(synth, kernel);
		if (folds && om_folds_set_kernel(folds, kernel) == 0)
			om_folds_apply(folds, synth, out, rect);
		else
			om_synth_frame(synth, out, rect);
	}
	om_scan_destroy(ref);
	for (size_t i = 0; i < (size_t)scan->cols * scan->rows; i++)
		valid += om_range_valid(scan->range[i]);
	disp_t = bench_median(td, frames);
	frame_t = bench_median(tf, frames);
	bw = bench_bandwidth();
	if (params.half) {
		/* error of the half-precision Psi against the float one */
		struct om_warp_params pf = params;
		struct om_warp *wf = NULL;
		struct om_synth *sf = NULL;
		double w[OM_EXPR_COUNT] = { 0.5, 0.25, 0.75, 1.0, 0.3, 1.25 };

		pf.half = false;
		if (om_warp_create(scan, &lm, &model, &pf, &wf, NULL) < 0 ||
		    om_synth_create(wf, &sf) < 0 ||
		    om_synth_run(sf, w, NULL) < 0 ||
		    om_synth_run(synth, w, NULL) < 0)
			return 1;
		for (size_t i = 0; i < om_warp_region_size(wf) * 3; i++) {
			double e = fabs(om_synth_displacement(sf)[i] -
					om_synth_displacement(synth)[i]);

			half_err = e > half_err ? e : half_err;
		}
		om_synth_destroy(sf);
		om_warp_destroy(wf);
	}
	if (params.coarse && coarse_error(scan, &lm, &model, &params, synth,
					  coarse_err) < 0)
		return 1;
	if (dump_dir) {
		double w[OM_EXPR_COUNT] = { 0.5, 0.25, 0.75, 1.0, 0.3, 1.25 };

		if (om_synth_run(synth, w, NULL) < 0 ||
		    dump(dump_dir, warp, synth, w) < 0) {
			fprintf(stderr, "bench_synth: cannot write %s\n",
				dump_dir);
			return 1;
		}
	}
	/* What a frame must move at the least: Psi and the lattice's runs
	 * and exact list read, the displacements written and read back, the neutral scan
	 * read and the frame written (range and colour, 16 bytes a pixel) */
	npx = (size_t)scan->cols * scan->rows;
	frame_bytes = (double)om_warp_psi_bytes(warp) +
		      (double)om_warp_lattice_bytes(warp) +
		      2.0 * om_warp_region_size(warp) * 3 * sizeof(float) +
		      2.0 * npx * 4 * sizeof(float);
	printf("{\"scan\": \"%s\", \"cols\": %d, \"rows\": %d, "
	       "\"threshold_mm\": %g, \"slit\": %s, \"half\": %s, \"pixels_with_data\": %zu,\n"
	       " \"precompute_ms\": %.2f, \"region\": %zu, \"psi_bytes\": %zu,\n"
	       " \"displacement_ms\": %.4f, \"frame_ms\": %.4f, "
	       "\"raster_ms\": %.4f, \"frames\": %d,\n"
	       " \"copy_ms\": %.4f, \"resample_ms\": %.4f, "
	       "\"triangles_ms\": %.4f, \"psi_ms\": %.4f, \"means_ms\": %.4f,\n"
	       " \"folds\": %s, \"folds_ms\": %.4f,\n"
	       " \"bandwidth_gbs\": %.3f, \"bound_ms\": %.4f, "
	       "\"displacement_over_bound\": %.3f,\n"
	       " \"still\": %zu, \"resampled\": %zu, \"rasterised\": %zu, "
	       "\"near\": %zu, \"quads\": %zu, \"half_max_error_mm\": %.3g,\n"
	       " \"raster_portable_mismatch_px\": %zu,\n"
	       " \"frame_bytes\": %.0f, \"frame_bound_ms\": %.4f, "
	       "\"frame_over_bound\": %.3f,\n"
	       " \"coarse\": %s, \"coarse_max_mm\": %.3g, "
	       "\"coarse_p99_mm\": %.3g, \"coarse_max_px\": %.3g, "
	       "\"coarse_p99_px\": %.3g}\n",
	       scan_path, scan->cols, scan->rows, params.threshold_mm,
	       params.slit ? "true" : "false", params.half ? "true" : "false",
	       valid,
	       pre * 1e3, om_warp_region_size(warp), om_warp_psi_bytes(warp),
	       disp_t * 1e3, frame_t * 1e3, (frame_t - disp_t) * 1e3, frames,
	       bench_median(ts[0], frames) * 1e3,
	       bench_median(ts[1], frames) * 1e3,
	       bench_median(ts[2], frames) * 1e3,
	       bench_median(ts[3], frames) * 1e3,
	       bench_median(ts[4], frames) * 1e3,
	       folds ? "true" : "false", bench_median(ts[5], frames) * 1e3,
	       bw / 1e9, bw > 0 ? om_warp_psi_bytes(warp) / bw * 1e3 : 0,
	       bw > 0 ? disp_t / (om_warp_psi_bytes(warp) / bw) : 0,
	       st.still, st.resampled, st.rasterised, st.near, st.quads,
	       half_err, mismatch, frame_bytes,
	       bw > 0 ? frame_bytes / bw * 1e3 : 0,
	       bw > 0 ? frame_t / (frame_bytes / bw) : 0,
	       params.coarse ? "true" : "false",
	       coarse_err[0], coarse_err[1], coarse_err[2], coarse_err[3]);
	for (int k = 0; k < 6; k++)
		free(ts[k]);
	om_folds_destroy(folds);
	free(td);
	free(tf);
	om_synth_destroy(synth);
	om_warp_destroy(warp);
	om_scan_destroy(out);
	om_scan_destroy(plain);
	om_scan_destroy(scan);
	return 0;
usage:
	fprintf(stderr, "usage: bench_synth [--scan S --landmarks L --model M]"
		" [--no-slit] [--half] [--coarse] [--r-fixed R] [--threshold MM]"
		" [--kernel auto|portable|avx2|avx512]"
		" [--frames N] [--repeat R] [--creates N] [--dump DIR] [--folds]\n");
	return 2;
}
