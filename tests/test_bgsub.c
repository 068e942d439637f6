/* Spherical background subtraction: hand-worked differences and thresholds,
 * and the OpenCL path against the C reference. */
#include "testutil.h"

#include <math.h>
#include <string.h>

#include "../src/seg/bgsub.h"

static const hc_bgsub_params defaults = {1, 0.5f, 4.0f, 0.06f, 40.0f};

static void test_diff_by_hand(void **state) {
  (void)state;
  const uint8_t f[3] = {200, 50, 50}, b[3] = {100, 150, 100};
  /* cos^2 = 32500^2 / (45000 * 42500) = 0.552288; sin = 0.669113;
   * |F| = 212.132, |B| = 206.155: 0.5 * 5.977 / 222.155 = 0.013452. */
  assert_float_equal(hc_bgsub_diff(f, b, 0.5f, 0.0f), 0.682565f, 1e-4f);
  /* Dark weight 40: the angle counts 206.155 / 246.155 = 0.837501:
   * 0.669113 * 0.837501 + 0.013452 = 0.573835. */
  assert_float_equal(hc_bgsub_diff(f, b, 0.5f, 40.0f), 0.573835f, 1e-4f);
  /* Near-black noise: (3,1,2) against (1,3,2) is 73.4 degrees apart
   * (cos = 10/14 = 0.714286, sin = 0.699854), but m = 3.742 makes it count
   * 3.742 / 43.742 = 0.085540: 0.059865 (no brightness change). */
  const uint8_t n1[3] = {3, 1, 2}, n2[3] = {1, 3, 2};
  assert_float_equal(hc_bgsub_diff(n1, n2, 0.5f, 40.0f), 0.059865f, 1e-4f);
  /* Same direction, half the length: no angle, brightness term only:
   * 0.5 * 103.078 / 222.155 = 0.231996. */
  const uint8_t half[3] = {50, 75, 50};
  assert_float_equal(hc_bgsub_diff(half, b, 0.5f, 40.0f), 0.231996f, 1e-4f);
  /* Identical pixels and black pixels differ by nothing. */
  assert_float_equal(hc_bgsub_diff(b, b, 0.5f, 40.0f), 0.0f, 1e-6f);
  const uint8_t black[3] = {0, 0, 0};
  assert_float_equal(hc_bgsub_diff(black, black, 0.5f, 40.0f), 0.0f, 1e-6f);
}

static void test_threshold_by_hand(void **state) {
  (void)state;
  uint32_t h[HC_BGSUB_BINS];
  hc_bgsub_params p = {1, 0.5f, 4.0f, 0.0f, 40.0f};
  memset(h, 0, sizeof h);
  h[10] = 40;
  h[12] = 40;
  h[30] = 20;
  /* median bin 12; half of 100 lies within 12 +- 2: MAD 2;
   * 12 + 4 * 1.4826 * 2 = 23.86 -> last background bin 23. */
  assert_int_equal(hc_bgsub_threshold_bin(h, &p), 23);
  /* A floor of 0.1 (bin 51.2) wins over a tiny spread. */
  p.min_threshold = 0.1f;
  assert_int_equal(hc_bgsub_threshold_bin(h, &p), 51);
}

static void test_above_by_hand(void **state) {
  (void)state;
  /* d = 3 / 512 exactly lies in bin 3: above 2, not above 3. */
  assert_true(hc_bgsub_above(3.0f, 512.0f, 2));
  assert_false(hc_bgsub_above(3.0f, 512.0f, 3));
  /* d = 1 / 3 is bin 170 (170.67): above 170 only up to t = 169. */
  assert_true(hc_bgsub_above(1.0f, 3.0f, 169));
  assert_false(hc_bgsub_above(1.0f, 3.0f, 170));
  /* The last bin holds everything from 1023 / 512 up: nothing is above
   * it, however large d is. */
  assert_true(hc_bgsub_above(1.9999f, 1.0f, HC_BGSUB_BINS - 2));
  assert_false(hc_bgsub_above(100.0f, 1.0f, HC_BGSUB_BINS - 1));
  /* Identical pixels: d = 0 is above no threshold. */
  const uint8_t b[3] = {100, 150, 100};
  float den, num = hc_bgsub_parts(b, b, 0.5f, 40.0f, &den);
  assert_true(den > 0.0f);
  assert_false(hc_bgsub_above(num, den, 0));
}

/* The comparison without division agrees with the binned difference on
 * seeded colour pairs and every threshold that the pairs' bins border. */
static void test_above_matches_bins(void **state) {
  (void)state;
  uint32_t seed = 7;
  int differ = 0;
  for (int i = 0; i < 20000; i++) {
    uint8_t f[3], b[3];
    for (int c = 0; c < 3; c++) {
      f[c] = (uint8_t)((seed = seed * 1664525u + 1013904223u) >> 24);
      b[c] = (uint8_t)((seed = seed * 1664525u + 1013904223u) >> 24);
    }
    float den, num = hc_bgsub_parts(f, b, 0.5f, 40.0f, &den);
    int bin = hc_bgsub_bin(num / den);
    for (int t = bin - 1; t <= bin; t++)
      differ += t >= 0 && hc_bgsub_above(num, den, t) != (bin > t);
  }
  assert_int_equal(differ, 0);
}

/* bgsub on the device (and the label fetched back) with cl, else the C
 * reference: the label ends up on the host either way. */
static void run_bgsub(hc_cl *cl, hc_planes *p, const hc_bgsub_params *prm,
                      float *thr) {
  if (cl) {
    assert_int_equal(hc_bgsub_cl(p, prm, thr), HC_OK);
    assert_int_equal(hc_planes_fetch_label(p), HC_OK);
  } else {
    assert_int_equal(hc_bgsub_ref(p, prm, thr), HC_OK);
  }
}

/* Plate and frame of 37x23 (rows not a multiple of 8) with noise; a
 * rectangle of another colour must come out exactly, on both paths. */
static void run_rect_case(hc_cl *cl) {
  uint32_t seed = 12345;
  int w = 37, h = 23;
  hc_image plate, frame;
  assert_int_equal(hc_image_new(&plate, w, h, 4), HC_OK);
  tu_fill(&plate, 100, 150, 100, 3, &seed);
  assert_int_equal(hc_image_copy(&frame, &plate), HC_OK);
  tu_rect(&frame, 9, 5, 30, 17, 200, 50, 50);
  hc_planes p;
  assert_int_equal(hc_planes_new(&p, cl, w, h), HC_OK);
  assert_int_equal(hc_planes_set_plate(&p, &plate), HC_OK);
  assert_int_equal(hc_planes_set_frame(&p, &frame), HC_OK);
  float thr = 0;
  run_bgsub(cl, &p, &defaults, &thr);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      int inside = x >= 9 && x < 30 && y >= 5 && y < 17;
      assert_int_equal(*hc_image_px(&p.label, x, y), inside ? HC_FG : HC_BG);
    }
  /* Noise of +-3 keeps the background well below the 0.06 floor. */
  assert_float_equal(thr, 31.0f / 512.0f, 1e-6f);
  hc_planes_release(&p);
  hc_image_release(&plate);
  hc_image_release(&frame);
}

/* A per-pixel spread above the rectangle's bin (0.682565 -> 349; 255 is the
 * most a spread can say, so use a weaker rectangle: half the plate's
 * brightness, d = 0.231996 -> bin 118) hides it where set: spread 200 on
 * x < 20, exactly 118 on x >= 25 (a bin must exceed it), 100 elsewhere
 * (below 118, so x 20..24 stays foreground). */
static void run_spread_case(hc_cl *cl) {
  uint32_t seed = 99;
  int w = 37, h = 23;
  hc_image plate, frame, spread;
  assert_int_equal(hc_image_new(&plate, w, h, 4), HC_OK);
  tu_fill(&plate, 100, 150, 100, 0, &seed);
  assert_int_equal(hc_image_copy(&frame, &plate), HC_OK);
  tu_rect(&frame, 9, 5, 30, 17, 50, 75, 50);
  assert_int_equal(hc_image_new(&spread, w, h, 1), HC_OK);
  tu_rect(&spread, 0, 0, w, h, 100, 0, 0);
  tu_rect(&spread, 0, 0, 20, h, 200, 0, 0);
  tu_rect(&spread, 25, 0, w, h, 118, 0, 0);
  hc_planes p;
  assert_int_equal(hc_planes_new(&p, cl, w, h), HC_OK);
  assert_int_equal(hc_planes_set_plate(&p, &plate), HC_OK);
  assert_int_equal(hc_planes_set_frame(&p, &frame), HC_OK);
  assert_int_equal(hc_planes_set_spread(&p, &spread), HC_OK);
  run_bgsub(cl, &p, &defaults, NULL);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      int fg = x >= 20 && x < 25 && y >= 5 && y < 17;
      assert_int_equal(*hc_image_px(&p.label, x, y), fg ? HC_FG : HC_BG);
    }
  /* One nonzero byte, the rectangle's last pixel (29, 16), in a spread
   * that is zero elsewhere: the device reads the plane for it too. */
  memset(spread.data, 0, spread.stride * (size_t)h);
  *hc_image_px(&spread, 29, 16) = 200;
  assert_int_equal(hc_planes_set_spread(&p, &spread), HC_OK);
  run_bgsub(cl, &p, &defaults, NULL);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      int fg = x >= 9 && x < 30 && y >= 5 && y < 17 && !(x == 29 && y == 16);
      assert_int_equal(*hc_image_px(&p.label, x, y), fg ? HC_FG : HC_BG);
    }
  hc_planes_release(&p);
  hc_image_release(&plate);
  hc_image_release(&frame);
  hc_image_release(&spread);
}

static void test_spread(void **state) {
  (void)state;
  run_spread_case(NULL);
  run_spread_case(tu_cl());
}

static void test_rect_ref(void **state) {
  (void)state;
  run_rect_case(NULL);
}

static void test_rect_cl(void **state) {
  (void)state;
  run_rect_case(tu_cl());
}

/* Random blobs on a noisy textured plate: both paths agree pixel for pixel
 * on PoCL (same IEEE float operations in the same order). */
static void test_cl_matches_ref(void **state) {
  (void)state;
  uint32_t seed = 777;
  int w = 203, h = 97;
  hc_image plate, frame;
  assert_int_equal(hc_image_new(&plate, w, h, 4), HC_OK);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      uint8_t *q = hc_image_px(&plate, x, y);
      q[0] = tu_clamp8(40 + x / 3 + tu_randi(&seed, -6, 6));
      q[1] = tu_clamp8(120 + y + tu_randi(&seed, -6, 6));
      q[2] = tu_clamp8(60 + tu_randi(&seed, -6, 6));
      q[3] = 255;
    }
  assert_int_equal(hc_image_copy(&frame, &plate), HC_OK);
  for (int i = 0; i < 12; i++) {
    int x0 = tu_randi(&seed, 0, w - 20), y0 = tu_randi(&seed, 0, h - 20);
    tu_rect(&frame, x0, y0, x0 + tu_randi(&seed, 3, 19),
            y0 + tu_randi(&seed, 3, 19), tu_randi(&seed, 0, 255),
            tu_randi(&seed, 0, 255), tu_randi(&seed, 0, 255));
  }
  hc_planes pr, pc;
  assert_int_equal(hc_planes_new(&pr, NULL, w, h), HC_OK);
  assert_int_equal(hc_planes_new(&pc, tu_cl(), w, h), HC_OK);
  hc_planes *both[2] = {&pr, &pc};
  for (int i = 0; i < 2; i++) {
    assert_int_equal(hc_planes_set_plate(both[i], &plate), HC_OK);
    assert_int_equal(hc_planes_set_frame(both[i], &frame), HC_OK);
  }
  hc_bgsub_params prm = {1, 0.5f, 4.0f, 0.0f,
                         40.0f}; /* threshold from the data */
  float tr = 0, tc = 0;
  assert_int_equal(hc_bgsub_ref(&pr, &prm, &tr), HC_OK);
  assert_int_equal(hc_bgsub_cl(&pc, &prm, &tc), HC_OK);
  assert_int_equal(hc_planes_fetch_label(&pc), HC_OK);
  assert_float_equal(tr, tc, 1e-6f);
  assert_int_equal(tu_mask_diff(&pr.label, &pc.label), 0);
  assert_true(tu_count(&pr.label, HC_FG) > 500); /* the blobs are found */
  hc_planes_release(&pr);
  hc_planes_release(&pc);
  hc_image_release(&plate);
  hc_image_release(&frame);
}

/* Stale aux and scratch from earlier stages must not leak into the pass. */
static void dirty_scratch(hc_planes *p) {
  assert_int_equal(hc_cl_fill(p->cl, p->aux_d, 0xab, HC_PLANES_AUX_BYTES),
                   HC_OK);
  assert_int_equal(hc_cl_fill(p->cl, p->scratch_d, 0xcd, p->scratch_bytes),
                   HC_OK);
}

/* Only rows 0, 4, 8 of this 21x9 frame feed the statistics. Plate
 * (100,150,100); on every row x < 14 is (200,50,50), d = 0.573835 (see
 * test_diff_by_hand) -> bin 293; row 2 also has (0,0,200) at x 15..19:
 * cos^2 = 20000^2 / (40000 * 42500) = 0.235294, sin = 0.874475, m = 200,
 * conf = 200 / 240 = 0.833333, brightness 0.5 * 6.155 / 222.155 =
 * 0.013853: d = 0.742582 -> bin 380. Sampled: 42 pixels in bin 293, 21 in
 * bin 0; half = 32, so the median is 293 and the MAD 0 (42 >= 32 within
 * 293 +- 0): threshold bin 293 (min_threshold 0). The red block is the
 * background of this frame; only the blue patch is foreground. Counting
 * all rows instead would give median 0 and a red foreground. */
/* Planes for plate and frame on one path (stale scratch on the device),
 * bgsub run with the threshold from the data alone (min_threshold 0). */
static float threshold_case(hc_cl *cl, hc_planes *p, const hc_image *plate,
                            const hc_image *frame) {
  assert_int_equal(hc_planes_new(p, cl, plate->width, plate->height), HC_OK);
  assert_int_equal(hc_planes_set_plate(p, plate), HC_OK);
  assert_int_equal(hc_planes_set_frame(p, frame), HC_OK);
  hc_bgsub_params prm = defaults;
  prm.min_threshold = 0.0f;
  float thr = 0;
  if (cl)
    dirty_scratch(p);
  run_bgsub(cl, p, &prm, &thr);
  return thr;
}

static void run_sampled_rows_case(hc_cl *cl) {
  int w = 21, h = 9;
  hc_image plate, frame;
  assert_int_equal(hc_image_new(&plate, w, h, 4), HC_OK);
  tu_fill(&plate, 100, 150, 100, 0, NULL);
  assert_int_equal(hc_image_copy(&frame, &plate), HC_OK);
  tu_rect(&frame, 0, 0, 14, h, 200, 50, 50);
  tu_rect(&frame, 15, 2, 20, 3, 0, 0, 200);
  hc_planes p;
  float thr = threshold_case(cl, &p, &plate, &frame);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      int fg = y == 2 && x >= 15 && x < 20;
      assert_int_equal(*hc_image_px(&p.label, x, y), fg ? HC_FG : HC_BG);
    }
  assert_float_equal(thr, 294.0f / 512.0f, 1e-6f);
  hc_planes_release(&p);
  hc_image_release(&plate);
  hc_image_release(&frame);
}

static void test_sampled_rows(void **state) {
  (void)state;
  run_sampled_rows_case(NULL);
  run_sampled_rows_case(tu_cl());
}

/* The sampling step: 4, doubled (up to 16) while the doubled step still
 * samples 250000 pixels. 1080p: 1080 / 8 = 135 rows x 1920 = 259200, so
 * 8; 1080 / 16 = 67 x 1920 = 128640, so not 16. 2000 x 2000: 2000 / 16 =
 * 125 x 2000 = 250000 exactly, so 16; one column less (1999) stops at 8.
 * lkB's 768 / 8 = 96 x 1024 = 98304: 4. 4K: 16, the largest. */
static void test_row_step(void **state) {
  (void)state;
  assert_int_equal(hc_bgsub_row_step(1920, 1080), 8);
  assert_int_equal(hc_bgsub_row_step(2000, 2000), 16);
  assert_int_equal(hc_bgsub_row_step(1999, 2000), 8);
  assert_int_equal(hc_bgsub_row_step(1024, 768), 4);
  assert_int_equal(hc_bgsub_row_step(320, 240), 4);
  assert_int_equal(hc_bgsub_row_step(3840, 2160), 16);
  assert_int_equal(hc_bgsub_row_step(1, 1), 4);
}

/* Step 8 on both paths, 1999 x 2000: rows 0, 8, 16, .. are (200,50,50)
 * over x < 1400 (bin 293, see run_sampled_rows_case), rows 4, 12, .. are
 * the plate, like the rest. Sampled (step 8): 70 % in bin 293, so the
 * median is 293 and the red rows are background. Every 4th row would
 * sample as many plate rows, 35 % in bin 293: median 0, red foreground. */
static void run_step8_case(hc_cl *cl) {
  int w = 1999, h = 2000;
  hc_image plate, frame;
  assert_int_equal(hc_image_new(&plate, w, h, 4), HC_OK);
  tu_fill(&plate, 100, 150, 100, 0, NULL);
  assert_int_equal(hc_image_copy(&frame, &plate), HC_OK);
  for (int y = 0; y < h; y += 8)
    tu_rect(&frame, 0, y, 1400, y + 1, 200, 50, 50);
  hc_planes p;
  assert_float_equal(threshold_case(cl, &p, &plate, &frame), 294.0f / 512.0f,
                     1e-6f);
  assert_int_equal(tu_count(&p.label, HC_FG), 0);
  hc_planes_release(&p);
  hc_image_release(&plate);
  hc_image_release(&frame);
}

static void test_step8_sampling(void **state) {
  (void)state;
  run_step8_case(NULL);
  run_step8_case(tu_cl());
}

/* The block flags bgsub_cl wrote (over stale bytes) are exactly
 * those of its label, padding blocks included (never set). */
static void expect_flags(hc_planes *p) {
  size_t n = hc_planes_flag_bytes(p);
  uint8_t *got = malloc(n), *want = malloc(n);
  assert_true(got && want);
  assert_true(p->flags_valid);
  assert_int_equal(hc_cl_read(p->cl, p->flags_d, 0, n, got), HC_OK);
  tu_label_flags(p, want, 0);
  assert_memory_equal(got, want, n);
  free(got);
  free(want);
}

/* Both paths on one generated size: a noisy gradient plate, a frame with
 * noise of its own and random blobs, a random per-pixel spread on a third
 * of the pixels; stale scratch and block flags. */
static void run_random_case(int w, int h, uint32_t seed) {
  hc_image plate, frame, spread;
  assert_int_equal(hc_image_new(&plate, w, h, 4), HC_OK);
  assert_int_equal(hc_image_new(&spread, w, h, 1), HC_OK);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      uint8_t *q = hc_image_px(&plate, x, y);
      q[0] = tu_clamp8(30 + x % 200 + tu_randi(&seed, -8, 8));
      q[1] = tu_clamp8(100 + y % 150 + tu_randi(&seed, -8, 8));
      q[2] = tu_clamp8(20 + tu_randi(&seed, -8, 8));
      q[3] = 255;
      *hc_image_px(&spread, x, y) =
          (uint8_t)(tu_randi(&seed, 0, 2) ? 0 : tu_randi(&seed, 0, 255));
    }
  assert_int_equal(hc_image_copy(&frame, &plate), HC_OK);
  for (int y = 0; y < h; y++) /* sensor noise of its own */
    for (int x = 0; x < w; x++)
      for (int c = 0; c < 3; c++) {
        uint8_t *q = hc_image_px(&frame, x, y) + c;
        *q = tu_clamp8(*q + tu_randi(&seed, -4, 4));
      }
  for (int i = 0; i < 8; i++) {
    int x0 = tu_randi(&seed, 0, w - 1), y0 = tu_randi(&seed, 0, h - 1);
    int x1 = x0 + tu_randi(&seed, 1, 15), y1 = y0 + tu_randi(&seed, 1, 9);
    tu_rect(&frame, x0, y0, x1 < w ? x1 : w, y1 < h ? y1 : h,
            tu_randi(&seed, 0, 255), tu_randi(&seed, 0, 255),
            tu_randi(&seed, 0, 255));
  }
  hc_planes pr, pc;
  assert_int_equal(hc_planes_new(&pr, NULL, w, h), HC_OK);
  assert_int_equal(hc_planes_new(&pc, tu_cl(), w, h), HC_OK);
  hc_planes *both[2] = {&pr, &pc};
  for (int i = 0; i < 2; i++) {
    assert_int_equal(hc_planes_set_plate(both[i], &plate), HC_OK);
    assert_int_equal(hc_planes_set_frame(both[i], &frame), HC_OK);
    assert_int_equal(hc_planes_set_spread(both[i], &spread), HC_OK);
  }
  dirty_scratch(&pc);
  assert_int_equal(
      hc_cl_fill(pc.cl, pc.flags_d, 0xee, hc_planes_flag_bytes(&pc)), HC_OK);
  hc_bgsub_params prm = defaults;
  prm.min_threshold = 0.0f; /* threshold from the data */
  float tr = -1, tc = -2;
  assert_int_equal(hc_bgsub_ref(&pr, &prm, &tr), HC_OK);
  assert_int_equal(hc_bgsub_cl(&pc, &prm, &tc), HC_OK);
  assert_int_equal(hc_planes_fetch_label(&pc), HC_OK);
  assert_float_equal(tr, tc, 1e-6f);
  assert_int_equal(tu_mask_diff(&pr.label, &pc.label), 0);
  expect_flags(&pc);
  hc_planes_release(&pr);
  hc_planes_release(&pc);
  hc_image_release(&plate);
  hc_image_release(&frame);
  hc_image_release(&spread);
}

/* Sizes: odd, one row, one 8-pixel block, and more sampled rows (70 rows:
 * 18) than histogram groups (16), so that groups take several rows. */
static void test_cl_matches_ref_sizes(void **state) {
  (void)state;
  run_random_case(37, 23, 4242);
  run_random_case(8, 1, 7);
  run_random_case(1, 5, 8);
  run_random_case(64, 70, 2024);
  run_random_case(131, 129, 31337);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_diff_by_hand),
      cmocka_unit_test(test_threshold_by_hand),
      cmocka_unit_test(test_above_by_hand),
      cmocka_unit_test(test_above_matches_bins),
      cmocka_unit_test(test_spread),
      cmocka_unit_test(test_rect_ref),
      cmocka_unit_test(test_rect_cl),
      cmocka_unit_test(test_cl_matches_ref),
      cmocka_unit_test(test_sampled_rows),
      cmocka_unit_test(test_row_step),
      cmocka_unit_test(test_step8_sampling),
      cmocka_unit_test(test_cl_matches_ref_sizes),
  };
  return cmocka_run_group_tests(tests, NULL, tu_cl_teardown);
}
