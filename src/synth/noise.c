#include "noise.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lanes.h"

#ifdef HC_LANES_X86
#define HC_NOISE_AVX2 1 /* chosen at run time */
#endif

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

#ifdef HC_NOISE_AVX2
/* value_noise's table path for 8 points: lanes whose cell lies outside
 * the table are cleared in *ok (the caller redoes them in scalar). */
__attribute__((target("avx2"))) static __m256
value_noise8(const hc_lattice *l, __m256 x, __m256 y, __m256 *ok) {
  __m256 fx = _mm256_floor_ps(x), fy = _mm256_floor_ps(y);
  __m256 i0 = _mm256_set1_ps((float)l->i0), j0 = _mm256_set1_ps((float)l->j0);
  __m256 i1 = _mm256_set1_ps((float)(l->i0 + l->ni - 2));
  __m256 j1 = _mm256_set1_ps((float)(l->j0 + l->nj - 2));
  /* the scalar test 0 <= i - i0 && i - i0 + 1 < ni, exact in float */
  __m256 in = _mm256_and_ps(_mm256_cmp_ps(fx, i0, _CMP_GE_OQ),
                            _mm256_cmp_ps(fx, i1, _CMP_LE_OQ));
  in = _mm256_and_ps(in, _mm256_cmp_ps(fy, j0, _CMP_GE_OQ));
  in = _mm256_and_ps(in, _mm256_cmp_ps(fy, j1, _CMP_LE_OQ));
  *ok = _mm256_and_ps(*ok, in);
  __m256 a, b, c, d;
  /* all 8 points in one cell (neighbouring pixels mostly are): its 4
   * values once, broadcast, instead of 4 gathers; the same values */
  __m256 x0 = _mm256_permute_ps(_mm256_permute2f128_ps(fx, fx, 0), 0);
  __m256 y0 = _mm256_permute_ps(_mm256_permute2f128_ps(fy, fy, 0), 0);
  __m256 one_cell = _mm256_and_ps(_mm256_cmp_ps(fx, x0, _CMP_EQ_OQ),
                                  _mm256_cmp_ps(fy, y0, _CMP_EQ_OQ));
  if (_mm256_movemask_ps(_mm256_and_ps(one_cell, in)) == 0xff) {
    const float *q =
        l->v + (size_t)(_mm256_cvtss_f32(fy) - (float)l->j0) * (size_t)l->ni +
        (size_t)(_mm256_cvtss_f32(fx) - (float)l->i0);
    a = _mm256_set1_ps(q[0]);
    b = _mm256_set1_ps(q[1]);
    c = _mm256_set1_ps(q[l->ni]);
    d = _mm256_set1_ps(q[l->ni + 1]);
  } else {
    __m256i di = _mm256_cvttps_epi32(_mm256_and_ps(_mm256_sub_ps(fx, i0), in));
    __m256i dj = _mm256_cvttps_epi32(_mm256_and_ps(_mm256_sub_ps(fy, j0), in));
    __m256i ni = _mm256_set1_epi32(l->ni);
    __m256i q = _mm256_add_epi32(_mm256_mullo_epi32(dj, ni), di);
    __m256i one = _mm256_set1_epi32(1), q2 = _mm256_add_epi32(q, ni);
    a = _mm256_i32gather_ps(l->v, q, 4);
    b = _mm256_i32gather_ps(l->v, _mm256_add_epi32(q, one), 4);
    c = _mm256_i32gather_ps(l->v, q2, 4);
    d = _mm256_i32gather_ps(l->v, _mm256_add_epi32(q2, one), 4);
  }
  __m256 two = _mm256_set1_ps(2), three = _mm256_set1_ps(3);
  __m256 u = _mm256_sub_ps(x, fx), v = _mm256_sub_ps(y, fy);
  u = _mm256_mul_ps(_mm256_mul_ps(u, u),
                    _mm256_sub_ps(three, _mm256_mul_ps(two, u)));
  v = _mm256_mul_ps(_mm256_mul_ps(v, v),
                    _mm256_sub_ps(three, _mm256_mul_ps(two, v)));
  __m256 ab = _mm256_add_ps(a, _mm256_mul_ps(_mm256_sub_ps(b, a), u));
  __m256 cd = _mm256_add_ps(c, _mm256_mul_ps(_mm256_sub_ps(d, c), u));
  return _mm256_add_ps(ab, _mm256_mul_ps(_mm256_sub_ps(cd, ab), v));
}

/* fbm over 8 points in fbm's order of operations; returns the lanes that
 * stayed inside every octave's table. */
__attribute__((target("avx2"))) static int
fbm8(const hc_noise_tab *t, const float *px, const float *py, float *out) {
  __m256 x = _mm256_loadu_ps(px), y = _mm256_loadu_ps(py);
  __m256 sum = _mm256_setzero_ps(), two = _mm256_set1_ps(2.0f);
  __m256 ok = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
  float amp = 1, norm = 0;
  for (int o = 0; o < t->octaves; o++) {
    __m256 n = value_noise8(&t->oct[o], x, y, &ok);
    sum = _mm256_add_ps(sum, _mm256_mul_ps(_mm256_set1_ps(amp), n));
    norm += amp;
    amp *= 0.5f;
    x = _mm256_mul_ps(x, two);
    y = _mm256_mul_ps(y, two);
  }
  _mm256_storeu_ps(out, _mm256_div_ps(sum, _mm256_set1_ps(norm)));
  return _mm256_movemask_ps(ok);
}

/* Groups of 8 (the last one padded with its first point); lanes outside
 * the tables are redone by the scalar path. */
static void fbm_n_avx2(const hc_noise_tab *t, const float *x, const float *y,
                       float *out, int n) {
  int k0 = 0;
  for (; k0 + 8 <= n; k0 += 8) { /* full groups straight from x, y */
    int ok = fbm8(t, x + k0, y + k0, out + k0);
    for (int k = 0; k < 8 && ok != 0xff; k++)
      if (!(ok >> k & 1))
        out[k0 + k] = hc_fbm2_tab(t, x[k0 + k], y[k0 + k]);
  }
  if (k0 == n)
    return;
  int m = n - k0;
  float bx[8], by[8], bo[8];
  for (int k = 0; k < 8; k++) {
    bx[k] = x[k0 + (k < m ? k : 0)];
    by[k] = y[k0 + (k < m ? k : 0)];
  }
  int ok = fbm8(t, bx, by, bo);
  for (int k = 0; k < m; k++)
    out[k0 + k] = ok >> k & 1 ? bo[k] : hc_fbm2_tab(t, bx[k], by[k]);
}
#endif

void hc_fbm2_tab_n(const hc_noise_tab *t, const float *x, const float *y,
                   float *out, int n) {
#ifdef HC_NOISE_AVX2
  if (t->avx2) {
    fbm_n_avx2(t, x, y, out, n);
    return;
  }
#endif
  for (int k = 0; k < n; k++)
    out[k] = hc_fbm2_tab(t, x[k], y[k]);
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
#ifdef HC_NOISE_AVX2
  /* every octave needs a table of at least one cell (the gathers of an
   * outside lane read cell 0) */
  t->avx2 = octaves <= HC_NOISE_TAB_OCTAVES && __builtin_cpu_supports("avx2");
  for (int o = 0; o < octaves && t->avx2; o++)
    t->avx2 = t->oct[o].ni >= 2 && t->oct[o].nj >= 2;
#endif
  return HC_OK;
}

void hc_noise_tab_free(hc_noise_tab *t) {
  for (int o = 0; o < HC_NOISE_TAB_OCTAVES; o++)
    free(t->oct[o].v);
  memset(t, 0, sizeof *t);
}
