/* Ground region growing: hand-worked HSV comparisons, generated studio
 * plates whose floor is known by construction, and the OpenCL path against
 * the C reference. */
#include "testutil.h"

#include <math.h>
#include <string.h>

#include "../src/seg/ground.h"

/* The documented defaults (src/seg/config.h). */
static const hc_ground_params defaults = {
    .enabled = 1,
    .seed_x = -1,
    .seed_y = -1,
    .step_hue = 6,
    .step_sat = 0.06f,
    .step_val = 10,
    .seed_hue = 30,
    .seed_sat = 0.35f,
    .seed_val = 110,
    .sat_for_hue = 0.12f,
};

static void test_hsvq_by_hand(void **state) {
  (void)state;
  /* (200, 100, 100): R largest, H = 60 * (0 + (100 - 100) / 100) = 0. */
  hc_hsvq a = hc_ground_hsvq(200, 100, 100, 1);
  assert_int_equal(a.max, 200);
  assert_int_equal(a.min, 100);
  assert_int_equal(a.sextant, 0);
  assert_int_equal(a.num, 0);
  /* (100, 200, 50): G largest, num = B - R = -50, delta 150:
   * H = 60 * (2 - 50 / 150) = 100 degrees. */
  hc_hsvq b = hc_ground_hsvq(100, 200, 50, 1);
  assert_int_equal(b.sextant, 2);
  assert_int_equal(b.num, -50);
  /* (10, 20, 30): B largest, num = R - G = -10: H = 60 * (4 - 0.5) = 210. */
  hc_hsvq c = hc_ground_hsvq(10, 20, 30, 1);
  assert_int_equal(c.sextant, 4);
  assert_int_equal(c.num, -10);
  /* Ties go to R then G: yellow (200, 200, 0) is 60 * (0 + 200/200) = 60. */
  hc_hsvq d = hc_ground_hsvq(200, 200, 0, 1);
  assert_int_equal(d.sextant, 0);
  assert_int_equal(d.num, 200);
}

static int close_rgb(int r1, int g1, int b1, int r2, int g2, int b2,
                     const hc_ground_tol *t) {
  hc_hsvq a = hc_ground_hsvq(r1, g1, b1, 1), b = hc_ground_hsvq(r2, g2, b2, 1);
  return hc_ground_close(&a, &b, t);
}

static void test_close_by_hand(void **state) {
  (void)state;
  hc_ground_tol t = hc_ground_step_tol(&defaults); /* 6 deg, .06, 10 */
  /* (200,100,100) is H 0, S .5, V 200; (200,105,100) is H 60*5/100 = 3,
   * S .5, V 200: close. (200,120,100) is H 12: hue too far. */
  assert_true(close_rgb(200, 100, 100, 200, 105, 100, &t));
  assert_false(close_rgb(200, 100, 100, 200, 120, 100, &t));
  /* (185,95,95): V 185 is 15 away from 200. */
  assert_false(close_rgb(200, 100, 100, 185, 95, 95, &t));
  /* (200,80,80): S = 120/200 = .6, .1 away from .5. */
  assert_false(close_rgb(200, 100, 100, 200, 80, 80, &t));
  /* Red: (200,100,104) is 60 * (-4/100) = -2.4 = 357.6 degrees,
   * (200,104,100) is 2.4 degrees: 4.8 apart across 0. */
  assert_true(close_rgb(200, 100, 104, 200, 104, 100, &t));
  /* Hues lie in -60..300 degrees, so the seam is at magenta: (200,100,201)
   * has B largest, 60 * (4 + 100/101) = 299.41; (200,100,199) has R largest,
   * 60 * (-99/100) = -59.4 = 300.6. Circularly 1.19 apart (201 / 10100
   * sextants in the integer form), 358.8 apart without the wrap. */
  assert_true(close_rgb(200, 100, 201, 200, 100, 199, &t));
  /* ... and not close when 12 degrees apart across the seam:
   * (200,100,180) is R largest, 60 * (-80/100) = -48 = 312 degrees. */
  assert_false(close_rgb(200, 100, 201, 200, 100, 180, &t));
  /* Nearly grey: (100,100,96) is H 60, (100,96,100) is H 300, but S = .04
   * is below sat_for_hue .12, so hue does not count; S and V agree. */
  assert_true(close_rgb(100, 100, 96, 100, 96, 100, &t));
  /* Symmetric, as the region-growing argument needs. */
  assert_int_equal(close_rgb(10, 20, 30, 12, 21, 33, &t),
                   close_rgb(12, 21, 33, 10, 20, 30, &t));
  /* A 5x5 seed: sums (5000, 2500, 2500) with weight 25 stand for the mean
   * (200, 100, 100); against (200, 100, 100) V differs by 0. */
  hc_hsvq seed = hc_ground_hsvq(5000, 2500, 2500, 25);
  hc_hsvq px = hc_ground_hsvq(200, 100, 100, 1);
  assert_true(hc_ground_close(&px, &seed, &t));
  /* (189, 95, 95) vs mean V 200: 11 > 10. */
  px = hc_ground_hsvq(189, 95, 95, 1);
  assert_false(hc_ground_close(&px, &seed, &t));
}

static void test_seed_position(void **state) {
  (void)state;
  int x, y;
  /* 37x23: x = 18, y = 23 - 1 - 23/20 = 21. */
  assert_int_equal(hc_ground_seed_xy(&defaults, 37, 23, &x, &y), HC_OK);
  assert_int_equal(x, 18);
  assert_int_equal(y, 21);
  /* 40x100: y = 99 - 5 = 94. */
  assert_int_equal(hc_ground_seed_xy(&defaults, 40, 100, &x, &y), HC_OK);
  assert_int_equal(x, 20);
  assert_int_equal(y, 94);
  assert_int_equal(hc_ground_seed_xy(&defaults, 1, 1, &x, &y), HC_OK);
  assert_int_equal(x, 0);
  assert_int_equal(y, 0);
  hc_ground_params g = defaults;
  g.seed_x = 3;
  g.seed_y = 4;
  assert_int_equal(hc_ground_seed_xy(&g, 37, 23, &x, &y), HC_OK);
  assert_int_equal(x, 3);
  assert_int_equal(y, 4);
}

/* Floor colour (60, 160, 60) times a shading factor growing towards the
 * camera, walls (60, 120, 170) with their own shading: the floor is H 120,
 * the walls H = 60 * (4 - 60/110) = 207, far beyond the 30 degree seed
 * tolerance. With +-1 noise on a floor pixel of delta >= 68, its hue moves
 * by at most 60 * 2 / 68 = 1.8 degrees, S by < .03 and V by 2 per row of
 * shading, all within the step tolerances. */
typedef struct {
  int w, h, horizon, cx;
} floor_geom;

static int on_floor(const floor_geom *f, int x, int y) {
  int hw = 6 + (y - f->horizon);
  return y >= f->horizon && abs(x - f->cx) <= hw;
}

static void paint_studio(hc_image *plate, const floor_geom *f, uint32_t *seed) {
  for (int y = 0; y < f->h; y++)
    for (int x = 0; x < f->w; x++) {
      uint8_t *q = hc_image_px(plate, x, y);
      int fl = on_floor(f, x, y);
      float s = fl ? 0.7f + 0.3f * (float)(y - f->horizon) / (float)f->h
                   : 0.6f + 0.4f * (float)x / (float)f->w;
      int r = 60, g = fl ? 160 : 120, b = fl ? 60 : 170;
      q[0] = tu_clamp8((int)(r * s) + tu_randi(seed, -1, 1));
      q[1] = tu_clamp8((int)(g * s) + tu_randi(seed, -1, 1));
      q[2] = tu_clamp8((int)(b * s) + tu_randi(seed, -1, 1));
      q[3] = 255;
    }
}

/* Runs one path on the plate, leaving the region in p->ground. */
static hc_status run_ground(hc_planes *p, hc_cl *cl, const hc_image *plate,
                            const hc_ground_params *g) {
  assert_int_equal(hc_planes_new(p, cl, plate->width, plate->height), HC_OK);
  assert_int_equal(hc_planes_set_plate(p, plate), HC_OK);
  hc_status s = cl ? hc_ground_cl(p, g) : hc_ground_ref(p, g);
  if (s == HC_OK && cl)
    assert_int_equal(hc_planes_fetch_ground(p), HC_OK);
  /* The plate upload is asynchronous: let it finish before the host planes
   * can be released (a rejected call never waits on the queue). */
  if (cl)
    assert_int_equal(hc_cl_finish(cl), HC_OK);
  return s;
}

static void run_floor_case(hc_cl *cl, int strip) {
  floor_geom f = {61, 45, 18, 30};
  uint32_t seed = 4242;
  hc_image plate;
  assert_int_equal(hc_image_new(&plate, f.w, f.h, 4), HC_OK);
  paint_studio(&plate, &f, &seed);
  /* Optional wall-coloured strip x in [40, 43) down the floor. */
  if (strip)
    tu_rect(&plate, 40, f.horizon, 43, f.h, 60, 120, 170);
  hc_planes p;
  assert_int_equal(run_ground(&p, cl, &plate, &defaults), HC_OK);
  for (int y = 0; y < f.h; y++)
    for (int x = 0; x < f.w; x++) {
      int want = on_floor(&f, x, y) && (!strip || x < 40);
      assert_int_equal(*hc_image_px(&p.ground, x, y), want ? 255 : 0);
    }
  hc_planes_release(&p);
  hc_image_release(&plate);
}

static void test_floor_ref(void **state) {
  (void)state;
  run_floor_case(NULL, 0);
}
static void test_floor_cl(void **state) {
  (void)state;
  run_floor_case(tu_cl(), 0);
}
static void test_split_floor_ref(void **state) {
  (void)state;
  run_floor_case(NULL, 1);
}
static void test_split_floor_cl(void **state) {
  (void)state;
  run_floor_case(tu_cl(), 1);
}

/* A magenta floor (160, 60+-1, 160+-1): with B largest its hue is
 * 60 * (4 + 100/101) = 299.4 degrees, with R largest (ties included)
 * 60 * (-99..-100 / 100) = 300..300.6. It is one region only when hue
 * differences wrap around the circle. */
static void run_magenta_case(hc_cl *cl) {
  uint32_t seed = 99;
  hc_image plate;
  assert_int_equal(hc_image_new(&plate, 37, 23, 4), HC_OK);
  tu_fill(&plate, 60, 120, 170, 0, &seed);
  for (int y = 8; y < 23; y++)
    for (int x = 0; x < 37; x++) {
      uint8_t *q = hc_image_px(&plate, x, y);
      q[0] = 160;
      q[1] = (uint8_t)tu_randi(&seed, 59, 61);
      q[2] = (uint8_t)tu_randi(&seed, 159, 161);
    }
  hc_planes p;
  assert_int_equal(run_ground(&p, cl, &plate, &defaults), HC_OK);
  for (int y = 0; y < 23; y++)
    for (int x = 0; x < 37; x++)
      assert_int_equal(*hc_image_px(&p.ground, x, y), y >= 8 ? 255 : 0);
  hc_planes_release(&p);
  hc_image_release(&plate);
}

static void test_magenta_wraps_ref(void **state) {
  (void)state;
  run_magenta_case(NULL);
}
static void test_magenta_wraps_cl(void **state) {
  (void)state;
  run_magenta_case(tu_cl());
}

/* Floor-coloured patch around the default seed of 37x23, (18, 21), and a
 * second patch elsewhere: only the first is the region. An explicit seed at
 * (3, 4) selects the 4x4 second patch instead: its 5x5 window holds 16 floor
 * and 9 wall pixels, mean (60, 145.6, 99.6), H = 60 * (2 + 39.6 / 85.6) =
 * 147.8, within 30 degrees of the floor's 120 and far from the walls' 207. */
static void run_patch_case(hc_cl *cl) {
  uint32_t seed = 5;
  hc_image plate;
  assert_int_equal(hc_image_new(&plate, 37, 23, 4), HC_OK);
  tu_fill(&plate, 60, 120, 170, 0, &seed);
  tu_rect(&plate, 15, 19, 22, 23, 60, 160, 60);
  tu_rect(&plate, 2, 2, 6, 6, 60, 160, 60);
  hc_planes p;
  assert_int_equal(run_ground(&p, cl, &plate, &defaults), HC_OK);
  for (int y = 0; y < 23; y++)
    for (int x = 0; x < 37; x++) {
      int in = x >= 15 && x < 22 && y >= 19;
      assert_int_equal(*hc_image_px(&p.ground, x, y), in ? 255 : 0);
    }
  hc_planes_release(&p);
  hc_ground_params g = defaults;
  g.seed_x = 3;
  g.seed_y = 4;
  assert_int_equal(run_ground(&p, cl, &plate, &g), HC_OK);
  assert_int_equal(tu_count(&p.ground, 255), 16);
  assert_int_equal(*hc_image_px(&p.ground, 5, 5), 255);
  hc_planes_release(&p);
  hc_image_release(&plate);
}

static void test_patch_ref(void **state) {
  (void)state;
  run_patch_case(NULL);
}
static void test_patch_cl(void **state) {
  (void)state;
  run_patch_case(tu_cl());
}

static void check_rejected(hc_cl *cl, const hc_ground_params *g) {
  hc_image plate;
  uint32_t seed = 1;
  assert_int_equal(hc_image_new(&plate, 37, 23, 4), HC_OK);
  tu_fill(&plate, 60, 160, 60, 0, &seed);
  hc_planes p;
  assert_int_equal(run_ground(&p, cl, &plate, g), HC_E_INVAL);
  assert_true(strlen(hc_last_error()) > 0);
  hc_planes_release(&p);
  hc_image_release(&plate);
}

static void test_bad_params(void **state) {
  (void)state;
  hc_ground_params bad[8];
  for (int i = 0; i < 8; i++)
    bad[i] = defaults;
  bad[0].seed_x = 37; /* one past the right edge */
  bad[1].seed_y = 23;
  bad[2].seed_x = -2; /* only -1 means "default" */
  bad[3].step_hue = -1;
  bad[4].seed_sat = 1.5f;
  bad[5].step_val = NAN;
  bad[6].sat_for_hue = -0.1f;
  bad[7].seed_val = 300;
  for (int i = 0; i < 8; i++) {
    check_rejected(NULL, &bad[i]);
    check_rejected(tu_cl(), &bad[i]);
  }
  int x, y;
  assert_int_equal(hc_ground_seed_xy(&defaults, 0, 5, &x, &y), HC_E_INVAL);
}

/* Snake corridor of floor colour: horizontal corridors joined by 2-pixel
 * gaps at alternating ends. The region is the whole snake; the device needs
 * about one sweep round per corridor, so this exercises its loop. */
static int on_snake(int x, int y, int w) {
  if (y % 4 != 3)
    return 1;
  return (y / 4) % 2 ? x < 2 : x >= w - 2;
}

static void run_snake_case(hc_cl *cl) {
  int w = 45, h = 43;
  uint32_t seed = 8;
  hc_image plate;
  assert_int_equal(hc_image_new(&plate, w, h, 4), HC_OK);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      uint8_t *q = hc_image_px(&plate, x, y);
      int fl = on_snake(x, y, w);
      q[0] = (uint8_t)(60 + tu_randi(&seed, -1, 1));
      q[1] = (uint8_t)((fl ? 160 : 120) + tu_randi(&seed, -1, 1));
      q[2] = (uint8_t)((fl ? 60 : 170) + tu_randi(&seed, -1, 1));
      q[3] = 255;
    }
  hc_planes p;
  assert_int_equal(run_ground(&p, cl, &plate, &defaults), HC_OK);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++)
      assert_int_equal(*hc_image_px(&p.ground, x, y),
                       on_snake(x, y, w) ? 255 : 0);
  hc_planes_release(&p);
  hc_image_release(&plate);
}

static void test_snake_ref(void **state) {
  (void)state;
  run_snake_case(NULL);
}
static void test_snake_cl(void **state) {
  (void)state;
  run_snake_case(tu_cl());
}

/* Noisy plates make ragged regions: both paths agree pixel for pixel.
 * Returns the region's size. */
static long compare_paths(int w, int h, int noise, const hc_ground_params *g,
                          uint32_t seed) {
  hc_image plate;
  assert_int_equal(hc_image_new(&plate, w, h, 4), HC_OK);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      uint8_t *q = hc_image_px(&plate, x, y);
      q[0] = tu_clamp8(80 + x / 4 + tu_randi(&seed, -noise, noise));
      q[1] = tu_clamp8(150 - y / 3 + tu_randi(&seed, -noise, noise));
      q[2] = tu_clamp8(70 + tu_randi(&seed, -noise, noise));
      q[3] = 255;
    }
  hc_planes pr, pc;
  assert_int_equal(run_ground(&pr, NULL, &plate, g), HC_OK);
  assert_int_equal(run_ground(&pc, tu_cl(), &plate, g), HC_OK);
  assert_int_equal(tu_mask_diff(&pr.ground, &pc.ground), 0);
  long n = tu_count(&pr.ground, 255);
  assert_int_equal(n + tu_count(&pr.ground, 0), (long)w * h);
  hc_planes_release(&pr);
  hc_planes_release(&pc);
  hc_image_release(&plate);
  return n;
}

static void test_cl_matches_ref(void **state) {
  (void)state;
  long n = (long)203 * 97;
  /* Noise +-5 against a step tolerance of 10 in V: a ragged region with
   * holes, neither the seed alone nor the whole image. */
  long r = compare_paths(203, 97, 5, &defaults, 13);
  assert_true(r > n / 2 && r < n - 100);
  compare_paths(203, 97, 4, &defaults, 17);
  compare_paths(203, 97, 6, &defaults, 12);
  compare_paths(37, 23, 6, &defaults, 11);
  compare_paths(1, 1, 5, &defaults, 14);
  compare_paths(8, 1, 5, &defaults, 15);
  compare_paths(1, 9, 5, &defaults, 16);
  hc_ground_params g = defaults;
  g.seed_x = 100;
  g.seed_y = 10;
  g.step_hue = 3;
  g.sat_for_hue = 0;
  assert_true(compare_paths(203, 97, 3, &g, 17) > 1);
  g.step_sat = 0.02f;
  g.step_val = 4;
  assert_true(compare_paths(128, 64, 2, &g, 18) > 1);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_hsvq_by_hand),
      cmocka_unit_test(test_close_by_hand),
      cmocka_unit_test(test_seed_position),
      cmocka_unit_test(test_floor_ref),
      cmocka_unit_test(test_floor_cl),
      cmocka_unit_test(test_split_floor_ref),
      cmocka_unit_test(test_split_floor_cl),
      cmocka_unit_test(test_magenta_wraps_ref),
      cmocka_unit_test(test_magenta_wraps_cl),
      cmocka_unit_test(test_patch_ref),
      cmocka_unit_test(test_patch_cl),
      cmocka_unit_test(test_bad_params),
      cmocka_unit_test(test_snake_ref),
      cmocka_unit_test(test_snake_cl),
      cmocka_unit_test(test_cl_matches_ref),
  };
  return cmocka_run_group_tests(tests, NULL, tu_cl_teardown);
}
