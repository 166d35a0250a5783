/*
 * Scans as OpenEXR (core/exr.h) through OpenEXR's C API, OpenEXRCore, on
 * memory buffers: a custom read_fn serves the decoder from the caller's bytes
 * and a custom write_fn grows a malloc'd buffer, so the server's store can do
 * its own I/O. The path helpers are thin wrappers for the command line.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <openexr.h>
/*
 * OpenEXRCore exports no half <-> float conversion (its own lives in an
 * internal header), but Imath's half.h provides C functions for exactly
 * this, with round-to-nearest-even, and OpenEXR already links Imath.
 */
#include <Imath/half.h>

#include "core/exr.h"
#include "core/file.h"

#define ATTR_PITCH "omoteRowPitch"
#define ATTR_TOP_Y "omoteTopY"
#define ATTR_CREDIT "omoteCredit"

/* The state behind read_fn / write_fn / the error handler of one context. */
struct mem_io {
	const uint8_t *rbuf;	/* decoding: the caller's bytes */
	size_t rlen;
	uint8_t *wbuf;		/* encoding: malloc'd, grows */
	size_t wlen, wcap;
	bool nomem;
	char msg[256];		/* the library's last error message */
};

static void
capture_error(exr_const_context_t ctx, exr_result_t code, const char *msg)
{
	void *ud = NULL;
	struct mem_io *io;

	if (exr_get_user_data(ctx, &ud) != EXR_ERR_SUCCESS || !ud)
		return;
	io = ud;
	snprintf(io->msg, sizeof(io->msg), "%s", msg ? msg :
		 exr_get_default_error_message(code));
}

static int64_t
mem_read(exr_const_context_t ctx, void *ud, void *buf, uint64_t sz,
	 uint64_t offset, exr_stream_error_func_ptr_t error_cb)
{
	struct mem_io *io = ud;
	uint64_t n;

	if (offset >= io->rlen)
		return 0;	/* a short read: the library reports it */
	n = io->rlen - offset;
	if (n > sz)
		n = sz;
	memcpy(buf, io->rbuf + offset, n);
	return (int64_t)n;
}

static int64_t
mem_size(exr_const_context_t ctx, void *ud)
{
	struct mem_io *io = ud;

	return (int64_t)io->rlen;
}

/* The library seeks back to write the chunk offset table: writes may land
 * anywhere, so the buffer grows to cover offset + sz. */
static int64_t
mem_write(exr_const_context_t ctx, void *ud, const void *buf, uint64_t sz,
	  uint64_t offset, exr_stream_error_func_ptr_t error_cb)
{
	struct mem_io *io = ud;
	uint64_t end = offset + sz;

	if (end > io->wcap) {
		size_t cap = io->wcap ? io->wcap : 65536;
		uint8_t *p;

		while (cap < end)
			cap *= 2;
		p = realloc(io->wbuf, cap);
		if (!p) {
			io->nomem = true;
			return error_cb(ctx, EXR_ERR_OUT_OF_MEMORY,
					"out of memory");
		}
		memset(p + io->wcap, 0, cap - io->wcap);
		io->wbuf = p;
		io->wcap = cap;
	}
	memcpy(io->wbuf + offset, buf, sz);
	if (end > io->wlen)
		io->wlen = end;
	return (int64_t)sz;
}

static const char *
lib_msg(const struct mem_io *io, exr_result_t rv)
{
	return io->msg[0] ? io->msg : exr_get_default_error_message(rv);
}

static const char *
type_name(exr_pixel_type_t t)
{
	switch (t) {
	case EXR_PIXEL_UINT:
		return "uint";
	case EXR_PIXEL_HALF:
		return "half";
	case EXR_PIXEL_FLOAT:
		return "float";
	default:
		return "unknown";
	}
}

/*
 * One channel to decode or encode, in the file's own type: cols * rows
 * samples, row-major. Decoding writes through `data`.
 */
struct plane {
	const char *name;
	exr_pixel_type_t type;
	const uint8_t *data;
};

/*
 * Points the pipeline's channels at the planes for the chunk at (x0, y0)
 * (relative to the data window); channels without a plane are skipped.
 */
static void
point_channels(exr_coding_channel_info_t *chs, int nch,
	       const struct plane *planes, int np, int cols, int x0, int y0,
	       bool decoding)
{
	for (int i = 0; i < nch; i++) {
		exr_coding_channel_info_t *ch = &chs[i];

		if (decoding)
			ch->decode_to_ptr = NULL;
		for (int k = 0; k < np; k++) {
			int bpe = planes[k].type == EXR_PIXEL_HALF ? 2 : 4;
			const uint8_t *p = planes[k].data +
				((size_t)y0 * (size_t)cols + (size_t)x0) *
				(size_t)bpe;

			if (strcmp(ch->channel_name, planes[k].name))
				continue;
			ch->user_data_type = (uint16_t)planes[k].type;
			ch->user_bytes_per_element = (int16_t)bpe;
			ch->user_pixel_stride = bpe;
			ch->user_line_stride = bpe * cols;
			if (decoding)
				ch->decode_to_ptr = (uint8_t *)p;
			else
				ch->encode_from_ptr = p;
		}
	}
}

/*
 * Decodes one chunk (a block of scanlines or one tile) into the planes.
 * x0, y0 are the chunk's position relative to the data window.
 */
static exr_result_t
decode_chunk(exr_const_context_t ctx, exr_decode_pipeline_t *dec,
	     bool *initialised, const exr_chunk_info_t *ci, int x0, int y0,
	     int cols, struct plane *planes, int nplanes)
{
	exr_result_t rv;

	rv = *initialised ? exr_decoding_update(ctx, 0, ci, dec) :
			    exr_decoding_initialize(ctx, 0, ci, dec);
	if (rv != EXR_ERR_SUCCESS)
		return rv;
	point_channels(dec->channels, dec->channel_count, planes, nplanes, cols,
		       x0, y0, true);
	if (!*initialised) {
		rv = exr_decoding_choose_default_routines(ctx, 0, dec);
		if (rv != EXR_ERR_SUCCESS)
			return rv;
		*initialised = true;
	}
	return exr_decoding_run(ctx, 0, dec);
}

/* Reads every chunk of part 0 (scanline, or level 0 of a tiled part). */
static int
decode_pixels(exr_const_context_t ctx, exr_storage_t storage,
	      const exr_attr_box2i_t *dw, int cols, int rows,
	      struct plane *planes, int nplanes, const char *source,
	      struct mem_io *io, const struct om_log *log)
{
	exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
	bool initialised = false;
	exr_chunk_info_t ci;
	exr_result_t rv = EXR_ERR_SUCCESS;
	int where = 0;

	if (storage == EXR_STORAGE_SCANLINE) {
		int32_t lines;

		rv = exr_get_scanlines_per_chunk(ctx, 0, &lines);
		for (int y = 0; rv == EXR_ERR_SUCCESS && y < rows;
		     y += lines) {
			where = y;
			rv = exr_read_scanline_chunk_info(ctx, 0, dw->min.y + y,
							  &ci);
			if (rv == EXR_ERR_SUCCESS)
				rv = decode_chunk(ctx, &dec, &initialised, &ci,
						  0, ci.start_y - dw->min.y,
						  cols, planes, nplanes);
		}
	} else {
		int32_t tw, th;

		rv = exr_get_tile_sizes(ctx, 0, 0, 0, &tw, &th);
		for (int ty = 0; rv == EXR_ERR_SUCCESS && ty * th < rows;
		     ty++)
			for (int tx = 0; rv == EXR_ERR_SUCCESS &&
			     tx * tw < cols; tx++) {
				where = ty * th;
				rv = exr_read_tile_chunk_info(ctx, 0, tx, ty, 0,
							      0, &ci);
				/* positions from the tile grid: start_x/y of
				 * tiles are not data-window coordinates */
				if (rv == EXR_ERR_SUCCESS)
					rv = decode_chunk(ctx, &dec,
							  &initialised, &ci,
							  tx * tw, ty * th,
							  cols, planes,
							  nplanes);
			}
	}
	exr_decoding_destroy(ctx, &dec);
	if (rv == EXR_ERR_OUT_OF_MEMORY)
		return -ENOMEM;
	if (rv != EXR_ERR_SUCCESS) {
		om_log_error(log, "%s: truncated or corrupt pixel data "
			     "(at row %d): %s", source, where, lib_msg(io, rv));
		return -EINVAL;
	}
	return 0;
}

/*
 * A float attribute. Missing: *out keeps its default and 0 is returned
 * unless `required`. Present with another type, or not finite: -EINVAL.
 */
static int
get_float_attr(exr_const_context_t ctx, const char *name, bool required,
	       double *out, const char *source, const struct om_log *log)
{
	const exr_attribute_t *attr = NULL;
	exr_result_t rv;

	rv = exr_get_attribute_by_name(ctx, 0, name, &attr);
	if (rv == EXR_ERR_NO_ATTR_BY_NAME || !attr) {
		if (!required)
			return 0;
		om_log_error(log, "%s: attribute %s: missing (a scan needs "
			     "its row pitch in mm)", source, name);
		return -EINVAL;
	}
	if (attr->type != EXR_ATTR_FLOAT) {
		om_log_error(log, "%s: attribute %s: type %s, expected float",
			     source, name, attr->type_name);
		return -EINVAL;
	}
	if (!isfinite(attr->f)) {
		om_log_error(log, "%s: attribute %s: not a finite number",
			     source, name);
		return -EINVAL;
	}
	*out = attr->f;
	return 0;
}

/* Starts a read context on `len` bytes, after checking the magic number;
 * a NULL *name (the file's, for messages) becomes "<exr>". */
static int
open_read(const void *buf, size_t len, const char **name, struct mem_io *io,
	  exr_context_t *ctx, const struct om_log *log)
{
	static const uint8_t magic[4] = { 0x76, 0x2f, 0x31, 0x01 };
	exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
	const char *source = *name ? *name : (*name = "<exr>");
	exr_result_t rv;

	*io = (struct mem_io){ .rbuf = buf, .rlen = len };
	*ctx = NULL;
	if (len < sizeof(magic) || memcmp(buf, magic, sizeof(magic))) {
		om_log_error(log, "%s: not an OpenEXR file (no EXR magic "
			     "number)", source);
		return -EINVAL;
	}
	init.user_data = io;
	init.read_fn = mem_read;
	init.size_fn = mem_size;
	init.error_handler_fn = capture_error;
	rv = exr_start_read(ctx, source, &init);
	if (rv != EXR_ERR_SUCCESS) {
		om_log_error(log, "%s: truncated or corrupt EXR header: %s",
			     source, lib_msg(io, rv));
		if (*ctx)
			exr_finish(ctx);
		*ctx = NULL;
		return rv == EXR_ERR_OUT_OF_MEMORY ? -ENOMEM : -EINVAL;
	}
	return 0;
}

int
om_exr_decode_credit(const void *buf, size_t len, const char *source,
		     char **credit, const struct om_log *log)
{
	const exr_attribute_t *attr = NULL;
	struct mem_io io;
	exr_context_t ctx;
	char *s = NULL;
	int ret;

	ret = open_read(buf, len, &source, &io, &ctx, log);
	if (ret < 0)
		return ret;
	if (exr_get_attribute_by_name(ctx, 0, ATTR_CREDIT, &attr) ==
	    EXR_ERR_SUCCESS && attr && attr->type == EXR_ATTR_STRING) {
		s = strndup(attr->string->str, (size_t)attr->string->length);
		if (!s)
			ret = -ENOMEM;
	}
	exr_finish(&ctx);
	if (ret == 0)
		*credit = s;
	return ret;
}

int
om_exr_decode(const void *buf, size_t len, const char *source,
	      struct om_scan **out, const struct om_log *log)
{
	static const char *const names[4] = { "Z", "R", "G", "B" };
	static const exr_pixel_type_t want[4] = {
		EXR_PIXEL_FLOAT, EXR_PIXEL_HALF, EXR_PIXEL_HALF, EXR_PIXEL_HALF
	};
	struct mem_io io;
	exr_context_t ctx = NULL;
	const exr_attr_chlist_t *chl;
	exr_attr_box2i_t dw;
	exr_storage_t storage;
	struct om_scan *scan = NULL;
	struct plane planes[4];
	uint16_t *half_rgb = NULL;
	double pitch = 0, top_y = 0;
	int64_t w, h;
	int parts, ret;
	size_t n;

	ret = open_read(buf, len, &source, &io, &ctx, log);
	if (ret < 0)
		return ret;
	ret = -EINVAL;
	if (exr_get_count(ctx, &parts) != EXR_ERR_SUCCESS || parts != 1) {
		om_log_error(log, "%s: %d parts; a scan is a one-part EXR file",
			     source, parts);
		goto err;
	}
	if (exr_get_storage(ctx, 0, &storage) != EXR_ERR_SUCCESS ||
	    (storage != EXR_STORAGE_SCANLINE &&
	     storage != EXR_STORAGE_TILED)) {
		om_log_error(log, "%s: deep EXR data; a scan is a flat image",
			     source);
		goto err;
	}
	if (exr_get_data_window(ctx, 0, &dw) != EXR_ERR_SUCCESS) {
		om_log_error(log, "%s: no data window", source);
		goto err;
	}
	w = (int64_t)dw.max.x - dw.min.x + 1;
	h = (int64_t)dw.max.y - dw.min.y + 1;
	if (w < 1 || h < 1 || w > OM_SCAN_MAX_COLS || h > OM_SCAN_MAX_ROWS) {
		om_log_error(log, "%s: absurd dimensions %lld x %lld (a scan "
			     "has 1 .. %d columns and 1 .. %d rows)", source,
			     (long long)w, (long long)h, OM_SCAN_MAX_COLS,
			     OM_SCAN_MAX_ROWS);
		goto err;
	}
	/* before a byte is allocated or decoded: a decompression bomb */
	if (w * h > OM_SCAN_MAX_PIXELS) {
		om_log_error(log, "%s: %lld x %lld = %lld pixels; a scan has "
			     "at most %d (OM_SCAN_MAX_PIXELS)", source,
			     (long long)w, (long long)h, (long long)(w * h),
			     OM_SCAN_MAX_PIXELS);
		goto err;
	}
	if (exr_get_channels(ctx, 0, &chl) != EXR_ERR_SUCCESS) {
		om_log_error(log, "%s: no channel list", source);
		goto err;
	}
	for (int k = 0; k < 4; k++) {
		const exr_attr_chlist_entry_t *e = NULL;

		for (int i = 0; i < chl->num_channels; i++)
			if (!strcmp(chl->entries[i].name.str, names[k]))
				e = &chl->entries[i];
		if (!e) {
			om_log_error(log, "%s: channel %s: missing (a scan has "
				     "Z float, R G B half)", source, names[k]);
			goto err;
		}
		if (e->pixel_type != want[k]) {
			om_log_error(log, "%s: channel %s: type %s, expected %s",
				     source, names[k],
				     type_name(e->pixel_type),
				     type_name(want[k]));
			goto err;
		}
		if (e->x_sampling != 1 || e->y_sampling != 1) {
			om_log_error(log, "%s: channel %s: subsampled %d x %d; "
				     "a scan has full-resolution channels",
				     source, names[k], e->x_sampling,
				     e->y_sampling);
			goto err;
		}
	}
	/* The pitch places rows in millimetres: without it every height is
	 * a guess, so it is required. omoteTopY only shifts the head, which
	 * the head frame ignores: missing means 0. */
	if (get_float_attr(ctx, ATTR_PITCH, true, &pitch, source, log) < 0 ||
	    get_float_attr(ctx, ATTR_TOP_Y, false, &top_y, source, log) < 0)
		goto err;
	if (!(pitch >= OM_SCAN_MIN_PITCH && pitch <= OM_SCAN_MAX_PITCH)) {
		om_log_error(log, "%s: attribute %s: %.3g mm; a head's row "
			     "pitch is %g .. %g mm", source, ATTR_PITCH, pitch,
			     OM_SCAN_MIN_PITCH, OM_SCAN_MAX_PITCH);
		goto err;
	}
	if (fabs(top_y) > OM_SCAN_MAX_MM) {
		om_log_error(log, "%s: attribute %s: %.3g mm; a head's top is "
			     "within %g mm of the origin", source, ATTR_TOP_Y,
			     top_y, OM_SCAN_MAX_MM);
		goto err;
	}

	ret = om_scan_create((int)w, (int)h, &scan);
	if (ret < 0)
		goto err;
	scan->pitch = pitch;
	scan->top_y = top_y;
	n = (size_t)w * (size_t)h;
	half_rgb = calloc(n * 3, sizeof(*half_rgb));
	if (!half_rgb) {
		ret = -ENOMEM;
		goto err;
	}
	planes[0] = (struct plane){ "Z", EXR_PIXEL_FLOAT,
				    (const uint8_t *)scan->range };
	for (int k = 0; k < 3; k++)
		planes[1 + k] = (struct plane){ names[1 + k], EXR_PIXEL_HALF,
						(const uint8_t *)(half_rgb + k * n) };
	ret = decode_pixels(ctx, storage, &dw, (int)w, (int)h, planes, 4,
			    source, &io, log);
	if (ret < 0)
		goto err;
	for (size_t i = 0; i < n; i++)
		if (isfinite(scan->range[i]) &&
		    scan->range[i] > OM_SCAN_MAX_MM) {
			om_log_error(log, "%s: channel Z: %.3g mm at column %zu "
				     "row %zu; a range is within %g mm of the "
				     "axis (<= 0 or not finite: no data)",
				     source, (double)scan->range[i],
				     i % (size_t)w, i / (size_t)w,
				     OM_SCAN_MAX_MM);
			ret = -EINVAL;
			goto err;
		}
	for (size_t i = 0; i < n; i++)
		for (int k = 0; k < 3; k++)
			scan->rgb[i * 3 + k] =
				imath_half_to_float(half_rgb[k * n + i]);
	free(half_rgb);
	exr_finish(&ctx);
	*out = scan;
	return 0;
err:
	free(half_rgb);
	om_scan_destroy(scan);
	if (ctx)
		exr_finish(&ctx);
	return ret;
}

/*
 * OpenEXRCore 3.1.5 keeps a ZIP chunk whose compressed size comes out
 * exactly equal to its raw size, but in the format equal sizes mean "stored
 * raw", so every reader (the C++ library too) scrambles that chunk's pixels.
 * Found by tests/fuzz/fuzz_exr (a 3-row last chunk). Such a chunk is stored
 * raw instead: the library's compressor, then this check.
 */
struct compress_guard {
	exr_result_t (*lib_compress)(exr_encode_pipeline_t *enc);
};

static exr_result_t
compress_unambiguous(exr_encode_pipeline_t *enc)
{
	const struct compress_guard *g = enc->encoding_user_data;
	exr_result_t rv = g->lib_compress(enc);

	if (rv == EXR_ERR_SUCCESS && enc->compressed_buffer &&
	    enc->compressed_buffer != enc->packed_buffer &&
	    enc->compressed_bytes == enc->packed_bytes)
		memcpy(enc->compressed_buffer, enc->packed_buffer,
		       enc->packed_bytes);
	return rv;
}

static int
set_float_attr(exr_context_t ctx, const char *name, double v)
{
	return exr_attr_set_float(ctx, 0, name, (float)v);
}

/*
 * Encodes a one-part scanline EXR (ZIP, lossless) to a malloc'd buffer.
 * `scan` (may be NULL) supplies the geometry attributes.
 */
static int
encode_planes(int cols, int rows, const struct plane *planes, int np,
	      const struct om_scan *scan, const char *credit, void **buf,
	      size_t *len, const struct om_log *log)
{
	exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
	exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
	struct mem_io io = { 0 };
	struct compress_guard guard = { NULL };
	exr_context_t ctx = NULL;
	exr_chunk_info_t ci;
	bool initialised = false;
	int32_t lines;
	int part, ret = -EIO;
	exr_result_t rv;

	init.user_data = &io;
	init.write_fn = mem_write;
	init.error_handler_fn = capture_error;
	rv = exr_start_write(&ctx, "<memory>", EXR_WRITE_FILE_DIRECTLY, &init);
	if (rv == EXR_ERR_SUCCESS)
		rv = exr_add_part(ctx, NULL, EXR_STORAGE_SCANLINE, &part);
	if (rv == EXR_ERR_SUCCESS)
		rv = exr_initialize_required_attr_simple(ctx, 0, cols, rows,
							 EXR_COMPRESSION_ZIP);
	for (int k = 0; rv == EXR_ERR_SUCCESS && k < np; k++)
		rv = exr_add_channel(ctx, 0, planes[k].name, planes[k].type,
				     EXR_PERCEPTUALLY_LINEAR, 1, 1);
	if (rv == EXR_ERR_SUCCESS && scan)
		rv = set_float_attr(ctx, ATTR_PITCH, scan->pitch);
	if (rv == EXR_ERR_SUCCESS && scan)
		rv = set_float_attr(ctx, ATTR_TOP_Y, scan->top_y);
	if (rv == EXR_ERR_SUCCESS && credit)
		rv = exr_attr_set_string(ctx, 0, ATTR_CREDIT, credit);
	if (rv == EXR_ERR_SUCCESS)
		rv = exr_write_header(ctx);
	if (rv == EXR_ERR_SUCCESS)
		rv = exr_get_scanlines_per_chunk(ctx, 0, &lines);
	for (int y = 0; rv == EXR_ERR_SUCCESS && y < rows; y += lines) {
		rv = exr_write_scanline_chunk_info(ctx, 0, y, &ci);
		if (rv != EXR_ERR_SUCCESS)
			break;
		rv = initialised ? exr_encoding_update(ctx, 0, &ci, &enc) :
				   exr_encoding_initialize(ctx, 0, &ci, &enc);
		if (rv != EXR_ERR_SUCCESS)
			break;
		point_channels(enc.channels, enc.channel_count, planes, np,
			       cols, 0, y, false);
		if (!initialised) {
			rv = exr_encoding_choose_default_routines(ctx, 0,
								  &enc);
			if (rv != EXR_ERR_SUCCESS)
				break;
			if (enc.compress_fn) {
				guard.lib_compress = enc.compress_fn;
				enc.compress_fn = compress_unambiguous;
				enc.encoding_user_data = &guard;
			}
			initialised = true;
		}
		rv = exr_encoding_run(ctx, 0, &enc);
	}
	if (initialised)
		exr_encoding_destroy(ctx, &enc);
	if (rv == EXR_ERR_SUCCESS) {
		rv = exr_finish(&ctx);	/* writes the chunk offset table */
		ctx = NULL;
	}
	if (rv != EXR_ERR_SUCCESS || io.nomem) {
		ret = io.nomem || rv == EXR_ERR_OUT_OF_MEMORY ? -ENOMEM : -EIO;
		om_log_error(log, "EXR encoding failed: %s", lib_msg(&io, rv));
		goto err;
	}
	*buf = io.wbuf;
	*len = io.wlen;
	return 0;
err:
	if (ctx)
		exr_finish(&ctx);
	free(io.wbuf);
	return ret;
}

int
om_exr_encode(const struct om_scan *scan, const char *credit, void **buf,
	      size_t *len, const struct om_log *log)
{
	size_t n = (size_t)scan->cols * (size_t)scan->rows;
	struct plane planes[4];
	uint16_t *half_rgb;
	int ret;

	half_rgb = malloc(n * 3 * sizeof(*half_rgb));
	if (!half_rgb)
		return -ENOMEM;
	for (size_t i = 0; i < n; i++)
		for (int k = 0; k < 3; k++)
			half_rgb[k * n + i] =
				imath_float_to_half(scan->rgb[i * 3 + k]);
	planes[0] = (struct plane){ "Z", EXR_PIXEL_FLOAT,
					(const uint8_t *)scan->range };
	planes[1] = (struct plane){ "R", EXR_PIXEL_HALF,
					(const uint8_t *)half_rgb };
	planes[2] = (struct plane){ "G", EXR_PIXEL_HALF,
					(const uint8_t *)(half_rgb + n) };
	planes[3] = (struct plane){ "B", EXR_PIXEL_HALF,
					(const uint8_t *)(half_rgb + 2 * n) };
	ret = encode_planes(scan->cols, scan->rows, planes, 4, scan, credit,
			    buf, len, log);
	free(half_rgb);
	return ret;
}

int
om_exr_read_file(const char *path, struct om_scan **out,
		 const struct om_log *log)
{
	char *buf = NULL;
	size_t len = 0;
	int ret;

	ret = om_file_read(path, SIZE_MAX, &buf, &len, log);
	if (ret < 0)
		return ret;
	ret = om_exr_decode(buf, len, path, out, log);
	free(buf);
	return ret;
}

int
om_exr_write_file(const char *path, const struct om_scan *scan,
		  const char *credit, const struct om_log *log)
{
	void *buf = NULL;
	size_t len = 0;
	int ret;

	ret = om_exr_encode(scan, credit, &buf, &len, log);
	if (ret < 0)
		return ret;
	ret = om_file_write(path, buf, len, log);
	free(buf);
	return ret;
}

int
om_exr_write_channels(const char *path, int cols, int rows, int nch,
		      const char *const names[], const float *const planes[],
		      const struct om_log *log)
{
	struct plane *op;
	void *buf = NULL;
	size_t len = 0;
	int ret;

	if (cols < 1 || rows < 1 || nch < 1 || nch > 64) {
		om_log_error(log, "%s: %d channels of %d x %d: nothing sensible "
			     "to write", path, nch, cols, rows);
		return -EINVAL;
	}
	op = calloc((size_t)nch, sizeof(*op));
	if (!op)
		return -ENOMEM;
	for (int k = 0; k < nch; k++)
		op[k] = (struct plane){ names[k], EXR_PIXEL_FLOAT,
					    (const uint8_t *)planes[k] };
	ret = encode_planes(cols, rows, op, nch, NULL, NULL, &buf, &len, log);
	free(op);
	if (ret < 0)
		return ret;
	ret = om_file_write(path, buf, len, log);
	free(buf);
	return ret;
}
