#include "noise.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static float lattice(uint64_t key, int64_t i, int64_t j) {
  uint64_t h = hc_hash2(key, (uint64_t)i * 0x1f1f1f1f1ULL ^ (uint64_t)j);
  return hc_unit(h) * 2.0f - 1.0f;
}

/* A lattice value from the table when it holds (i, j): the same value. */
static float lattice_at(const hc_lattice *t, uint64_t key, int64_t i,
                        int64_t j) {
  if (t && i >= t->i0 && j >= t->j0 && i < t->i0 + t->ni && j < t->j0 + t->nj)
    return t->v[(size_t)(j - t->j0) * (size_t)t->ni + (size_t)(i - t->i0)];
  return lattice(key, i, j);
}

static float value_noise(const hc_lattice *t, uint64_t key, float x, float y) {
  float fx = floorf(x), fy = floorf(y);
  int64_t i = (int64_t)fx, j = (int64_t)fy;
  float u = x - fx, v = y - fy;
  u = u * u * (3 - 2 * u); /* smoothstep: C1 between cells */
  v = v * v * (3 - 2 * v);
  float a, b, c, d;
  int64_t di = t ? i - t->i0 : -1, dj = t ? j - t->j0 : -1;
  if (di >= 0 && dj >= 0 && di + 1 < t->ni && dj + 1 < t->nj) {
    /* the whole cell is in the table: one bounds test, four reads */
    const float *q = t->v + (size_t)dj * (size_t)t->ni + (size_t)di;
    a = q[0];
    b = q[1];
    c = q[t->ni];
    d = q[t->ni + 1];
  } else {
    a = lattice_at(t, key, i, j);
    b = lattice_at(t, key, i + 1, j);
    c = lattice_at(t, key, i, j + 1);
    d = lattice_at(t, key, i + 1, j + 1);
  }
  return (a + (b - a) * u) + ((c + (d - c) * u) - (a + (b - a) * u)) * v;
}

float hc_value_noise2(uint64_t key, float x, float y) {
  return value_noise(NULL, key, x, y);
}

static float fbm(const hc_noise_tab *t, uint64_t key, float x, float y,
                 int octaves) {
  float sum = 0, amp = 1, norm = 0;
  for (int o = 0; o < octaves; o++) {
    const hc_lattice *l = t && o < HC_NOISE_TAB_OCTAVES ? &t->oct[o] : NULL;
    sum += amp * value_noise(l, key + (uint64_t)o, x, y);
    norm += amp;
    amp *= 0.5f;
    x *= 2.0f;
    y *= 2.0f;
  }
  return sum / norm;
}

float hc_fbm2(uint64_t key, float x, float y, int octaves) {
  return fbm(NULL, key, x, y, octaves);
}

float hc_fbm2_tab(const hc_noise_tab *t, float x, float y) {
  return fbm(t, t->key, x, y, t->octaves);
}

hc_status hc_noise_tab_init(hc_noise_tab *t, uint64_t key, int octaves,
                            float x0, float y0, float x1, float y1) {
  memset(t, 0, sizeof *t);
  t->key = key;
  t->octaves = octaves;
  for (int o = 0; o < octaves && o < HC_NOISE_TAB_OCTAVES; o++) {
    float s = (float)(1 << o);
    hc_lattice *l = &t->oct[o];
    l->i0 = (int64_t)floorf(x0 * s) - 1;
    l->j0 = (int64_t)floorf(y0 * s) - 1;
    l->ni = (int)((int64_t)floorf(x1 * s) + 3 - l->i0);
    l->nj = (int)((int64_t)floorf(y1 * s) + 3 - l->j0);
    l->v = malloc((size_t)l->ni * (size_t)l->nj * sizeof *l->v);
    if (!l->v) {
      hc_noise_tab_free(t);
      return hc_fail(HC_E_NOMEM, "noise: no memory for a lattice table");
    }
    for (int j = 0; j < l->nj; j++)
      for (int i = 0; i < l->ni; i++)
        l->v[(size_t)j * l->ni + i] =
            lattice(key + (uint64_t)o, l->i0 + i, l->j0 + j);
  }
  return HC_OK;
}

void hc_noise_tab_free(hc_noise_tab *t) {
  for (int o = 0; o < HC_NOISE_TAB_OCTAVES; o++)
    free(t->oct[o].v);
  memset(t, 0, sizeof *t);
}
