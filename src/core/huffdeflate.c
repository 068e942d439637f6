#include "huffdeflate.h"

#include <libdeflate.h>
#include <string.h>

enum { NLIT = 257, NCL = 19, MAX_BITS = 15, MAX_CL_BITS = 7 };
/* A dynamic block's header at most: 17 bits, 19 x 3, 258 x 7. */
#define HEADER_BITS_MAX 1880

/* Ascending sort of m distinct keys: bottom-up merges through tmp. */
static void sort_keys(uint64_t *k, uint64_t *tmp, int m) {
  for (int w = 1; w < m; w *= 2) {
    for (int lo = 0; lo < m; lo += 2 * w) {
      int mid = lo + w < m ? lo + w : m, hi = lo + 2 * w < m ? lo + 2 * w : m;
      int i = lo, j = mid, o = lo;
      while (i < mid && j < hi)
        tmp[o++] = k[j] < k[i] ? k[j++] : k[i++];
      while (i < mid)
        tmp[o++] = k[i++];
      while (j < hi)
        tmp[o++] = k[j++];
    }
    memcpy(k, tmp, (size_t)m * sizeof *k);
  }
}

/* Huffman's construction on the used symbols, leaves sorted by count and
 * the merged nodes taken in the order they are made (two queues); the
 * depth of each leaf is its code length. */
static int build_lengths(const uint64_t *w0, int n, uint8_t *len) {
  int leaf[288], m = 0;
  uint64_t key[288], tmp[288];
  for (int s = 0; s < n; s++) {
    len[s] = 0;
    if (w0[s]) /* by count, then symbol: count above 9 bits of symbol */
      key[m++] = w0[s] << 9 | (uint64_t)s;
  }
  sort_keys(key, tmp, m); /* an insertion sort was 1.4 % of a take */
  for (int k = 0; k < m; k++)
    leaf[k] = (int)(key[k] & 511);
  if (m == 1)
    len[leaf[0]] = 1;
  if (m <= 1)
    return m;
  uint64_t w[2 * 288];
  int parent[2 * 288] = {0}, depth[2 * 288], i = 0, j = m;
  for (int k = 0; k < m; k++)
    w[k] = w0[leaf[k]];
  for (int k = m; k < 2 * m - 1; k++) {
    int pick[2];
    for (int q = 0; q < 2; q++)
      pick[q] = i < m && (j >= k || w[i] <= w[j]) ? i++ : j++;
    w[k] = w[pick[0]] + w[pick[1]];
    parent[pick[0]] = parent[pick[1]] = k;
  }
  int longest = 0;
  depth[2 * m - 2] = 0;
  for (int k = 2 * m - 3; k >= 0; k--) /* a parent comes after its children */
    depth[k] = depth[parent[k]] + 1;
  for (int k = 0; k < m; k++) {
    len[leaf[k]] = (uint8_t)depth[k];
    longest = depth[k] > longest ? depth[k] : longest;
  }
  return longest;
}

void hc_huff_code_lengths(const uint32_t *freq, int n, int max, uint8_t *len) {
  uint64_t w[288];
  for (int s = 0; s < n; s++)
    w[s] = freq[s];
  int changed = 1;
  /* All counts 1 give the flattest code: nothing more to halve then. */
  while (build_lengths(w, n, len) > max && changed) {
    changed = 0;
    for (int s = 0; s < n; s++) {
      uint64_t h = (w[s] + 1) / 2;
      changed |= h != w[s];
      w[s] = h;
    }
  }
}

/* Canonical codes of the lengths (RFC 1951 3.2.2), bit-reversed: deflate
 * sends a code's first bit first into a stream filled from the LSB. */
static void canonical_codes(const uint8_t *len, int n, uint16_t *code) {
  int count[MAX_BITS + 1] = {0}, next[MAX_BITS + 1];
  for (int s = 0; s < n; s++)
    count[len[s]]++;
  count[0] = 0;
  for (int b = 1, c = 0; b <= MAX_BITS; b++)
    next[b] = c = (c + count[b - 1]) << 1;
  for (int s = 0; s < n; s++) {
    code[s] = 0;
    if (!len[s])
      continue;
    unsigned c = (unsigned)next[len[s]]++, r = 0;
    for (int b = 0; b < len[s]; b++, c >>= 1)
      r = r << 1 | (c & 1);
    code[s] = (uint16_t)r;
  }
}

/* LSB-first bit writer; the caller has checked the room (the bound). */
typedef struct {
  uint8_t *p;
  uint64_t acc;
  int n;
} bitw;

static inline void put(bitw *w, uint32_t v, int k) {
  w->acc |= (uint64_t)v << w->n;
  w->n += k;
  if (w->n >= 32) {
    for (int i = 0; i < 4; i++)
      w->p[i] = (uint8_t)(w->acc >> (8 * i));
    w->p += 4;
    w->acc >>= 32;
    w->n -= 32;
  }
}

static void flush(bitw *w) {
  for (; w->n > 0; w->n -= 8, w->acc >>= 8)
    *w->p++ = (uint8_t)w->acc;
  w->n = 0;
}

/* The zlib header at dst: a bit writer just past it. */
static bitw zlib_open(uint8_t *dst) {
  dst[0] = 0x78; /* deflate, 32 KiB window */
  dst[1] = 0x01; /* (0x78 * 256 + 0x01) % 31 == 0 */
  return (bitw){dst + 2, 0, 0};
}

/* The last bits, then the Adler-32 of src's n bytes: the stream's length
 * from dst. */
static size_t zlib_close(bitw *w, const uint8_t *src, size_t n,
                         const uint8_t *dst) {
  flush(w);
  uint32_t a = libdeflate_adler32(1, src, n);
  for (int i = 0; i < 4; i++)
    w->p[i] = (uint8_t)(a >> (24 - 8 * i));
  return (size_t)(w->p + 4 - dst);
}

/* Byte counts of src, in four sub-histograms (runs of equal bytes would
 * otherwise wait on one counter). */
static void count_bytes(const uint8_t *src, size_t n, uint32_t freq[NLIT]) {
  uint32_t h[4][256];
  memset(h, 0, sizeof h);
  size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    h[0][src[i]]++;
    h[1][src[i + 1]]++;
    h[2][src[i + 2]]++;
    h[3][src[i + 3]]++;
  }
  for (; i < n; i++)
    h[0][src[i]]++;
  for (int s = 0; s < 256; s++)
    freq[s] = h[0][s] + h[1][s] + h[2][s] + h[3][s];
  freq[256] = 1; /* end of block */
}

/* The block header (RFC 1951 3.2.7): 257 literal/length codes and one
 * unused distance code, their lengths sent with the code-length code as
 * plain lengths 0..15 (no repeat codes). */
static void put_header(bitw *w, const uint8_t *lit, int final) {
  static const uint8_t order[NCL] = {16, 17, 18, 0, 8,  7, 9,  6, 10, 5,
                                     11, 4,  12, 3, 13, 2, 14, 1, 15};
  uint8_t all[NLIT + 1];
  memcpy(all, lit, NLIT);
  all[NLIT] = 0; /* the distance code: none used */
  uint32_t cf[NCL] = {0};
  for (int i = 0; i <= NLIT; i++)
    cf[all[i]]++;
  uint8_t cl[NCL];
  uint16_t cc[NCL];
  hc_huff_code_lengths(cf, NCL, MAX_CL_BITS, cl);
  canonical_codes(cl, NCL, cc);
  int hclen = NCL;
  while (hclen > 4 && cl[order[hclen - 1]] == 0)
    hclen--;
  put(w, (uint32_t) final, 1);
  put(w, 2, 2); /* dynamic Huffman codes */
  put(w, NLIT - 257, 5);
  put(w, 0, 5); /* one distance code */
  put(w, (uint32_t)(hclen - 4), 4);
  for (int i = 0; i < hclen; i++)
    put(w, cl[order[i]], 3);
  for (int i = 0; i <= NLIT; i++)
    put(w, cc[all[i]], cl[all[i]]);
}

static inline void store_le64(uint8_t *p, uint64_t v) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  memcpy(p, &v, 8);
#else
  for (int k = 0; k < 8; k++)
    p[k] = (uint8_t)(v >> (8 * k));
#endif
}

/* The literals, three codes (at most 45 bits) per step into a word that
 * holds fewer than 8 bits before it, then every whole byte out at once:
 * an 8-byte store that may reach 7 bytes past the data (the bound's
 * slack covers it). */
static void put_literals(bitw *w, const uint8_t *src, size_t n,
                         const uint16_t *code, const uint8_t *len) {
  uint64_t acc = w->acc;
  int nb = w->n;
  uint8_t *p = w->p;
  for (; nb >= 8; nb -= 8, acc >>= 8)
    *p++ = (uint8_t)acc;
  size_t i = 0;
  for (; i + 3 <= n; i += 3) {
    acc |= (uint64_t)code[src[i]] << nb;
    nb += len[src[i]];
    acc |= (uint64_t)code[src[i + 1]] << nb;
    nb += len[src[i + 1]];
    acc |= (uint64_t)code[src[i + 2]] << nb;
    nb += len[src[i + 2]];
    store_le64(p, acc);
    p += nb >> 3;
    acc >>= nb & ~7;
    nb &= 7;
  }
  w->acc = acc;
  w->n = nb;
  w->p = p;
  for (; i < n; i++)
    put(w, code[src[i]], len[src[i]]);
}

/* Stored blocks (RFC 1951 3.2.4) of at most 65535 bytes each: the header
 * bits, padding to a byte, LEN and its complement, the bytes. */
static void put_stored(bitw *w, const uint8_t *src, size_t n, int final) {
  size_t at = 0;
  do {
    size_t k = n - at < 65535 ? n - at : 65535;
    put(w, (uint32_t)(final && at + k == n), 1);
    put(w, 0, 2);
    put(w, 0, (8 - w->n % 8) % 8);
    flush(w);
    uint8_t h[4] = {(uint8_t)k, (uint8_t)(k >> 8), (uint8_t)~k,
                    (uint8_t)(~k >> 8)};
    memcpy(w->p, h, 4);
    if (k)
      memcpy(w->p + 4, src + at, k);
    w->p += 4 + k;
    at += k;
  } while (at < n);
}

/* A block with a code of its own, or stored when the code would not make
 * it smaller (random bytes: literals cost more than 8 bits there). */
static void put_block(bitw *w, const uint8_t *src, size_t n, int final) {
  uint32_t freq[NLIT];
  uint8_t len[NLIT];
  uint16_t code[NLIT];
  count_bytes(src, n, freq);
  hc_huff_code_lengths(freq, NLIT, MAX_BITS, len);
  uint64_t bits = HEADER_BITS_MAX;
  for (int s = 0; s < NLIT; s++)
    bits += (uint64_t)freq[s] * len[s];
  if (bits >= 8 * (uint64_t)n) {
    put_stored(w, src, n, final);
    return;
  }
  canonical_codes(len, NLIT, code);
  put_header(w, len, final);
  put_literals(w, src, n, code, len);
  put(w, code[256], len[256]);
}

static size_t nblocks(size_t n) {
  return n ? (n + HC_HUFF_BLOCK - 1) / HC_HUFF_BLOCK : 1;
}

size_t hc_huff_zlib_bound(size_t n) {
  /* A block is coded only when that is smaller than its bytes, so no block
   * passes its stored size: the bytes and, per stored piece of 65535 (a
   * block may start one more), 6 bytes of header and padding. Then the
   * zlib header and Adler-32, and 32 bytes for put_literals' wide stores. */
  return n + 6 * (n / 65535 + 2 * nblocks(n)) + 6 + 32;
}

hc_status hc_huff_zlib(const uint8_t *src, size_t n, uint8_t *dst, size_t cap,
                       size_t *len) {
  *len = 0;
  if (cap < hc_huff_zlib_bound(n))
    return hc_fail(HC_E_SIZE, "huffman deflate: %zu bytes of room for %zu", cap,
                   n);
  bitw w = zlib_open(dst);
  size_t nb = nblocks(n);
  for (size_t b = 0; b < nb; b++) {
    size_t at = b * HC_HUFF_BLOCK,
           k = n - at < HC_HUFF_BLOCK ? n - at : HC_HUFF_BLOCK;
    put_block(&w, k ? src + at : src, k, b == nb - 1); /* src may be NULL */
  }
  *len = zlib_close(&w, src, n, dst);
  return HC_OK;
}

/* ---- runs: the fixed code ---- */

/* Deflate's fixed literal/length code (RFC 1951 3.2.6): the canonical
 * code of these lengths, bit-reversed as canonical_codes makes them. */
static void fixed_codes(uint16_t code[288], uint8_t clen[288]) {
  for (int s = 0; s < 288; s++)
    clen[s] = s < 144 ? 8 : s < 256 ? 9 : s < 280 ? 7 : 8;
  canonical_codes(clen, 288, code);
}

/* A match of length 3..258 at distance 1: length symbol, its extra bits,
 * then distance code 0 (five zero bits, no extra bits). */
static void put_run(bitw *w, const uint16_t *code, const uint8_t *clen, int n) {
  static const uint16_t base[29] = {3,  4,  5,  6,   7,   8,   9,   10,  11, 13,
                                    15, 17, 19, 23,  27,  31,  35,  43,  51, 59,
                                    67, 83, 99, 115, 131, 163, 195, 227, 258};
  static const uint8_t extra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                    2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
  int k = 28;
  while (base[k] > n)
    k--;
  put(w, code[257 + k], clen[257 + k]);
  put(w, (uint32_t)(n - base[k]), extra[k]);
  put(w, 0, 5);
}

/* How many bytes from src[i] on equal v, at most n - i: 8 a step. */
static size_t run_length(const uint8_t *src, size_t i, size_t n, uint8_t v) {
  uint64_t vv = 0x0101010101010101ull * v;
  size_t j = i;
  for (; j + 8 <= n; j += 8) {
    uint64_t x;
    memcpy(&x, src + j, 8);
    x ^= vv;
    if (x) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
      return j - i + (size_t)(__builtin_ctzll(x) >> 3);
#else
      break;
#endif
    }
  }
  while (j < n && src[j] == v)
    j++;
  return j - i;
}

size_t hc_rle_zlib_bound(size_t n) {
  /* at worst every byte a 9-bit literal: then the block's 3 + 7 bits, the
   * zlib header and Adler-32, and slack for the writer's 4-byte steps */
  return n + n / 8 + 2 + 4 + 16;
}

hc_status hc_rle_zlib(const uint8_t *src, size_t n, uint8_t *dst, size_t cap,
                      size_t *len) {
  *len = 0;
  if (cap < hc_rle_zlib_bound(n))
    return hc_fail(HC_E_SIZE, "run-length deflate: %zu bytes of room for %zu",
                   cap, n);
  uint16_t code[288];
  uint8_t clen[288];
  fixed_codes(code, clen);
  bitw w = zlib_open(dst);
  put(&w, 1, 1); /* the final block */
  put(&w, 1, 2); /* fixed Huffman codes */
  for (size_t i = 0; i < n;) {
    put(&w, code[src[i]], clen[src[i]]);
    size_t r = run_length(src, i + 1, n, src[i]);
    i++;
    for (; r >= 3; r -= r < 258 ? r : 258) {
      int m = r < 258 ? (int)r : 258;
      put_run(&w, code, clen, m);
      i += (size_t)m;
    }
    for (; r > 0; r--, i++) /* one or two left: literals */
      put(&w, code[src[i]], clen[src[i]]);
  }
  put(&w, code[256], clen[256]);
  *len = zlib_close(&w, src, n, dst);
  return HC_OK;
}
