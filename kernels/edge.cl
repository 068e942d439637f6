/* Edge refinement of the label's outline; the rule, in integers, is in
 * src/seg/edge.h and the C reference in src/seg/edge.c. `scratch` starts
 * with a copy of the label taken before the stage: every decision reads it,
 * and the label is written only where a pixel changes. Two passes over
 * blocks of 8 pixels of a row: edge_find lists the blocks whose 3 x 10
 * neighbourhood holds foreground and other pixels (a frame's outline is a
 * few thousand pixels), edge_refine decides their outline pixels. There
 * the label around the block becomes bit rows (8 + 2 window + 2 columns
 * from xs = x0 - window - 1), so that the solid-foreground test is a few
 * ANDs per row, and the solid colours are summed per column once for all 8
 * pixels' windows. */
#include "common.h"

#define EDGE_ROWS (2 * HC_EDGE_MAX_WINDOW + 3)
#define EDGE_COLS (HC_PPW + 2 * HC_EDGE_MAX_WINDOW + 2)

/* Bits j = 0 .. n - 1 (n <= 26) for columns xs + j of one row: fg where the
 * label is foreground, in where the column lies inside the image. On a
 * little-endian device from two 16-byte loads at max(xs, 0): bytes past the
 * row (padding, the next row, the space behind the copy in scratch) are
 * masked off by `in`. */
inline uint edge_row_bits(__global const uchar *row, int xs, int n, int width,
                          uint *in) {
  int lo = max(-xs, 0), hi = min(width - xs, n);
  uint inside = hi > lo ? ((1u << hi) - 1u) & ~((1u << lo) - 1u) : 0u;
  *in = inside;
#ifdef __ENDIAN_LITTLE__
  __global const uchar *px = row + (xs + lo);
  uint b = (uint)(hc_fg_bits16(vload16(0, px)) |
                  hc_fg_bits16(vload16(1, px)) << 16);
  return (b << lo) & inside;
#else
  uint fg = 0;
  for (int j = lo; j < hi; j++)
    fg |= (row[xs + j] == HC_LABEL_FG ? 1u : 0u) << j;
  return fg;
#endif
}

/* The pixel's decision from the solid-foreground sum S of n pixels around
 * it: 1 foreground, 0 background, -1 keep the label (edge.h). */
inline int edge_decide(long3 s, long n, __global const uchar *frame,
                       __global const uchar *plate, size_t at,
                       long alpha_milli, long contrast_sq) {
  if (n == 0)
    return -1;
  long3 c = convert_long3(vload4(0, frame + at * 4).xyz);
  long3 b = convert_long3(vload4(0, plate + at * 4).xyz);
  long3 d = s - n * b, e = n * (c - b);
  long dd = d.x * d.x + d.y * d.y + d.z * d.z;
  long ed = e.x * d.x + e.y * d.y + e.z * d.z;
  if (dd == 0 || dd < contrast_sq * n * n) /* dd = 0: no alpha at all */
    return -1;
  return 1000 * ed > alpha_milli * dd;
}

/* Zero when the 3 x 10 neighbourhood of the 8 pixels at x0 is all
 * foreground or all other pixels; a conservative test on 16 bytes per row
 * from x0 - 4 (bytes of the neighbouring rows or of the padding can only
 * make it say yes: the exact test follows). src is scratch, which is larger
 * than the label copy in it, so the last row's load stays inside it. */
inline int edge_near_outline(__global const uchar *src, int x0, int y,
                             int height, int pitch) {
  char16 anyfg = (char16)(0), allfg = (char16)(-1);
  for (int yy = max(y - 1, 0); yy <= min(y + 1, height - 1); yy++) {
    size_t at = (size_t)yy * pitch + (size_t)x0;
    char16 f = as_char16(vload16(0, src + (at >= 4 ? at - 4 : 0)) ==
                         (uchar16)(HC_LABEL_FG));
    anyfg |= f;
    allfg &= f;
  }
  return any(anyfg) && !all(allfg);
}

/* Pass 1: the work-items near the outline append their 8-pixel block
 * (x0 / 8 in the low 16 bits, y in the high) to a list in scratch at byte
 * offset list_at; count (aux) was zeroed. With 8 or 16 work-items run as
 * one vector on a CPU device, the outline work in the same kernel ran for
 * every lane of a vector that held one outline block. */
__kernel void edge_find(__global uchar *scratch, __global uint *count,
                        int width, int height, int pitch, int list_at) {
  int x0 = get_global_id(0) * HC_PPW, y = get_global_id(1);
  if (x0 >= width || y >= height ||
      !edge_near_outline(scratch, x0, y, height, pitch))
    return;
  __global uint *list = (__global uint *)(scratch + list_at);
  list[atomic_inc(count)] = (uint)y << 16 | (uint)(x0 / HC_PPW);
}

/* The label around a block as bit rows: rows y - r - 1 .. y + r + 1 (i =
 * 0 .. 2r + 2), columns xs = x0 - r - 1 .. xs + span - 1. fg and in as
 * edge_row_bits; solid[1 .. 2r + 1] the solid foreground (3x3 all
 * foreground inside the image: rows and columns outside it count as
 * foreground for the erosion, and are never solid themselves). */
typedef struct {
  uint fg[EDGE_ROWS], in[EDGE_ROWS], solid[EDGE_ROWS];
} edge_rows;

inline void edge_block_rows(__global const uchar *src, int xs, int y, int r,
                            int width, int height, int pitch, edge_rows *b) {
  int span = HC_PPW + 2 * r + 2, nrows = 2 * r + 3;
  uint er[EDGE_ROWS];
  for (int i = 0; i < nrows; i++) {
    int yy = y - r - 1 + i;
    if (yy < 0 || yy >= height) {
      b->fg[i] = b->in[i] = 0;
      er[i] = ~0u;
      continue;
    }
    b->fg[i] =
        edge_row_bits(src + (size_t)yy * pitch, xs, span, width, &b->in[i]);
    uint f = b->fg[i] | ~b->in[i];
    er[i] = f & (f << 1) & (f >> 1);
  }
  for (int i = 1; i < nrows - 1; i++)
    b->solid[i] = er[i - 1] & er[i] & er[i + 1] & b->fg[i];
}

/* Bits j (column xs + j) of the block's pixels on the outline (3x3 holds
 * foreground and other pixels) that are not shadow; row y is b->fg[c]. */
inline uint edge_block_todo(__global const uchar *src, const edge_rows *b,
                            int x0, int xs, int y, int c, int width,
                            int pitch) {
  uint todo = 0;
  for (int x = x0; x < min(x0 + HC_PPW, width); x++) {
    int j = x - xs;
    uint m3 = 7u << (j - 1), f = 0, o = 0;
    for (int i = c - 1; i <= c + 1; i++) {
      f |= b->fg[i] & m3;
      o |= ~b->fg[i] & b->in[i] & m3;
    }
    if (f && o && src[(size_t)y * pitch + x] != HC_LABEL_SHADOW)
      todo |= 1u << j;
  }
  return todo;
}

/* Column sums (colour, count) of the solid foreground over rows y - r ..
 * y + r, for columns j = 1 .. span - 2; each window is 2r + 1 of them.
 * Uniform trip counts (no loops over set bits): the work-items of a vector
 * of them then run in step instead of waiting for the slowest. */
inline void edge_column_sums(__global const uchar *frame, const edge_rows *b,
                             int xs, int y, int r, int c, int width,
                             int height, int pitch, long3 *cs, long *cn) {
  int span = HC_PPW + 2 * r + 2;
  for (int j = 0; j < span; j++) {
    cs[j] = (long3)(0);
    cn[j] = 0;
  }
  for (int yy = max(y - r, 0); yy <= min(y + r, height - 1); yy++) {
    __global const uchar *frow = frame + (size_t)yy * pitch * 4;
    uint m = b->solid[yy - y + c];
    for (int j = 1; j < span - 1; j++) {
      long3 v = convert_long3(
          vload4(0, frow + (size_t)clamp(xs + j, 0, width - 1) * 4).xyz);
      long on = (m >> j) & 1u;
      cs[j] += v * on;
      cn[j] += on;
    }
  }
}

/* Pass 2: one listed block per work-item. */
__kernel void edge_refine(__global const uchar *scratch, int list_at, int n,
                          __global uchar *label, __global const uchar *frame,
                          __global const uchar *plate, int width, int height,
                          int pitch, int window, long alpha_milli,
                          long contrast_sq) {
  int id = get_global_id(0);
  if (id >= n)
    return;
  uint blk = ((__global const uint *)(scratch + list_at))[id];
  int x0 = (int)(blk & 0xffffu) * HC_PPW, y = (int)(blk >> 16), r = window;
  int xs = x0 - r - 1, c = r + 1; /* c: row y in the bit rows */
  edge_rows b;
  edge_block_rows(scratch, xs, y, r, width, height, pitch, &b);
  uint todo = edge_block_todo(scratch, &b, x0, xs, y, c, width, pitch);
  if (!todo)
    return;
  long3 cs[EDGE_COLS];
  long cn[EDGE_COLS];
  edge_column_sums(frame, &b, xs, y, r, c, width, height, pitch, cs, cn);
  for (int j = r + 1; j < r + 1 + HC_PPW; j++) {
    if (!((todo >> j) & 1u))
      continue;
    long3 s = (long3)(0);
    long m = 0;
    for (int k = j - r; k <= j + r; k++) {
      s += cs[k];
      m += cn[k];
    }
    size_t at = (size_t)y * pitch + (size_t)(xs + j);
    int v = edge_decide(s, m, frame, plate, at, alpha_milli, contrast_sq);
    if (v >= 0 && v != (int)((b.fg[c] >> j) & 1u))
      label[at] = v ? HC_LABEL_FG : HC_LABEL_BG;
  }
}
