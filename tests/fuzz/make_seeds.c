/*
 * Writes the seed corpora of the fuzz targets (tests/fuzz/corpus/) from the
 * project's own encoders: small scans as EXR in every compression OpenEXR
 * offers, scanline and tiled; landmark files of both kinds; model files with
 * and without the spread block. Run by hand when a format changes:
 *   build-fuzz/tests/fuzz/make_seeds tests/fuzz/corpus
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <openexr.h>
#include <Imath/half.h>

#include "core/exr.h"
#include "core/file.h"
#include "core/landmarks.h"
#include "core/model.h"
#include "core/scan.h"
#include "log_stderr.h"

static int failures;

LOG_STDERR(logger, "make_seeds");

static void
put(const char *dir, const char *name, const void *buf, size_t len)
{
	char path[512];

	snprintf(path, sizeof(path), "%s/%s", dir, name);
	if (om_file_write(path, buf, len, &logger) < 0)
		failures++;
}

/* A head-like patch: range falls off from the centre, one hole. */
static struct om_scan *
small_scan(int cols, int rows)
{
	struct om_scan *scan;

	if (om_scan_create(cols, rows, &scan) < 0)
		exit(1);
	scan->pitch = 0.7;
	scan->top_y = 155;
	for (int r = 0; r < rows; r++)
		for (int c = 0; c < cols; c++) {
			size_t i = (size_t)r * cols + c;
			double u = (c - cols / 2.0) / cols;

			scan->range[i] = (float)(95 - 40 * u * u + 0.1 * r);
			scan->rgb[3 * i] = 0.8f;
			scan->rgb[3 * i + 1] = (float)r / rows;
			scan->rgb[3 * i + 2] = 0.25f;
		}
	if (cols > 1 && rows > 1)
		scan->range[cols + 1] = 0;	/* no data */
	return scan;
}

/*
 * The same scan written with OpenEXRCore directly, so the decoder's seeds
 * cover what other tools may send: any compression, scanline or tiles.
 */
static void
put_exr_variant(const char *dir, const char *name, const struct om_scan *scan,
		exr_compression_t comp, bool tiled)
{
	exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
	exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
	static const char *const names[4] = { "B", "G", "R", "Z" };
	int cols = scan->cols, rows = scan->rows, part, tw = 8, th = 8;
	size_t n = (size_t)cols * rows;
	uint16_t *half = malloc(n * 3 * sizeof(*half));
	bool initialised = false;
	exr_context_t ctx = NULL;
	exr_chunk_info_t ci;
	exr_result_t rv;
	char path[512];
	int32_t lines = 1;

	for (size_t i = 0; i < n; i++)
		for (int k = 0; k < 3; k++)
			half[k * n + i] = imath_float_to_half(scan->rgb[3 * i + k]);
	snprintf(path, sizeof(path), "%s/%s", dir, name);
	rv = exr_start_write(&ctx, path, EXR_WRITE_FILE_DIRECTLY, &init);
	if (rv == EXR_ERR_SUCCESS)
		rv = exr_add_part(ctx, NULL, tiled ? EXR_STORAGE_TILED :
				  EXR_STORAGE_SCANLINE, &part);
	if (rv == EXR_ERR_SUCCESS)
		rv = exr_initialize_required_attr_simple(ctx, 0, cols, rows,
							 comp);
	for (int k = 0; rv == EXR_ERR_SUCCESS && k < 4; k++)
		rv = exr_add_channel(ctx, 0, names[k], k == 3 ?
				     EXR_PIXEL_FLOAT : EXR_PIXEL_HALF,
				     EXR_PERCEPTUALLY_LINEAR, 1, 1);
	if (rv == EXR_ERR_SUCCESS && tiled)
		rv = exr_set_tile_descriptor(ctx, 0, tw, th, EXR_TILE_ONE_LEVEL,
					     EXR_TILE_ROUND_DOWN);
	if (rv == EXR_ERR_SUCCESS)
		rv = exr_attr_set_float(ctx, 0, "omoteRowPitch",
					(float)scan->pitch);
	if (rv == EXR_ERR_SUCCESS)
		rv = exr_attr_set_float(ctx, 0, "omoteTopY", (float)scan->top_y);
	if (rv == EXR_ERR_SUCCESS)
		rv = exr_write_header(ctx);
	if (rv == EXR_ERR_SUCCESS && !tiled)
		rv = exr_get_scanlines_per_chunk(ctx, 0, &lines);
	for (int y = 0; rv == EXR_ERR_SUCCESS && y < rows;
	     y += tiled ? th : lines)
		for (int x = 0; rv == EXR_ERR_SUCCESS && x < cols;
		     x += tiled ? tw : cols) {
			rv = tiled ? exr_write_tile_chunk_info(ctx, 0, x / tw,
							       y / th, 0, 0,
							       &ci) :
				     exr_write_scanline_chunk_info(ctx, 0, y,
								   &ci);
			if (rv != EXR_ERR_SUCCESS)
				break;
			rv = initialised ?
				exr_encoding_update(ctx, 0, &ci, &enc) :
				exr_encoding_initialize(ctx, 0, &ci, &enc);
			for (int i = 0; rv == EXR_ERR_SUCCESS &&
			     i < enc.channel_count; i++) {
				exr_coding_channel_info_t *ch = &enc.channels[i];
				int k = ch->channel_name[0] == 'Z' ? 3 :
					ch->channel_name[0] == 'R' ? 0 :
					ch->channel_name[0] == 'G' ? 1 : 2;
				int bpe = k == 3 ? 4 : 2;
				size_t at = (size_t)y * cols + x;

				ch->user_data_type = k == 3 ? EXR_PIXEL_FLOAT :
							      EXR_PIXEL_HALF;
				ch->user_bytes_per_element = (int16_t)bpe;
				ch->user_pixel_stride = bpe;
				ch->user_line_stride = bpe * cols;
				ch->encode_from_ptr = k == 3 ?
					(const uint8_t *)(scan->range + at) :
					(const uint8_t *)(half + k * n + at);
			}
			if (rv == EXR_ERR_SUCCESS && !initialised) {
				rv = exr_encoding_choose_default_routines(
					ctx, 0, &enc);
				initialised = true;
			}
			if (rv == EXR_ERR_SUCCESS)
				rv = exr_encoding_run(ctx, 0, &enc);
		}
	if (initialised)
		exr_encoding_destroy(ctx, &enc);
	if (ctx && exr_finish(&ctx) != EXR_ERR_SUCCESS)
		rv = EXR_ERR_FILE_ACCESS;
	if (rv != EXR_ERR_SUCCESS) {
		fprintf(stderr, "make_seeds: %s: %s\n", path,
			exr_get_default_error_message(rv));
		failures++;
	}
	free(half);
}

static void
exr_seeds(const char *dir)
{
	static const struct {
		const char *name;
		exr_compression_t comp;
		bool tiled;
	} variants[] = {
		{ "none.exr", EXR_COMPRESSION_NONE, false },
		{ "rle.exr", EXR_COMPRESSION_RLE, false },
		{ "zips.exr", EXR_COMPRESSION_ZIPS, false },
		{ "piz.exr", EXR_COMPRESSION_PIZ, false },
		{ "pxr24.exr", EXR_COMPRESSION_PXR24, false },
		{ "b44.exr", EXR_COMPRESSION_B44, false },
		{ "tiled_zip.exr", EXR_COMPRESSION_ZIP, true },
		{ "tiled_none.exr", EXR_COMPRESSION_NONE, true },
	};
	struct om_scan *scan = small_scan(21, 19), *one = small_scan(1, 1);
	void *buf;
	size_t len;

	if (om_exr_encode(scan, "fuzz seed", &buf, &len, NULL) < 0)
		exit(1);
	put(dir, "zip.exr", buf, len);	/* what the project writes */
	free(buf);
	if (om_exr_encode(one, NULL, &buf, &len, NULL) < 0)
		exit(1);
	put(dir, "one_pixel.exr", buf, len);
	free(buf);
	for (size_t i = 0; i < sizeof(variants) / sizeof(variants[0]); i++)
		put_exr_variant(dir, variants[i].name, scan, variants[i].comp,
				variants[i].tiled);
	om_scan_destroy(scan);
	om_scan_destroy(one);
}

/* A landmark seed: one byte for the fuzz target's need level, then text. */
static void
put_landmarks(const char *dir, const char *name, enum om_landmarks_need need,
	      const struct om_landmarks *lm, const char *comment)
{
	char *text, *seed;
	size_t len;

	if (om_landmarks_format(lm, comment, &text, &len) < 0)
		exit(1);
	seed = malloc(len + 1);
	seed[0] = (char)need;
	memcpy(seed + 1, text, len);
	put(dir, name, seed, len + 1);
	free(seed);
	free(text);
}

static void
landmark_seeds(const char *dir)
{
	struct om_landmarks lm = { .kind = OM_LANDMARKS_3D };

	for (int i = 0; i < OM_LANDMARK_COUNT; i++) {
		lm.present[i] = true;
		lm.p[i][0] = -40 + 1.5 * i;
		lm.p[i][1] = 60 - 0.75 * i;
		lm.p[i][2] = 90 + 0.01 * i;
	}
	put_landmarks(dir, "all_3d.tsv", OM_NEED_ALL, &lm, "59 points, mm");
	lm.kind = OM_LANDMARKS_IMAGE;
	for (int i = 0; i < OM_LANDMARK_COUNT; i++) {
		lm.present[i] = om_landmark_is_enrolled(i);
		lm.p[i][0] = 256 + 0.5 * i;
		lm.p[i][1] = 100 + 2 * i;
		lm.p[i][2] = 0;
	}
	put_landmarks(dir, "enrolled_image.tsv", OM_NEED_ENROLLED, &lm,
		      "the 11 enrolled points\non a 512 x 450 scan");
	lm.present[OM_LM_N] = false;
	put_landmarks(dir, "subset_image.tsv", OM_NEED_NONE, &lm, NULL);
}

static void
model_seeds(const char *dir)
{
	static struct om_model m;
	char *text;
	size_t len;

	for (int i = 0; i < OM_LANDMARK_COUNT; i++)
		for (int j = 0; j < 3; j++) {
			m.neutral[i][j] = 0.01 * (i + 1) * (j + 1);
			m.sd_neutral[i][j] = 0.001 * j;
			for (int e = 0; e < OM_EXPR_COUNT; e++) {
				m.change[e][i][j] = 1e-3 * (e - 2.5) * (i % 7);
				m.sd_change[e][i][j] = 1e-4 * e;
			}
		}
	if (om_model_format(&m, "no spread", &text, &len) < 0)
		exit(1);
	put(dir, "model.tsv", text, len);
	free(text);
	m.has_sd = true;
	if (om_model_format(&m, "with spread", &text, &len) < 0)
		exit(1);
	put(dir, "model_sd.tsv", text, len);
	free(text);
}

int
main(int argc, char **argv)
{
	char dir[512];

	if (argc != 2) {
		fprintf(stderr, "usage: make_seeds CORPUS-DIR\n");
		return 2;
	}
	snprintf(dir, sizeof(dir), "%s/exr", argv[1]);
	mkdir(dir, 0777);
	exr_seeds(dir);
	snprintf(dir, sizeof(dir), "%s/landmarks", argv[1]);
	mkdir(dir, 0777);
	landmark_seeds(dir);
	snprintf(dir, sizeof(dir), "%s/model", argv[1]);
	mkdir(dir, 0777);
	model_seeds(dir);
	return failures ? 1 : 0;
}
