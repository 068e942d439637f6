#include "plate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bgsub.h"

hc_status hc_plate_median(const hc_image *frames, int n, hc_image *out) {
  if (n <= 0)
    return hc_fail(HC_E_EMPTY, "no frames for a median plate");
  if (n > HC_PLATE_MAX_FRAMES)
    return hc_fail(HC_E_INVAL, "a median plate takes at most %d frames, got %d",
                   HC_PLATE_MAX_FRAMES, n);
  for (int i = 1; i < n; i++)
    if (frames[i].width != frames[0].width ||
        frames[i].height != frames[0].height)
      return hc_fail(HC_E_SIZE, "plate frame %d is %dx%d, frame 0 is %dx%d", i,
                     frames[i].width, frames[i].height, frames[0].width,
                     frames[0].height);
  HC_TRY(hc_image_new(out, frames[0].width, frames[0].height, 4));
  /* Counting histogram per value: n is small, values are bytes. */
  uint32_t hist[256];
  int want = (n - 1) / 2; /* 0-based rank of the lower median */
  for (int y = 0; y < out->height; y++)
    for (int x = 0; x < out->width; x++) {
      uint8_t *o = hc_image_px(out, x, y);
      for (int c = 0; c < 3; c++) {
        memset(hist, 0, sizeof hist);
        for (int i = 0; i < n; i++)
          hist[hc_image_px(&frames[i], x, y)[c]]++;
        int v = 0, seen = hist[0];
        while (seen <= want)
          seen += hist[++v];
        o[c] = (uint8_t)v;
      }
      o[3] = 255;
    }
  return HC_OK;
}

/* The rank-th smallest of v[0..n) (Hoare's quickselect; v is reordered). */
static uint16_t select_rank(uint16_t *v, int n, int rank) {
  int lo = 0, hi = n - 1;
  while (lo < hi) {
    uint16_t pivot = v[(lo + hi) / 2];
    int i = lo, j = hi;
    while (i <= j) {
      while (v[i] < pivot)
        i++;
      while (v[j] > pivot)
        j--;
      if (i <= j) {
        uint16_t t = v[i];
        v[i++] = v[j];
        v[j--] = t;
      }
    }
    if (rank <= j)
      hi = j;
    else if (rank >= i)
      lo = i;
    else
      break;
  }
  return v[rank];
}

hc_status hc_plate_spread(const hc_image *frames, int n, const hc_image *plate,
                          const hc_bgsub_params *bg, float k, float q,
                          hc_image *out) {
  if (n <= 0 || n > HC_PLATE_MAX_FRAMES)
    return hc_fail(HC_E_INVAL, "spread needs 1..%d frames, got %d",
                   HC_PLATE_MAX_FRAMES, n);
  if (!(k >= 0 && k <= 64))
    return hc_fail(HC_E_INVAL, "spread factor %g outside 0..64", (double)k);
  if (!(q >= 0 && q <= 1))
    return hc_fail(HC_E_INVAL, "spread quantile %g outside 0..1", (double)q);
  for (int i = 0; i < n; i++)
    if (frames[i].width != plate->width || frames[i].height != plate->height)
      return hc_fail(HC_E_SIZE, "spread frame %d is %dx%d, plate is %dx%d", i,
                     frames[i].width, frames[i].height, plate->width,
                     plate->height);
  HC_TRY(hc_image_new(out, plate->width, plate->height, 1));
  uint16_t *bins = malloc((size_t)n * sizeof *bins);
  if (!bins)
    return hc_fail(HC_E_NOMEM, "spread");
  int rank = (int)floorf(q * (float)(n - 1)); /* lower q-quantile */
  for (int y = 0; y < plate->height; y++)
    for (int x = 0; x < plate->width; x++) {
      const uint8_t *b = hc_image_px(plate, x, y);
      for (int i = 0; i < n; i++)
        bins[i] = (uint16_t)hc_bgsub_bin(
            hc_bgsub_diff(hc_image_px(&frames[i], x, y), b,
                          bg->brightness_weight, bg->dark_weight));
      float v = floorf(k * (float)select_rank(bins, n, rank));
      *hc_image_px(out, x, y) = (uint8_t)(v > 255.0f ? 255.0f : v);
    }
  free(bins);
  return HC_OK;
}

hc_status hc_overlay(const hc_image *frame, const hc_image *label,
                     const hc_image *ground, const hc_image *green_removed,
                     hc_image *out) {
  if (frame->width != label->width || frame->height != label->height)
    return hc_fail(HC_E_SIZE, "overlay: frame and mask sizes differ");
  HC_TRY(hc_image_new(out, frame->width, frame->height, 3));
  for (int y = 0; y < frame->height; y++)
    for (int x = 0; x < frame->width; x++) {
      const uint8_t *f = hc_image_px(frame, x, y);
      uint8_t *o = hc_image_px(out, x, y);
      uint8_t l = *hc_image_px(label, x, y);
      uint8_t g = (uint8_t)((f[0] + 2 * f[1] + f[2]) / 8); /* dim grey */
      uint8_t rgb[3] = {g, g, g};
      if (ground && *hc_image_px(ground, x, y))
        rgb[0] = (uint8_t)(g + 96);
      if (green_removed && *hc_image_px(green_removed, x, y) && l == HC_BG)
        rgb[0] = 0, rgb[1] = 200, rgb[2] = 0;
      if (l == HC_SHADOW)
        rgb[0] = rgb[1] = rgb[2] = 150;
      if (l == HC_FG)
        rgb[0] = 30, rgb[1] = 60, rgb[2] = 230;
      memcpy(o, rgb, 3);
    }
  return HC_OK;
}
