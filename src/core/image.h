/* Host images: 8-bit, interleaved, 1 (mask) / 3 (RGB) / 4 (RGBA) channels.
 * Colour images inside hullcast are RGBA (A unused) so that device kernels
 * can load whole pixels with vector loads. */
#ifndef HC_IMAGE_H
#define HC_IMAGE_H

#include <stddef.h>
#include <stdint.h>

#include "status.h"

#include "../../kernels/shared.h"

/* Mask codes (CDnet convention, DESIGN.md "Formats"). */
enum { HC_BG = HC_LABEL_BG, HC_SHADOW = HC_LABEL_SHADOW, HC_FG = HC_LABEL_FG };

/* Upper bound on either side, so that absurd sizes fail before allocating. */
#define HC_IMAGE_MAX_SIDE 16384

typedef struct hc_image {
  int width, height, channels;
  size_t stride; /* bytes per row */
  uint8_t *data; /* owned unless borrowed via hc_image_wrap */
} hc_image;

hc_status hc_image_new(hc_image *im, int width, int height, int channels);
void hc_image_release(hc_image *im);
hc_status hc_image_copy(hc_image *dst, const hc_image *src);
/* True when both images have the same width, height and channels. */
int hc_image_same_shape(const hc_image *a, const hc_image *b);
/* True when a colour image holds no colour: R = G = B at every pixel
 * (grey decoded into RGB/RGBA); 1-channel images too. A camera frame's
 * noise stops the scan within its first pixels. */
int hc_image_is_grey(const hc_image *im);
/* Bounding rectangle r = x0 x1 y0 y1 (inclusive) of the pixels equal to
 * value in a 1-channel image; 0 when there is none. memchr / memrchr
 * find each row's first and last at memory speed. */
int hc_image_value_rect(const hc_image *im, uint8_t value, int r[4]);

static inline uint8_t *hc_image_row(const hc_image *im, int y) {
  return im->data + (size_t)y * im->stride;
}
static inline uint8_t *hc_image_px(const hc_image *im, int x, int y) {
  return im->data + (size_t)y * im->stride + (size_t)x * (size_t)im->channels;
}
/* Coordinates clamped to the image (replicated border). */
static inline const uint8_t *hc_image_px_clamped(const hc_image *im, int x,
                                                 int y) {
  x = x < 0 ? 0 : (x >= im->width ? im->width - 1 : x);
  y = y < 0 ? 0 : (y >= im->height ? im->height - 1 : y);
  return hc_image_px(im, x, y);
}

#endif
