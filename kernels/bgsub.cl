/* Background subtraction in the spherical colour representation; see
 * src/seg/bgsub.c for the C reference of the same formula. */
#include "common.h"

/* Sub-histograms per group: lane k counts into copy k % BGSUB_SUBS, so
 * that runs of equal bins do not wait on each other's increments. */
#define BGSUB_SUBS 4

/* Spherical difference of N pixels: sin(angle) * conf + wb * brightness
 * term, as numerator and denominator (hc_bgsub_parts: the same operations
 * in the same order). */
#define BGSUB_PARTS(N)                                                         \
  inline float##N bgsub_parts##N(hc_rgb##N f, hc_rgb##N b, float wb,          \
                                 float dw, float##N *den) {                    \
    float##N ff = f.r * f.r + f.g * f.g + f.b * f.b;                           \
    float##N pp = b.r * b.r + b.g * b.g + b.b * b.b;                           \
    float##N cx = f.g * b.b - f.b * b.g, cy = f.b * b.r - f.r * b.b;           \
    float##N cz = f.r * b.g - f.g * b.r;                                       \
    float##N cr = sqrt(cx * cx + cy * cy + cz * cz);                           \
    float##N nf = sqrt(ff), nb = sqrt(pp);                                    \
    float##N q = nf * nb;                                                      \
    q = select((float##N)(1.0f), q, q > 0.0f);                                 \
    float##N m = fmin(nf, nb);                                                 \
    float##N cn = dw > 0.0f ? m : (float##N)(1.0f);                            \
    float##N cd = dw > 0.0f ? m + dw : (float##N)(1.0f);                       \
    float##N nb16 = nb + 16.0f;                                                \
    float##N num = cr * cn * nb16 + wb * fabs(nf - nb) * q * cd;               \
    *den = q * cd * nb16;                                                      \
    return num;                                                                \
  }

BGSUB_PARTS(8)
BGSUB_PARTS(16)

/* The difference itself (hc_bgsub_diff), and its bin (hc_bgsub_bin). */
#define BGSUB_BIN_OF(N)                                                        \
  inline int##N bgsub_bins##N(hc_rgb##N f, hc_rgb##N b, float wb, float dw) { \
    float##N den, num = bgsub_parts##N(f, b, wb, dw, &den);                    \
    return clamp(convert_int##N##_rtz(num / den * 512.0f), 0,                  \
                 HC_BGSUB_BINS - 1);                                           \
  }

BGSUB_BIN_OF(8)
BGSUB_BIN_OF(16)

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
  /* HC_BGSUB_COLS pixels (8 at the end of an odd row), as bgsub_label. */
  int x0 = get_global_id(0) * HC_BGSUB_COLS, i = get_global_id(1);
  size_t px = (size_t)i * step * pitch + x0;
  __global ushort *out = bins + (size_t)i * pitch + x0;
  if (x0 + HC_BGSUB_COLS > pitch) {
    *(__global ushort8 *)out = convert_ushort8(bgsub_bins8(
        hc_load_rgb8(frame, px), hc_load_rgb8(plate, px), wb, dw));
    return;
  }
  ushort16 bin = convert_ushort16(bgsub_bins16(
      hc_load_rgb16(frame, px), hc_load_rgb16(plate, px), wb, dw));
  *(__global ushort8 *)out = bin.lo;
  *(__global ushort8 *)(out + 8) = bin.hi;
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
 * padding lanes stay 0. Each block of 8 also gets its flag (planes.h,
 * flags_d): whether it has a foreground lane, so that green and shadow
 * skip empty blocks with one load.
 *
 * A work-item owns 16 pixels (the last one of a row whose pitch is an odd
 * multiple of 8 owns 8): float16 maths, one AVX-512 register a value on
 * PoCL's CPU device, took a fifth less time here than float8. Loads and
 * stores of the byte planes stay aligned 8-byte blocks. */
inline int8 bgsub_fg8(__global const uchar *frame, __global const uchar *plate,
                      __global const ushort *brow, __global const uchar *spread,
                      size_t px, int x0, int sampled, int tb, float wb,
                      float dw, int use_spread) {
  /* An all-zero spread (planes.spread_any 0) is not read. */
  int8 own = use_spread
                 ? convert_int8(*(__global const uchar8 *)(spread + px))
                 : (int8)(0);
  int8 t = max(own, (int8)(tb));
  if (sampled)
    return convert_int8(*(__global const ushort8 *)(brow + x0)) > t;
  float8 den, num = bgsub_parts8(hc_load_rgb8(frame, px),
                                 hc_load_rgb8(plate, px), wb, dw, &den);
  return (t < HC_BGSUB_BINS - 1) &
         (num * 512.0f >= convert_float8(t + 1) * den);
}

inline int16 bgsub_fg16(__global const uchar *frame,
                        __global const uchar *plate,
                        __global const ushort *brow,
                        __global const uchar *spread, size_t px, int x0,
                        int sampled, int tb, float wb, float dw,
                        int use_spread) {
  int16 own = (int16)(0);
  if (use_spread)
    own = convert_int16(
        (uchar16)(*(__global const uchar8 *)(spread + px),
                  *(__global const uchar8 *)(spread + px + 8)));
  int16 t = max(own, (int16)(tb));
  if (sampled)
    return convert_int16((ushort16)(*(__global const ushort8 *)(brow + x0),
                                    *(__global const ushort8 *)(brow + x0 +
                                                                8))) > t;
  float16 den, num = bgsub_parts16(hc_load_rgb16(frame, px),
                                   hc_load_rgb16(plate, px), wb, dw, &den);
  return (t < HC_BGSUB_BINS - 1) &
         (num * 512.0f >= convert_float16(t + 1) * den);
}

/* Label bytes and flag of the block of 8 at px (x0 ..); a block's flags
 * are contiguous by row (x0 / 8 * height + y), so that the stages that read
 * them load a tile's at once. */
inline void bgsub_store8(__global uchar *label, __global uchar *flags,
                         size_t px, int x0, int y, int width, int height,
                         int8 fg) {
  uchar8 lab = as_uchar8(convert_char8(fg & hc_lanes_inside(x0, width)));
  *(__global uchar8 *)(label + px) = lab;
  flags[(size_t)(x0 / HC_PPW) * height + y] = as_ulong(lab) != 0;
}

__kernel void bgsub_label(__global const uchar *frame,
                          __global const uchar *plate,
                          __global const ushort *bins,
                          __global const uchar *spread, __global uchar *label,
                          __global uchar *flags, int width, int height,
                          int pitch, int step, int tb, float wb, float dw,
                          int use_spread) {
  int x0 = get_global_id(0) * HC_BGSUB_COLS, y = get_global_id(1);
  size_t px = (size_t)y * pitch + x0;
  __global const ushort *brow = bins + (size_t)(y / step) * pitch;
  int sampled = y % step == 0;
  if (x0 + HC_BGSUB_COLS > pitch) {
    bgsub_store8(label, flags, px, x0, y, width, height,
                 bgsub_fg8(frame, plate, brow, spread, px, x0, sampled, tb, wb,
                           dw, use_spread));
    return;
  }
  int16 fg = bgsub_fg16(frame, plate, brow, spread, px, x0, sampled, tb, wb,
                        dw, use_spread);
  /* As bgsub_store8 on both blocks, but masked and packed as one vector:
   * two bgsub_store8 calls cost a tenth more of the kernel. */
  int16 x = (int16)(x0) + (int16)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13,
                                  14, 15);
  ulong2 lab = as_ulong2(convert_char16(fg & (x < (int16)(width))));
  *(__global ulong *)(label + px) = lab.s0;
  *(__global ulong *)(label + px + 8) = lab.s1;
  size_t f = (size_t)(x0 / HC_PPW) * height + y;
  flags[f] = lab.s0 != 0;
  flags[f + height] = lab.s1 != 0;
}
