/* Background subtraction in the spherical colour representation; see
 * src/seg/bgsub.c for the C reference of the same formula. */
#include "common.h"

/* Sub-histograms per group: lane k counts into copy k % BGSUB_SUBS, so
 * that runs of equal bins do not wait on each other's increments. */
#define BGSUB_SUBS 4

/* Spherical difference of 8 pixels: sin(angle) * conf + wb * brightness
 * term, as numerator and denominator (hc_bgsub_parts: the same operations
 * in the same order). */
inline float8 bgsub_parts8(hc_rgb8 f, hc_rgb8 b, float wb, float dw,
                           float8 *den) {
  float8 ff = f.r * f.r + f.g * f.g + f.b * f.b;
  float8 pp = b.r * b.r + b.g * b.g + b.b * b.b;
  float8 cx = f.g * b.b - f.b * b.g, cy = f.b * b.r - f.r * b.b;
  float8 cz = f.r * b.g - f.g * b.r;
  float8 cr = sqrt(cx * cx + cy * cy + cz * cz);
  float8 nf = sqrt(ff), nb = sqrt(pp);
  float8 q = nf * nb;
  q = select((float8)(1.0f), q, q > 0.0f);
  float8 m = fmin(nf, nb);
  float8 cn = dw > 0.0f ? m : (float8)(1.0f);
  float8 cd = dw > 0.0f ? m + dw : (float8)(1.0f);
  float8 nb16 = nb + 16.0f;
  float8 num = cr * cn * nb16 + wb * fabs(nf - nb) * q * cd;
  *den = q * cd * nb16;
  return num;
}

/* The difference itself (hc_bgsub_diff). */
inline float8 bgsub_diff8(hc_rgb8 f, hc_rgb8 b, float wb, float dw) {
  float8 den, num = bgsub_parts8(f, b, wb, dw, &den);
  return num / den;
}

/* Bins (hc_bgsub_bin) of the 8 pixels at px. */
inline int8 bgsub_bins8(__global const uchar *frame,
                        __global const uchar *plate, size_t px, float wb,
                        float dw) {
  float8 d =
      bgsub_diff8(hc_load_rgb8(frame, px), hc_load_rgb8(plate, px), wb, dw);
  return clamp(convert_int8_rtz(d * 512.0f), 0, HC_BGSUB_BINS - 1);
}

/* Counts the inside lanes of one 8-pixel block (x0.., image width). */
inline void bgsub_count8(__local uint *lh, int8 bin, int x0, int width) {
  int b[8];
  vstore8(bin, 0, b);
  if (x0 + HC_PPW <= width) {
    for (int i = 0; i < HC_PPW; i++)
      lh[(i % BGSUB_SUBS) * HC_BGSUB_BINS + b[i]]++;
    return;
  }
  for (int i = 0; i < width - x0; i++)
    lh[(i % BGSUB_SUBS) * HC_BGSUB_BINS + b[i]]++;
}

/* Bins of the rows the statistics use (every step-th, hc_bgsub_row_step):
 * sampled row i goes to `bins` at i * pitch, for bgsub_hist and for
 * bgsub_label, which then need not work them out again. A data-parallel
 * pass of its own: inside the histogram's few serial work-items the same
 * arithmetic ran at half the speed. */
__kernel void bgsub_bins(__global const uchar *frame,
                         __global const uchar *plate, __global ushort *bins,
                         int pitch, int step, float wb, float dw) {
  int x0 = get_global_id(0) * HC_PPW, i = get_global_id(1);
  size_t px = (size_t)i * step * pitch + x0;
  int8 bin = bgsub_bins8(frame, plate, px, wb, dw);
  *(__global ushort8 *)(bins + (size_t)i * pitch + x0) = convert_ushort8(bin);
}

/* Histogram of the sampled rows' bins: n groups of one work-item each take
 * every n-th sampled row, count in local memory without atomics and add
 * their nonzero bins to `hist` (zeroed by the host). */
__kernel void bgsub_hist(__global const ushort *bins, __global uint *hist,
                         int width, int rows, int pitch) {
  __local uint lh[BGSUB_SUBS * HC_BGSUB_BINS];
  for (int i = 0; i < BGSUB_SUBS * HC_BGSUB_BINS; i++)
    lh[i] = 0;
  int n = get_num_groups(0);
  for (int i = get_group_id(0); i < rows; i += n) {
    __global const ushort *row = bins + (size_t)i * pitch;
    for (int x0 = 0; x0 < width; x0 += HC_PPW)
      bgsub_count8(lh, convert_int8(*(__global const ushort8 *)(row + x0)), x0,
                   width);
  }
  for (int i = 0; i < HC_BGSUB_BINS; i++) {
    uint c = 0;
    for (int s = 0; s < BGSUB_SUBS; s++)
      c += lh[s * HC_BGSUB_BINS + i];
    if (c)
      atomic_add(&hist[i], c);
  }
}

/* Foreground: above the frame's robust threshold tb and above the pixel's
 * own spread learned with the plate. Sampled rows take their bins from
 * bgsub_bins, the others compare without the division (hc_bgsub_above);
 * padding lanes stay 0. The block's flag (planes.h, flags_d) says whether
 * it has a foreground lane, so that green and shadow skip empty blocks
 * with one load. */
__kernel void bgsub_label(__global const uchar *frame,
                          __global const uchar *plate,
                          __global const ushort *bins,
                          __global const uchar *spread, __global uchar *label,
                          __global uchar *flags, int width, int height,
                          int pitch, int step, int tb, float wb, float dw,
                          int use_spread) {
  int x0 = get_global_id(0) * HC_PPW, y = get_global_id(1);
  size_t px = (size_t)y * pitch + x0;
  /* An all-zero spread (planes.spread_any 0) is not read. */
  int8 own = use_spread
                 ? convert_int8(*(__global const uchar8 *)(spread + px))
                 : (int8)(0);
  int8 t = max(own, (int8)(tb));
  int8 fg;
  if (y % step == 0) {
    int8 bin = convert_int8(
        *(__global const ushort8 *)(bins + (size_t)(y / step) * pitch + x0));
    fg = bin > t;
  } else {
    float8 den, num = bgsub_parts8(hc_load_rgb8(frame, px),
                                   hc_load_rgb8(plate, px), wb, dw, &den);
    fg = (t < HC_BGSUB_BINS - 1) &
         (num * 512.0f >= convert_float8(t + 1) * den);
  }
  uchar8 lab = as_uchar8(convert_char8(fg & hc_lanes_inside(x0, width)));
  *(__global uchar8 *)(label + px) = lab;
  /* A block's rows are contiguous (x0 / 8 * height + y): a tile's flags
   * are one load for the stages that read them. */
  flags[(size_t)get_global_id(0) * height + y] = as_ulong(lab) != 0;
}
