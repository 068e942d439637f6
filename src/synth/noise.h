/* Deterministic randomness for the synthetic takes: a counter-based hash
 * (no hidden state, so any pixel renders the same on any thread), sensor
 * noise, and smooth value noise for textures (cloth, ground). */
#ifndef HC_SYNTH_NOISE_H
#define HC_SYNTH_NOISE_H

#include <stdint.h>

#include "../core/status.h"

/* splitmix64's finaliser: a strong 64-bit mix. */
static inline uint64_t hc_mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
static inline uint64_t hc_hash2(uint64_t a, uint64_t b) {
  return hc_mix64(a * 0x9e3779b97f4a7c15ULL +
                  hc_mix64(b + 0x632be59bd9b4e019ULL));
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

/* The lattice values of one octave over a rectangle of cells, computed
 * once: textures of a fixed extent (the studio's cloth) then cost a table
 * read instead of two hashes per lattice point, with the same values. */
#define HC_NOISE_TAB_OCTAVES 4
typedef struct hc_lattice {
  int64_t i0, j0;
  int ni, nj;
  float *v;
} hc_lattice;
typedef struct hc_noise_tab {
  uint64_t key;
  int octaves;
  int avx2; /* hc_fbm2_tab_n may take its AVX2 path (set by init) */
  hc_lattice oct[HC_NOISE_TAB_OCTAVES];
} hc_noise_tab;
/* Tables for hc_fbm2(key, x, y, octaves) over [x0, x1] x [y0, y1];
 * points outside fall back to hashing. */
hc_status hc_noise_tab_init(hc_noise_tab *t, uint64_t key, int octaves,
                            float x0, float y0, float x1, float y1);
void hc_noise_tab_free(hc_noise_tab *t);
/* Equals hc_fbm2(t->key, x, y, t->octaves) bit for bit. */
float hc_fbm2_tab(const hc_noise_tab *t, float x, float y);
/* out[k] = hc_fbm2_tab(t, x[k], y[k]) bit for bit, k < n: 8 points per
 * step on AVX2 cores (the same float operations, no FMA). */
void hc_fbm2_tab_n(const hc_noise_tab *t, const float *x, const float *y,
                   float *out, int n);

#endif
