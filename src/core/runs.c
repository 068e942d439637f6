#include "runs.h"

#include <string.h>

/* Index of the first byte that differs, from the XOR of two 8-byte words. */
static inline int first_diff(uint64_t d) {
#if __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  return __builtin_ctzll(d) >> 3;
#else
  return __builtin_clzll(d) >> 3;
#endif
}

int hc_run_end(const uint8_t *row, int x, int w, uint8_t v) {
  const uint64_t pat = 0x0101010101010101ull * v;
  for (; x + 8 <= w; x += 8) {
    uint64_t q;
    memcpy(&q, row + x, 8);
    if (q != pat)
      return x + first_diff(q ^ pat);
  }
  while (x < w && row[x] == v)
    x++;
  return x;
}

int hc_run_start(const uint8_t *row, int x, int w, uint8_t v) {
  if (x >= w)
    return w;
  const uint8_t *p = memchr(row + x, v, (size_t)(w - x));
  return p ? (int)(p - row) : w;
}
