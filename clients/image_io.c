/*
 * JPEG and PNG reading (clients/image_io.h) with libjpeg and
 * libpng's simplified API. Sizes are bounded before allocating.
 */
#include "config.h"

#include <errno.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jpeglib.h>
#include <png.h>

#include "cli.h"
#include "core/import.h"
#include "image_io.h"

#define MAX_SIDE 16384

struct jpeg_fail {
	struct jpeg_error_mgr mgr;
	jmp_buf jmp;
};

static void
jpeg_fail_exit(j_common_ptr cinfo)
{
	struct jpeg_fail *f = (struct jpeg_fail *)cinfo->err;
	char msg[JMSG_LENGTH_MAX];

	cinfo->err->format_message(cinfo, msg);
	cli_error("JPEG: %s", msg);
	longjmp(f->jmp, 1);
}

static int
read_jpeg(FILE *fp, const char *path, struct cli_image *img)
{
	struct jpeg_decompress_struct cinfo;
	struct jpeg_fail fail;
	uint8_t *volatile rgb = NULL;

	cinfo.err = jpeg_std_error(&fail.mgr);
	fail.mgr.error_exit = jpeg_fail_exit;
	if (setjmp(fail.jmp)) {
		jpeg_destroy_decompress(&cinfo);
		free(rgb);
		cli_error("%s: cannot decode JPEG", path);
		return -EINVAL;
	}
	jpeg_create_decompress(&cinfo);
	jpeg_stdio_src(&cinfo, fp);
	jpeg_read_header(&cinfo, TRUE);
	cinfo.out_color_space = JCS_RGB;
	jpeg_start_decompress(&cinfo);
	if (cinfo.output_width > MAX_SIDE || cinfo.output_height > MAX_SIDE ||
	    cinfo.output_components != 3) {
		cli_error("%s: %ux%u JPEG is not a usable texture", path,
			  cinfo.output_width, cinfo.output_height);
		jpeg_destroy_decompress(&cinfo);
		return -EINVAL;
	}
	rgb = malloc((size_t)cinfo.output_width * cinfo.output_height * 3);
	if (!rgb) {
		jpeg_destroy_decompress(&cinfo);
		return -ENOMEM;
	}
	while (cinfo.output_scanline < cinfo.output_height) {
		JSAMPROW row = rgb + (size_t)cinfo.output_scanline *
				      cinfo.output_width * 3;

		jpeg_read_scanlines(&cinfo, &row, 1);
	}
	jpeg_finish_decompress(&cinfo);
	img->width = (int)cinfo.output_width;
	img->height = (int)cinfo.output_height;
	jpeg_destroy_decompress(&cinfo);
	img->rgb = rgb;
	return 0;
}

static int
read_png(const char *path, struct cli_image *img)
{
	png_image png;
	uint8_t *rgb;

	memset(&png, 0, sizeof(png));
	png.version = PNG_IMAGE_VERSION;
	if (!png_image_begin_read_from_file(&png, path)) {
		cli_error("%s: PNG: %s", path, png.message);
		return -EINVAL;
	}
	if (png.width > MAX_SIDE || png.height > MAX_SIDE) {
		cli_error("%s: %ux%u PNG is too big", path, png.width,
			  png.height);
		png_image_free(&png);
		return -EINVAL;
	}
	png.format = PNG_FORMAT_RGB;
	rgb = malloc(PNG_IMAGE_SIZE(png));
	if (!rgb) {
		png_image_free(&png);
		return -ENOMEM;
	}
	if (!png_image_finish_read(&png, NULL, rgb, 0, NULL)) {
		cli_error("%s: PNG: %s", path, png.message);
		free(rgb);
		return -EINVAL;
	}
	img->width = (int)png.width;
	img->height = (int)png.height;
	img->rgb = rgb;
	return 0;
}

int
cli_image_read(const char *path, struct cli_image *img)
{
	unsigned char magic[8] = { 0 };
	FILE *fp = fopen(path, "rb");
	int ret;

	if (!fp) {
		ret = -errno;
		cli_error("%s: %s", path, strerror(errno));
		return ret;
	}
	if (fread(magic, 1, sizeof(magic), fp) < 3) {
		fclose(fp);
		cli_error("%s: too short for an image", path);
		return -EINVAL;
	}
	rewind(fp);
	if (magic[0] == 0xff && magic[1] == 0xd8) {
		ret = read_jpeg(fp, path, img);
	} else if (!png_sig_cmp(magic, 0, 8)) {
		ret = read_png(path, img);
	} else {
		cli_error("%s: neither JPEG nor PNG", path);
		ret = -EINVAL;
	}
	fclose(fp);
	return ret;
}

int
cli_texture_read(const char *path, struct cli_image *img,
		 struct om_import_texture *tex, struct om_import_params *params)
{
	int ret = cli_image_read(path, img);

	if (ret < 0)
		return ret;
	tex->width = img->width;
	tex->height = img->height;
	tex->rgb = img->rgb;
	params->texture = tex;
	return 0;
}
