/* In-memory PNG encoding (clients/png_encode.h) through libpng's write
 * callbacks; libpng reports errors by longjmp, caught once here. */
#include "config.h"

#include <errno.h>
#include <png.h>
#include <setjmp.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "png_encode.h"

struct sink {
	uint8_t *data;
	size_t len, cap;
	bool oom;
};

static void
sink_write(png_structp png, png_bytep bytes, size_t n)
{
	struct sink *s = png_get_io_ptr(png);

	if (s->len + n > s->cap) {
		size_t cap = s->cap ? s->cap * 2 : 1 << 16;
		uint8_t *p;

		while (cap < s->len + n)
			cap *= 2;
		p = realloc(s->data, cap);
		if (!p) {
			s->oom = true;
			png_error(png, "out of memory");
		}
		s->data = p;
		s->cap = cap;
	}
	memcpy(s->data + s->len, bytes, n);
	s->len += n;
}

static void
sink_flush(png_structp png)
{
}

int
cli_png_encode(int width, int height, const uint8_t *rgb, void **buf,
	       size_t *len)
{
	/* set before setjmp and not changed after it, so still valid after
	 * a longjmp; the sink lives on the heap for the same reason */
	struct sink *s = calloc(1, sizeof(*s));
	png_structp png = NULL;
	png_infop info = NULL;
	uint8_t **rows = NULL;

	if (width < 1 || height < 1 || width > 1 << 16 || height > 1 << 16) {
		free(s);
		return -EINVAL;
	}
	png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
	if (png)
		info = png_create_info_struct(png);
	rows = malloc((size_t)height * sizeof(*rows));
	if (!s || !png || !info || !rows)
		goto err;
	if (setjmp(png_jmpbuf(png)))
		goto err;
	for (int r = 0; r < height; r++)
		rows[r] = (uint8_t *)rgb + (size_t)r * width * 3;
	png_set_write_fn(png, s, sink_write, sink_flush);
	png_set_IHDR(png, info, (png_uint_32)width, (png_uint_32)height, 8,
		     PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
		     PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
	/* the pixels are sRGB (glTF base colour textures must be) */
	png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
	png_set_rows(png, info, rows);
	png_write_png(png, info, PNG_TRANSFORM_IDENTITY, NULL);
	png_destroy_write_struct(&png, &info);
	free(rows);
	*buf = s->data;
	*len = s->len;
	free(s);
	return 0;
err:
	cli_error("PNG encoding failed%s", !s || s->oom ? ": out of memory" : "");
	png_destroy_write_struct(&png, &info);
	free(rows);
	if (s)
		free(s->data);
	free(s);
	return -ENOMEM;
}
