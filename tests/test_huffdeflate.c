/* The literals-only zlib coder: code lengths worked out by hand, the
 * length limit, sizes from the entropy, and round trips through
 * libdeflate's inflater (an independent reader). */
#include "testutil.h"

#include <libdeflate.h>
#include <stdlib.h>
#include <string.h>

#include "../src/core/huffdeflate.h"

/* Kraft sum of the used lengths times 2^15: 2^15 for a complete code. */
static long kraft(const uint8_t *len, int n) {
  long k = 0;
  for (int s = 0; s < n; s++)
    k += len[s] ? 1L << (15 - len[s]) : 0;
  return k;
}

/* Counts 1, 1, 2, 4 (and an unused symbol): Huffman merges 1+1, then 2+2,
 * then 4+4, so the lengths are 3, 3, 2, 1. */
static void test_lengths_by_hand(void **state) {
  (void)state;
  uint32_t f[5] = {1, 0, 1, 2, 4};
  uint8_t len[5];
  hc_huff_code_lengths(f, 5, 15, len);
  uint8_t want[5] = {3, 0, 3, 2, 1};
  assert_memory_equal(len, want, 5);
  uint32_t one[3] = {0, 9, 0}; /* one used symbol: length 1 */
  hc_huff_code_lengths(one, 3, 15, len);
  assert_int_equal(len[0], 0);
  assert_int_equal(len[1], 1);
  assert_int_equal(len[2], 0);
  uint32_t even[4] = {5, 5, 5, 5}; /* four equal counts: 2 bits each */
  hc_huff_code_lengths(even, 4, 15, len);
  for (int s = 0; s < 4; s++)
    assert_int_equal(len[s], 2);
}

/* Fibonacci counts make the deepest Huffman tree: 30 symbols would need
 * codes of 29 bits. Limited to 15 (and to 7) the code stays complete and
 * a more frequent symbol never gets a longer code. */
static void test_length_limit(void **state) {
  (void)state;
  uint32_t f[30];
  f[0] = f[1] = 1;
  for (int s = 2; s < 30; s++)
    f[s] = f[s - 1] + f[s - 2];
  uint8_t len[30];
  hc_huff_code_lengths(f, 30, 29, len);
  assert_int_equal(len[0], 29);
  for (int max = 15; max >= 7; max -= 8) {
    hc_huff_code_lengths(f, 30, max, len);
    for (int s = 0; s < 30; s++) {
      assert_true(len[s] >= 1 && len[s] <= max);
      if (s)
        assert_true(len[s] <= len[s - 1]);
    }
    assert_int_equal(kraft(len, 30), 1L << 15);
  }
}

/* The construction as it was built with an insertion sort of the used
 * symbols by count, then symbol (the order the tie-breaking, and so the
 * coded bytes, depend on), with the same halving loop. */
static int ref_build(const uint64_t *w0, int n, uint8_t *len) {
  int leaf[288], m = 0, parent[2 * 288] = {0}, depth[2 * 288], longest = 0;
  uint64_t w[2 * 288];
  for (int s = 0; s < n; s++) {
    len[s] = 0;
    if (w0[s])
      leaf[m++] = s;
  }
  for (int i = 1; i < m; i++)
    for (int j = i; j > 0 && w0[leaf[j - 1]] > w0[leaf[j]]; j--) {
      int t = leaf[j];
      leaf[j] = leaf[j - 1];
      leaf[j - 1] = t;
    }
  if (m <= 1) {
    if (m == 1)
      len[leaf[0]] = 1;
    return m;
  }
  for (int k = 0; k < m; k++)
    w[k] = w0[leaf[k]];
  for (int k = m, i = 0, j = m; k < 2 * m - 1; k++) {
    int pick[2];
    for (int q = 0; q < 2; q++)
      pick[q] = i < m && (j >= k || w[i] <= w[j]) ? i++ : j++;
    w[k] = w[pick[0]] + w[pick[1]];
    parent[pick[0]] = parent[pick[1]] = k;
  }
  depth[2 * m - 2] = 0;
  for (int k = 2 * m - 3; k >= 0; k--)
    depth[k] = depth[parent[k]] + 1;
  for (int k = 0; k < m; k++) {
    len[leaf[k]] = (uint8_t)depth[k];
    longest = depth[k] > longest ? depth[k] : longest;
  }
  return longest;
}

static void ref_code_lengths(const uint32_t *freq, int n, int max,
                             uint8_t *len) {
  uint64_t w[288];
  int changed = 1;
  for (int s = 0; s < n; s++)
    w[s] = freq[s];
  while (ref_build(w, n, len) > max && changed) {
    changed = 0;
    for (int s = 0; s < n; s++) {
      uint64_t h = (w[s] + 1) / 2;
      changed |= h != w[s];
      w[s] = h;
    }
  }
}

/* The code lengths as the insertion-sort construction gave them, on
 * random counts with many ties, unused symbols and skewed (noise-like)
 * tables that need the length limit. */
static void test_lengths_as_before(void **state) {
  (void)state;
  uint32_t x = 12345, f[288];
  uint8_t got[288], want[288];
  const int ns[3] = {19, 257, 288};
  for (int it = 0; it < 600; it++) {
    int n = ns[it % 3], max = it % 5 == 0 ? 7 : 15, kind = it / 3 % 4;
    for (int s = 0; s < n; s++) {
      x = x * 1664525u + 1013904223u;
      uint32_t r = x >> 8;
      f[s] = kind == 0   ? r % 4                        /* ties and zeros */
             : kind == 1 ? r % 100000                   /* mostly distinct */
             : kind == 2 ? (r % 3 ? 1u << (r % 18) : 0) /* powers: ties */
                         : 200000u >> (s % 64 < 18 ? s % 64 : 18);
    }
    hc_huff_code_lengths(f, n, max, got);
    ref_code_lengths(f, n, max, want);
    assert_memory_equal(got, want, (size_t)n);
  }
}

/* Compresses with the literals-only coder, or with rle the runs-only one,
 * into exactly the bound (64 guard bytes behind it must stay as they
 * were) and inflates with libdeflate; returns the size. */
static size_t coder_round_trip(const uint8_t *src, size_t n, int rle) {
  size_t cap = rle ? hc_rle_zlib_bound(n) : hc_huff_zlib_bound(n), len = 0,
         got = 0;
  uint8_t *z = malloc(cap + 64), *back = malloc(n ? n : 1);
  assert_non_null(z);
  assert_non_null(back);
  memset(z, 0xA5, cap + 64);
  assert_int_equal(rle ? hc_rle_zlib(src, n, z, cap, &len)
                       : hc_huff_zlib(src, n, z, cap, &len),
                   HC_OK);
  assert_true(len <= cap);
  for (size_t i = cap; i < cap + 64; i++)
    if (z[i] != 0xA5)
      fail_msg("n = %zu: byte %zu past the bound was written", n, i - cap);
  struct libdeflate_decompressor *d = libdeflate_alloc_decompressor();
  assert_int_equal(libdeflate_zlib_decompress(d, z, len, back, n, &got),
                   LIBDEFLATE_SUCCESS);
  assert_int_equal(got, n);
  assert_memory_equal(back, src, n);
  libdeflate_free_decompressor(d);
  free(z);
  free(back);
  return len;
}

static size_t round_trip(const uint8_t *src, size_t n) {
  return coder_round_trip(src, n, 0);
}

/* Runs of every length 1..600 (matches of 258 and their remainders of 1
 * and 2, which go as literals), the first byte of a stream a run, 0..64
 * bytes, and the worst case for the bound: no byte repeats its neighbour
 * and all take 9-bit literals (144..255). */
static void test_rle_round_trips(void **state) {
  (void)state;
  size_t n = 0, cap = 700 * 601;
  uint8_t *b = malloc(cap);
  assert_non_null(b);
  for (int r = 1; r <= 600; r++)
    for (int k = 0; k < r; k++)
      b[n++] = (uint8_t)(r & 1 ? 0 : 255 - r % 3);
  coder_round_trip(b, n, 1);
  for (size_t k = 0; k <= 64; k++)
    coder_round_trip(b, k, 1);
  for (size_t i = 0; i < 100000; i++)
    b[i] = (uint8_t)(144 + i % 112);
  size_t len = coder_round_trip(b, 100000, 1);
  assert_true(len > 100000 * 9 / 8); /* every byte a literal of 9 bits */
  free(b);
}

/* The size worked out from RFC 1951: n = 1 + 258 k zero bytes are 3
 * header bits, a literal 0 (8 bits), k matches of 258 at distance 1 (code
 * 285: 8 bits, no extra bits; distance code 0: 5 bits) and the end code
 * (7 bits); then the 2-byte zlib header and the 4-byte Adler-32. */
static void test_rle_size_by_hand(void **state) {
  (void)state;
  const size_t ks[] = {0, 1, 5, 1000};
  for (int i = 0; i < 4; i++) {
    size_t k = ks[i], n = 1 + 258 * k;
    uint8_t *b = calloc(n, 1);
    assert_non_null(b);
    size_t bits = 3 + 8 + 13 * k + 7;
    assert_int_equal(coder_round_trip(b, n, 1), (bits + 7) / 8 + 2 + 4);
    free(b);
  }
}

/* Sizes across the block boundaries, one byte, one value only, and every
 * value: all read back. */
static void test_round_trips(void **state) {
  (void)state;
  size_t n = 3 * HC_HUFF_BLOCK + 17;
  uint8_t *b = malloc(n);
  uint32_t seed = 11;
  for (size_t i = 0; i < n; i++)
    b[i] = (uint8_t)(tu_rand(&seed) % 7 + (i & 64));
  size_t sizes[] = {
      1, 2, 255, HC_HUFF_BLOCK - 1, HC_HUFF_BLOCK, HC_HUFF_BLOCK + 1, n};
  for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++)
    round_trip(b, sizes[k]);
  for (size_t k = 0; k <= 64; k++) /* 0 included: only the end code */
    round_trip(b, k);
  memset(b, 200, 5000);
  round_trip(b, 5000);
  for (size_t i = 0; i < 4096; i++)
    b[i] = (uint8_t)i;
  round_trip(b, 4096);
  free(b);
}

/* The longest code (unlimited) of lengths for counts f[0..n). */
static int longest(const uint32_t *f, int n) {
  uint8_t len[288];
  hc_huff_code_lengths(f, n, 64, len);
  int m = 0;
  for (int s = 0; s < n; s++)
    m = len[s] > m ? len[s] : m;
  return m;
}

/* Blocks that need each limit: byte v appearing F(v + 2) times (1, 2, 3,
 * 5, ... for v = 0 .. 23; with the end code's 1 every merge takes the last
 * merged node and the next byte) wants literal codes of 24 bits; bytes with
 * counts 2^(18 - L) for a spread of lengths L (many long ones) make the
 * lengths' own counts Fibonacci-like, so the code-length code wants more than 7
 * bits. Both must come out limited, and read back. */
static void test_limits_in_a_stream(void **state) {
  (void)state;
  uint8_t *b = malloc(HC_HUFF_BLOCK);
  uint32_t f[257] = {0}, fib[26] = {1, 1};
  for (int v = 2; v < 26; v++)
    fib[v] = fib[v - 1] + fib[v - 2];
  size_t n = 0;
  for (int v = 0; v < 24; v++)
    for (uint32_t k = 0; k < fib[v + 1]; k++)
      b[n++] = (uint8_t)v;
  for (size_t i = 0; i < n; i++)
    f[b[i]]++;
  f[256] = 1;
  assert_true(longest(f, 257) > 15);
  round_trip(b, n);
  /* 16 such bytes: exactly 16 bits deep, one too many */
  memset(f, 0, sizeof f);
  n = 0;
  for (int v = 0; v < 16; v++)
    for (uint32_t k = 0; k < fib[v + 1]; k++)
      b[n++] = (uint8_t)v, f[v]++;
  f[256] = 1;
  assert_int_equal(longest(f, 257), 16);
  round_trip(b, n);
  /* how many bytes get each length L: 1, 1, 1, 1, 0, 1, 1, 3, 4, 6, 8,
   * 14, 21, 34, 55 for L = 1 .. 15 */
  static const int per_len[16] = {0, 1, 1, 1, 1,  0,  1,  1,
                                  3, 4, 6, 8, 14, 21, 34, 55};
  memset(f, 0, sizeof f);
  n = 0;
  int v = 0;
  for (int L = 1; L <= 15; L++)
    for (int k = 0; k < per_len[L]; k++, v++)
      for (uint32_t c = 0; c < (1u << (18 - L)); c++)
        b[n++] = (uint8_t)v;
  assert_true(n <= HC_HUFF_BLOCK);
  for (size_t i = 0; i < n; i++)
    f[b[i]]++;
  f[256] = 1;
  uint8_t len[257];
  hc_huff_code_lengths(f, 257, 15, len);
  uint32_t cf[19] = {1}; /* the unused distance code's length 0 */
  for (int s = 0; s < 257; s++)
    cf[len[s]]++;
  assert_true(longest(cf, 19) > 7);
  round_trip(b, n);
  free(b);
}

/* 16 values, each equally often, and the end-of-block code once: the
 * Huffman code of those 17 counts gives 15 values 4 bits and one value and
 * the end code 5 (Kraft: 15/16 + 2/32 = 1), so a block of k bytes is
 * k * 65 / 128 bytes of literals plus its header (under 240 bytes), and
 * the zlib wrapper adds 6. */
static void test_size_from_entropy(void **state) {
  (void)state;
  size_t n = 2 * HC_HUFF_BLOCK;
  uint8_t *b = malloc(n);
  for (size_t i = 0; i < n; i++)
    b[i] = (uint8_t)(40 + (i * 7) % 16);
  size_t len = round_trip(b, n), lits = n * 65 / 128;
  assert_true(len >= lits + 6);
  assert_true(len <= lits + 6 + 2 * 240);
  free(b);
}

/* Uniformly random bytes: a code would cost more than 8 bits a byte, so
 * the blocks are stored (at most 6 bytes per 65535 over the bytes); a
 * stream mixing a skewed block, a random one and a constant one reads
 * back too, and only the random block is stored. */
static void test_stored_where_smaller(void **state) {
  (void)state;
  size_t n = 2 * HC_HUFF_BLOCK + 1000;
  uint8_t *b = malloc(3 * HC_HUFF_BLOCK);
  uint32_t seed = 99;
  for (size_t i = 0; i < n; i++)
    b[i] = (uint8_t)tu_rand(&seed);
  size_t len = round_trip(b, n);
  assert_true(len >= n + 6);
  assert_true(len <= n + 6 + 6 * (n / 65535 + 3));
  for (size_t i = 0; i < HC_HUFF_BLOCK; i++) /* skewed, random, constant */
    b[i] = (uint8_t)(tu_rand(&seed) % 4);
  memset(b + 2 * HC_HUFF_BLOCK, 7, HC_HUFF_BLOCK);
  len = round_trip(b, 3 * HC_HUFF_BLOCK);
  /* four equal counts and the end code: lengths 2, 2, 2, 3 (2.25 bits a
   * byte); the random block stored (its bytes, 5 pieces of 6); one value
   * and the end code: 1 bit a byte */
  size_t k = HC_HUFF_BLOCK;
  assert_true(len >= k * 9 / 32 + k + k / 8);
  assert_true(len <= k * 9 / 32 + k + 5 * 6 + k / 8 + 3 * 240 + 6);
  free(b);
}

static void test_too_little_room(void **state) {
  (void)state;
  uint8_t src[100] = {0}, dst[512];
  size_t len = 1;
  size_t need = hc_huff_zlib_bound(100);
  assert_true(need <= sizeof dst);
  assert_int_equal(hc_huff_zlib(src, 100, dst, need - 1, &len), HC_E_SIZE);
  assert_int_equal(len, 0);
  assert_non_null(strstr(hc_last_error(), "room"));
  need = hc_rle_zlib_bound(100);
  assert_true(need <= sizeof dst);
  len = 1;
  assert_int_equal(hc_rle_zlib(src, 100, dst, need - 1, &len), HC_E_SIZE);
  assert_int_equal(len, 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_lengths_by_hand),
      cmocka_unit_test(test_length_limit),
      cmocka_unit_test(test_lengths_as_before),
      cmocka_unit_test(test_round_trips),
      cmocka_unit_test(test_rle_round_trips),
      cmocka_unit_test(test_rle_size_by_hand),
      cmocka_unit_test(test_limits_in_a_stream),
      cmocka_unit_test(test_size_from_entropy),
      cmocka_unit_test(test_stored_where_smaller),
      cmocka_unit_test(test_too_little_room),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
