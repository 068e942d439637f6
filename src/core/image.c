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
  im->data = calloc((size_t)height, stride);
  if (!im->data)
    return hc_fail(HC_E_NOMEM, "cannot allocate %dx%dx%d image", width, height,
                   channels);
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

hc_status hc_image_copy(hc_image *dst, const hc_image *src) {
  HC_TRY(hc_image_new(dst, src->width, src->height, src->channels));
  size_t row = (size_t)src->width * (size_t)src->channels;
  for (int y = 0; y < src->height; y++)
    memcpy(hc_image_row(dst, y), hc_image_row(src, y), row);
  return HC_OK;
}
