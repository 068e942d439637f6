/* Ground region growing on the plate; see src/seg/ground.h for the rule and
 * src/seg/ground.c for the C reference of the same integer HSV tests. The
 * region is the seed's component of a graph whose edges and node test are
 * per-pixel flags, so the growth is propagation of those flags to a fixed
 * point by row and column sweeps. */
#include "common.h"

#define GROUND_SEED_R 2
#define GROUND_SEED_W 25
#define GROUND_ELIG 1  /* close to the seed colour */
#define GROUND_RIGHT 2 /* step-close to the pixel at x + 1 */
#define GROUND_DOWN 4  /* step-close to the pixel at y + 1 */
#define GROUND_AUX_CHANGED 4 /* int index of the changed flag in aux */

/* hc_ground_tol: hue in sextants, saturation, value, sat_for_hue. */
typedef struct {
  float hue6, sat, val, sat_for_hue;
} ground_tol;

/* hc_hsvq of 8 pixels (the weight is passed separately). */
typedef struct {
  int8 max, min, sextant, num;
} ground_hsvq8;

inline ground_hsvq8 ground_hsvq8_of(int8 r, int8 g, int8 b) {
  ground_hsvq8 c;
  c.max = max(max(r, g), b);
  c.min = min(min(r, g), b);
  /* Largest channel picks the sextant; ties go to R, then G. */
  int8 is_r = (r >= g) & (r >= b);
  int8 is_g = ~is_r & (g >= b);
  c.sextant = select(select((int8)(4), (int8)(2), is_g), (int8)(0), is_r);
  c.num = select(select(r - g, b - r, is_g), g - b, is_r);
  return c;
}

inline ground_hsvq8 ground_rgb8_hsvq(hc_rgb8 c) {
  return ground_hsvq8_of(convert_int8(c.r), convert_int8(c.g),
                         convert_int8(c.b));
}

inline int8 ground_abs8(int8 v) { return select(v, -v, v < 0); }

/* hc_ground_close on 8 lanes, a of weight wa against b of weight wb:
 * -1 where close. Same integer and float expressions as the reference. */
inline int8 ground_close8(ground_hsvq8 a, int wa, ground_hsvq8 b, int wb,
                          ground_tol t) {
  int8 dv = ground_abs8(a.max * wb - b.max * wa);
  int8 ok = convert_float8(dv) <= t.val * (float)(wa * wb);
  int8 da = a.max - a.min, db = b.max - b.min;
  int8 ma = max(a.max, 1), mb = max(b.max, 1);
  int8 ds = ground_abs8(da * mb - db * ma);
  ok &= convert_float8(ds) <= t.sat * convert_float8(ma * mb);
  int8 hue = (convert_float8(da) > t.sat_for_hue * convert_float8(a.max)) &
             (convert_float8(db) > t.sat_for_hue * convert_float8(b.max));
  int8 dd = da * db;
  int8 dh = ground_abs8((a.sextant - b.sextant) * dd + a.num * db - b.num * da);
  int8 circ = min(dh, 6 * dd - dh);
  int8 hue_ok = convert_float8(circ) <= t.hue6 * convert_float8(dd);
  return ok & (~hue | hue_ok);
}

/* One work-item: channel sums of the 5x5 window at the seed (replicated
 * border) as the seed colour, aux[0..3] = max, min, sextant, num. */
__kernel void ground_seed(__global const uchar *plate, __global int *aux,
                          int sx, int sy, int width, int height, int pitch) {
  int3 s = (int3)(0);
  for (int dy = -GROUND_SEED_R; dy <= GROUND_SEED_R; dy++)
    for (int dx = -GROUND_SEED_R; dx <= GROUND_SEED_R; dx++)
      s += convert_int3(
          hc_load_rgb1(plate, sx + dx, sy + dy, pitch, width, height));
  ground_hsvq8 q = ground_hsvq8_of((int8)(s.x), (int8)(s.y), (int8)(s.z));
  aux[0] = q.max.s0;
  aux[1] = q.min.s0;
  aux[2] = q.sextant.s0;
  aux[3] = q.num.s0;
}

/* Graph flags of 8 pixels: seed test, edge to the right, edge downwards.
 * Padding lanes get no flags, so nothing ever grows into them. */
__kernel void ground_flags(__global const uchar *plate, __global uchar *flags,
                           __global const int *aux, int width, int height,
                           int pitch, ground_tol step, ground_tol st) {
  int x0 = get_global_id(0) * HC_PPW, y = get_global_id(1);
  size_t px = (size_t)y * pitch + x0;
  hc_rgb8 c = hc_load_rgb8(plate, px);
  ground_hsvq8 a = ground_rgb8_hsvq(c);
  ground_hsvq8 seed = {(int8)(aux[0]), (int8)(aux[1]), (int8)(aux[2]),
                       (int8)(aux[3])};
  int8 elig = ground_close8(a, 1, seed, GROUND_SEED_W, st);
  /* Right neighbours: lanes 1..7, then the next block's first pixel
   * (clamped; the last column has no right edge anyway). */
  float3 e = hc_load_rgb1(plate, x0 + HC_PPW, y, pitch, width, height);
  hc_rgb8 n = {(float8)(c.r.s1234, c.r.s567, e.x),
               (float8)(c.g.s1234, c.g.s567, e.y),
               (float8)(c.b.s1234, c.b.s567, e.z)};
  int8 right = ground_close8(a, 1, ground_rgb8_hsvq(n), 1, step) &
               hc_lanes_inside(x0 + 1, width);
  int8 down = (int8)(0);
  if (y + 1 < height) {
    ground_hsvq8 b = ground_rgb8_hsvq(hc_load_rgb8(plate, px + pitch));
    down = ground_close8(a, 1, b, 1, step);
  }
  int8 f = (elig & GROUND_ELIG) | (right & GROUND_RIGHT) |
           (down & GROUND_DOWN);
  f &= hc_lanes_inside(x0, width);
  vstore8(convert_uchar8(f), 0, flags + px);
}

/* Region = the seed pixel alone (padding included: all zero). */
__kernel void ground_init(__global uchar *ground, int pitch, int sx, int sy) {
  int x0 = get_global_id(0) * HC_PPW, y = get_global_id(1);
  vstore8((uchar8)(0), 0, ground + (size_t)y * pitch + x0);
  if (y == sy && sx >= x0 && sx < x0 + HC_PPW)
    ground[(size_t)y * pitch + sx] = 255;
}

/* One work-item per row: propagate left to right, then right to left. */
__kernel void ground_rows(__global const uchar *flags, __global uchar *ground,
                          __global int *aux, int width, int pitch) {
  size_t row = (size_t)get_global_id(1) * pitch;
  __global const uchar *f = flags + row;
  __global uchar *g = ground + row;
  int changed = 0;
  uchar in = g[0];
  for (int x = 1; x < width; x++) {
    uchar cur = g[x];
    if (!cur && in && (f[x - 1] & GROUND_RIGHT) && (f[x] & GROUND_ELIG)) {
      cur = g[x] = 255;
      changed = 1;
    }
    in = cur;
  }
  in = g[width - 1];
  for (int x = width - 2; x >= 0; x--) {
    uchar cur = g[x];
    if (!cur && in && (f[x] & GROUND_RIGHT) && (f[x] & GROUND_ELIG)) {
      cur = g[x] = 255;
      changed = 1;
    }
    in = cur;
  }
  if (changed)
    aux[GROUND_AUX_CHANGED] = 1;
}

/* Pixels of row y joining from the row `from` above or below them: the
 * edge flags are those of the upper row of the pair. */
inline char8 ground_join8(uchar8 g_from, uchar8 f_edge, uchar8 g, uchar8 f) {
  return (g_from != (uchar8)(0)) &
         ((f_edge & (uchar8)(GROUND_DOWN)) != (uchar8)(0)) &
         ((f & (uchar8)(GROUND_ELIG)) != (uchar8)(0)) & (g == (uchar8)(0));
}

/* One work-item per 8 columns: propagate downwards, then upwards. */
__kernel void ground_cols(__global const uchar *flags, __global uchar *ground,
                          __global int *aux, int height, int pitch) {
  size_t x0 = get_global_id(0) * HC_PPW;
  int changed = 0;
  uchar8 gp = vload8(0, ground + x0), fp = vload8(0, flags + x0);
  for (int y = 1; y < height; y++) {
    size_t px = (size_t)y * pitch + x0;
    uchar8 g = vload8(0, ground + px), f = vload8(0, flags + px);
    char8 add = ground_join8(gp, fp, g, f);
    if (any(add)) {
      g |= as_uchar8(add);
      vstore8(g, 0, ground + px);
      changed = 1;
    }
    gp = g;
    fp = f;
  }
  for (int y = height - 2; y >= 0; y--) {
    size_t px = (size_t)y * pitch + x0;
    uchar8 g = vload8(0, ground + px), f = vload8(0, flags + px);
    char8 add = ground_join8(gp, f, g, f);
    if (any(add)) {
      g |= as_uchar8(add);
      vstore8(g, 0, ground + px);
      changed = 1;
    }
    gp = g;
  }
  if (changed)
    aux[GROUND_AUX_CHANGED] = 1;
}
