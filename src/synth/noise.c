#include "noise.h"

#include <math.h>

static float lattice(uint64_t key, int64_t i, int64_t j) {
  uint64_t h = hc_hash2(key, (uint64_t)i * 0x1f1f1f1f1ULL ^ (uint64_t)j);
  return hc_unit(h) * 2.0f - 1.0f;
}

float hc_value_noise2(uint64_t key, float x, float y) {
  float fx = floorf(x), fy = floorf(y);
  int64_t i = (int64_t)fx, j = (int64_t)fy;
  float u = x - fx, v = y - fy;
  u = u * u * (3 - 2 * u); /* smoothstep: C1 between cells */
  v = v * v * (3 - 2 * v);
  float a = lattice(key, i, j), b = lattice(key, i + 1, j);
  float c = lattice(key, i, j + 1), d = lattice(key, i + 1, j + 1);
  return (a + (b - a) * u) + ((c + (d - c) * u) - (a + (b - a) * u)) * v;
}

float hc_fbm2(uint64_t key, float x, float y, int octaves) {
  float sum = 0, amp = 1, norm = 0;
  for (int o = 0; o < octaves; o++) {
    sum += amp * hc_value_noise2(key + (uint64_t)o, x, y);
    norm += amp;
    amp *= 0.5f;
    x *= 2.0f;
    y *= 2.0f;
  }
  return sum / norm;
}
