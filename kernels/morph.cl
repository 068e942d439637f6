/* Binary opening and closing of the foreground (label == 255) as separable
 * min/max passes on 0/255 planes; see src/seg/morph.h for the border rule
 * (outside the image is ignored) and src/seg/morph.c for the reference. */
#include "common.h"

#define MORPH_FG 255
#define MORPH_SHADOW 50

/* 0xFF in the lanes of x0.. that lie inside the image. */
inline uchar8 morph_inside8(int x0, int width) {
  return as_uchar8(convert_char8(hc_lanes_inside(x0, width)));
}

/* Erosion is computed as a dilation of the complement: values are XORed
 * with inv (0 to dilate, 255 to erode) and the maximum is XORed back.
 * Outside pixels are 0 after the XOR, the neutral element of max, so they
 * are ignored. */
inline uchar8 morph_block8(__global const uchar *src, int bx, int width,
                           int pitch, int binarise, uchar inv) {
  if (bx < 0 || bx >= pitch)
    return (uchar8)(0);
  uchar8 v = vload8(0, src + bx);
  if (binarise) /* the label: 255 is foreground, anything else is not */
    v = as_uchar8(v == (uchar8)(MORPH_FG));
  v ^= (uchar8)(inv);
  if (bx + HC_PPW > width) /* padding lanes are outside */
    v &= morph_inside8(bx, width);
  return v;
}

#define MORPH_IOTA ((uchar8)(0, 1, 2, 3, 4, 5, 6, 7))

/* Pixels x + kk and x - kk for the 8 lanes, kk = 1..15, from the blocks
 * around the work-item's own by constant shuffles (sh = kk within the
 * block pair). */
#define MORPH_PAIR(kk, sh, nlo, nhi, plo, phi)                                 \
  if (r >= (kk))                                                               \
    acc = max(acc, max(shuffle2(plo, phi, (uchar8)(sh) + MORPH_IOTA),         \
                       shuffle2(nlo, nhi, (uchar8)(8 - (sh)) + MORPH_IOTA)));

/* Horizontal min (erosion) or max (dilation) over x - r .. x + r, r <= 15,
 * from the blocks of 8 left and right of the work-item's own (two each
 * side when r > 8). src_off < 0 reads the label, else scratch. */
__kernel void morph_h(__global const uchar *label, __global uchar *s,
                      int src_off, int dst_off, int width, int pitch, int r,
                      int dilate) {
  int x0 = get_global_id(0) * HC_PPW, y = get_global_id(1);
  size_t row = (size_t)y * pitch;
  int bin = src_off < 0;
  __global const uchar *src = (bin ? label : s + src_off) + row;
  uchar inv = dilate ? 0 : MORPH_FG;
  uchar8 l1 = morph_block8(src, x0 - HC_PPW, width, pitch, bin, inv);
  uchar8 c = morph_block8(src, x0, width, pitch, bin, inv);
  uchar8 r1 = morph_block8(src, x0 + HC_PPW, width, pitch, bin, inv);
  uchar8 acc = c;
  MORPH_PAIR(1, 1, l1, c, c, r1)
  MORPH_PAIR(2, 2, l1, c, c, r1)
  MORPH_PAIR(3, 3, l1, c, c, r1)
  MORPH_PAIR(4, 4, l1, c, c, r1)
  MORPH_PAIR(5, 5, l1, c, c, r1)
  MORPH_PAIR(6, 6, l1, c, c, r1)
  MORPH_PAIR(7, 7, l1, c, c, r1)
  MORPH_PAIR(8, 8, l1, c, c, r1)
  if (r > HC_PPW) {
    uchar8 l2 = morph_block8(src, x0 - 2 * HC_PPW, width, pitch, bin, inv);
    uchar8 r2 = morph_block8(src, x0 + 2 * HC_PPW, width, pitch, bin, inv);
    MORPH_PAIR(9, 1, l2, l1, r1, r2)
    MORPH_PAIR(10, 2, l2, l1, r1, r2)
    MORPH_PAIR(11, 3, l2, l1, r1, r2)
    MORPH_PAIR(12, 4, l2, l1, r1, r2)
    MORPH_PAIR(13, 5, l2, l1, r1, r2)
    MORPH_PAIR(14, 6, l2, l1, r1, r2)
    MORPH_PAIR(15, 7, l2, l1, r1, r2)
  }
  vstore8((acc ^ (uchar8)(inv)) & morph_inside8(x0, width), 0,
          s + dst_off + row + x0);
}

/* Vertical min or max over y - r .. y + r of scratch plane src_off, as a
 * maximum of XORed values like morph_h; rows outside the image are
 * ignored. dst_off < 0 writes the label: 255 where foreground, else 50
 * where it was 50, else 0. */
__kernel void morph_v(__global uchar *label, __global uchar *s, int src_off,
                      int dst_off, int width, int height, int pitch, int r,
                      int dilate) {
  int x0 = get_global_id(0) * HC_PPW, y = get_global_id(1);
  __global const uchar *src = s + src_off + x0;
  uchar8 inv = (uchar8)(dilate ? 0 : MORPH_FG), acc = (uchar8)(0);
  for (int yy = max(y - r, 0); yy <= min(y + r, height - 1); yy++)
    acc = max(acc, vload8(0, src + (size_t)yy * pitch) ^ inv);
  acc = (acc ^ inv) & morph_inside8(x0, width);
  size_t px = (size_t)y * pitch + x0;
  if (dst_off >= 0) {
    vstore8(acc, 0, s + dst_off + px);
    return;
  }
  uchar8 old = vload8(0, label + px);
  uchar8 keep =
      as_uchar8(old == (uchar8)(MORPH_SHADOW)) & (uchar8)(MORPH_SHADOW);
  vstore8(acc | (keep & morph_inside8(x0, width)), 0, label + px);
}
