/* Deterministic randomness for the synthetic takes: a counter-based hash
 * (no hidden state, so any pixel renders the same on any thread), sensor
 * noise, and smooth value noise for textures (cloth, ground). */
#ifndef HC_SYNTH_NOISE_H
#define HC_SYNTH_NOISE_H

#include <stdint.h>

/* splitmix64's finaliser: a strong 64-bit mix. */
static inline uint64_t hc_mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
static inline uint64_t hc_hash2(uint64_t a, uint64_t b) {
  return hc_mix64(a * 0x9e3779b97f4a7c15ULL + hc_mix64(b + 0x632be59bd9b4e019ULL));
}
/* Uniform in [0, 1) from 24 bits of a hash. */
static inline float hc_unit(uint64_t h) {
  return (float)(h >> 40) * (1.0f / 16777216.0f);
}
/* Approximately standard normal: Irwin-Hall sum of four 16-bit uniforms,
 * scaled to unit variance (bounded at +-3.46, harmless for sensor noise). */
static inline float hc_gauss(uint64_t h) {
  uint32_t s = (uint32_t)(h & 0xffff) + (uint32_t)((h >> 16) & 0xffff) +
               (uint32_t)((h >> 32) & 0xffff) + (uint32_t)(h >> 48);
  return ((float)s - 131070.0f) * (1.7320508f / 65535.0f);
}

/* Seeded PRNG for scene set-up (positions, phases): a counter. */
typedef struct hc_rng {
  uint64_t key, n;
} hc_rng;
static inline void hc_rng_init(hc_rng *r, uint64_t seed, uint64_t stream) {
  r->key = hc_hash2(seed, stream);
  r->n = 0;
}
static inline float hc_rng_uniform(hc_rng *r, float lo, float hi) {
  return lo + (hi - lo) * hc_unit(hc_hash2(r->key, r->n++));
}

/* Smooth value noise in about [-1, 1] with unit lattice spacing. */
float hc_value_noise2(uint64_t key, float x, float y);
/* Sum of octaves (gain 1/2, lacunarity 2), normalised to about [-1, 1]. */
float hc_fbm2(uint64_t key, float x, float y, int octaves);

#endif
