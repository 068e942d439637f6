/* Background subtraction in the spherical colour representation; see
 * src/seg/bgsub.c for the C reference of the same formula. */
#include "common.h"

#define BGSUB_BINS 1024

/* Spherical difference of 8 pixels: sin(angle) + wb * brightness term. */
inline float8 bgsub_diff8(hc_rgb8 f, hc_rgb8 b, float wb, float dw) {
  float8 ff = f.r * f.r + f.g * f.g + f.b * f.b;
  float8 pp = b.r * b.r + b.g * b.g + b.b * b.b;
  float8 dot = f.r * b.r + f.g * b.g + f.b * b.b;
  float8 prod = ff * pp;
  float8 s2 = select((float8)(0.0f), 1.0f - (dot * dot) / prod, prod > 0.0f);
  float8 sin_a = sqrt(fmax(s2, 0.0f));
  float8 nf = sqrt(ff), nb = sqrt(pp);
  float8 m = fmin(nf, nb);
  float8 conf = dw > 0.0f ? m / (m + dw) : (float8)(1.0f);
  return sin_a * conf + wb * (fabs(nf - nb) / (nb + 16.0f));
}

/* Binned differences of 8 pixels into `bins` (ushort per pixel). */
__kernel void bgsub_diff(__global const uchar *frame,
                         __global const uchar *plate, __global ushort *bins,
                         int pitch, float wb, float dw) {
  size_t px = (size_t)get_global_id(1) * pitch + get_global_id(0) * HC_PPW;
  float8 d = bgsub_diff8(hc_load_rgb8(frame, px), hc_load_rgb8(plate, px), wb, dw);
  int8 bin = clamp(convert_int8_rtz(d * 512.0f), 0, BGSUB_BINS - 1);
  vstore8(convert_ushort8(bin), 0, bins + px);
}

/* Histogram of the bins of every 4th row (HC_BGSUB_HIST_ROW_STEP): a few
 * work-groups stride over all sampled 8-pixel blocks and count in local
 * memory, then merge, so that zeroing and merging 1024 bins happens only
 * once per group, not once per 512 pixels. */
__kernel void bgsub_hist(__global const ushort *bins, __global uint *hist,
                         int width, int height, int pitch) {
  __local uint lh[BGSUB_BINS];
  int lid = get_local_id(0), lsz = get_local_size(0);
  for (int i = lid; i < BGSUB_BINS; i += lsz)
    lh[i] = 0;
  barrier(CLK_LOCAL_MEM_FENCE);
  int blocks = pitch / HC_PPW, rows = (height + 3) / 4;
  int total = blocks * rows, step = get_global_size(0);
  for (int v = get_global_id(0); v < total; v += step) {
    int y = v / blocks * 4, x0 = v % blocks * HC_PPW;
    ushort b[8];
    vstore8(vload8(0, bins + (size_t)y * pitch + x0), 0, b);
    int n = min(HC_PPW, width - x0);
    for (int i = 0; i < n; i++)
      atomic_inc(&lh[b[i]]);
  }
  barrier(CLK_LOCAL_MEM_FENCE);
  for (int i = lid; i < BGSUB_BINS; i += lsz)
    if (lh[i])
      atomic_add(&hist[i], lh[i]);
}

/* Foreground: above the frame's robust threshold and above the pixel's own
 * spread learned with the plate. */
__kernel void bgsub_threshold(__global const ushort *bins,
                              __global const uchar *spread,
                              __global uchar *label, int pitch, int tb) {
  size_t px = (size_t)get_global_id(1) * pitch + get_global_id(0) * HC_PPW;
  short8 bin = convert_short8(vload8(0, bins + px));
  short8 fg = bin > (short8)(tb) & bin > convert_short8(vload8(0, spread + px));
  vstore8(as_uchar8(convert_char8(fg)), 0, label + px);
}
