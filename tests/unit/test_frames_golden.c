/*
 * The frames are the same bytes from one refactoring to the next: the demo
 * avatar, fixed models (tests/data/golden-model.tsv, the 59-point model as
 * it was when the hashes were taken, and golden-dense-model.tsv, the
 * 100-point default's, for the configurations named "-dense") and a few
 * blends, synthesised by every
 * warp configuration the product uses and every kernel this CPU runs; the
 * SHA-256 of each frame's range, colour and displacement must equal the
 * line of tests/data/frames-golden.tsv. A change that means to move pixels
 * rewrites that file: test_frames_golden --write tests/data/frames-golden.tsv.
 */
#include "config.h"

#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <openssl/evp.h>

#include "core/exr.h"
#include "core/landmarks.h"
#include "core/model.h"
#include "core/scan.h"
#include "core/warp.h"
#include "golden_demo.h"
#include "test.h"

#define GOLDEN OMOTE_SRC_DATADIR "/../../tests/data/frames-golden.tsv"

struct config {
	const char *name;
	enum om_domain domain;
	bool half, coarse, dense;
};

static const struct config configs[] = {
	{ "image", OM_DOMAIN_IMAGE, false, false, false },  /* omote synth */
	{ "frame", OM_DOMAIN_IMAGE, true, true, false },    /* the server's FRAME */
	{ "cartesian", OM_DOMAIN_CARTESIAN, false, false, false },
	/* the same with the 100-point default model */
	{ "image-dense", OM_DOMAIN_IMAGE, false, false, true },
	{ "frame-dense", OM_DOMAIN_IMAGE, true, true, true },
};

static const double blends[][OM_EXPR_COUNT] = {
	{ 0, 0, 0, 1.0, 0, 0 },
	{ 0.5, 0.25, 0.75, 1.0, 0.3, 1.25 },
	{ 0, 0, 0, 0, 0, 1.75 },	/* the mouth open */
};

static const struct {
	const char *name;
	enum om_kernel kernel;
} kernels[] = {
	{ "portable", OM_KERNEL_PORTABLE },
	{ "avx2", OM_KERNEL_AVX2 },
	{ "avx512", OM_KERNEL_AVX512 },
};

static struct om_scan *scan;
static struct om_landmarks lm;
static struct om_model model, dense_model;
static char lines[64][160];
static int nlines;

static void
sha256(const void *a, size_t na, const void *b, size_t nb, const void *c,
       size_t nc, char hex[65])
{
	unsigned char md[32];
	unsigned int len = 0;
	EVP_MD_CTX *ctx = EVP_MD_CTX_new();

	EVP_DigestInit_ex(ctx, EVP_sha256(), NULL);
	EVP_DigestUpdate(ctx, a, na);
	EVP_DigestUpdate(ctx, b, nb);
	EVP_DigestUpdate(ctx, c, nc);
	EVP_DigestFinal_ex(ctx, md, &len);
	EVP_MD_CTX_free(ctx);
	for (int i = 0; i < 32; i++)
		snprintf(hex + 2 * i, 3, "%02x", md[i]);
}

/* Every (configuration, blend) with each kernel this CPU has. Psi alpha's
 * SIMD kernels sum in another order than the portable one (FMAs), so each
 * kernel has its own line; the rasteriser's variants are bit for bit the
 * portable one given the same displacement (test_raster checks that). */
static void
frames(void)
{
	size_t px = (size_t)scan->cols * scan->rows;

	for (size_t c = 0; c < sizeof(configs) / sizeof(configs[0]); c++) {
		struct om_warp_params p;
		struct om_warp *warp = NULL;
		struct om_synth *synth = NULL;
		struct om_scan *out = NULL;

		om_warp_params_default(&p);
		p.domain = configs[c].domain;
		p.half = configs[c].half;
		p.coarse = configs[c].coarse;
		CHECK_INT_EQ(om_warp_create(scan, &lm, configs[c].dense ?
					    &dense_model : &model, &p, &warp,
					    NULL), 0);
		CHECK_INT_EQ(om_synth_create(warp, &synth), 0);
		CHECK_INT_EQ(om_scan_create(scan->cols, scan->rows, &out), 0);
		for (size_t k = 0; synth && out &&
		     k < sizeof(kernels) / sizeof(kernels[0]); k++) {
			if (om_synth_set_kernel(synth, kernels[k].kernel) < 0)
				continue;	/* not on this CPU */
			for (size_t b = 0; b < sizeof(blends) / sizeof(blends[0]);
			     b++) {
				char hex[65];

				CHECK_INT_EQ(om_synth_run(synth, blends[b], NULL), 0);
				CHECK_INT_EQ(om_synth_frame(synth, out, NULL), 0);
				sha256(out->range, px * sizeof(float), out->rgb,
				       px * 3 * sizeof(float),
				       om_synth_displacement(synth),
				       om_warp_region_size(warp) * 3 *
					       sizeof(float), hex);
				snprintf(lines[nlines++], sizeof(lines[0]),
					 "%s\t%s\t%zu\t%s\n", configs[c].name,
					 kernels[k].name, b, hex);
			}
		}
		om_scan_destroy(out);
		om_synth_destroy(synth);
		om_warp_destroy(warp);
	}
}

/* Each frame computed here is its golden line; a kernel this CPU lacks
 * (valgrind has no AVX-512) has lines that are not checked. */
static void
same_as_golden(void)
{
	char line[160];
	int found = 0;
	FILE *f = fopen(GOLDEN, "r");

	CHECK(f != NULL);
	if (!f)
		return;
	for (int i = 0; i < nlines; i++) {
		size_t key = strrchr(lines[i], '\t') - lines[i];
		bool seen = false;

		rewind(f);
		while (fgets(line, sizeof(line), f) && !seen) {
			if (strncmp(line, lines[i], key + 1))
				continue;
			seen = true;
			if (strcmp(line, lines[i])) {
				printf("# golden: %s# now:    %s", line, lines[i]);
				CHECK(!strcmp(line, lines[i]));
			}
		}
		if (!seen)
			printf("# no golden line for %.*s\n", (int)key, lines[i]);
		CHECK(seen);
		found += seen;
	}
	fclose(f);
	/* at least the portable kernel's frames */
	CHECK(found >= (int)(sizeof(configs) / sizeof(configs[0]) *
			     sizeof(blends) / sizeof(blends[0])));
}

int
main(int argc, char **argv)
{
	if (golden_demo_read(&scan, &lm, &model, &dense_model) < 0)
		return 1;
	RUN(frames);
	if (argc == 3 && !strcmp(argv[1], "--write")) {
		FILE *f = fopen(argv[2], "w");

		if (!f)
			return 1;
		fprintf(f, "# configuration\tkernel\tblend\tSHA-256 of range, "
			   "colour and displacement (test_frames_golden.c)\n");
		for (int i = 0; i < nlines; i++)
			fputs(lines[i], f);
		return fclose(f) ? 1 : 0;
	}
	RUN(same_as_golden);
	om_scan_destroy(scan);
	return test_done();
}
