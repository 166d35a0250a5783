/*
 * FRAME_PACKED's range: the deflate of a delta's residuals (zlib format),
 * coded here rather than by zlib, and its Adler-32.
 */
#include "config.h"

#include <errno.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include <immintrin.h>
#include <zlib.h>

#include "fcodec_deflate.h"

/*
 * A delta's residuals are mostly 0 and +-1 in short runs, and with the
 * full-grid warp the whole picture changes a little each frame: 230 KB of
 * them on the demo avatar, on which zlib's Z_RLE spends about 1.5 ms (20
 * cycles a byte). The same kind of stream, literals and distance-1 matches
 * in dynamic-Huffman blocks, is coded here in one pass to tokens and one to
 * bits: any inflate reads it (RFC 1950 and 1951).
 */

/* Deflate's length codes 257..285: first length and extra bits. */
static const uint16_t len_base[29] = {
	3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51,
	59, 67, 83, 99, 115, 131, 163, 195, 227, 258,
};
static const uint8_t len_extra[29] = {
	0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4,
	4, 5, 5, 5, 5, 0,
};

/* Order of the code-length code's lengths in the block header. */
static const uint8_t clen_order[19] = {
	16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15,
};

/* Symbols per block: a block's code follows the statistics of its part,
 * like zlib's (memLevel 8) but four times the size, fewer headers. */
#define RLE_BLOCK 65536

struct bits {
	uint8_t *p;
	uint64_t buf;
	int n;
};

/* Appends the k <= 32 low bits of v, least significant first. */
static inline void
put_bits(struct bits *b, uint32_t v, int k)
{
	b->buf |= (uint64_t)v << b->n;
	b->n += k;
	if (b->n >= 32) {
		for (int i = 0; i < 4; i++)
			b->p[i] = (uint8_t)(b->buf >> 8 * i);
		b->p += 4;
		b->buf >>= 32;
		b->n -= 32;
	}
}

static void
flush_bits(struct bits *b)
{
	while (b->n > 0) {
		*b->p++ = (uint8_t)b->buf;
		b->buf >>= 8;
		b->n -= 8;
	}
	b->n = 0;
}

/*
 * Huffman code lengths <= limit for the n symbols' frequencies, at least
 * two of them nonzero; unused symbols get 0. Too long a code halves the
 * frequencies (keeping them nonzero) and builds again: rare, and costs
 * little size.
 */
static void
huff_lengths(const uint32_t *freq, int n, int limit, uint8_t *len)
{
	uint32_t f[320];
	uint64_t w[640];
	int sym[320], parent[640], depth[640], m = 0;

	for (int s = 0; s < n; s++) {
		f[s] = freq[s];
		len[s] = 0;
		if (freq[s])
			sym[m++] = s;
	}
	for (;;) {
		int leaf = 0, node = m, next = m, max = 0;

		/* insertion sort by frequency: m <= 286, mostly few */
		for (int i = 1; i < m; i++) {
			int s = sym[i], j = i;

			for (; j > 0 && f[sym[j - 1]] > f[s]; j--)
				sym[j] = sym[j - 1];
			sym[j] = s;
		}
		for (int i = 0; i < m; i++)
			w[i] = f[sym[i]];
		/* two queues: leaves in order, and nodes as they are made */
		while (next < 2 * m - 1) {
			int a[2];

			for (int k = 0; k < 2; k++)
				a[k] = leaf < m && (node >= next ||
						    w[leaf] <= w[node]) ?
					leaf++ : node++;
			w[next] = w[a[0]] + w[a[1]];
			parent[a[0]] = parent[a[1]] = next++;
		}
		depth[2 * m - 2] = 0;
		for (int i = 2 * m - 3; i >= 0; i--) {
			depth[i] = depth[parent[i]] + 1;
			max = i < m && depth[i] > max ? depth[i] : max;
		}
		if (max <= limit) {
			for (int i = 0; i < m; i++)
				len[sym[i]] = (uint8_t)depth[i];
			return;
		}
		for (int i = 0; i < m; i++)
			f[sym[i]] = f[sym[i]] / 2 | 1;
	}
}

/* Canonical codes of the lengths (RFC 1951, 3.2.2), bits reversed for
 * deflate's order. */
static void
huff_codes(const uint8_t *len, int n, uint16_t *code)
{
	uint16_t count[16] = { 0 }, next[16];
	uint32_t c = 0;

	for (int s = 0; s < n; s++)
		count[len[s]]++;
	count[0] = 0;
	for (int k = 1; k < 16; k++) {
		c = (c + count[k - 1]) << 1;
		next[k] = (uint16_t)c;
	}
	for (int s = 0; s < n; s++) {
		uint32_t v = len[s] ? next[len[s]]++ : 0, r = 0;

		for (int k = 0; k < len[s]; k++)
			r |= ((v >> k) & 1) << (len[s] - 1 - k);
		code[s] = (uint16_t)r;
	}
}

/* Code-length symbols (with their extra bits in the high byte) for the
 * sequence of n lengths: runs as 16, 17 and 18. Returns how many. */
static int
clen_symbols(const uint8_t *l, int n, uint16_t *out)
{
	int k = 0;

	for (int i = 0; i < n;) {
		int v = l[i], run = 1, left;

		while (i + run < n && l[i + run] == v)
			run++;
		i += run;
		left = run;
		if (v == 0) {
			for (; left >= 11; ) {
				int r = left > 138 ? 138 : left;

				out[k++] = (uint16_t)(18 | (r - 11) << 8);
				left -= r;
			}
			if (left >= 3) {
				out[k++] = (uint16_t)(17 | (left - 3) << 8);
				left = 0;
			}
		} else {
			out[k++] = (uint16_t)v;
			left--;
			for (; left >= 3; ) {
				int r = left > 6 ? 6 : left;

				out[k++] = (uint16_t)(16 | (r - 3) << 8);
				left -= r;
			}
		}
		while (left-- > 0)
			out[k++] = (uint16_t)v;
	}
	return k;
}

/*
 * How many bytes from in[i] (i >= 1) on are literals for rle_tokens: no
 * run of three equal to the byte before starts among them. 32 at a time,
 * their tokens stored (up to 31 more beyond: a token is at least a byte,
 * so tok has room); stops at the first run or 34 bytes from the end.
 */
__attribute__((target("avx2"))) static size_t
literals_avx2(const uint8_t *in, size_t i, size_t n, uint16_t *tok)
{
	size_t k = 0;

	for (; i + k + 34 <= n; k += 32) {
		const uint8_t *p = in + i + k;
		__m256i a = _mm256_loadu_si256((const __m256i *)(p - 1));
		__m256i b = _mm256_loadu_si256((const __m256i *)p);
		__m256i c = _mm256_loadu_si256((const __m256i *)(p + 1));
		__m256i d = _mm256_loadu_si256((const __m256i *)(p + 2));
		uint32_t run = (uint32_t)_mm256_movemask_epi8(_mm256_and_si256(
			_mm256_and_si256(_mm256_cmpeq_epi8(b, a),
					 _mm256_cmpeq_epi8(c, b)),
			_mm256_cmpeq_epi8(d, c)));

		_mm256_storeu_si256((__m256i *)(tok + k), _mm256_cvtepu8_epi16(
			_mm256_castsi256_si128(b)));
		_mm256_storeu_si256((__m256i *)(tok + k + 16),
				    _mm256_cvtepu8_epi16(
					_mm256_extracti128_si256(b, 1)));
		if (run)
			return k + (size_t)__builtin_ctz(run);
	}
	return k;
}

/* Token: a literal byte 0..255, or 256 + a distance-1 match's length.
 * With `simd` the literals between runs go 32 at a time: same tokens. */
static size_t
rle_tokens(const uint8_t *in, size_t n, bool simd, uint16_t *tok)
{
	size_t i = 0, k = 0;

	if (n)
		tok[k++] = in[i++];
	while (i < n) {
		uint64_t pat = 0x0101010101010101ull * in[i - 1], x;
		size_t run = 0, cap;

		if (simd) {
			size_t lit = literals_avx2(in, i, n, tok + k);

			i += lit;
			k += lit;
			if (i == n)
				break;
			pat = 0x0101010101010101ull * in[i - 1];
		}
		cap = n - i < 258 ? n - i : 258;
		while (run + 8 <= cap) {
			memcpy(&x, in + i + run, 8);
			x ^= pat;
			if (x) {
				/* little-endian load: the first byte is lowest */
				run += (size_t)__builtin_ctzll(x) / 8;
				goto counted;
			}
			run += 8;
		}
		while (run < cap && in[i + run] == in[i - 1])
			run++;
counted:
		/* no branch: literal against run is a coin toss here */
		tok[k++] = run >= 3 ? (uint16_t)(256 + run) : in[i];
		i += run >= 3 ? run : 1;
	}
	return k;
}

/* Index into len_base of a match length 3..258. */
static int
len_index(unsigned l)
{
	int i = 0;

	while (i < 28 && len_base[i + 1] <= l)
		i++;
	return i;
}

/* One dynamic-Huffman block of tokens tok[0..n), final if `last`. */
static void
rle_block(struct bits *b, const uint16_t *tok, size_t n, bool last,
	  const uint8_t *lidx)
{
	uint32_t tf[2][515] = { { 0 } }, lf[286] = { 0 }, cf[19] = { 0 };
	uint32_t tc[515];
	uint8_t ll[286 + 2], cl[19], tn[515];
	uint16_t lc[286], cc[19], cs[286 + 2];
	int hlit = 286, hclen = 19, ncs, used = 0;

	/* two tables: runs of one token would wait on each increment */
	for (size_t i = 0; i + 1 < n; i += 2) {
		tf[0][tok[i]]++;
		tf[1][tok[i + 1]]++;
	}
	if (n & 1)
		tf[0][tok[n - 1]]++;
	for (int t = 0; t < 515; t++)
		lf[t < 256 ? t : t < 259 ? 256 : 257 + lidx[t - 256]] +=
			tf[0][t] + tf[1][t];
	lf[256] = 1;		/* end of block (lengths 0..2 never occur) */
	if (n == 0)
		lf[0] = 1;	/* two codes at least */
	huff_lengths(lf, 286, 15, ll);
	huff_codes(ll, 286, lc);
	/* each token's bits at once: a match's length code, its extra
	 * bits and distance code 0 (one bit, 0) */
	for (int t = 0; t < 515; t++) {
		if (t < 256) {
			tc[t] = lc[t];
			tn[t] = ll[t];
		} else if (t >= 259) {
			int x = lidx[t - 256], s = 257 + x;

			tc[t] = lc[s] | (uint32_t)(t - 256 - len_base[x]) << ll[s];
			tn[t] = (uint8_t)(ll[s] + len_extra[x] + 1);
		}
	}
	while (hlit > 257 && !ll[hlit - 1])
		hlit--;
	/* distance 1 only; two codes of one bit, as zlib sends */
	ll[hlit] = ll[hlit + 1] = 1;
	ncs = clen_symbols(ll, hlit + 2, cs);
	for (int i = 0; i < ncs; i++)
		cf[cs[i] & 0xff]++;
	for (int i = 0; i < 19; i++)
		used += cf[i] != 0;
	if (used < 2)
		cf[cf[0] ? 1 : 0] = 1;	/* two codes at least */
	huff_lengths(cf, 19, 7, cl);
	huff_codes(cl, 19, cc);
	while (hclen > 4 && !cl[clen_order[hclen - 1]])
		hclen--;
	put_bits(b, last | 2 << 1, 3);
	put_bits(b, (uint32_t)(hlit - 257), 5);
	put_bits(b, 1, 5);	/* HDIST: 2 codes */
	put_bits(b, (uint32_t)(hclen - 4), 4);
	for (int i = 0; i < hclen; i++)
		put_bits(b, cl[clen_order[i]], 3);
	for (int i = 0; i < ncs; i++) {
		int s = cs[i] & 0xff, e = cs[i] >> 8;

		put_bits(b, cc[s], cl[s]);
		if (s >= 16)
			put_bits(b, (uint32_t)e, s == 16 ? 2 : s == 17 ? 3 : 7);
	}
	{	/* locals: the byte stores could alias *b, kept in memory */
		struct bits l = *b;

		for (size_t i = 0; i < n; i++)
			put_bits(&l, tc[tok[i]], tn[tok[i]]);
		*b = l;
	}
	put_bits(b, lc[256], ll[256]);
}

/*
 * Adler-32 (RFC 1950) 32 bytes a step: for a step of bytes x0..x31 from
 * sums (a, b), a gains their sum and b 32 a plus their sum weighted
 * 32 .. 1. Blocks of up to 173 steps (zlib's NMAX, 5,552 bytes) keep the
 * lanes in 32 bits; the block's total is taken in 64. zlib's own is
 * scalar, a quarter of the RLE deflate's time.
 */
__attribute__((target("avx2"))) static uint32_t
adler32_avx2(uint32_t adler, const uint8_t *p, size_t n)
{
	const __m256i w = _mm256_setr_epi8(32, 31, 30, 29, 28, 27, 26, 25,
		24, 23, 22, 21, 20, 19, 18, 17, 16, 15, 14, 13, 12, 11, 10, 9,
		8, 7, 6, 5, 4, 3, 2, 1);
	const __m256i ones = _mm256_set1_epi16(1), zero = _mm256_setzero_si256();
	uint64_t a = adler & 0xffff, b = adler >> 16;

	while (n >= 32) {
		size_t steps = n / 32 < 173 ? n / 32 : 173;
		__m256i s1 = zero, before = zero, s2 = zero;
		uint32_t v1[8], vb[8], v2[8];
		uint64_t t1 = 0, tb = 0, t2 = 0;

		for (size_t i = 0; i < steps; i++, p += 32) {
			__m256i x = _mm256_loadu_si256((const __m256i *)p);

			before = _mm256_add_epi32(before, s1);
			s1 = _mm256_add_epi32(s1, _mm256_sad_epu8(x, zero));
			s2 = _mm256_add_epi32(s2, _mm256_madd_epi16(
				_mm256_maddubs_epi16(x, w), ones));
		}
		_mm256_storeu_si256((__m256i *)v1, s1);
		_mm256_storeu_si256((__m256i *)vb, before);
		_mm256_storeu_si256((__m256i *)v2, s2);
		for (int k = 0; k < 8; k++) {
			t1 += v1[k];
			tb += vb[k];
			t2 += v2[k];
		}
		b = (b + 32 * a * steps + 32 * tb + t2) % 65521;
		a = (a + t1) % 65521;
		n -= 32 * steps;
	}
	for (size_t i = 0; i < n; i++) {
		a += p[i];
		b += a;
	}
	return (uint32_t)((b % 65521) << 16 | a % 65521);
}

uint32_t
om_fcodec_adler32(uint32_t adler, const uint8_t *p, size_t n,
		  enum om_kernel kernel)
{
	if (kernel != OM_KERNEL_PORTABLE && __builtin_cpu_supports("avx2"))
		return adler32_avx2(adler, p, n);
	return (uint32_t)adler32_z(adler, p, n);
}

int
om_fcodec_rle_deflate(const uint8_t *in, size_t n, enum om_kernel kernel,
		      uint8_t **out, size_t *len)
{
	/* a literal is at most 15 bits, a block's header at most 600 bytes */
	size_t cap = 2 * n + 600 * (n / RLE_BLOCK + 1) + 16, k;
	uint16_t *tok = malloc((n + 1) * sizeof(*tok));
	uint8_t *z = malloc(cap), lidx[259];
	struct bits b;
	uint32_t adler = om_fcodec_adler32(1, in, n, OM_KERNEL_AUTO);

	if (!tok || !z) {
		free(tok);
		free(z);
		return -ENOMEM;
	}
	for (unsigned l = 3; l <= 258; l++)
		lidx[l] = (uint8_t)len_index(l);
	k = rle_tokens(in, n, kernel != OM_KERNEL_PORTABLE &&
		       __builtin_cpu_supports("avx2"), tok);
	z[0] = 0x78;		/* deflate, 32 KB window */
	z[1] = 0x01;		/* fastest; (0x78 << 8 | 0x01) % 31 == 0 */
	b = (struct bits){ z + 2, 0, 0 };
	for (size_t i = 0; i == 0 || i < k; i += RLE_BLOCK)
		rle_block(&b, tok + i, k - i < RLE_BLOCK ? k - i : RLE_BLOCK,
			  i + RLE_BLOCK >= k, lidx);
	flush_bits(&b);
	for (int i = 3; i >= 0; i--)
		*b.p++ = (uint8_t)(adler >> 8 * i);
	*len = (size_t)(b.p - z);
	*out = z;
	free(tok);
	return 0;
}
