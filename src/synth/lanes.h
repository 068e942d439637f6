/* GCC vector types for runs of pixels. Every lane does the scalar code's
 * operations in the scalar order (the build contracts nothing into FMA),
 * and IEEE division and square root round each lane as the scalar ones
 * do, so every lane gives the scalar value bit for bit. Vectors go to
 * functions by pointer: by value their ABI would depend on AVX. */
#ifndef HC_SYNTH_LANES_H
#define HC_SYNTH_LANES_H

#include <math.h>
#include <stdint.h>

/* x86-64 with GCC's intrinsics: SSE2 on every core, AVX2 where the code
 * asks the CPU at run time. */
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define HC_LANES_X86 1
#endif

typedef float v16f __attribute__((vector_size(64)));
typedef int32_t v16i __attribute__((vector_size(64)));
typedef double v4d __attribute__((vector_size(32)));
typedef float v4f __attribute__((vector_size(16)));
typedef int32_t v4i __attribute__((vector_size(16)));

/* Square roots in place. */
static inline void v4_sqrtf(v4f *x) {
#ifdef HC_LANES_X86
  _mm_storeu_ps((float *)x, _mm_sqrt_ps(_mm_loadu_ps((float *)x)));
#else
  for (int k = 0; k < 4; k++)
    (*x)[k] = sqrtf((*x)[k]);
#endif
}

static inline void v16_sqrt(v16f *x) {
  for (int k = 0; k < 16; k += 4)
    v4_sqrtf((v4f *)((float *)x + k));
}

static inline void v4_sqrt(v4d *x) {
#ifdef HC_LANES_X86
  for (int k = 0; k < 4; k += 2)
    _mm_storeu_pd((double *)x + k, _mm_sqrt_pd(_mm_loadu_pd((double *)x + k)));
#else
  for (int k = 0; k < 4; k++)
    (*x)[k] = sqrt((*x)[k]);
#endif
}

/* m ? a : b per lane (m: all ones or zero), and fmaxf(0, x) per lane
 * (the scalar code's x > 0 ? x : 0). */
#define V16_SEL(m, a, b) ((v16f)(((v16i)(a) & (m)) | ((v16i)(b) & ~(m))))
#define V16_POS0(x) V16_SEL((x) > 0.0f, (x), (v16f){0})
#define V4_SEL(m, a, b) ((v4f)(((v4i)(a) & (m)) | ((v4i)(b) & ~(m))))
#define V4_POS0(x) V4_SEL((x) > 0.0f, (x), (v4f){0})

/* Lanes of a and b picked by the 4 indices (0-3 a, 4-7 b). */
#ifdef __clang__
#define V4_SHUF(a, b, i, j, k, l) __builtin_shufflevector(a, b, i, j, k, l)
#else
#define V4_SHUF(a, b, i, j, k, l) __builtin_shuffle(a, b, (v4i){i, j, k, l})
#endif

/* 4 points stored x y z x y z ... (12 floats) to lanes x, y, z and back:
 * moves of the same bits. */
static inline void v4_load3(const float *a, v4f v[3]) {
  v4f p, q, r;
  __builtin_memcpy(&p, a, sizeof p);
  __builtin_memcpy(&q, a + 4, sizeof q);
  __builtin_memcpy(&r, a + 8, sizeof r);
  v[0] = V4_SHUF(V4_SHUF(p, q, 0, 3, 6, 5), r, 0, 1, 2, 5);
  v[1] = V4_SHUF(V4_SHUF(p, q, 1, 4, 7, 0), r, 0, 1, 2, 6);
  v[2] = V4_SHUF(V4_SHUF(p, q, 2, 5, 0, 0), r, 0, 1, 4, 7);
}

static inline void v4_store3(float *a, const v4f v[3]) {
  v4f p = V4_SHUF(V4_SHUF(v[0], v[1], 0, 4, 1, 5), v[2], 0, 1, 4, 2);
  v4f q = V4_SHUF(V4_SHUF(v[1], v[2], 1, 5, 2, 6), v[0], 0, 1, 6, 2);
  v4f r = V4_SHUF(V4_SHUF(v[0], v[1], 3, 7, 3, 7), v[2], 6, 0, 1, 7);
  __builtin_memcpy(a, &p, sizeof p);
  __builtin_memcpy(a + 4, &q, sizeof q);
  __builtin_memcpy(a + 8, &r, sizeof r);
}

#endif
