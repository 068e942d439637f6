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
 * OpenCL device (PoCL's CPU device by default): one frame, and (given
 * plates) the frame and its mirror image two in flight and one after the
 * other on one pipeline (the plate's cached values serve the second);
 * each mask must equal the C reference's byte for byte, as the tools'
 * --cpu path promises.
 * Build and run: `make fuzz-seg` (clang; not part of the cmocka tests). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../src/cl/runtime.h"
#include "../src/seg/options.h"
#include "../src/seg/pipeline.h"

/* The input being run: written out by a failed check, since an abort
 * from under PoCL's threads may end the process before libFuzzer saves
 * it. */
static const uint8_t *fz_input;
static size_t fz_input_size;

static void fz_check(int ok, const char *what) {
  if (!ok) {
    fprintf(stderr, "fuzz_seg: %s\n", what);
    FILE *f = fopen("fuzz-seg-failed.bin", "wb");
    if (f) {
      fwrite(fz_input, 1, fz_input_size, f);
      fclose(f);
      fprintf(stderr, "fuzz_seg: input written to fuzz-seg-failed.bin\n");
    }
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

/* Segments frames[0] (against plate, or the plate estimated from it) on
 * cl (NULL: the C reference) into masks[0]; with lanes 2, frames[0] and
 * frames[1] at once into masks[0..1], with lanes 0 one after the other.
 * 0 when some step refused. */
static int fz_segment(hc_cl *cl, const hc_seg_config *cfg, int estimate,
                      int lanes, const hc_image *frames, const hc_image *plate,
                      hc_image *masks) {
  hc_pipeline *pl = NULL;
  if (hc_pipeline_new(&pl, cl, frames->width, frames->height, cfg) != HC_OK)
    return 0;
  hc_status s = estimate ? hc_pipeline_estimate_plate(pl, frames)
                         : hc_pipeline_set_plate(pl, plate);
  if (s == HC_OK && lanes > 1)
    s = hc_pipeline_set_lanes(pl, lanes);
  if (s == HC_OK)
    s = lanes > 1 ? hc_pipeline_run_many(pl, frames, masks, 2, NULL)
                  : hc_pipeline_run(pl, frames, masks);
  /* lanes 0: the second frame after the first on the same pipeline (the
   * plate's cached values are built on a plate's second frame) */
  if (s == HC_OK && lanes == 0)
    s = hc_pipeline_run(pl, frames + 1, masks + 1);
  hc_pipeline_release(pl);
  return s == HC_OK;
}

static void fz_same(const hc_image *a, const hc_image *b, const char *what) {
  for (int y = 0; y < a->height; y++)
    fz_check(memcmp(hc_image_px(a, 0, y), hc_image_px(b, 0, y),
                    (size_t)a->width) == 0,
             what);
}

static hc_cl *fz_cl(void) {
  static int tried;
  static hc_cl *cl;
  if (!tried++ && getenv("FUZZ_SEG_CL") && hc_cl_new(&cl, NULL) != HC_OK)
    fz_check(0, "FUZZ_SEG_CL: no OpenCL device");
  return cl;
}

/* The C reference's mask of frames[k], checked for its values. */
static int fz_reference(const hc_seg_config *cfg, int estimate,
                        const hc_image *frame, const hc_image *plate,
                        hc_image *mask) {
  if (!fz_segment(NULL, cfg, estimate, 1, frame, plate, mask))
    return 0;
  for (int y = 0; y < mask->height; y++)
    for (int x = 0; x < mask->width; x++) {
      uint8_t v = *hc_image_px(mask, x, y);
      fz_check(v == 0 || v == 255 || (v == 50 && cfg->shadow_label),
               "a mask value other than 0, 255 (and 50)");
    }
  return 1;
}

/* frames[1] is frames[0] mirrored left to right: a second frame for the
 * lanes that differs from the first. */
static void fz_mirror(const hc_image *src, hc_image *dst) {
  for (int y = 0; y < src->height; y++)
    for (int x = 0; x < src->width; x++)
      memcpy(hc_image_px(dst, src->width - 1 - x, y), hc_image_px(src, x, y),
             3);
}

static void fz_run(const hc_seg_config *cfg, int w, int h, int estimate,
                   const uint8_t *px, size_t npx) {
  hc_image frames[2], plate, ref[2], got[2];
  int ok = 1;
  for (int k = 0; k < 2; k++)
    ok &= hc_image_new(&frames[k], w, h, 3) == HC_OK &&
          hc_image_new(&ref[k], w, h, 1) == HC_OK &&
          hc_image_new(&got[k], w, h, 1) == HC_OK;
  fz_check(ok && hc_image_new(&plate, w, h, 3) == HC_OK,
           "no memory for the images");
  size_t at = 0;
  fz_fill(&frames[0], px, npx, &at);
  fz_fill(&plate, px, npx, &at);
  fz_mirror(&frames[0], &frames[1]);
  ok = fz_reference(cfg, estimate, &frames[0], &plate, &ref[0]);
  hc_cl *cl = fz_cl();
  if (cl) {
    /* one frame, then two in flight (the plate estimated from frame 0) */
    fz_check(fz_segment(cl, cfg, estimate, 1, frames, &plate, got) == ok,
             "OpenCL and C differ in what they refuse");
    if (ok)
      fz_same(&ref[0], &got[0], "OpenCL and C masks differ");
    if (ok && !estimate && fz_reference(cfg, 0, &frames[1], &plate, &ref[1]) &&
        fz_segment(cl, cfg, 0, 2, frames, &plate, got)) {
      fz_same(&ref[0], &got[0], "two in flight: frame 0 differs from C");
      fz_same(&ref[1], &got[1], "two in flight: frame 1 differs from C");
      fz_check(fz_segment(cl, cfg, 0, 0, frames, &plate, got),
               "a second frame refused");
      fz_same(&ref[0], &got[0], "one after the other: frame 0 differs");
      fz_same(&ref[1], &got[1], "one after the other: frame 1 differs");
    }
  }
  for (int k = 0; k < 2; k++) {
    hc_image_release(&frames[k]);
    hc_image_release(&ref[k]);
    hc_image_release(&got[k]);
  }
  hc_image_release(&plate);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fz_input = data;
  fz_input_size = size;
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
