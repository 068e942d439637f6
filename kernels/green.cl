/* Green filtering: BGF (eq. 1) and AGF (eqs. 2-4); see src/seg/green.c for
 * the C reference of the same operations in the same order. */
#include "common.h"

/* The 8 labels at px as one aligned 8-byte word (pitch and x0 are
 * multiples of 8): vload8/vstore8 on bytes compile to byte accesses. */
inline uchar8 green_label8(__global const uchar *label, size_t px) {
  return *(__global const uchar8 *)(label + px);
}

/* Lanes that are foreground, inside the image and flagged become 0; label
 * values 0 and 50 and padding columns stay as they are. */
inline void green_clear(__global uchar *label, size_t px, int8 bg, int x0,
                        int width) {
  uchar8 lab = green_label8(label, px);
  int8 hit = bg & (convert_int8(lab) == (int8)(HC_LABEL_FG)) &
             hc_lanes_inside(x0, width);
  *(__global uchar8 *)(label + px) =
      select(lab, (uchar8)(0), convert_char8(hit));
}

/* Eq. 1 on the frame. */
__kernel void green_bgf(__global const uchar *frame, __global uchar *label,
                        int width, int pitch, float tau1, float tau2) {
  int x0 = get_global_id(0) * HC_PPW;
  size_t px = (size_t)get_global_id(1) * pitch + x0;
  hc_rgb8 f = hc_load_rgb8(frame, px);
  int8 bg = (f.g - f.r > tau1) & (f.g - f.b > tau2);
  green_clear(label, px, bg, x0, width);
}

/* AGF keeps no frame factor planes: a work-item owns 16 pixels of each of
 * HC_GREEN_ROWS rows (the code is written for HC_GREEN_COLS = 16) and
 * works out the factors of its window rows from the frame (and from the
 * plate until the plate cache holds its means), only for rows that a
 * foreground pixel's 5x5 window covers, each row once, in a ring of the
 * last five. */

/* The helpers that take the factor rings: PoCL kept them as calls, the
 * rings passed through memory, a tenth of green_agf's time. */
#define GREEN_INLINE __attribute__((always_inline)) inline

#ifdef __ENDIAN_LITTLE__
#define GREEN_LE 1
#else
#define GREEN_LE 0
#endif

/* green_halfN: x rounded to half and back, as hc_green_factor on the host
 * (a half variable needs cl_khr_fp16, a half pointer does not). */
#define GREEN_HALF(N)                                                          \
  inline float##N green_half##N(float##N x) {                                  \
    ushort h[N];                                                               \
    vstore_half##N##_rte(x, 0, (half *)h);                                     \
    return vload_half##N(0, (half *)h);                                        \
  }

/* green_loadN: R, G, B of the N pixels xs .. xs+N-1 of one row, x clamped
 * to the image (replicated border, never padding). Inside the image on a
 * little-endian device: one load of N RGBA words split by shifts, much
 * cheaper here than byte swizzles. */
#define GREEN_LOAD(N)                                                          \
  GREEN_INLINE void green_load##N(__global const uchar *rgba, size_t row,      \
                                  int xs, int width, float##N *r,              \
                                  float##N *g, float##N *b) {                  \
    if (GREEN_LE && xs >= 0 && xs + N - 1 < width) {                           \
      uint##N v =                                                              \
          vload##N(0, (__global const uint *)(rgba + (row + xs) * 4));         \
      *r = convert_float##N(v & 0xffu);                                        \
      *g = convert_float##N(v >> 8 & 0xffu);                                   \
      *b = convert_float##N(v >> 16 & 0xffu);                                  \
      return;                                                                  \
    }                                                                          \
    float vr[N], vg[N], vb[N];                                                 \
    for (int i = 0; i < N; i++) {                                              \
      uchar4 p = vload4(0, rgba + (row + clamp(xs + i, 0, width - 1)) * 4);    \
      vr[i] = p.x;                                                             \
      vg[i] = p.y;                                                             \
      vb[i] = p.z;                                                             \
    }                                                                          \
    *r = vload##N(0, vr);                                                      \
    *g = vload##N(0, vg);                                                      \
    *b = vload##N(0, vb);                                                      \
  }

GREEN_HALF(16)
GREEN_HALF(8)
GREEN_LOAD(16)
GREEN_LOAD(8)

/* Eqs. 3-4 for one factor, eq. 4 multiplied by pf (> 0): no division. */
inline int8 green_agf8(float8 pf, float8 pb, float alpha, float t) {
  float8 lo = (1.0f - t * pb) * pf;
  float8 hi = (1.0f + t * pb) * pf;
  return (pb > alpha) & (pf > alpha) & (lo < pb) & (pb < hi);
}

/* Ring slot of window row k (0 top .. 4 bottom) of the output row whose
 * bottom window row was just stored in slot i % 5. */
#define GREEN_SLOT(i, k) (((i) + 1 + (k)) % 5)

/* One factor of the 24 pixels x0-4 .. x0+19 of a window row that a
 * 16-pixel work-item (x0 ..) needs: x0-4 .. x0+11 in a, the rest in b. */
typedef struct {
  float16 a;
  float8 b;
} green_f24;

/* Both factors of those 24 pixels of image row y (already clamped). */
GREEN_INLINE void green_factors24(__global const uchar *rgba, int x0, int y,
                                  int width, int pitch, green_f24 *p1,
                                  green_f24 *p2) {
  size_t row = (size_t)y * pitch;
  float16 r, g, b;
  float8 r8, g8, b8;
  green_load16(rgba, row, x0 - 4, width, &r, &g, &b);
  green_load8(rgba, row, x0 + 12, width, &r8, &g8, &b8);
  p1->a = green_half16((g + 1.0f) / (r + 1.0f));
  p2->a = green_half16((g + 1.0f) / (b + 1.0f));
  p1->b = green_half8((g8 + 1.0f) / (r8 + 1.0f));
  p2->b = green_half8((g8 + 1.0f) / (b8 + 1.0f));
}

/* The five column sums of each 5x5 window left to right, times 0.04f, of
 * the 8 pixels whose window columns are elements 2 .. 13 of cs. */
inline float8 green_hsum5(float16 cs) {
  float8 s =
      cs.s23456789 + cs.s3456789a + cs.s456789ab + cs.s56789abc + cs.s6789abcd;
  return s * 0.04f;
}

/* 5x5 means of the 16 pixels x0 .. x0+15 (lo: the first 8, hi: the rest)
 * from one factor's ring: column sums top to bottom, then green_hsum5, as
 * agf_mean5 in the reference (a column sum is per lane, so hi may take
 * its columns from both parts). */
GREEN_INLINE void green_mean5x16(const green_f24 *w, int i, float8 *lo,
                                 float8 *hi) {
  int a = GREEN_SLOT(i, 0), b = GREEN_SLOT(i, 1), c = GREEN_SLOT(i, 2),
      d = GREEN_SLOT(i, 3), e = GREEN_SLOT(i, 4);
  float16 cs = w[a].a + w[b].a + w[c].a + w[d].a + w[e].a;
  float8 cs8 = w[a].b + w[b].b + w[c].b + w[d].b + w[e].b;
  *lo = green_hsum5(cs);
  *hi = green_hsum5((float16)(cs.s89abcdef, cs8));
}

/* The plate's 5x5 means of a row of 16 pixels, b = (phi1 lo, phi1 hi,
 * phi2 lo, phi2 hi) as green_mean5x16: from the plate's rings (b1, b2),
 * or with `cached` from the plate cache's two planes (plane 1 at means,
 * plane 2 at means + plane, indexed like the label; hi only where the
 * work-item has 16 pixels, two). */
GREEN_INLINE void green_plate_means(const green_f24 *b1, const green_f24 *b2,
                                    __global const float *means, size_t plane,
                                    size_t px, int two, int cached, int i,
                                    float8 b[4]) {
  if (!cached) {
    green_mean5x16(b1, i, &b[0], &b[1]);
    green_mean5x16(b2, i, &b[2], &b[3]);
    return;
  }
  b[0] = vload8(0, means + px);
  b[2] = vload8(0, means + plane + px);
  b[1] = two ? vload8(0, means + px + 8) : (float8)(0.0f);
  b[3] = two ? vload8(0, means + plane + px + 8) : (float8)(0.0f);
}

/* Eqs. 3-4 on one row of 16 pixels (lo, hi as green_mean5x16) from the
 * rings of the frame's factors (f1, f2) and the plate's means b. */
GREEN_INLINE void green_agf_row(const green_f24 *f1, const green_f24 *f2,
                                const float8 b[4], int i, float alpha1,
                                float alpha2, float t, int8 *lo, int8 *hi) {
  float8 f1l, f1h, f2l, f2h;
  green_mean5x16(f1, i, &f1l, &f1h);
  green_mean5x16(f2, i, &f2l, &f2h);
  *lo = green_agf8(f1l, b[0], alpha1, t) & green_agf8(f2l, b[2], alpha2, t);
  *hi = green_agf8(f1h, b[1], alpha1, t) & green_agf8(f2h, b[3], alpha2, t);
}

/* Bit j set when label x + j of the 8 at px may be foreground: its top
 * bit is set. Labels are 0, 50 and 255, so that is 255; any other value
 * only costs work, since green_clear tests for 255 itself. Scalar bit
 * tricks on one 8-byte word: vector compares and any() cost more here. */
inline uint green_fg_bits(__global const uchar *label, size_t px) {
#ifdef __ENDIAN_LITTLE__
  ulong v = *(__global const ulong *)(label + px);
  ulong top = v >> 7 & 0x0101010101010101UL; /* byte j: top bit of label j */
  return hc_bits8_of_bytes01(top);
#else
  uchar8 top = green_label8(label, px) >> (uchar8)(7);
  top *= (uchar8)(1, 2, 4, 8, 16, 32, 64, 128);
  return top.s0 | top.s1 | top.s2 | top.s3 | top.s4 | top.s5 | top.s6 | top.s7;
#endif
}

/* Nonzero when one of the 8 pixels at px may hold a foreground label whose
 * plate passes eq. 3 (one byte per 8 pixels of the mask, bit j for pixel
 * j, hc_plate_cache), or without the mask any foreground label (padding
 * lanes may count too; green_clear leaves them alone). */
inline uint green_fg8(__global const uchar *label, __global const uchar *pass,
                      int use_pass, size_t px) {
  uint fg = green_fg_bits(label, px);
  return use_pass ? fg & pass[px / 8] : fg;
}

/* Bit r set when row y0 + r of the 16 pixels at x0 (8 where `two` is 0)
 * may hold foreground by the block flags (planes.h: bgsub_label's, one
 * byte per block of 8 pixels, a block's rows contiguous); every row
 * without them. Two loads for the 16 rows instead of 32 label words. */
inline uint green_flag_rows(__global const uchar *flags, int use_flags,
                            int x0, int y0, int two, int height) {
  if (!use_flags)
    return 0xffffu;
  __global const uchar *f = flags + (size_t)(x0 / HC_PPW) * height + y0;
  __global const uchar *g = two ? f + height : f;
#ifdef __ENDIAN_LITTLE__
  if (y0 + HC_GREEN_ROWS <= height)
    return (uint)hc_fg_bits16(
        as_uchar16((vload16(0, f) | vload16(0, g)) != (uchar16)(0)));
#endif
  uint rows = 0;
  for (int r = 0; r < HC_GREEN_ROWS && y0 + r < height; r++)
    rows |= (uint)((f[r] | g[r]) != 0) << r;
  return rows;
}

/* Bit r set when row y0 + r of the 16 pixels at x0 (8 where the row ends
 * first, `two` = 0) has a pixel for green_fg8; only rows in `rows` (from
 * green_flag_rows) can. */
inline uint green_fg_rows(__global const uchar *label,
                          __global const uchar *pass, int use_pass, int x0,
                          int y0, int two, int height, int pitch, uint rows) {
  uint act = 0;
  for (int r = 0; r < HC_GREEN_ROWS && y0 + r < height; r++) {
    if (!(rows >> r & 1))
      continue;
    size_t px = (size_t)(y0 + r) * pitch + x0;
    uint fg = green_fg8(label, pass, use_pass, px);
    if (two)
      fg |= green_fg8(label, pass, use_pass, px + 8);
    act |= (uint)(fg != 0) << r;
  }
  return act;
}

/* A work-item owns 16 pixels (x0 = 16 * id; the last one of a row whose
 * pitch is an odd multiple of 8 owns 8) of HC_GREEN_ROWS rows. */
__kernel void green_agf(__global const uchar *frame,
                        __global const uchar *plate, __global const uchar *pass,
                        __global const float *means, __global uchar *label,
                        __global const uchar *flags, int width, int height,
                        int pitch, float alpha1, float alpha2, float t,
                        int use_pass, int use_flags) {
  int x0 = get_global_id(0) * HC_GREEN_COLS;
  int y0 = get_global_id(1) * HC_GREEN_ROWS;
  int two = x0 + 8 < pitch;
  uint rows = green_flag_rows(flags, use_flags, x0, y0, two, height);
  if (!rows)
    return;
  uint act =
      green_fg_rows(label, pass, use_pass, x0, y0, two, height, pitch, rows);
  /* Most pixels are background after subtraction, or cannot be green
   * screen by their plate alone: skip their windows. */
  if (!act)
    return;
  /* Window row i is image row y0 - 2 + i (clamped); output row r reads
   * window rows r .. r + 4, so those are the rows to work out. */
  uint need = act | act << 1 | act << 2 | act << 3 | act << 4;
  green_f24 f1[5], f2[5], b1[5], b2[5];
  for (int i = 0; i < HC_GREEN_ROWS + 4; i++) {
    if (need >> i & 1) {
      int y = clamp(y0 - 2 + i, 0, height - 1);
      green_factors24(frame, x0, y, width, pitch, &f1[i % 5], &f2[i % 5]);
      if (!use_pass) /* with the cache the plate's means are stored */
        green_factors24(plate, x0, y, width, pitch, &b1[i % 5], &b2[i % 5]);
    }
    int r = i - 4;
    if (r < 0 || !(act >> r & 1))
      continue;
    int8 lo, hi;
    size_t px = (size_t)(y0 + r) * pitch + x0;
    float8 b[4];
    green_plate_means(b1, b2, means, (size_t)pitch * height, px, two,
                      use_pass, i, b);
    green_agf_row(f1, f2, b, i, alpha1, alpha2, t, &lo, &hi);
    green_clear(label, px, lo, x0, width);
    if (two)
      green_clear(label, px + 8, hi, x0 + 8, width);
  }
}

/* One byte of the plate pass mask: bit j for lane j of ok. */
inline uchar green_pass_byte(int8 ok) {
  uchar8 on = select((uchar8)(0), (uchar8)(1, 2, 4, 8, 16, 32, 64, 128),
                     convert_char8(ok));
  return on.s0 | on.s1 | on.s2 | on.s3 | on.s4 | on.s5 | on.s6 | on.s7;
}

/* The plate pass mask (hc_plate_cache): the plate's side of eq. 3 for
 * both factors, worked out once per plate with the same factors and means
 * as green_agf, on the same 16-pixel work-items; lanes outside the image
 * get 0. The means themselves are kept too, for green_agf's eq. 4. */
__kernel void green_plate_pass(__global const uchar *plate,
                               __global uchar *pass, __global float *means,
                               int width, int height, int pitch, float alpha1,
                               float alpha2) {
  size_t plane = (size_t)pitch * height;
  int x0 = get_global_id(0) * HC_GREEN_COLS;
  int y0 = get_global_id(1) * HC_GREEN_ROWS;
  green_f24 b1[5], b2[5];
  for (int i = 0; i < HC_GREEN_ROWS + 4 && y0 + i - 4 < height; i++) {
    green_factors24(plate, x0, clamp(y0 - 2 + i, 0, height - 1), width, pitch,
                    &b1[i % 5], &b2[i % 5]);
    if (i < 4)
      continue;
    float8 m1l, m1h, m2l, m2h;
    green_mean5x16(b1, i, &m1l, &m1h);
    green_mean5x16(b2, i, &m2l, &m2h);
    size_t px = (size_t)(y0 + i - 4) * pitch + x0;
    pass[px / 8] = green_pass_byte((m1l > alpha1) & (m2l > alpha2) &
                                   hc_lanes_inside(x0, width));
    vstore8(m1l, 0, means + px);
    vstore8(m2l, 0, means + plane + px);
    if (x0 + 8 < pitch) {
      pass[px / 8 + 1] = green_pass_byte((m1h > alpha1) & (m2h > alpha2) &
                                         hc_lanes_inside(x0 + 8, width));
      vstore8(m1h, 0, means + px + 8);
      vstore8(m2h, 0, means + plane + px + 8);
    }
  }
}
