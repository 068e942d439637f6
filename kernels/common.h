/* Shared helpers for all kernel families. Every kernel works on planes whose
 * rows are `pitch` pixels long (a multiple of 8) and lets one work-item own
 * 8 consecutive pixels of a row: global id 0 is x / 8, global id 1 is y.
 * PoCL's CPU device vectorises float8 maths well and one-pixel work-items
 * badly (DESIGN.md). */
#include "shared.h"

#pragma OPENCL FP_CONTRACT OFF

typedef struct {
  float8 r, g, b;
} hc_rgb8;

/* Eight RGBA pixels starting at pixel index px, split into channels. On a
 * little-endian device one load of 8 RGBA words split by shifts and masks:
 * byte swizzles cost far more on PoCL; the values are the same. */
inline hc_rgb8 hc_load_rgb8(__global const uchar *rgba, size_t px) {
  hc_rgb8 c;
#ifdef __ENDIAN_LITTLE__
  uint8 v = vload8(0, (__global const uint *)(rgba + px * 4));
  c.r = convert_float8(v & 0xffu);
  c.g = convert_float8(v >> 8 & 0xffu);
  c.b = convert_float8(v >> 16 & 0xffu);
#else
  uchar16 lo = vload16(0, rgba + px * 4);
  uchar16 hi = vload16(0, rgba + px * 4 + 16);
  c.r = convert_float8((uchar8)(lo.s048c, hi.s048c));
  c.g = convert_float8((uchar8)(lo.s159d, hi.s159d));
  c.b = convert_float8((uchar8)(lo.s26ae, hi.s26ae));
#endif
  return c;
}

/* The same for 16 pixels. */
typedef struct {
  float16 r, g, b;
} hc_rgb16;

inline hc_rgb16 hc_load_rgb16(__global const uchar *rgba, size_t px) {
  hc_rgb16 c;
#ifdef __ENDIAN_LITTLE__
  uint16 v = vload16(0, (__global const uint *)(rgba + px * 4));
  c.r = convert_float16(v & 0xffu);
  c.g = convert_float16(v >> 8 & 0xffu);
  c.b = convert_float16(v >> 16 & 0xffu);
#else
  hc_rgb8 lo = hc_load_rgb8(rgba, px), hi = hc_load_rgb8(rgba, px + 8);
  c.r = (float16)(lo.r, hi.r);
  c.g = (float16)(lo.g, hi.g);
  c.b = (float16)(lo.b, hi.b);
#endif
  return c;
}

/* One RGBA pixel at (x, y), coordinates clamped to the image. */
inline float3 hc_load_rgb1(__global const uchar *rgba, int x, int y, int pitch,
                           int width, int height) {
  x = clamp(x, 0, width - 1);
  y = clamp(y, 0, height - 1);
  uchar4 p = vload4(0, rgba + ((size_t)y * pitch + x) * 4);
  return convert_float3(p.xyz);
}

/* Lane mask of the 8 pixels at x0.. that lie inside the image (-1 = inside). */
inline int8 hc_lanes_inside(int x0, int width) {
  int8 x = (int8)(x0) + (int8)(0, 1, 2, 3, 4, 5, 6, 7);
  return x < (int8)(width);
}

/* 8 bytes of 0 or 1 (byte j of a little-endian word) to 8 bits, bit j =
 * byte j: the multiplication sums the bytes into the top byte without
 * carries. */
inline uint hc_bits8_of_bytes01(ulong v) {
  return (uint)(v * 0x0102040810204080UL >> 56);
}

/* 16 label bytes to 16 bits, bit i = (v.si == 255, foreground): each
 * 0x00/0xFF byte keeps one distinct bit, and the multiplication sums the 8
 * bytes of a ulong into its top byte without carries. Needs little-endian
 * lanes (callers test __ENDIAN_LITTLE__). */
inline ulong hc_fg_bits16(uchar16 v) {
  ulong2 m = as_ulong2(as_uchar16(v == (uchar16)(255)));
  m = (m & (ulong2)(0x8040201008040201ul)) * (ulong2)(0x0101010101010101ul);
  m >>= (ulong2)(56);
  return m.x | (m.y << 8);
}
