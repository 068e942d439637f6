/* A zlib stream (RFC 1950, 1951) of literals only: each strip of the input
 * gets a Huffman code of its own (a dynamic block), or is stored where a
 * code would not make it smaller, and no string matching is tried, as
 * zlib's Z_HUFFMAN_ONLY strategy. For data with sensor noise
 * (PNG rows of rendered frames) string matching finds little: the result
 * is smaller than libdeflate's level 1 there, and several times faster.
 * Any inflater reads it. */
#ifndef HC_CORE_HUFFDEFLATE_H
#define HC_CORE_HUFFDEFLATE_H

#include <stddef.h>
#include <stdint.h>

#include "status.h"

/* Bytes of input per block (each block has its own code). */
#define HC_HUFF_BLOCK (256u * 1024u)

/* The most bytes hc_huff_zlib can write for n input bytes. */
size_t hc_huff_zlib_bound(size_t n);

/* Compresses src[0..n) into dst (cap bytes, at least hc_huff_zlib_bound(n))
 * and sets *len; HC_E_SIZE when cap is too small. */
hc_status hc_huff_zlib(const uint8_t *src, size_t n, uint8_t *dst, size_t cap,
                       size_t *len);

/* A zlib stream for data of long runs (PNG rows of masks): one block of
 * deflate's fixed code (RFC 1951 3.2.6) in which a byte that repeats the
 * byte before it starts a run, sent as matches of 3..258 bytes at distance
 * 1, and every other byte is a literal. No string search, no code to
 * build: on a 1080p mask about twenty times faster than libdeflate's
 * level 1, and a few times larger (still a few tens of KB). */
size_t hc_rle_zlib_bound(size_t n);
hc_status hc_rle_zlib(const uint8_t *src, size_t n, uint8_t *dst, size_t cap,
                      size_t *len);

/* Code lengths of a Huffman code for freq[0..n-1] (0: unused symbol, no
 * code), none longer than max bits, n <= 288. Huffman's construction;
 * while the longest code is too long, the counts are halved (rounding up,
 * so no used symbol drops out) and the code is built again. One used
 * symbol gets length 1. With more used symbols than 2^max no code fits:
 * the flattest one (all counts 1) is returned, longer than max (the coder
 * never asks: 257 <= 2^15, 19 <= 2^7). Exposed for tests. */
void hc_huff_code_lengths(const uint32_t *freq, int n, int max, uint8_t *len);

#endif
