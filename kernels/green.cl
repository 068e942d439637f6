/* Green filtering: BGF (eq. 1) and AGF (eqs. 2-4); see src/seg/green.c for
 * the C reference of the same operations in the same order. */
#include "common.h"

/* Lanes that are foreground, inside the image and flagged become 0; label
 * values 0 and 50 and padding columns stay as they are. */
inline uchar8 green_clear(uchar8 lab, int8 bg, int x0, int width) {
  int8 hit = bg & (convert_int8(lab) == (int8)(255)) &
             hc_lanes_inside(x0, width);
  return select(lab, (uchar8)(0), convert_char8(hit));
}

/* Eq. 1 on the frame. */
__kernel void green_bgf(__global const uchar *frame, __global uchar *label,
                        int width, int pitch, float tau1, float tau2) {
  int x0 = get_global_id(0) * HC_PPW;
  size_t px = (size_t)get_global_id(1) * pitch + x0;
  hc_rgb8 f = hc_load_rgb8(frame, px);
  int8 bg = (f.g - f.r > tau1) & (f.g - f.b > tau2);
  vstore8(green_clear(vload8(0, label + px), bg, x0, width), 0, label + px);
}

/* Eq. 2 with +1 (src/seg/green.h): four half planes of pitch * height,
 * phi1 and phi2 of the frame, then of the plate. */
__kernel void green_factors(__global const uchar *frame,
                            __global const uchar *plate, __global half *fac,
                            int pitch, int height) {
  size_t plane = (size_t)pitch * height;
  size_t px = (size_t)get_global_id(1) * pitch + get_global_id(0) * HC_PPW;
  hc_rgb8 f = hc_load_rgb8(frame, px), b = hc_load_rgb8(plate, px);
  float8 fg = f.g + 1.0f, bg = b.g + 1.0f;
  vstore_half8_rte(fg / (f.r + 1.0f), 0, fac + px);
  vstore_half8_rte(fg / (f.b + 1.0f), 0, fac + plane + px);
  vstore_half8_rte(bg / (b.r + 1.0f), 0, fac + 2 * plane + px);
  vstore_half8_rte(bg / (b.b + 1.0f), 0, fac + 3 * plane + px);
}

/* Pixels x0-4 .. x0+11 of one row, x clamped to the image (replicated
 * border, never padding). */
inline float16 green_row16(__global const half *pl, size_t row, int x0,
                           int width) {
  int xs = x0 - 4;
  if (xs >= 0 && xs + 15 < width)
    return vload_half16(0, pl + row + xs);
  float v[16];
  for (int i = 0; i < 16; i++)
    v[i] = vload_half(0, pl + row + clamp(xs + i, 0, width - 1));
  return vload16(0, v);
}

/* 5x5 means of 8 pixels: column sums top to bottom, then the five column
 * sums of each window left to right, times 0.04f, as agf_mean5 in the
 * reference. Lane j of window column dx is element j + dx + 4. */
inline float8 green_mean5(__global const half *pl, int x0, int y, int width,
                          int height, int pitch) {
  float16 cs = 0.0f;
  for (int dy = -2; dy <= 2; dy++) {
    size_t row = (size_t)clamp(y + dy, 0, height - 1) * pitch;
    cs += green_row16(pl, row, x0, width);
  }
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

__kernel void green_agf(__global const half *fac, __global uchar *label,
                        int width, int height, int pitch, float alpha1,
                        float alpha2, float t) {
  int x0 = get_global_id(0) * HC_PPW, y = get_global_id(1);
  size_t plane = (size_t)pitch * height, px = (size_t)y * pitch + x0;
  uchar8 lab = vload8(0, label + px);
  /* Most pixels are background after subtraction: skip their windows. */
  if (!any(convert_int8(lab) == (int8)(255)))
    return;
  float8 f1 = green_mean5(fac, x0, y, width, height, pitch);
  float8 f2 = green_mean5(fac + plane, x0, y, width, height, pitch);
  float8 b1 = green_mean5(fac + 2 * plane, x0, y, width, height, pitch);
  float8 b2 = green_mean5(fac + 3 * plane, x0, y, width, height, pitch);
  int8 bg = green_agf8(f1, b1, alpha1, t) & green_agf8(f2, b2, alpha2, t);
  vstore8(green_clear(lab, bg, x0, width), 0, label + px);
}
