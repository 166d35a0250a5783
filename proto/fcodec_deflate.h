/*
 * The residuals' one-pass deflate and Adler-32 (fcodec_deflate.c): the
 * lowest layer of the frame codec, used by fcodec.c's range coder.
 */
#ifndef OM_FCODEC_DEFLATE_H
#define OM_FCODEC_DEFLATE_H

#include <stddef.h>
#include <stdint.h>

#include "core/kernel.h"

/*
 * A zlib stream (RFC 1950) of the n bytes `in`: literals and distance-1
 * matches (runs) in dynamic-Huffman blocks, as zlib's Z_RLE codes them, in
 * under half its time. For a delta's residuals, mostly 0 and +-1. Our own
 * because the libraries are slower on them: on the demo's 230 KB deltas
 * 0.5-0.6 ms against 1.5 for zlib's Z_RLE and 1.07 for Debian's
 * libdeflate at level 1 (same data, one run); any inflate reads it
 * (fuzz_deflate checks against zlib's). The
 * same bytes with either kernel (AVX2 when the CPU has it and the kernel
 * allows). *out malloc'd (caller frees), *len its length. 0 or -ENOMEM.
 */
int om_fcodec_rle_deflate(const uint8_t *in, size_t n, enum om_kernel kernel,
			  uint8_t **out, size_t *len);

/*
 * Adler-32 of n bytes continuing from `adler` (1 to start), as zlib's
 * adler32_z (OM_KERNEL_PORTABLE calls it); AVX2 when the CPU has it and
 * the kernel allows.
 */
uint32_t om_fcodec_adler32(uint32_t adler, const uint8_t *p, size_t n,
			   enum om_kernel kernel);

#endif
