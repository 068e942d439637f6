/* Estimated clean plate: keying and growing by hand, push-pull fills worked
 * by hand, the OpenCL path against the C reference, bad parameters. */
#include "testutil.h"

#include <math.h>
#include <string.h>

#include "../src/seg/cleanplate.h"

static const hc_cleanplate_params defaults = {1.12f, 30.0f, 4};

/* Builds the plate of `frame` on the reference (cl NULL) or OpenCL path;
 * on success `plate` receives a copy (RGBA). */
static hc_status make_plate(hc_cl *cl, const hc_image *frame,
                            const hc_cleanplate_params *c, hc_image *plate) {
  hc_planes p;
  assert_int_equal(hc_planes_new(&p, cl, frame->width, frame->height), HC_OK);
  assert_int_equal(hc_planes_set_frame(&p, frame), HC_OK);
  hc_status s = cl ? hc_cleanplate_cl(&p, c) : hc_cleanplate_ref(&p, c);
  if (s == HC_OK && cl)
    assert_int_equal(hc_planes_fetch_plate(&p), HC_OK);
  if (s == HC_OK)
    assert_int_equal(hc_image_copy(plate, &p.plate), HC_OK);
  /* The frame upload is asynchronous and nothing waits for it when the
   * stage fails early: let it finish before the host frame is freed. */
  if (cl)
    assert_int_equal(hc_cl_finish(cl), HC_OK);
  hc_planes_release(&p);
  return s;
}

static void set_px(hc_image *im, int x, int y, int r, int g, int b) {
  uint8_t *q = hc_image_px(im, x, y);
  q[0] = (uint8_t)r;
  q[1] = (uint8_t)g;
  q[2] = (uint8_t)b;
  if (im->channels == 4)
    q[3] = 255;
}

static void test_key_by_hand(void **state) {
  (void)state;
  hc_image im, m;
  assert_int_equal(hc_image_new(&im, 6, 1, 4), HC_OK);
  set_px(&im, 0, 0, 100, 113, 50); /* 113 > 1.12 * 100 = 112: screen */
  set_px(&im, 1, 0, 100, 112, 50); /* 112 is not > 112 (1.12f is above) */
  set_px(&im, 2, 0, 10, 29, 10);   /* ratio fine, but G < key_min_g = 30 */
  set_px(&im, 3, 0, 10, 30, 10);   /* G = 30 >= 30 and 30 > 11.2: screen */
  set_px(&im, 4, 0, 40, 200, 190); /* 1.12 * 190 = 212.8 > 200: cyan-ish */
  set_px(&im, 5, 0, 0, 0, 0);      /* black is never screen */
  hc_cleanplate_params c = defaults;
  c.grow = 0;
  assert_int_equal(hc_cleanplate_key_ref(&im, &m, &c), HC_OK);
  const uint8_t want[6] = {255, 0, 0, 255, 0, 0};
  for (int x = 0; x < 6; x++)
    assert_int_equal(*hc_image_px(&m, x, 0), want[x]);
  hc_image_release(&m);
  hc_image_release(&im);
}

/* Actor pixels at (10, 12) and in the corner (0, 0) of a green 37 x 23
 * frame: growing by 2 blanks the 5 x 5 square around the first and the
 * 3 x 3 square the border leaves of the second, 25 + 9 = 34 pixels. */
static void test_grow_by_hand(void **state) {
  (void)state;
  uint32_t seed = 5;
  hc_image im, m;
  assert_int_equal(hc_image_new(&im, 37, 23, 4), HC_OK);
  tu_fill(&im, 40, 200, 40, 0, &seed);
  set_px(&im, 10, 12, 200, 40, 40);
  set_px(&im, 0, 0, 200, 40, 40);
  hc_cleanplate_params c = defaults;
  c.grow = 0;
  assert_int_equal(hc_cleanplate_key_ref(&im, &m, &c), HC_OK);
  assert_int_equal(tu_count(&m, 0), 2);
  hc_image_release(&m);
  c.grow = 2;
  assert_int_equal(hc_cleanplate_key_ref(&im, &m, &c), HC_OK);
  assert_int_equal(tu_count(&m, 0), 34);
  for (int y = 0; y < 23; y++)
    for (int x = 0; x < 37; x++) {
      int near = (abs(x - 10) <= 2 && abs(y - 12) <= 2) || (x <= 2 && y <= 2);
      assert_int_equal(*hc_image_px(&m, x, y), near ? 0 : 255);
    }
  hc_image_release(&m);
  hc_image_release(&im);
}

/* A bright screen pixel 2 px from the actor: with grow 2 it is not a
 * sample, so the plate there is the plain green of every other sample; with
 * grow 1 it is a sample and keeps its colour. Both paths. */
static void run_grow_unused(hc_cl *cl) {
  uint32_t seed = 6;
  hc_image im, plate;
  assert_int_equal(hc_image_new(&im, 37, 23, 4), HC_OK);
  tu_fill(&im, 40, 200, 40, 0, &seed);
  set_px(&im, 10, 12, 200, 40, 40);
  set_px(&im, 12, 12, 40, 250, 40);
  hc_cleanplate_params c = defaults;
  c.grow = 2;
  assert_int_equal(make_plate(cl, &im, &c, &plate), HC_OK);
  const uint8_t *q = hc_image_px(&plate, 12, 12);
  assert_int_equal(q[1], 200); /* all samples are 200: so is every mean */
  assert_int_equal(hc_image_px(&plate, 10, 12)[1], 200);
  hc_image_release(&plate);
  c.grow = 1;
  assert_int_equal(make_plate(cl, &im, &c, &plate), HC_OK);
  assert_int_equal(hc_image_px(&plate, 12, 12)[1], 250);
  hc_image_release(&plate);
  hc_image_release(&im);
}

static void test_grow_unused_ref(void **state) {
  (void)state;
  run_grow_unused(NULL);
}

static void test_grow_unused_cl(void **state) {
  (void)state;
  run_grow_unused(tu_cl());
}

/* Uniform green with a red rectangle: every sample is (40, 200, 40), a mean
 * of equal values is that value and so is a bilinear mix of them, so the
 * plate is that green everywhere, exactly. */
static void run_uniform(hc_cl *cl) {
  uint32_t seed = 7;
  hc_image im, plate;
  assert_int_equal(hc_image_new(&im, 45, 31, 4), HC_OK);
  tu_fill(&im, 40, 200, 40, 0, &seed);
  tu_rect(&im, 15, 8, 30, 22, 200, 30, 30);
  assert_int_equal(make_plate(cl, &im, &defaults, &plate), HC_OK);
  for (int y = 0; y < 31; y++)
    for (int x = 0; x < 45; x++) {
      const uint8_t *q = hc_image_px(&plate, x, y);
      assert_int_equal(q[0], 40);
      assert_int_equal(q[1], 200);
      assert_int_equal(q[2], 40);
      assert_int_equal(q[3], 255);
    }
  hc_image_release(&plate);
  hc_image_release(&im);
}

static void test_uniform_ref(void **state) {
  (void)state;
  run_uniform(NULL);
}

static void test_uniform_cl(void **state) {
  (void)state;
  run_uniform(tu_cl());
}

/* 64 x 6 screen with G = 100 + 2x (R = B = 40) and an actor band over all
 * rows at x = 18..45; grow 2 leaves samples at x < 16 and x >= 48. Every
 * row is the same at every level, so the fill is the 1-D push-pull of the
 * row (grey levels; block means of the linear G are exact):
 *   level 4 (4 px): samples 115 (cols 0-15), 211 (cols 48-63); level 5
 *   (2 px) = 115, 211; pull: 3/4*115 + 1/4*211 = 139, and 187.
 *   level 3 (8 px): 107 123 [133 151 175 193] 203 219, e.g. 133 =
 *   3/4*139 + 1/4*115.
 *   level 2 (16 px): 103 111 119 127 [130.5 137.5 146.5 157 169 179.5
 *   188.5 195.5] 199 207 215 223.
 *   level 1 (32 px): 101 .. 129 (step 4) [129.625 132.25 135.75 139.75
 *   144.25 149.125 154.375 160 166 171.625 176.875 181.75 186.25 190.25
 *   193.75 196.375] 197 .. 225: non-decreasing.
 *   level 0 (x = 16..47) interpolates that row at increasing positions,
 *   so it is non-decreasing too: x = 16: 3/4*129.625 + 1/4*129 = 129.47
 *   -> 129; x = 17: 130.28 -> 130; x = 31: 3/4*160 + 1/4*166 = 161.5 ->
 *   162 (half up); x = 32: 3/4*166 + 1/4*160 = 164.5 -> 165; x = 46:
 *   195.72 -> 196; x = 47: 3/4*196.375 + 1/4*197 = 196.53 -> 197.
 * Every value is a convex mix of samples, so it lies within the samples'
 * range 100..226. (Coarse samples are block means centred inside the
 * block, so the fill may pass the nearest sample by a grey level: 129 next
 * to 130 at x = 15, 197 next to 196 at x = 48.) */
static void run_gradient(hc_cl *cl) {
  int w = 64, h = 6;
  hc_image im, plate;
  assert_int_equal(hc_image_new(&im, w, h, 4), HC_OK);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++)
      set_px(&im, x, y, 40, 100 + 2 * x, 40);
  tu_rect(&im, 18, 0, 46, h, 200, 40, 40);
  hc_cleanplate_params c = defaults;
  c.grow = 2;
  assert_int_equal(make_plate(cl, &im, &c, &plate), HC_OK);
  for (int y = 0; y < h; y++) {
    for (int x = 0; x < w; x++) {
      const uint8_t *q = hc_image_px(&plate, x, y);
      assert_int_equal(q[0], 40);
      assert_int_equal(q[2], 40);
      assert_int_equal(q[3], 255);
      if (x < 16 || x >= 48)
        assert_int_equal(q[1], 100 + 2 * x); /* samples keep their colour */
      else {
        assert_in_range(q[1], 100, 226);
        if (x > 16)
          assert_true(q[1] >= hc_image_px(&plate, x - 1, y)[1]);
        assert_int_equal(q[1], hc_image_px(&plate, x, 0)[1]);
      }
    }
    const int xs[6] = {16, 17, 31, 32, 46, 47},
              g[6] = {129, 130, 162, 165, 196, 197};
    for (int i = 0; i < 6; i++)
      assert_int_equal(hc_image_px(&plate, xs[i], y)[1], g[i]);
  }
  hc_image_release(&plate);
  hc_image_release(&im);
}

static void test_gradient_ref(void **state) {
  (void)state;
  run_gradient(NULL);
}

static void test_gradient_cl(void **state) {
  (void)state;
  run_gradient(tu_cl());
}

/* No screen at all, a screen wholly inside the grown actor area, and a
 * 1 x 1 red frame: HC_E_EMPTY with the message, on both paths. */
static void run_empty(hc_cl *cl) {
  uint32_t seed = 8;
  hc_image red, small, one, plate;
  assert_int_equal(hc_image_new(&red, 20, 10, 4), HC_OK);
  tu_fill(&red, 200, 40, 40, 5, &seed);
  assert_int_equal(make_plate(cl, &red, &defaults, &plate), HC_E_EMPTY);
  assert_non_null(strstr(hc_last_error(), "no screen-coloured pixels"));
  assert_int_equal(hc_image_new(&small, 5, 5, 4), HC_OK);
  tu_fill(&small, 40, 200, 40, 0, &seed);
  set_px(&small, 2, 2, 200, 40, 40);
  hc_cleanplate_params c = defaults;
  c.grow = 2;
  assert_int_equal(make_plate(cl, &small, &c, &plate), HC_E_EMPTY);
  c.grow = 1; /* the corners are 2 px away: 16 samples remain */
  assert_int_equal(make_plate(cl, &small, &c, &plate), HC_OK);
  assert_int_equal(hc_image_px(&plate, 2, 2)[1], 200);
  hc_image_release(&plate);
  assert_int_equal(hc_image_new(&one, 1, 1, 4), HC_OK);
  set_px(&one, 0, 0, 200, 40, 40);
  assert_int_equal(make_plate(cl, &one, &defaults, &plate), HC_E_EMPTY);
  hc_image_release(&red);
  hc_image_release(&small);
  hc_image_release(&one);
}

static void test_empty_ref(void **state) {
  (void)state;
  run_empty(NULL);
}

static void test_empty_cl(void **state) {
  (void)state;
  run_empty(tu_cl());
}

/* Noisy green screen with a vertical gradient and random blocks of random
 * colours (some of them greenish, so keyed as screen). */
static void noisy_frame(hc_image *im, int w, int h, uint32_t seed) {
  assert_int_equal(hc_image_new(im, w, h, 4), HC_OK);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++)
      set_px(im, x, y, tu_clamp8(50 + tu_randi(&seed, -8, 8)),
             tu_clamp8(140 + y / 2 + tu_randi(&seed, -20, 20)),
             tu_clamp8(60 + x / 8 + tu_randi(&seed, -8, 8)));
  int blocks = w * h / 600 + 1;
  for (int i = 0; i < blocks; i++) {
    int x0 = tu_randi(&seed, 0, w - 1), y0 = tu_randi(&seed, 0, h - 1);
    int x1 = x0 + tu_randi(&seed, 1, 25), y1 = y0 + tu_randi(&seed, 1, 25);
    tu_rect(im, x0, y0, x1 < w ? x1 : w, y1 < h ? y1 : h,
            tu_randi(&seed, 0, 255), tu_randi(&seed, 0, 255),
            tu_randi(&seed, 0, 255));
  }
}

static long plate_diff(const hc_image *a, const hc_image *b) {
  long n = 0;
  for (int y = 0; y < a->height; y++)
    n += memcmp(hc_image_row(a, y), hc_image_row(b, y), (size_t)a->width * 4) !=
         0;
  return n;
}

/* Integer arithmetic on both sides: the plates agree byte for byte. Odd
 * sizes, 1-pixel-wide and 1-row frames (whose coarse levels spill into the
 * aux plane), and several grow values. */
static void test_cl_matches_ref(void **state) {
  (void)state;
  const int sizes[][2] = {{203, 97}, {1, 1},  {1, 77}, {77, 1},
                          {1000, 1}, {65, 3}, {9, 2},  {640, 361}};
  const int grows[] = {4, 0, 7, 1};
  for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++)
    for (size_t g = 0; g < 4; g++) {
      int w = sizes[s][0], h = sizes[s][1];
      hc_image im, pr, pc;
      noisy_frame(&im, w, h, 1000u + (uint32_t)(s * 7 + g));
      if (w * h == 1)
        set_px(&im, 0, 0, 40, 200, 40);
      hc_cleanplate_params c = defaults;
      c.grow = grows[g];
      hc_status sr = make_plate(NULL, &im, &c, &pr);
      hc_status sc = make_plate(tu_cl(), &im, &c, &pc);
      assert_int_equal(sr, sc);
      if (sr == HC_OK) {
        if (plate_diff(&pr, &pc))
          fail_msg("%dx%d grow %d: plates differ", w, h, c.grow);
        hc_image_release(&pr);
        hc_image_release(&pc);
      } else {
        assert_int_equal(sr, HC_E_EMPTY); /* 1-px wide strips, grow 7 */
      }
      hc_image_release(&im);
    }
}

/* Samples keep their colour on the noisy frame; every pixel is opaque. */
static void test_samples_kept(void **state) {
  (void)state;
  hc_image im, m, plate;
  noisy_frame(&im, 203, 97, 99);
  assert_int_equal(hc_cleanplate_key_ref(&im, &m, &defaults), HC_OK);
  assert_true(tu_count(&m, 255) > 203 * 97 / 2);
  assert_true(tu_count(&m, 0) > 500);
  assert_int_equal(make_plate(tu_cl(), &im, &defaults, &plate), HC_OK);
  for (int y = 0; y < 97; y++)
    for (int x = 0; x < 203; x++) {
      const uint8_t *f = hc_image_px(&im, x, y), *q = hc_image_px(&plate, x, y);
      if (*hc_image_px(&m, x, y))
        assert_memory_equal(f, q, 3);
      assert_int_equal(q[3], 255);
    }
  hc_image_release(&im);
  hc_image_release(&m);
  hc_image_release(&plate);
}

/* 1920 x 1080: level 1 is 960 x 540 = 518400 px; levels 2..11 are 480x270,
 * 240x135, 120x68, 60x34, 30x17, 15x9, 8x5, 4x3, 2x2, 1x1 = 172902 px;
 * 691302 px x 8 bytes = 5530416. 2 x 1: level 1 has rows of pitch/2 = 4. */
static void test_pyramid_bytes(void **state) {
  (void)state;
  assert_int_equal(hc_cleanplate_pyramid_bytes(1920, 1080), 5530416);
  assert_int_equal(hc_cleanplate_pyramid_bytes(2, 1), 32);
  assert_int_equal(hc_cleanplate_pyramid_bytes(1, 1), 0);
  assert_int_equal(hc_cleanplate_pyramid_bytes(0, 5), 0);
}

static void test_bad_params(void **state) {
  (void)state;
  uint32_t seed = 9;
  hc_image im, m, plate;
  assert_int_equal(hc_image_new(&im, 9, 7, 4), HC_OK);
  tu_fill(&im, 40, 200, 40, 3, &seed);
  const hc_cleanplate_params bad[] = {
      {0.99f, 30, 4},  {4.0f, 30, 4},   {NAN, 30, 4},    {1.12f, -1, 4},
      {1.12f, 256, 4}, {1.12f, NAN, 4}, {1.12f, 30, -1}, {1.12f, 30, 65}};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    assert_int_equal(hc_cleanplate_check(&bad[i]), HC_E_INVAL);
    assert_int_equal(hc_cleanplate_key_ref(&im, &m, &bad[i]), HC_E_INVAL);
    assert_int_equal(make_plate(NULL, &im, &bad[i], &plate), HC_E_INVAL);
    assert_int_equal(make_plate(tu_cl(), &im, &bad[i], &plate), HC_E_INVAL);
  }
  assert_non_null(strstr(hc_last_error(), "grow"));
  assert_int_equal(hc_cleanplate_check(NULL), HC_E_INVAL);
  const hc_cleanplate_params edge = {1.0f, 255, 64};
  assert_int_equal(hc_cleanplate_check(&edge), HC_OK);
  /* The OpenCL path needs device planes. */
  hc_planes p;
  assert_int_equal(hc_planes_new(&p, NULL, 9, 7), HC_OK);
  assert_int_equal(hc_cleanplate_cl(&p, &defaults), HC_E_INVAL);
  hc_planes_release(&p);
  hc_image_release(&im);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_key_by_hand),
      cmocka_unit_test(test_grow_by_hand),
      cmocka_unit_test(test_grow_unused_ref),
      cmocka_unit_test(test_grow_unused_cl),
      cmocka_unit_test(test_uniform_ref),
      cmocka_unit_test(test_uniform_cl),
      cmocka_unit_test(test_gradient_ref),
      cmocka_unit_test(test_gradient_cl),
      cmocka_unit_test(test_empty_ref),
      cmocka_unit_test(test_empty_cl),
      cmocka_unit_test(test_cl_matches_ref),
      cmocka_unit_test(test_samples_kept),
      cmocka_unit_test(test_pyramid_bytes),
      cmocka_unit_test(test_bad_params),
  };
  return cmocka_run_group_tests(tests, NULL, tu_cl_teardown);
}
