#include "crc32c.h"

#include "../core/le.h"

#include <pthread.h>
#include <string.h>

#define HC_CRC32C_POLY 0x82F63B78u /* 0x1EDC6F41 bit-reversed */

/* table[k][b]: CRC of byte b followed by k zero bytes, so that eight bytes
 * are folded with eight independent look-ups (slicing-by-8). */
static uint32_t table[8][256];
static pthread_once_t table_once = PTHREAD_ONCE_INIT;

static void crc_init_tables(void) {
  for (uint32_t b = 0; b < 256; b++) {
    uint32_t c = b;
    for (int k = 0; k < 8; k++)
      c = (c >> 1) ^ (HC_CRC32C_POLY & (0u - (c & 1u)));
    table[0][b] = c;
  }
  for (uint32_t b = 0; b < 256; b++)
    for (int k = 1; k < 8; k++)
      table[k][b] = (table[k - 1][b] >> 8) ^ table[0][table[k - 1][b] & 0xFF];
}

uint32_t hc_crc32c_sw(uint32_t crc, const void *data, size_t len) {
  pthread_once(&table_once, crc_init_tables);
  const uint8_t *p = data;
  uint32_t c = ~crc;
  for (; len >= 8; p += 8, len -= 8) {
    uint32_t lo = c ^ hc_get32(p), hi = hc_get32(p + 4);
    c = table[7][lo & 0xFF] ^ table[6][(lo >> 8) & 0xFF] ^
        table[5][(lo >> 16) & 0xFF] ^ table[4][lo >> 24] ^ table[3][hi & 0xFF] ^
        table[2][(hi >> 8) & 0xFF] ^ table[1][(hi >> 16) & 0xFF] ^
        table[0][hi >> 24];
  }
  while (len--)
    c = (c >> 8) ^ table[0][(c ^ *p++) & 0xFF];
  return ~c;
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <nmmintrin.h>

/* The crc32 instruction computes exactly CRC-32C; compiled for SSE4.2 only
 * here and called only when the CPU reports it. */
__attribute__((target("sse4.2"))) static uint32_t
crc_hw(uint32_t crc, const uint8_t *p, size_t len) {
  uint64_t c = ~crc;
  for (; len >= 8; p += 8, len -= 8) {
    uint64_t v;
    memcpy(&v, p, 8);
    c = _mm_crc32_u64(c, v);
  }
  uint32_t c32 = (uint32_t)c;
  while (len--)
    c32 = _mm_crc32_u8(c32, *p++);
  return ~c32;
}

uint32_t hc_crc32c(uint32_t crc, const void *data, size_t len) {
  static int have_hw = -1; /* benign: every thread computes the same value */
  int hw = __atomic_load_n(&have_hw, __ATOMIC_RELAXED);
  if (hw < 0) {
    __builtin_cpu_init();
    hw = __builtin_cpu_supports("sse4.2") ? 1 : 0;
    __atomic_store_n(&have_hw, hw, __ATOMIC_RELAXED);
  }
  return hw ? crc_hw(crc, data, len) : hc_crc32c_sw(crc, data, len);
}
#else
uint32_t hc_crc32c(uint32_t crc, const void *data, size_t len) {
  return hc_crc32c_sw(crc, data, len);
}
#endif
