/* PNG writing with libpng (clients/png_io.h). */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "png_io.h"

uint8_t
png_srgb8(float linear)
{
	double v = linear > 1 ? 1 : linear > 0 ? linear : 0;

	v = v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1 / 2.4) - 0.055;
	return (uint8_t)lround(v * 255);
}

int
png_write_rgb(const char *path, int w, int h, const uint8_t *rgb)
{
	png_image img;

	memset(&img, 0, sizeof(img));
	img.version = PNG_IMAGE_VERSION;
	img.width = (png_uint_32)w;
	img.height = (png_uint_32)h;
	img.format = PNG_FORMAT_RGB;
	/* the simplified API writes sRGB, tags it and checks every call */
	if (!png_image_write_to_file(&img, path, 0, rgb, w * 3, NULL)) {
		cli_error("%s: cannot write PNG: %s", path, img.message);
		png_image_free(&img);
		return -EIO;
	}
	return 0;
}
