/* Estimated clean plate: key, grow the actor area, push-pull fill. See
 * src/seg/cleanplate.c for the C reference of the same integer arithmetic
 * (levels below full resolution: ushort4 per pixel, r g b in 1/256 grey
 * level and a known flag). */
#include "common.h"


/* Step (a): 255 where the pixel is screen colour, 0 elsewhere and in the
 * padding. Same float comparisons as the reference. */
__kernel void cleanplate_key(__global const uchar *frame,
                             __global uchar *scratch, int key_off, int width,
                             int pitch, float ratio, float min_g) {
  int x0 = get_global_id(0) * HC_PPW, y = get_global_id(1);
  size_t px = (size_t)y * pitch + x0;
  hc_rgb8 f = hc_load_rgb8(frame, px);
  int8 s = (f.g > ratio * fmax(f.r, f.b)) & (f.g >= min_g) &
           hc_lanes_inside(x0, width);
  vstore8(as_uchar8(convert_char8(s)), 0, scratch + key_off + px);
}

/* Step (b), along rows: 255 where every key pixel within +-grow is 255.
 * Columns are clamped to the image (clips the window at the border). */
__kernel void cleanplate_erode_h(__global uchar *scratch, int in_off,
                                 int out_off, int width, int pitch, int grow) {
  int x0 = get_global_id(0) * HC_PPW, y = get_global_id(1);
  __global const uchar *row = scratch + in_off + (size_t)y * pitch;
  int lo = x0 - grow;
  uchar8 v;
  if (lo >= 0 && x0 + HC_PPW - 1 + grow <= width - 1) {
    v = vload8(0, row + lo); /* interior: no clamping needed */
    for (int d = 1; d <= 2 * grow; d++)
      v &= vload8(0, row + lo + d);
  } else {
    uchar span[HC_PPW + 2 * HC_CLEANPLATE_MAX_GROW];
    for (int i = 0; i < HC_PPW + 2 * grow; i++)
      span[i] = row[clamp(lo + i, 0, width - 1)];
    v = vload8(0, span);
    for (int d = 1; d <= 2 * grow; d++)
      v &= vload8(0, span + d);
  }
  vstore8(v, 0, scratch + out_off + (size_t)y * pitch + x0);
}

/* Step (b), along columns, into the plate: RGB of the frame, alpha 255 for
 * a usable screen sample and 0 otherwise (padding included): level 0. */
__kernel void cleanplate_erode_v(__global const uchar *frame,
                                 __global const uchar *scratch, int row_off,
                                 __global uchar *plate, int width, int height,
                                 int pitch, int grow) {
  int x0 = get_global_id(0) * HC_PPW, y = get_global_id(1);
  __global const uchar *m = scratch + row_off + x0;
  uchar8 v = (uchar8)(255);
  for (int d = -grow; d <= grow; d++)
    v &= vload8(0, m + (size_t)clamp(y + d, 0, height - 1) * pitch);
  v &= as_uchar8(convert_char8(hc_lanes_inside(x0, width)));
  size_t px = ((size_t)y * pitch + x0) * 4;
  uchar16 lo = vload16(0, frame + px), hi = vload16(0, frame + px + 16);
  lo.s37bf = v.s0123;
  hi.s37bf = v.s4567;
  vstore16(lo, 0, plate + px);
  vstore16(hi, 0, plate + px + 16);
}

/* Rounded mean floor((2t + n) / 2n) of n = 0..4 known children with sum t;
 * 0 when n = 0. Division by 6 as a multiply-high: floor(v / 3) =
 * mul_hi(v, 0xAAAAAAAB) >> 1 for every 32-bit v. */
inline uint4 cleanplate_mean(uint4 t, uint4 n) {
  uint4 v = 2u * t + n;
  uint4 q = v >> 1;
  q = select(q, v >> 2, n == 2u);
  q = select(q, mul_hi(v, (uint4)(0xAAAAAAABu)) >> 2, n == 3u);
  q = select(q, v >> 3, n == 4u);
  return select(q, (uint4)(0u), n == 0u);
}

typedef struct {
  uint8 r, g, b, k; /* colour 0..255 and known flag 0/1 */
} cleanplate_px8;

/* Eight level-0 pixels; lanes past the width are never known. */
inline cleanplate_px8 cleanplate_load8(__global const uchar *plate, size_t px,
                                       int8 inside) {
  uchar16 lo = vload16(0, plate + px * 4), hi = vload16(0, plate + px * 4 + 16);
  cleanplate_px8 c;
  c.r = convert_uint8((uchar8)(lo.s048c, hi.s048c));
  c.g = convert_uint8((uchar8)(lo.s159d, hi.s159d));
  c.b = convert_uint8((uchar8)(lo.s26ae, hi.s26ae));
  uint8 a = convert_uint8((uchar8)(lo.s37bf, hi.s37bf));
  c.k = select((uint8)(0u), (uint8)(1u), (a != 0u) & inside);
  return c;
}

/* Sum of the known children of 4 coarse pixels in one channel, scaled to
 * 1/256 grey level. */
inline uint4 cleanplate_sum4(uint8 ka, uint8 ca, uint8 kb, uint8 cb) {
  uint8 a = ka * ca, b = kb * cb;
  return (a.even + a.odd + b.even + b.odd) << 8;
}

/* Push from the plate to level 1: 8 fine pixels of rows 2y, 2y+1 make 4
 * coarse pixels (8 pixels per work-item on the full-resolution rows). */
__kernel void cleanplate_push0(__global const uchar *plate, int width,
                               int height, int pitch, __global ushort *dst,
                               int doff, int dpitch) {
  int i = get_global_id(0), y = get_global_id(1);
  int x0 = i * HC_PPW, ya = 2 * y, yb = min(ya + 1, height - 1);
  int8 inside = hc_lanes_inside(x0, width);
  cleanplate_px8 a = cleanplate_load8(plate, (size_t)ya * pitch + x0, inside);
  cleanplate_px8 b = cleanplate_load8(plate, (size_t)yb * pitch + x0, inside);
  if (ya + 1 >= height) /* odd height: the last coarse row has one child row */
    b.k = (uint8)(0u);
  uint4 n = a.k.even + a.k.odd + b.k.even + b.k.odd;
  ushort4 r =
      convert_ushort4(cleanplate_mean(cleanplate_sum4(a.k, a.r, b.k, b.r), n));
  ushort4 g =
      convert_ushort4(cleanplate_mean(cleanplate_sum4(a.k, a.g, b.k, b.g), n));
  ushort4 bl =
      convert_ushort4(cleanplate_mean(cleanplate_sum4(a.k, a.b, b.k, b.b), n));
  ushort4 f = convert_ushort4(min(n, 1u));
  ushort16 o = (ushort16)(r.s0, g.s0, bl.s0, f.s0, r.s1, g.s1, bl.s1, f.s1,
                          r.s2, g.s2, bl.s2, f.s2, r.s3, g.s3, bl.s3, f.s3);
  vstore16(o, 0, dst + ((size_t)doff + (size_t)y * dpitch + 4 * i) * 4);
}

inline uint4 cleanplate_ld(__global const ushort *l, int off, int pitch, int x,
                           int y) {
  return convert_uint4(
      vload4(0, l + ((size_t)off + (size_t)y * pitch + x) * 4));
}

/* Push between coarse levels, one pixel per work-item. */
__kernel void cleanplate_push(__global const ushort *src, int soff, int sw,
                              int sh, int spitch, __global ushort *dst,
                              int doff, int dpitch) {
  int x = get_global_id(0), y = get_global_id(1);
  uint4 t = (uint4)(0u);
  uint n = 0;
  for (int dy = 0; dy < 2; dy++)
    for (int dx = 0; dx < 2; dx++) {
      int xs = 2 * x + dx, ys = 2 * y + dy;
      if (xs >= sw || ys >= sh)
        continue;
      uint4 q = cleanplate_ld(src, soff, spitch, xs, ys);
      if (q.w) {
        t += q;
        n++;
      }
    }
  uint4 o = cleanplate_mean(t, (uint4)(n));
  o.w = min(n, 1u);
  vstore4(convert_ushort4(o), 0,
          dst + ((size_t)doff + (size_t)y * dpitch + x) * 4);
}

/* Coarse neighbour mixed in with weight 1/4 by the bilinear upsampling. */
inline int cleanplate_nb(int x, int n) {
  int j = x >> 1;
  return (x & 1) ? min(j + 1, n - 1) : max(j - 1, 0);
}

/* Pull between coarse levels: an unknown pixel takes the bilinear
 * upsampling of the complete level above, rounded from 1/16 units. */
__kernel void cleanplate_pull(__global ushort *dst, int doff, int dpitch,
                              __global const ushort *src, int soff, int sw,
                              int sh, int spitch) {
  int x = get_global_id(0), y = get_global_id(1);
  __global ushort *o = dst + ((size_t)doff + (size_t)y * dpitch + x) * 4;
  if (o[3])
    return;
  int jx = x >> 1, jy = y >> 1;
  int nx = cleanplate_nb(x, sw), ny = cleanplate_nb(y, sh);
  uint4 fp = cleanplate_ld(src, soff, spitch, jx, jy);
  uint4 fn = cleanplate_ld(src, soff, spitch, nx, jy);
  uint4 gp = cleanplate_ld(src, soff, spitch, jx, ny);
  uint4 gn = cleanplate_ld(src, soff, spitch, nx, ny);
  uint4 v = (3u * (3u * fp + fn) + (3u * gp + gn) + 8u) >> 4;
  v.w = 1u;
  vstore4(convert_ushort4(v), 0, o);
}

typedef struct {
  uint8 r, g, b;
} cleanplate_rgb8u;

/* Horizontal half of the upsampling for 8 fine pixels x0 = 8i.. of one
 * coarse row: 3 * primary + neighbour. Fine lane l has primary coarse column
 * 4i + l/2 and neighbour 4i + l/2 -+ 1, so the work-item needs the 6
 * columns c0 = 4i-1 .. 4i+4, clamped to the level at its borders (the
 * reference's rule). */
inline cleanplate_rgb8u cleanplate_rowmix(__global const ushort *l, int off,
                                          int cw, int c0) {
  __global const ushort *row = l + (size_t)off * 4;
  ushort16 a; /* columns c0 .. c0+3 */
  ushort8 b;  /* columns c0+4, c0+5 */
  if (c0 >= 0 && c0 + 5 <= cw - 1) {
    a = vload16(0, row + (size_t)c0 * 4);
    b = vload8(0, row + (size_t)(c0 + 4) * 4);
  } else {
    ushort4 q[6];
    for (int m = 0; m < 6; m++)
      q[m] = vload4(0, row + (size_t)clamp(c0 + m, 0, cw - 1) * 4);
    a = (ushort16)(q[0], q[1], q[2], q[3]);
    b = (ushort8)(q[4], q[5]);
  }
  uint8 r = convert_uint8((ushort8)(a.s048c, b.s04, (ushort2)(0)));
  uint8 g = convert_uint8((ushort8)(a.s159d, b.s15, (ushort2)(0)));
  uint8 bl = convert_uint8((ushort8)(a.s26ae, b.s26, (ushort2)(0)));
  cleanplate_rgb8u s;
  s.r = 3u * r.s11223344 + r.s02132435;
  s.g = 3u * g.s11223344 + g.s02132435;
  s.b = 3u * bl.s11223344 + bl.s02132435;
  return s;
}

/* Last pull, level 1 into the plate, 8 pixels per work-item: unknown
 * pixels take the upsampling rounded once from 1/4096 grey level; alpha
 * becomes 255 everywhere. */
__kernel void cleanplate_pull0(__global uchar *plate, int pitch,
                               __global const ushort *src, int soff, int sw,
                               int sh, int spitch) {
  int i = get_global_id(0), y = get_global_id(1);
  int jy = y >> 1, ny = cleanplate_nb(y, sh), c0 = 4 * i - 1;
  cleanplate_rgb8u a = cleanplate_rowmix(src, soff + jy * spitch, sw, c0);
  cleanplate_rgb8u b = cleanplate_rowmix(src, soff + ny * spitch, sw, c0);
  uchar8 ur = convert_uchar8((3u * a.r + b.r + 2048u) >> 12);
  uchar8 ug = convert_uchar8((3u * a.g + b.g + 2048u) >> 12);
  uchar8 ub = convert_uchar8((3u * a.b + b.b + 2048u) >> 12);
  size_t px = ((size_t)y * pitch + i * HC_PPW) * 4;
  uchar16 lo = vload16(0, plate + px), hi = vload16(0, plate + px + 16);
  char8 known = (uchar8)(lo.s37bf, hi.s37bf) != (uchar8)(0);
  uchar8 r = select(ur, (uchar8)(lo.s048c, hi.s048c), known);
  uchar8 g = select(ug, (uchar8)(lo.s159d, hi.s159d), known);
  uchar8 bl = select(ub, (uchar8)(lo.s26ae, hi.s26ae), known);
  lo = (uchar16)(r.s0, g.s0, bl.s0, 255, r.s1, g.s1, bl.s1, 255, r.s2, g.s2,
                 bl.s2, 255, r.s3, g.s3, bl.s3, 255);
  hi = (uchar16)(r.s4, g.s4, bl.s4, 255, r.s5, g.s5, bl.s5, 255, r.s6, g.s6,
                 bl.s6, 255, r.s7, g.s7, bl.s7, 255);
  vstore16(lo, 0, plate + px);
  vstore16(hi, 0, plate + px + 16);
}
