/*
 * jpeg_decode IN.jpg OUT.rgb: decodes a JPEG with libjpeg (not omote's
 * decoder) to raw 8-bit RGB and prints "WIDTH HEIGHT COMPONENTS
 * PROGRESSIVE": the integration test's independent check of FRAME_PACKED
 * colour (Debian's Python has no JPEG module).
 */
#include "config.h"

#include <stdio.h>
#include <stdlib.h>

#include <jpeglib.h>

int
main(int argc, char **argv)
{
	struct jpeg_decompress_struct ci;
	struct jpeg_error_mgr err;
	FILE *in, *out;
	unsigned char *row;

	if (argc != 3 || !(in = fopen(argv[1], "rb")) ||
	    !(out = fopen(argv[2], "wb"))) {
		fprintf(stderr, "usage: jpeg_decode IN.jpg OUT.rgb\n");
		return 2;
	}
	ci.err = jpeg_std_error(&err);	/* errors exit with a message */
	jpeg_create_decompress(&ci);
	jpeg_stdio_src(&ci, in);
	jpeg_read_header(&ci, TRUE);
	printf("%u %u %d %d\n", ci.image_width, ci.image_height,
	       ci.num_components, (int)ci.progressive_mode);
	ci.out_color_space = JCS_RGB;
	jpeg_start_decompress(&ci);
	row = malloc((size_t)ci.output_width * 3);
	while (row && ci.output_scanline < ci.output_height) {
		jpeg_read_scanlines(&ci, &row, 1);
		fwrite(row, 3, ci.output_width, out);
	}
	jpeg_finish_decompress(&ci);
	jpeg_destroy_decompress(&ci);
	free(row);
	fclose(in);
	return fclose(out) == 0 && err.num_warnings == 0 ? 0 : 1;
}
