/* Binary opening and closing of the foreground (label == 255) on bit-packed
 * masks; see src/seg/morph.h for the border rule (outside the image is
 * ignored) and src/seg/morph.c for the C reference.
 *
 * A bit plane has rows of `stride` ulong words, a multiple of 4; bit i of
 * word wx is pixel 64 wx + i. Stored words hold 0 for pixels x >= width.
 * morph_pack's work-items own one word (64 pixels), the operations' four
 * (256 pixels, a ulong4: scalar words ran 4x slower on PoCL). */
#include "common.h"

#define MORPH_WBITS 64

#define MORPH_BIT8 ((uchar8)(1, 2, 4, 8, 16, 32, 64, 128))
#define MORPH_BIT16 ((uchar16)(MORPH_BIT8, MORPH_BIT8))

/* Bits of word wx whose pixels lie inside the image (x < width). */
inline ulong morph_inside64(int wx, int width) {
  int n = width - wx * MORPH_WBITS;
  return n >= MORPH_WBITS ? ~0ul : (n <= 0 ? 0ul : (1ul << n) - 1ul);
}

/* The same for words wx0 .. wx0 + 3. */
inline ulong4 morph_inside4(int wx0, int width) {
  long4 n = (long4)(width) -
            ((long4)(wx0) + (long4)(0, 1, 2, 3)) * (long4)(MORPH_WBITS);
  ulong4 m = ((ulong4)(1) << as_ulong4(clamp(n, 0l, 63l))) - (ulong4)(1);
  return select(m, (ulong4)(~0ul), n >= (long4)(MORPH_WBITS));
}

/* 8 label bytes to 8 bits, bit i = (v.si == 255); lane weights and an OR
 * tree, so the result does not depend on the device's byte order. */
inline uint morph_bits8(uchar8 v) {
  uchar8 b = as_uchar8(v == (uchar8)(HC_LABEL_FG)) & MORPH_BIT8;
  uchar4 q = b.lo | b.hi;
  uchar2 d = q.lo | q.hi;
  return (uint)(d.x | d.y);
}

/* 16 bits to 16 bytes of 0xFF (bit set) or 0. */
inline uchar16 morph_bytes16(uint bits) {
  uchar16 b = (uchar16)((uchar8)((uchar)bits), (uchar8)((uchar)(bits >> 8)));
  return as_uchar16((b & MORPH_BIT16) != (uchar16)(0));
}

/* Label -> bit plane at word offset dst, one word per work-item (padding
 * words of the stride too). Padding columns are loaded with their 8-pixel
 * block but masked off. */
__kernel void morph_pack(__global const uchar *label, __global ulong *s,
                         int dst, int width, int pitch, int stride) {
  int wx = get_global_id(0), y = get_global_id(1), x0 = wx * MORPH_WBITS;
  __global const uchar *px = label + (size_t)y * pitch + x0;
  ulong w = 0;
#ifdef __ENDIAN_LITTLE__
  if (x0 + MORPH_WBITS <= pitch) /* twice as fast as the OR tree */
    w = hc_fg_bits16(vload16(0, px)) | hc_fg_bits16(vload16(1, px)) << 16 |
        hc_fg_bits16(vload16(2, px)) << 32 | hc_fg_bits16(vload16(3, px)) << 48;
  else
#endif
    for (int j = 0; j < MORPH_WBITS / HC_PPW && x0 + j * HC_PPW < pitch; j++)
      w |= (ulong)morph_bits8(vload8(j, px)) << (j * HC_PPW);
  s[dst + (size_t)y * stride + wx] = w & morph_inside64(wx, width);
}

/* One operation at words wx0 .. wx0 + 3 of row y: dilation of the
 * foreground, or erosion as the dilation of its complement (inv = ~0:
 * words are XORed with inv before and after). In that domain pixels
 * outside the image are 0, the neutral element of OR, so they are ignored.
 * The vertical OR over rows y - r .. y + r is taken for the four words and
 * their neighbours wx0 - 1 and wx0 + 4, then the horizontal OR over
 * x - r .. x + r, with the bits shifted in from the neighbouring words
 * (r < 64). A square is the product of the two segments. */
inline ulong4 morph_square(__global const ulong *src, int wx0, int y, int width,
                           int height, int stride, int r, int dilate) {
  ulong inv = dilate ? 0ul : ~0ul, pl = 0, pn = 0;
  ulong4 c = (ulong4)(0);
  int hasl = wx0 > 0, hasn = wx0 + HC_MORPH_VW < stride;
  for (int yy = max(y - r, 0); yy <= min(y + r, height - 1); yy++) {
    __global const ulong *row = src + (size_t)yy * stride + wx0;
    c |= vload4(0, row) ^ (ulong4)(inv);
    pl |= hasl ? row[-1] ^ inv : 0ul; /* a whole word, inside the image */
    pn |= hasn ? row[HC_MORPH_VW] ^ inv : 0ul;
  }
  ulong4 in = morph_inside4(wx0, width);
  c &= in;
  pn &= morph_inside64(wx0 + HC_MORPH_VW, width);
  ulong4 l = (ulong4)(pl, c.s012), n = (ulong4)(c.s123, pn), acc = c;
  for (int k = 1; k <= r; k++) {
    ulong4 kk = (ulong4)(k), rk = (ulong4)(MORPH_WBITS - k);
    acc |= (c << kk) | (l >> rk) | (c >> kk) | (n << rk);
  }
  return (acc ^ (ulong4)(inv)) & in;
}

/* Bit plane at word offset src -> bit plane at dst. */
__kernel void morph_op(__global ulong *s, int src, int dst, int width,
                       int height, int stride, int r, int dilate) {
  int wx0 = get_global_id(0) * HC_MORPH_VW, y = get_global_id(1);
  vstore4(morph_square(s + src, wx0, y, width, height, stride, r, dilate), 0,
          s + dst + (size_t)y * stride + wx0);
}

/* Writes the 64 pixels of word fg from x0 into a label row: 255 where
 * foreground, else 50 where it was 50, else 0; padding columns become 0. */
inline void morph_unpack64(__global uchar *row, int x0, int width, int pitch,
                           ulong fg) {
  ulong in = morph_inside64(x0 / MORPH_WBITS, width);
  for (int j = 0; j < MORPH_WBITS / 16 && x0 + j * 16 < pitch; j++) {
    uchar16 v = morph_bytes16((uint)(fg >> (j * 16)));
    uchar16 m = morph_bytes16((uint)(in >> (j * 16)));
    __global uchar *px = row + x0 + j * 16;
    if (x0 + j * 16 + 16 <= pitch) {
      uchar16 old = vload16(0, px);
      v |= as_uchar16(old == (uchar16)(HC_LABEL_SHADOW)) &
           (uchar16)(HC_LABEL_SHADOW);
      vstore16(v & m, 0, px);
    } else { /* pitch is a multiple of 8: one half block is left */
      uchar8 old = vload8(0, px);
      uchar8 keep = as_uchar8(old == (uchar8)(HC_LABEL_SHADOW));
      vstore8((v.lo | (keep & (uchar8)(HC_LABEL_SHADOW))) & m.lo, 0, px);
    }
  }
}

/* The last operation, written into the label instead of a bit plane: only
 * the words whose bits differ from the label as packed (plane 0), since
 * the others already hold 255 where set and 0 or 50 where not. Most words
 * do not change. Padding columns of unchanged words keep whatever they
 * held; no kernel reads padding as pixels. */
__kernel void morph_last(__global uchar *label, __global const ulong *s,
                         int src, int width, int height, int pitch, int stride,
                         int r, int dilate) {
  int wx0 = get_global_id(0) * HC_MORPH_VW, y = get_global_id(1);
  ulong4 fg = morph_square(s + src, wx0, y, width, height, stride, r, dilate);
  ulong4 ch = fg ^ vload4(0, s + (size_t)y * stride + wx0); /* plane 0 */
  if (!(ch.s0 | ch.s1 | ch.s2 | ch.s3))
    return;
  __global uchar *row = label + (size_t)y * pitch;
  int x0 = wx0 * MORPH_WBITS;
  if (ch.s0)
    morph_unpack64(row, x0, width, pitch, fg.s0);
  if (ch.s1)
    morph_unpack64(row, x0 + MORPH_WBITS, width, pitch, fg.s1);
  if (ch.s2)
    morph_unpack64(row, x0 + 2 * MORPH_WBITS, width, pitch, fg.s2);
  if (ch.s3)
    morph_unpack64(row, x0 + 3 * MORPH_WBITS, width, pitch, fg.s3);
}
