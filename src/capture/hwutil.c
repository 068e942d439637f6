#include "hwutil.h"

#include <time.h>

static const char *const pix_names[HC_PIX_COUNT] = {[HC_PIX_RGB24] = "RGB24",
                                                    [HC_PIX_BGR24] = "BGR24",
                                                    [HC_PIX_RGBX32] = "RGBX32",
                                                    [HC_PIX_BGRX32] = "BGRX32",
                                                    [HC_PIX_YUYV] = "YUYV"};

const char *hc_pix_name(hc_pixlayout l) {
  return (unsigned)l < HC_PIX_COUNT ? pix_names[l] : "unknown";
}

size_t hc_pix_row_bytes(hc_pixlayout l, int width) {
  size_t w = width > 0 ? (size_t)width : 0;
  switch (l) {
  case HC_PIX_RGB24:
  case HC_PIX_BGR24:
    return w * 3;
  case HC_PIX_RGBX32:
  case HC_PIX_BGRX32:
    return w * 4;
  case HC_PIX_YUYV:
    return (w + 1) / 2 * 4;
  default:
    return 0;
  }
}

size_t hc_pix_frame_bytes(hc_pixlayout l, int width, int height,
                          size_t stride) {
  if (width <= 0 || height <= 0)
    return 0;
  return stride * (size_t)(height - 1) + hc_pix_row_bytes(l, width);
}

hc_status hc_image_ensure(hc_image *img, int width, int height, int channels) {
  if (img->data && img->width == width && img->height == height &&
      img->channels == channels)
    return HC_OK;
  hc_image_release(img);
  return hc_image_new(img, width, height, channels);
}

static uint8_t clip8(int v) {
  /* v is 256 x the value (+128 for rounding); clamp before the shift so
   * that no negative number is shifted. */
  if (v < 0)
    return 0;
  v >>= 8;
  return (uint8_t)(v > 255 ? 255 : v);
}

void hc_yuv_to_rgb(int y, int u, int v, uint8_t rgb[3]) {
  int c = 298 * (y - 16), d = u - 128, e = v - 128;
  rgb[0] = clip8(c + 409 * e + 128);
  rgb[1] = clip8(c - 100 * d - 208 * e + 128);
  rgb[2] = clip8(c + 516 * d + 128);
}

static void row_yuyv(const uint8_t *s, uint8_t *d, int width) {
  for (int x = 0; x < width; x += 2, s += 4) {
    uint8_t rgb[3];
    hc_yuv_to_rgb(s[0], s[1], s[3], rgb);
    d[0] = rgb[0], d[1] = rgb[1], d[2] = rgb[2], d[3] = 255;
    d += 4;
    if (x + 1 < width) { /* odd widths: the last pair has one pixel */
      hc_yuv_to_rgb(s[2], s[1], s[3], rgb);
      d[0] = rgb[0], d[1] = rgb[1], d[2] = rgb[2], d[3] = 255;
      d += 4;
    }
  }
}

/* ri/bi: offsets of R and B in a source pixel of `step` bytes. */
static void row_rgb(const uint8_t *s, uint8_t *d, int width, int step, int ri,
                    int bi) {
  for (int x = 0; x < width; x++, s += step, d += 4) {
    d[0] = s[ri];
    d[1] = s[1];
    d[2] = s[bi];
    d[3] = 255;
  }
}

hc_status hc_pix_to_rgba(hc_pixlayout l, const uint8_t *src, size_t stride,
                         size_t len, hc_image *dst) {
  if ((unsigned)l >= HC_PIX_COUNT || dst->channels != 4 || !src)
    return hc_fail(HC_E_INVAL, "pixel conversion: bad layout or target");
  int w = dst->width, h = dst->height;
  if (stride < hc_pix_row_bytes(l, w))
    return hc_fail(HC_E_SIZE, "%s frame: stride %zu below a row of %d px",
                   hc_pix_name(l), stride, w);
  size_t need = hc_pix_frame_bytes(l, w, h, stride);
  if (len < need)
    return hc_fail(HC_E_SIZE, "%s frame %dx%d: %zu bytes, %zu needed",
                   hc_pix_name(l), w, h, len, need);
  for (int y = 0; y < h; y++) {
    const uint8_t *s = src + (size_t)y * stride;
    uint8_t *d = hc_image_row(dst, y);
    switch (l) {
    case HC_PIX_RGB24:
      row_rgb(s, d, w, 3, 0, 2);
      break;
    case HC_PIX_BGR24:
      row_rgb(s, d, w, 3, 2, 0);
      break;
    case HC_PIX_RGBX32:
      row_rgb(s, d, w, 4, 0, 2);
      break;
    case HC_PIX_BGRX32:
      row_rgb(s, d, w, 4, 2, 0);
      break;
    default:
      row_yuyv(s, d, w);
      break;
    }
  }
  return HC_OK;
}

#define HWUTIL_DEFAULT_TIMEOUT_MS 3000
static _Atomic int frame_timeout_ms = HWUTIL_DEFAULT_TIMEOUT_MS;

void hc_capture_set_frame_timeout_ms(int ms) {
  frame_timeout_ms = ms > 0 ? ms : HWUTIL_DEFAULT_TIMEOUT_MS;
}

int hc_capture_frame_timeout_ms(void) { return frame_timeout_ms; }

uint64_t hc_clock_ns(int clock_id) {
  struct timespec ts;
  clock_gettime((clockid_t)clock_id, &ts);
  return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

uint64_t hc_mono_to_realtime_ns(uint64_t mono_ns) {
  uint64_t mono = hc_clock_ns(CLOCK_MONOTONIC);
  uint64_t real = hc_clock_ns(CLOCK_REALTIME);
  /* A stamp from the future (clock skew between reads) counts as now. */
  return mono_ns >= mono ? real : real - (mono - mono_ns);
}
