/* Cast-shadow removal, four colour models (studio paper, section 4); see
 * src/seg/shadow.c for the C reference of the same operations, in the same
 * order, so that both give the same mask. */
#include "common.h"

#define SHADOW_LABEL 50
#define SHADOW_FG 255
#define SHADOW_PI_4 0.78539816339744830962f
#define SHADOW_PI_2 1.57079632679489661923f

/* Eq. 6 guarded against a black plate: (F + 1) / (B + 1). */
inline float8 shadow_factor8(float8 f, float8 b) {
  return (f + 1.0f) / (b + 1.0f);
}

inline float8 shadow_max3(hc_rgb8 c) { return fmax(c.r, fmax(c.g, c.b)); }
inline float8 shadow_min3(hc_rgb8 c) { return fmin(c.r, fmin(c.g, c.b)); }

/* Cephes atanf on [0, 1] (the reference's atan01): no library atan, so
 * that host and device round identically. */
inline float8 shadow_atan01(float8 t) {
  int8 big = t > 0.41421356f;
  float8 x = select(t, (t - 1.0f) / (t + 1.0f), big);
  float8 y0 = select((float8)(0.0f), (float8)(SHADOW_PI_4), big);
  float8 z = x * x;
  float8 p = (((8.05374449538e-2f * z - 1.38776856032e-1f) * z +
               1.99777106478e-1f) * z - 3.33329491539e-1f) * z * x + x;
  return y0 + p;
}

/* atan(n / d) for whole channel values n, d >= 0; d = 0 gives pi/2. */
inline float8 shadow_atan_ratio8(float8 n, float8 d) {
  float8 lo = fmin(n, d), hi = fmax(fmax(n, d), 1.0f);
  float8 a = shadow_atan01(lo / hi);
  return select(a, SHADOW_PI_2 - a, n > d);
}

/* Hue in degrees [0, 360), 0 for greys (d = max - min = 0). */
inline float8 shadow_hue8(hc_rgb8 c, float8 mx, float8 d) {
  float8 hr = 60.0f * (c.g - c.b) / d;
  float8 hg = 60.0f * (c.b - c.r) / d + 120.0f;
  float8 hb = 60.0f * (c.r - c.g) / d + 240.0f;
  float8 h = select(select(hb, hg, mx == c.g), hr, mx == c.r);
  h = select(h, h + 360.0f, h < 0.0f);
  return select((float8)(0.0f), h, d > 0.0f);
}

/* Eq. 9 with the lower bound: ratio_lo <= c^k < tau_cand, k = R, G, B. */
inline int8 shadow_candidate8(hc_rgb8 f, hc_rgb8 b, float lo, float hi) {
  float8 cr = shadow_factor8(f.r, b.r), cg = shadow_factor8(f.g, b.g);
  float8 cb = shadow_factor8(f.b, b.b);
  return (cr >= lo) & (cr < hi) & (cg >= lo) & (cg < hi) & (cb >= lo) &
         (cb < hi);
}

/* Foreground lanes inside the image, in the ground region unless that is
 * switched off, not too dark (max channel of the frame >= dark). */
inline int8 shadow_eligible8(uchar8 lab, __global const uchar *ground,
                             hc_rgb8 f, size_t px, int x0, int width,
                             int inside_ground, float dark) {
  int8 ok = (convert_int8(lab) == SHADOW_FG) & hc_lanes_inside(x0, width);
  ok &= shadow_max3(f) >= dark;
  if (inside_ground)
    ok &= convert_int8(vload8(0, ground + px)) == 255;
  return ok;
}

inline void shadow_store8(__global uchar *label, size_t px, uchar8 lab,
                          int8 shadow) {
  uchar8 out = select(lab, (uchar8)(SHADOW_LABEL), convert_char8(shadow));
  vstore8(out, 0, label + px);
}

/* Values at x0 - 2 .. x0 + 9 of one half row, x clamped to the image
 * (never into the padding), in lanes 0..11. */
inline float16 shadow_row12(__global const half *row, int x0, int width) {
  if (x0 >= 2 && x0 + 9 < width)
    return (float16)(vload_half8(0, row + x0 - 2), vload_half4(0, row + x0 + 6),
                     (float4)(0.0f));
  float v[16];
  for (int i = 0; i < 12; i++)
    v[i] = vload_half(clamp(x0 - 2 + i, 0, width - 1), row);
  for (int i = 12; i < 16; i++)
    v[i] = 0.0f;
  return vload16(0, v);
}

/* 5x5 means of 8 pixels: each row summed left to right, rows top to
 * bottom, divided by 25 (the reference's window_mean). */
inline float8 shadow_mean8(__global const half *q, int x0, int y, int width,
                           int height, int pitch) {
  float8 sum = (float8)(0.0f);
  for (int dy = -2; dy <= 2; dy++) {
    int yy = clamp(y + dy, 0, height - 1);
    float16 w = shadow_row12(q + (size_t)yy * pitch, x0, width);
    sum += w.s01234567 + w.s12345678 + w.s23456789 + w.s3456789a +
           w.s456789ab;
  }
  return sum / 25.0f;
}

/* ---- per-pixel passes into scratch: three half planes ---- */

__kernel void shadow_rgb_factors(__global const uchar *frame,
                                 __global const uchar *plate,
                                 __global half *q, int pitch, int plane) {
  size_t px = (size_t)get_global_id(1) * pitch + get_global_id(0) * HC_PPW;
  hc_rgb8 f = hc_load_rgb8(frame, px), b = hc_load_rgb8(plate, px);
  vstore_half8_rte(shadow_factor8(f.r, b.r), 0, q + px);
  vstore_half8_rte(shadow_factor8(f.g, b.g), 0, q + plane + px);
  vstore_half8_rte(shadow_factor8(f.b, b.b), 0, q + 2 * (size_t)plane + px);
}

/* |c_i^F - c_i^B| of eq. 10, c1 = atan(R / max(G, B)) and so on. */
__kernel void shadow_c123_diffs(__global const uchar *frame,
                                __global const uchar *plate,
                                __global half *q, int pitch, int plane) {
  size_t px = (size_t)get_global_id(1) * pitch + get_global_id(0) * HC_PPW;
  hc_rgb8 f = hc_load_rgb8(frame, px), b = hc_load_rgb8(plate, px);
  float8 d1 = fabs(shadow_atan_ratio8(f.r, fmax(f.g, f.b)) -
                   shadow_atan_ratio8(b.r, fmax(b.g, b.b)));
  float8 d2 = fabs(shadow_atan_ratio8(f.g, fmax(f.r, f.b)) -
                   shadow_atan_ratio8(b.g, fmax(b.r, b.b)));
  float8 d3 = fabs(shadow_atan_ratio8(f.b, fmax(f.r, f.g)) -
                   shadow_atan_ratio8(b.b, fmax(b.r, b.g)));
  vstore_half8_rte(d1, 0, q + px);
  vstore_half8_rte(d2, 0, q + plane + px);
  vstore_half8_rte(d3, 0, q + 2 * (size_t)plane + px);
}

/* ---- decision kernels, one signature; t holds the model's thresholds ---- */

#define SHADOW_DECIDE_ARGS                                                     \
  __global const uchar *frame, __global const uchar *plate,                    \
      __global uchar *label, __global const uchar *ground,                     \
      __global const half *q, int width, int height, int pitch,                \
      int inside_ground, float dark, float8 t

/* Eq. 7 on 5x5 mean factors, which must lie in [ratio_lo, ratio_hi).
 * t = (ratio_lo, tau_C, ratio_hi). */
__kernel void shadow_rgb_decide(SHADOW_DECIDE_ARGS) {
  int x0 = get_global_id(0) * HC_PPW, y = get_global_id(1);
  size_t px = (size_t)y * pitch + x0, plane = (size_t)pitch * height;
  uchar8 lab = vload8(0, label + px);
  int8 ok = shadow_eligible8(lab, ground, hc_load_rgb8(frame, px), px, x0,
                             width, inside_ground, dark);
  if (!any(ok))
    return;
  float8 mr = shadow_mean8(q, x0, y, width, height, pitch);
  float8 mg = shadow_mean8(q + plane, x0, y, width, height, pitch);
  float8 mb = shadow_mean8(q + 2 * plane, x0, y, width, height, pitch);
  float lo = t.s0, tau = t.s1, hi = t.s2;
  ok &= (mr >= lo) & (mr < hi) & (mg >= lo) & (mg < hi) & (mb >= lo) &
        (mb < hi);
  ok &= (fabs(mr - mg) < tau) & (fabs(mr - mb) < tau) & (fabs(mg - mb) < tau);
  shadow_store8(label, px, lab, ok);
}

/* Eq. 8. t = (beta1, beta2, tau_S, tau_H, sat_for_hue). */
__kernel void shadow_hsv_decide(SHADOW_DECIDE_ARGS) {
  int x0 = get_global_id(0) * HC_PPW, y = get_global_id(1);
  size_t px = (size_t)y * pitch + x0;
  uchar8 lab = vload8(0, label + px);
  hc_rgb8 f = hc_load_rgb8(frame, px), b = hc_load_rgb8(plate, px);
  int8 ok = shadow_eligible8(lab, ground, f, px, x0, width, inside_ground, dark);
  float8 vf = shadow_max3(f), vb = shadow_max3(b);
  float8 df = vf - shadow_min3(f), db = vb - shadow_min3(b);
  float8 sf = select((float8)(0.0f), df / vf, vf > 0.0f);
  float8 sb = select((float8)(0.0f), db / vb, vb > 0.0f);
  float8 ratio = shadow_factor8(vf, vb);
  ok &= (ratio >= t.s0) & (ratio <= t.s1) & (sf - sb <= t.s2);
  float8 dh = fabs(shadow_hue8(f, vf, df) - shadow_hue8(b, vb, db));
  dh = select(dh, 360.0f - dh, dh > 180.0f);
  ok &= (sf < t.s4) | (sb < t.s4) | (dh <= t.s3);
  shadow_store8(label, px, lab, ok);
}

/* Eq. 10 on 5x5 mean differences, eq. 9 on the pixel itself.
 * t = (ratio_lo, tau_cand, tau_c1c2c3). */
__kernel void shadow_c123_decide(SHADOW_DECIDE_ARGS) {
  int x0 = get_global_id(0) * HC_PPW, y = get_global_id(1);
  size_t px = (size_t)y * pitch + x0, plane = (size_t)pitch * height;
  uchar8 lab = vload8(0, label + px);
  hc_rgb8 f = hc_load_rgb8(frame, px), b = hc_load_rgb8(plate, px);
  int8 ok = shadow_eligible8(lab, ground, f, px, x0, width, inside_ground, dark);
  ok &= shadow_candidate8(f, b, t.s0, t.s1);
  if (!any(ok))
    return;
  float8 m1 = shadow_mean8(q, x0, y, width, height, pitch);
  float8 m2 = shadow_mean8(q + plane, x0, y, width, height, pitch);
  float8 m3 = shadow_mean8(q + 2 * plane, x0, y, width, height, pitch);
  ok &= (m1 < t.s2) & (m2 < t.s2) & (m3 < t.s2);
  shadow_store8(label, px, lab, ok);
}

/* Eqs. 9 and 11: r = R / (R + G + B), b = B / (R + G + B).
 * t = (ratio_lo, tau_cand, tau_r, tau_b). */
__kernel void shadow_nrgb_decide(SHADOW_DECIDE_ARGS) {
  int x0 = get_global_id(0) * HC_PPW, y = get_global_id(1);
  size_t px = (size_t)y * pitch + x0;
  uchar8 lab = vload8(0, label + px);
  hc_rgb8 f = hc_load_rgb8(frame, px), b = hc_load_rgb8(plate, px);
  int8 ok = shadow_eligible8(lab, ground, f, px, x0, width, inside_ground, dark);
  ok &= shadow_candidate8(f, b, t.s0, t.s1);
  float8 nf = fmax(f.r + f.g + f.b, 1.0f), nb = fmax(b.r + b.g + b.b, 1.0f);
  ok &= (fabs(f.r / nf - b.r / nb) < t.s2) & (fabs(f.b / nf - b.b / nb) < t.s3);
  shadow_store8(label, px, lab, ok);
}
