/* Cast-shadow removal, four colour models (studio paper, section 4); see
 * src/seg/shadow.c for the C reference of the same operations, in the same
 * order, so that both give the same mask. */
#include "common.h"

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
 * switched off, not too dark (max channel of the frame >= dark). The frame
 * is read into *f only for blocks with a candidate lane left; when none is
 * left, *f is not set and the caller returns at once. */
inline int8 shadow_eligible8(uchar8 lab, __global const uchar *ground,
                             __global const uchar *frame, hc_rgb8 *f,
                             size_t px, int x0, int width, int inside_ground,
                             float dark) {
  int8 ok = (convert_int8(lab) == HC_LABEL_FG) & hc_lanes_inside(x0, width);
  if (inside_ground && any(ok))
    ok &= convert_int8(vload8(0, ground + px)) == 255;
  if (!any(ok))
    return ok;
  *f = hc_load_rgb8(frame, px);
  return ok & (shadow_max3(*f) >= dark);
}

inline void shadow_store8(__global uchar *label, size_t px, uchar8 lab,
                          int8 shadow) {
  if (!any(shadow))
    return;
  uchar8 out = select(lab, (uchar8)(HC_LABEL_SHADOW), convert_char8(shadow));
  vstore8(out, 0, label + px);
}

/* ---- 5x5 window means, on the fly ----
 * Rows of 12 RGBA pixels stay interleaved as in memory, 4 pixels per
 * float16: the per-pixel quantities need no deinterleaving, and the 5-sums
 * along x are sums of vectors shifted by whole pixels. Alpha lanes carry
 * finite junk that no result uses. */

/* c1 = atan(R / max(G, B)), c2 = atan(G / max(R, B)), c3 = atan(B / max(R,
 * G)) of 4 interleaved pixels (the reference's hc_shadow_c1c2c3). */
inline float16 shadow_c123_16(float16 v) {
  float16 o = fmax(v.s120356479a8bdecf, v.s20136457a89becdf);
  return (float16)(shadow_atan_ratio8(v.lo, o.lo),
                   shadow_atan_ratio8(v.hi, o.hi));
}

/* The window inputs of 4 interleaved pixels, rounded to half as the
 * reference stores them: rgb factors (eq. 6) or, with c123, the
 * differences |c_i^F - c_i^B| of eq. 10. */
inline float16 shadow_input16(float16 f, float16 b, int c123) {
  float16 q = c123 ? fabs(shadow_c123_16(f) - shadow_c123_16(b))
                   : (f + 1.0f) / (b + 1.0f);
  ushort bits[16]; /* half arrays need cl_khr_fp16; half pointers do not */
  __private half *h = (__private half *)bits;
  vstore_half16_rte(q, 0, h);
  return vload_half16(0, h);
}

/* Pixels x0 - 2 .. x0 + 9 of one RGBA row as bytes, 4 pixels per vector,
 * x clamped to the image (never into the padding). */
inline void shadow_row12(__global const uchar *rgba, size_t row, int x0,
                         int width, uchar16 v[3]) {
  if (x0 >= 2 && x0 + 9 < width) {
    __global const uchar *s = rgba + (row + x0 - 2) * 4;
    for (int i = 0; i < 3; i++)
      v[i] = vload16(i, s);
    return;
  }
  uchar c[48];
  for (int i = 0; i < 12; i++)
    vstore4(vload4(0, rgba + (row + clamp(x0 - 2 + i, 0, width - 1)) * 4), i,
            c);
  for (int i = 0; i < 3; i++)
    v[i] = vload16(i, c);
}

/* For each pixel j of 4 (interleaved), inputs j .. j + 4 of a (pixels
 * 0..3) and b (4..7) summed left to right, the reference's order. */
inline float16 shadow_hsum5(float16 a, float16 b) {
  float16 s1 = (float16)(a.s456789ab, a.scdef, b.s0123);
  float16 s2 = (float16)(a.s89abcdef, b.s01234567);
  float16 s3 = (float16)(a.scdef, b.s0123, b.s456789ab);
  return a + s1 + s2 + s3 + b;
}

/* Horizontal 5-sums of the window inputs of one window row (frame bytes f,
 * plate bytes b, shadow_row12's) for the 8 pixels x0 .. x0+7: x0 .. x0+3
 * in *h0, the rest in *h1, 4 interleaved pixels each. */
inline void shadow_hrow(const uchar16 *f, const uchar16 *b, int c123,
                        float16 *h0, float16 *h1) {
  float16 q[3];
  for (int i = 0; i < 3; i++)
    q[i] = shadow_input16(convert_float16(f[i]), convert_float16(b[i]), c123);
  *h0 = shadow_hsum5(q[0], q[1]);
  *h1 = shadow_hsum5(q[1], q[2]);
}

/* ---- decision kernels, one signature; t holds the model's thresholds ---- */

/* A work-item of a per-pixel model (hsv, nrgb) owns HC_SHADOW_BLOCKS = 8
 * blocks of 8 consecutive pixels of a row, one 64-byte span of the label:
 * so few blocks have an eligible pixel that skipping the others cheaply is
 * most of the work. The host sizes the
 * global range by the same number (kernels/shared.h). */

#define SHADOW_DECIDE_ARGS                                                     \
  __global const uchar *frame, __global const uchar *plate,                    \
      __global uchar *label, __global const uchar *ground, int width,          \
      int height, int pitch, int inside_ground, float dark, float8 t

/* Per byte, the top bit set where the byte may be 255 (zero-byte test on
 * the complement: exact for "some byte of this ulong", and never misses a
 * 255 byte; a borrow can flag more bytes above a true one). */
inline ulong8 shadow_maybe255(ulong8 v) {
  v = ~v;
  return (v - 0x0101010101010101UL) & ~v & 0x8080808080808080UL;
}
inline ulong shadow_maybe255_word(ulong v) {
  v = ~v;
  return (v - 0x0101010101010101UL) & ~v & 0x8080808080808080UL;
}

/* For each block of the span at px (one ulong of 8 label bytes), nonzero
 * unless the block surely has no foreground pixel in the ground region
 * (ground counts only with inside_ground). A span that passes the end of
 * the row (pitch not a multiple of 64) keeps every block. */
inline ulong8 shadow_span_candidates(__global const uchar *label,
                                     __global const uchar *ground, size_t px,
                                     int xs, int pitch, int inside_ground) {
  if (xs + HC_SHADOW_BLOCKS * HC_PPW > pitch)
    return (ulong8)(1);
  ulong8 m = shadow_maybe255(vload8(0, (__global const ulong *)(label + px)));
  if (inside_ground && any(m != 0))
    m &= shadow_maybe255(vload8(0, (__global const ulong *)(ground + px)));
  return m;
}

/* The prologue of every block: its 8 pixels, their labels, the eligible
 * lanes and the frame; blocks without an eligible pixel stop here. */
#define SHADOW_BLOCK_BEGIN                                                     \
  size_t px = (size_t)y * pitch + x0;                                          \
  uchar8 lab = vload8(0, label + px);                                          \
  hc_rgb8 f;                                                                   \
  int8 ok = shadow_eligible8(lab, ground, frame, &f, px, x0, width,            \
                             inside_ground, dark);                             \
  if (!any(ok))                                                                \
    return;

/* The block flags (planes.h: bgsub_label's, one byte per block of 8
 * pixels, a block's rows contiguous) and whether they hold for this
 * label; every kernel takes them after SHADOW_DECIDE_ARGS. */
#define SHADOW_FLAG_ARGS __global const uchar *flags, int use_flags

/* The kernel of one model: its block function on each candidate block of
 * the span it owns, blocks without a flag skipped before their label. */
#define SHADOW_DECIDE_KERNEL(name, block)                                      \
  __kernel void name(SHADOW_DECIDE_ARGS, SHADOW_FLAG_ARGS) {                   \
    int y = get_global_id(1);                                                  \
    int xs = (int)get_global_id(0) * HC_SHADOW_BLOCKS * HC_PPW;                \
    uint fl = 0xffu;                                                           \
    if (use_flags) {                                                           \
      __global const uchar *f = flags + (size_t)(xs / HC_PPW) * height + y;    \
      fl = 0;                                                                  \
      for (int i = 0; i < HC_SHADOW_BLOCKS && xs + i * HC_PPW < pitch; i++)    \
        fl |= (uint)(f[(size_t)i * height] != 0) << i;                         \
      if (!fl)                                                                 \
        return;                                                                \
    }                                                                          \
    size_t ps = (size_t)y * pitch + xs;                                        \
    ulong8 m =                                                                 \
        shadow_span_candidates(label, ground, ps, xs, pitch, inside_ground);   \
    if (!any(m != 0))                                                          \
      return;                                                                  \
    ulong c[HC_SHADOW_BLOCKS];                                                 \
    vstore8(m, 0, c);                                                          \
    for (int i = 0; i < HC_SHADOW_BLOCKS; i++) {                               \
      int x0 = xs + i * HC_PPW;                                                \
      if (x0 >= pitch)                                                         \
        return;                                                                \
      if (c[i] && (fl >> i & 1))                                               \
        block(frame, plate, label, ground, width, height, pitch,               \
              inside_ground, dark, t, x0, y);                                  \
    }                                                                          \
  }

/* Eq. 8. t = (beta1, beta2, tau_S, tau_H, sat_for_hue). */
inline void shadow_hsv_block(SHADOW_DECIDE_ARGS, int x0, int y) {
  SHADOW_BLOCK_BEGIN
  hc_rgb8 b = hc_load_rgb8(plate, px);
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
SHADOW_DECIDE_KERNEL(shadow_hsv_decide, shadow_hsv_block)

/* Eqs. 9 and 11: r = R / (R + G + B), b = B / (R + G + B).
 * t = (ratio_lo, tau_cand, tau_r, tau_b). */
inline void shadow_nrgb_block(SHADOW_DECIDE_ARGS, int x0, int y) {
  SHADOW_BLOCK_BEGIN
  hc_rgb8 b = hc_load_rgb8(plate, px);
  ok &= shadow_candidate8(f, b, t.s0, t.s1);
  float8 nf = fmax(f.r + f.g + f.b, 1.0f), nb = fmax(b.r + b.g + b.b, 1.0f);
  ok &= (fabs(f.r / nf - b.r / nb) < t.s2) & (fabs(f.b / nf - b.b / nb) < t.s3);
  shadow_store8(label, px, lab, ok);
}
SHADOW_DECIDE_KERNEL(shadow_nrgb_decide, shadow_nrgb_block)

/* ---- windowed models (rgb, c1c2c3) on tiles ----
 * A work-item owns 8 pixels of HC_SHADOW_ROWS rows. It finds its eligible
 * lanes first, then works out the horizontal 5-sums of only the window
 * rows those need, each once, in a ring of the last five (GREEN_SLOT's
 * scheme): a block per row recomputed all five of its window rows, so
 * neighbouring rows repeated most of each other's divisions. */

/* Bit j set for lane j of ok, and back. */
inline uint shadow_lane_bits(int8 ok) {
  int8 w = ok & (int8)(1, 2, 4, 8, 16, 32, 64, 128);
  return (uint)(w.s0 | w.s1 | w.s2 | w.s3 | w.s4 | w.s5 | w.s6 | w.s7);
}
inline int8 shadow_bits_lanes(uint bits) {
  return ((int8)((int)bits) & (int8)(1, 2, 4, 8, 16, 32, 64, 128)) != 0;
}

/* Eligible lanes of row y (SHADOW_BLOCK_BEGIN's test), with c123 also
 * eq. 9 on the pixel itself (t = (ratio_lo, tau_cand, ...)). */
inline uint shadow_tile_row_ok(SHADOW_DECIDE_ARGS, int x0, int y, int c123) {
  size_t px = (size_t)y * pitch + x0;
  hc_rgb8 f;
  int8 ok = shadow_eligible8(vload8(0, label + px), ground, frame, &f, px, x0,
                             width, inside_ground, dark);
  if (c123 && any(ok))
    ok &= shadow_candidate8(f, hc_load_rgb8(plate, px), t.s0, t.s1);
  return shadow_lane_bits(ok);
}

/* The model's test on the 5x5 means m: eq. 7 with the factors in
 * [ratio_lo, ratio_hi), t = (ratio_lo, tau_C, ratio_hi); or eq. 10,
 * t = (ratio_lo, tau_cand, tau_c1c2c3). */
inline int8 shadow_window_fits(hc_rgb8 m, float8 t, int c123) {
  if (c123)
    return (m.r < t.s2) & (m.g < t.s2) & (m.b < t.s2);
  float lo = t.s0, tau = t.s1, hi = t.s2;
  int8 ok = (m.r >= lo) & (m.r < hi) & (m.g >= lo) & (m.g < hi) &
            (m.b >= lo) & (m.b < hi);
  return ok & (fabs(m.r - m.g) < tau) & (fabs(m.r - m.b) < tau) &
         (fabs(m.g - m.b) < tau);
}

/* Output row i - 4 of the tile from the ring: its window rows i - 4 .. i
 * (slots (i + 1) % 5 ..) summed top to bottom, divided by 25 (the
 * reference's window_mean; its sum starts at +0, which adds nothing to
 * these non-negative inputs). */
inline hc_rgb8 shadow_ring_means(const float16 *h0, const float16 *h1, int i) {
  float16 s0 = h0[(i + 1) % 5], s1 = h1[(i + 1) % 5];
  for (int k = 2; k <= 5; k++) {
    s0 += h0[(i + k) % 5];
    s1 += h1[(i + k) % 5];
  }
  hc_rgb8 m;
  m.r = (float8)(s0.s048c, s1.s048c) / 25.0f;
  m.g = (float8)(s0.s159d, s1.s159d) / 25.0f;
  m.b = (float8)(s0.s26ae, s1.s26ae) / 25.0f;
  return m;
}

/* Bit r set when row y0 + r of the 8 pixels at x0 may hold foreground by
 * the block flags; every row without them. One load for the tile. */
inline uint shadow_flag_rows(SHADOW_FLAG_ARGS, int x0, int y0, int height) {
  if (!use_flags)
    return 0xffu;
  __global const uchar *f = flags + (size_t)(x0 / HC_PPW) * height + y0;
#ifdef __ENDIAN_LITTLE__
  if (y0 + HC_SHADOW_ROWS <= height) /* byte r (0 or 1) to bit r */
    return hc_bits8_of_bytes01(as_ulong(vload8(0, f)));
#endif
  uint rows = 0;
  for (int r = 0; r < HC_SHADOW_ROWS && y0 + r < height; r++)
    rows |= (uint)(f[r] != 0) << r;
  return rows;
}

/* Nonzero unless the tile surely has no foreground pixel in the ground
 * region: shadow_maybe255 on its label rows in `rows` (and ground rows),
 * one ulong each, so that the many empty tiles cost a few loads. */
inline ulong shadow_tile_maybe(__global const uchar *label,
                               __global const uchar *ground, int x0, int y0,
                               int height, int pitch, int inside_ground,
                               uint rows) {
  ulong m = 0, g = 0;
  for (int r = 0; r < HC_SHADOW_ROWS && y0 + r < height; r++)
    if (rows >> r & 1)
      m |= shadow_maybe255_word(
          *(__global const ulong *)(label + (size_t)(y0 + r) * pitch + x0));
  if (!m || !inside_ground)
    return m;
  for (int r = 0; r < HC_SHADOW_ROWS && y0 + r < height; r++)
    if (rows >> r & 1)
      g |= shadow_maybe255_word(
          *(__global const ulong *)(ground + (size_t)(y0 + r) * pitch + x0));
  return g;
}

inline void shadow_window_tile(SHADOW_DECIDE_ARGS, SHADOW_FLAG_ARGS,
                               int c123) {
  int x0 = (int)get_global_id(0) * HC_PPW;
  int y0 = (int)get_global_id(1) * HC_SHADOW_ROWS;
  uint rows = shadow_flag_rows(flags, use_flags, x0, y0, height);
  if (!rows || !shadow_tile_maybe(label, ground, x0, y0, height, pitch,
                                  inside_ground, rows))
    return;
  uint ok[HC_SHADOW_ROWS], act = 0;
  for (int r = 0; r < HC_SHADOW_ROWS && y0 + r < height; r++) {
    ok[r] = rows >> r & 1
                ? shadow_tile_row_ok(frame, plate, label, ground, width,
                                     height, pitch, inside_ground, dark, t, x0,
                                     y0 + r, c123)
                : 0u;
    act |= (uint)(ok[r] != 0) << r;
  }
  if (!act)
    return;
  /* Window row i is image row y0 - 2 + i (clamped); output row r reads
   * window rows r .. r + 4. */
  uint need = act | act << 1 | act << 2 | act << 3 | act << 4;
  /* All window rows' bytes first, then the arithmetic: the loads (most of
   * them misses on the cars' tiles) then overlap instead of each waiting
   * behind the row before it. */
  uchar16 fr[HC_SHADOW_ROWS + 4][3], pr[HC_SHADOW_ROWS + 4][3];
  for (int i = 0; i < HC_SHADOW_ROWS + 4; i++)
    if (need >> i & 1) {
      size_t row = (size_t)clamp(y0 - 2 + i, 0, height - 1) * pitch;
      shadow_row12(frame, row, x0, width, fr[i]);
      shadow_row12(plate, row, x0, width, pr[i]);
    }
  float16 h0[5], h1[5];
  for (int i = 0; i < HC_SHADOW_ROWS + 4; i++) {
    if (need >> i & 1)
      shadow_hrow(fr[i], pr[i], c123, &h0[i % 5], &h1[i % 5]);
    int r = i - 4;
    if (r < 0 || !(act >> r & 1))
      continue;
    size_t px = (size_t)(y0 + r) * pitch + x0;
    int8 fits = shadow_bits_lanes(ok[r]) &
                shadow_window_fits(shadow_ring_means(h0, h1, i), t, c123);
    shadow_store8(label, px, vload8(0, label + px), fits);
  }
}

/* Eq. 7 on 5x5 mean factors, which must lie in [ratio_lo, ratio_hi). */
__kernel void shadow_rgb_decide(SHADOW_DECIDE_ARGS, SHADOW_FLAG_ARGS) {
  shadow_window_tile(frame, plate, label, ground, width, height, pitch,
                     inside_ground, dark, t, flags, use_flags, 0);
}

/* Eq. 10 on 5x5 mean differences, eq. 9 on the pixel itself. */
__kernel void shadow_c123_decide(SHADOW_DECIDE_ARGS, SHADOW_FLAG_ARGS) {
  shadow_window_tile(frame, plate, label, ground, width, height, pitch,
                     inside_ground, dark, t, flags, use_flags, 1);
}

/* ---- edge band (src/seg/shadow.c, band_line) ----
 * Each line of the label is walked from the shadow side inwards; d counts
 * the pixels since the end of the last run of at least `gap` background
 * pixels, -1 before the first one. A shadow pixel with d < 0 or d > reach
 * goes back to foreground. One work-item owns its lines, so it relabels in
 * place. */

/* The band's reach on row y (hc_shadow_band_reach in shadow.h). */
inline int shadow_band_reach(int reach, int reach_top, int y, int height) {
  if (reach_top < 0 || height < 2)
    return reach;
  return reach_top + (reach - reach_top) * y / (height - 1);
}

/* One step of 8 lanes; returns the lanes to put back to foreground. */
inline int8 shadow_band_step8(int8 lab, int8 *d, int8 *run, int reach,
                              int gap) {
  int8 bg = (lab != HC_LABEL_SHADOW) & (lab != HC_LABEL_FG);
  *run = select((int8)(0), *run + 1, bg);
  *d = select(select((int8)(-1), *d + 1, *d >= 0), (int8)(0), *run >= gap);
  return (lab == HC_LABEL_SHADOW) & ((*d < 0) | (*d > reach));
}

/* Sides down (0) and up (1): 8 columns per work-item. */
__kernel void shadow_band_columns(__global uchar *label, int width, int height,
                                  int pitch, int reach, int reach_top, int gap,
                                  int side) {
  int x0 = (int)get_global_id(0) * HC_PPW;
  int8 inside = hc_lanes_inside(x0, width);
  int8 d = (int8)(-1), run = (int8)(0);
  for (int i = 0; i < height; i++) {
    int y = side == 0 ? height - 1 - i : i;
    size_t px = (size_t)y * pitch + x0;
    uchar8 lab = vload8(0, label + px);
    int8 back =
        shadow_band_step8(convert_int8(lab), &d, &run,
                          shadow_band_reach(reach, reach_top, y, height), gap) &
        inside;
    if (any(back))
      vstore8(select(lab, (uchar8)(HC_LABEL_FG), convert_char8(back)), 0,
              label + px);
  }
}

/* Sides left (2) and right (3): one row per work-item. */
__kernel void shadow_band_rows(__global uchar *label, int width, int height,
                               int pitch, int reach, int reach_top, int gap,
                               int side) {
  int y = (int)get_global_id(0);
  if (y >= height)
    return;
  __global uchar *row = label + (size_t)y * pitch;
  int d = -1, run = 0;
  reach = shadow_band_reach(reach, reach_top, y, height);
  for (int i = 0; i < width; i++) {
    int x = side == 3 ? width - 1 - i : i;
    int lab = row[x];
    run = lab != HC_LABEL_SHADOW && lab != HC_LABEL_FG ? run + 1 : 0;
    d = run >= gap ? 0 : (d >= 0 ? d + 1 : -1);
    if (lab == HC_LABEL_SHADOW && (d < 0 || d > reach))
      row[x] = HC_LABEL_FG;
  }
}
