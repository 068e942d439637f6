/* libFuzzer target for the studio pipeline's C reference path under the
 * options a user may give: every setting hc_seg_config_validate accepts
 * must segment any frame and plate without crashing, hanging or reading
 * out of bounds, and give a mask of 0 and 255 (and 50 with
 * --shadow-label) only. Input:
 *   byte 0, 1    width and height, 1..40 each;
 *   byte 2       bit 0: the plate is estimated from the frame instead of
 *                given; bits 1-3: how many options follow (0..7);
 *   per option   a byte picking the option, then its value up to a ';'
 *                (at most 15 bytes; flags take none);
 *   the rest     frame and plate bytes, repeated to fill both (RGB).
 * With FUZZ_SEG_CL=1 in the environment every case also runs on the
 * OpenCL device (PoCL's CPU device by default), and the two masks must be
 * equal byte for byte, as the tools' --cpu path promises.
 * Build and run: `make fuzz-seg` (clang; not part of the cmocka tests). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../src/cl/runtime.h"
#include "../src/seg/options.h"
#include "../src/seg/pipeline.h"

static void fz_check(int ok, const char *what) {
  if (!ok) {
    fprintf(stderr, "fuzz_seg: %s\n", what);
    abort();
  }
}

/* The options at d[*at..n): applied in order; a refused one is skipped
 * (the tools stop there, with its message). */
static void fz_options(hc_seg_config *cfg, const uint8_t *d, size_t n,
                       size_t *at, int count) {
  const hc_seg_option *t;
  int nt = hc_seg_options(&t);
  for (int k = 0; k < count && *at < n; k++) {
    int i = d[(*at)++] % nt;
    char v[16];
    size_t m = 0;
    while (t[i].has_arg && *at < n && d[*at] != ';' && m < sizeof v - 1)
      v[m++] = (char)d[(*at)++];
    v[m] = 0;
    if (t[i].has_arg && *at < n && d[*at] == ';')
      (*at)++;
    (void)hc_seg_option_apply(cfg, i, t[i].has_arg ? v : NULL);
  }
}

static void fz_fill(hc_image *im, const uint8_t *d, size_t n, size_t *at) {
  for (int y = 0; y < im->height; y++)
    for (int x = 0; x < im->width * 3; x++) {
      im->data[(size_t)y * im->stride + (size_t)x] = n ? d[*at % n] : 0;
      (*at)++;
    }
}

/* Segments frame (against plate, or the plate estimated from it) on cl
 * (NULL: the C reference) into mask; 0 when some step refused. */
static int fz_segment(hc_cl *cl, const hc_seg_config *cfg, int estimate,
                      const hc_image *frame, const hc_image *plate,
                      hc_image *mask) {
  hc_pipeline *pl = NULL;
  if (hc_pipeline_new(&pl, cl, frame->width, frame->height, cfg) != HC_OK)
    return 0;
  hc_status s = estimate ? hc_pipeline_estimate_plate(pl, frame)
                         : hc_pipeline_set_plate(pl, plate);
  if (s == HC_OK)
    s = hc_pipeline_run(pl, frame, mask);
  hc_pipeline_release(pl);
  return s == HC_OK;
}

static hc_cl *fz_cl(void) {
  static int tried;
  static hc_cl *cl;
  if (!tried++ && getenv("FUZZ_SEG_CL") && hc_cl_new(&cl, NULL) != HC_OK)
    fz_check(0, "FUZZ_SEG_CL: no OpenCL device");
  return cl;
}

static void fz_run(const hc_seg_config *cfg, int w, int h, int estimate,
                   const uint8_t *px, size_t npx) {
  hc_image frame, plate, mask, mask_cl;
  fz_check(hc_image_new(&frame, w, h, 3) == HC_OK &&
               hc_image_new(&plate, w, h, 3) == HC_OK &&
               hc_image_new(&mask, w, h, 1) == HC_OK &&
               hc_image_new(&mask_cl, w, h, 1) == HC_OK,
           "no memory for the images");
  size_t at = 0;
  fz_fill(&frame, px, npx, &at);
  fz_fill(&plate, px, npx, &at);
  int ok = fz_segment(NULL, cfg, estimate, &frame, &plate, &mask);
  for (int y = 0; y < h && ok; y++)
    for (int x = 0; x < w; x++) {
      uint8_t v = *hc_image_px(&mask, x, y);
      fz_check(v == 0 || v == 255 || (v == 50 && cfg->shadow_label),
               "a mask value other than 0, 255 (and 50)");
    }
  hc_cl *cl = fz_cl();
  if (cl) {
    int ok_cl = fz_segment(cl, cfg, estimate, &frame, &plate, &mask_cl);
    fz_check(ok_cl == ok, "OpenCL and C differ in what they refuse");
    for (int y = 0; y < h && ok; y++)
      fz_check(memcmp(hc_image_px(&mask, 0, y), hc_image_px(&mask_cl, 0, y),
                      (size_t)w) == 0,
               "OpenCL and C masks differ");
  }
  hc_image_release(&frame);
  hc_image_release(&plate);
  hc_image_release(&mask);
  hc_image_release(&mask_cl);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 3)
    return 0;
  int w = 1 + data[0] % 40, h = 1 + data[1] % 40;
  int estimate = data[2] & 1, count = (data[2] >> 1) & 7;
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  size_t at = 3;
  fz_options(&cfg, data, size, &at, count);
  if (hc_seg_config_validate(&cfg) == HC_OK)
    fz_run(&cfg, w, h, estimate, data + at, size - at);
  return 0;
}
