/* Little-endian byte order for everything that goes on the wire or to
 * disk (packets, control messages, take files), byte by byte: the same
 * bytes on any host, no alignment needed. */
#ifndef HC_CORE_LE_H
#define HC_CORE_LE_H

#include <stdint.h>

static inline void hc_put16(uint8_t *p, uint16_t v) {
  p[0] = (uint8_t)v;
  p[1] = (uint8_t)(v >> 8);
}
static inline void hc_put32(uint8_t *p, uint32_t v) {
  hc_put16(p, (uint16_t)v);
  hc_put16(p + 2, (uint16_t)(v >> 16));
}
static inline void hc_put64(uint8_t *p, uint64_t v) {
  hc_put32(p, (uint32_t)v);
  hc_put32(p + 4, (uint32_t)(v >> 32));
}
static inline uint16_t hc_get16(const uint8_t *p) {
  return (uint16_t)(p[0] | p[1] << 8);
}
static inline uint32_t hc_get32(const uint8_t *p) {
  return (uint32_t)hc_get16(p) | (uint32_t)hc_get16(p + 2) << 16;
}
static inline uint64_t hc_get64(const uint8_t *p) {
  return (uint64_t)hc_get32(p) | (uint64_t)hc_get32(p + 4) << 32;
}

#endif
