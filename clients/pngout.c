/* PNG output through libpng (clients/pngout.h). */
#include "config.h"

#include <errno.h>
#include <png.h>
#include <stdio.h>

#include "cli.h"
#include "pngout.h"

int
pngout_write(const char *path, int width, int height, const uint8_t *rgb)
{
	png_image img = { .version = PNG_IMAGE_VERSION };

	img.width = (png_uint_32)width;
	img.height = (png_uint_32)height;
	img.format = PNG_FORMAT_RGB;
	if (!png_image_write_to_file(&img, path, 0, rgb, width * 3, NULL)) {
		cli_error("%s: %s", path, img.message);
		return -EIO;
	}
	return 0;
}
