#define _GNU_SOURCE /* memrchr */
#include "image.h"

#include <stdlib.h>
#include <string.h>

hc_status hc_image_new(hc_image *im, int width, int height, int channels) {
  memset(im, 0, sizeof *im);
  if (width <= 0 || height <= 0 || width > HC_IMAGE_MAX_SIDE ||
      height > HC_IMAGE_MAX_SIDE)
    return hc_fail(HC_E_INVAL, "image size %dx%d out of range (1..%d)", width,
                   height, HC_IMAGE_MAX_SIDE);
  if (channels != 1 && channels != 3 && channels != 4)
    return hc_fail(HC_E_INVAL, "unsupported channel count %d", channels);
  size_t stride = (size_t)width * (size_t)channels;
  size_t bytes = stride * (size_t)height;
  /* Aligned (pages for frames, 128 bytes for small images), so that a
   * host-unified OpenCL device can read the pixels in place (USE_HOST_PTR
   * alignment) instead of copying each frame. */
  void *data = NULL;
  if (posix_memalign(&data, bytes >= 65536 ? 4096 : 128, bytes) != 0 || !data)
    return hc_fail(HC_E_NOMEM, "cannot allocate %dx%dx%d image", width, height,
                   channels);
  im->data = memset(data, 0, bytes);
  im->width = width;
  im->height = height;
  im->channels = channels;
  im->stride = stride;
  return HC_OK;
}

void hc_image_release(hc_image *im) {
  if (!im)
    return;
  free(im->data);
  memset(im, 0, sizeof *im);
}

int hc_image_same_shape(const hc_image *a, const hc_image *b) {
  return a->width == b->width && a->height == b->height &&
         a->channels == b->channels;
}

int hc_image_is_grey(const hc_image *im) {
  if (im->channels < 3)
    return 1;
  for (int y = 0; y < im->height; y++) {
    const uint8_t *p = hc_image_row(im, y);
    for (int x = 0; x < im->width; x++, p += im->channels)
      if (p[0] != p[1] || p[1] != p[2])
        return 0;
  }
  return 1;
}

hc_status hc_image_copy(hc_image *dst, const hc_image *src) {
  HC_TRY(hc_image_new(dst, src->width, src->height, src->channels));
  size_t row = (size_t)src->width * (size_t)src->channels;
  for (int y = 0; y < src->height; y++)
    memcpy(hc_image_row(dst, y), hc_image_row(src, y), row);
  return HC_OK;
}

int hc_image_value_rect(const hc_image *im, uint8_t value, int r[4]) {
  r[0] = im->width, r[1] = -1, r[2] = im->height, r[3] = -1;
  for (int y = 0; y < im->height; y++) {
    const uint8_t *row = hc_image_row(im, y);
    const uint8_t *f = memchr(row, value, (size_t)im->width);
    if (!f)
      continue;
    const uint8_t *l = memrchr(row, value, (size_t)im->width);
    int x0 = (int)(f - row), x1 = (int)(l - row);
    r[0] = x0 < r[0] ? x0 : r[0];
    r[1] = x1 > r[1] ? x1 : r[1];
    r[2] = y < r[2] ? y : r[2];
    r[3] = y;
  }
  return r[1] >= 0;
}
