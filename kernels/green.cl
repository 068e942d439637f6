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
  int8 hit = bg & (convert_int8(lab) == (int8)(255)) &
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

/* AGF keeps no factor planes: a work-item owns 8 pixels of each of
 * GREEN_ROWS rows (HC_GREEN_ROWS in green.c) and works out the factors of
 * its window rows from frame and plate, only for rows that a foreground
 * pixel's 5x5 window covers, each row once, in a ring of the last five. */
#define GREEN_ROWS 8

/* Factors (eq. 2 with +1, src/seg/green.h) of 16 pixels of one row:
 * phi1, phi2 of the frame (f1, f2) and of the plate (b1, b2). */
typedef struct {
  float16 f1, f2, b1, b2;
} green_fac16;

/* x rounded to half and back, as hc_green_factor on the host (a half
 * variable needs cl_khr_fp16, a half pointer does not). */
inline float16 green_half16(float16 x) {
  ushort h[16];
  vstore_half16_rte(x, 0, (half *)h);
  return vload_half16(0, (half *)h);
}

/* R, G, B of the 16 pixels xs .. xs+15 of one row, x clamped to the image
 * (replicated border, never padding). Inside the image: one load of 16
 * RGBA words split by shifts, much cheaper here than byte swizzles. */
inline void green_load16(__global const uchar *rgba, size_t row, int xs,
                         int width, float16 *r, float16 *g, float16 *b) {
#ifdef __ENDIAN_LITTLE__
  if (xs >= 0 && xs + 15 < width) {
    uint16 v = vload16(0, (__global const uint *)(rgba + (row + xs) * 4));
    *r = convert_float16(v & 0xffu);
    *g = convert_float16(v >> 8 & 0xffu);
    *b = convert_float16(v >> 16 & 0xffu);
    return;
  }
#endif
  float vr[16], vg[16], vb[16];
  for (int i = 0; i < 16; i++) {
    uchar4 p = vload4(0, rgba + (row + clamp(xs + i, 0, width - 1)) * 4);
    vr[i] = p.x;
    vg[i] = p.y;
    vb[i] = p.z;
  }
  *r = vload16(0, vr);
  *g = vload16(0, vg);
  *b = vload16(0, vb);
}

/* Factors of pixels x0-4 .. x0+11 of image row y (already clamped). */
inline green_fac16 green_factors16(__global const uchar *frame,
                                   __global const uchar *plate, int x0, int y,
                                   int width, int pitch) {
  size_t row = (size_t)y * pitch;
  float16 r, g, b;
  green_fac16 o;
  green_load16(frame, row, x0 - 4, width, &r, &g, &b);
  o.f1 = green_half16((g + 1.0f) / (r + 1.0f));
  o.f2 = green_half16((g + 1.0f) / (b + 1.0f));
  green_load16(plate, row, x0 - 4, width, &r, &g, &b);
  o.b1 = green_half16((g + 1.0f) / (r + 1.0f));
  o.b2 = green_half16((g + 1.0f) / (b + 1.0f));
  return o;
}

/* 5x5 means of 8 pixels from the factors of its five window rows, top to
 * bottom: column sums top to bottom, then the five column sums of each
 * window left to right, times 0.04f, as agf_mean5 in the reference. Lane
 * j of window column dx is element j + dx + 4. */
inline float8 green_mean5(float16 r0, float16 r1, float16 r2, float16 r3,
                          float16 r4) {
  float16 cs = r0 + r1 + r2 + r3 + r4;
  float8 s = cs.s23456789 + cs.s3456789a + cs.s456789ab + cs.s56789abc +
             cs.s6789abcd;
  return s * 0.04f;
}

/* Eqs. 3-4 for one factor, eq. 4 multiplied by pf (> 0): no division. */
inline int8 green_agf8(float8 pf, float8 pb, float alpha, float t) {
  float8 lo = (1.0f - t * pb) * pf;
  float8 hi = (1.0f + t * pb) * pf;
  return (pb > alpha) & (pf > alpha) & (lo < pb) & (pb < hi);
}

/* Eqs. 3-4 on one row of 8 pixels whose window rows, top to bottom, are
 * ring slots (i + 1) % 5 .. i % 5. */
inline int8 green_agf_row(const green_fac16 *w, int i, float alpha1,
                          float alpha2, float t) {
  const green_fac16 *a = w + (i + 1) % 5, *b = w + (i + 2) % 5,
                    *c = w + (i + 3) % 5, *d = w + (i + 4) % 5, *e = w + i % 5;
  float8 f1 = green_mean5(a->f1, b->f1, c->f1, d->f1, e->f1);
  float8 f2 = green_mean5(a->f2, b->f2, c->f2, d->f2, e->f2);
  float8 b1 = green_mean5(a->b1, b->b1, c->b1, d->b1, e->b1);
  float8 b2 = green_mean5(a->b2, b->b2, c->b2, d->b2, e->b2);
  return green_agf8(f1, b1, alpha1, t) & green_agf8(f2, b2, alpha2, t);
}

/* Bit r set when row y0 + r of the 8 pixels at x0 holds a foreground label
 * (padding lanes may set it too; green_clear leaves them alone). */
inline uint green_fg_rows(__global const uchar *label, int x0, int y0,
                          int height, int pitch) {
  uint act = 0;
  for (int r = 0; r < GREEN_ROWS && y0 + r < height; r++) {
    uchar8 lab = green_label8(label, (size_t)(y0 + r) * pitch + x0);
    act |= (uint)any(convert_char8(lab == (uchar8)(255))) << r;
  }
  return act;
}

__kernel void green_agf(__global const uchar *frame,
                        __global const uchar *plate, __global uchar *label,
                        int width, int height, int pitch, float alpha1,
                        float alpha2, float t) {
  int x0 = get_global_id(0) * HC_PPW, y0 = get_global_id(1) * GREEN_ROWS;
  uint act = green_fg_rows(label, x0, y0, height, pitch);
  /* Most pixels are background after subtraction: skip their windows. */
  if (!act)
    return;
  /* Window row i is image row y0 - 2 + i (clamped); output row r reads
   * window rows r .. r + 4, so those are the rows to work out. */
  uint need = act | act << 1 | act << 2 | act << 3 | act << 4;
  green_fac16 w[5];
  for (int i = 0; i < GREEN_ROWS + 4; i++) {
    if (need >> i & 1)
      w[i % 5] = green_factors16(frame, plate, x0,
                                 clamp(y0 - 2 + i, 0, height - 1), width,
                                 pitch);
    int r = i - 4;
    if (r >= 0 && (act >> r & 1))
      green_clear(label, (size_t)(y0 + r) * pitch + x0,
                  green_agf_row(w, i, alpha1, alpha2, t), x0, width);
  }
}
