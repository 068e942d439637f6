/* Median plates and overlays, by hand. */
#include "testutil.h"

#include "../src/seg/plate.h"

static void test_median_by_hand(void **state) {
  (void)state;
  hc_image f[4];
  const int vals[4][3] = {{10, 0, 255}, {200, 50, 0}, {30, 50, 7}, {31, 9, 7}};
  for (int i = 0; i < 4; i++) {
    assert_int_equal(hc_image_new(&f[i], 3, 2, 3), HC_OK);
    uint32_t seed = 1;
    tu_fill(&f[i], vals[i][0], vals[i][1], vals[i][2], 0, &seed);
  }
  hc_image out;
  /* Three frames: R {10,200,30} -> 30; G {0,50,50} -> 50; B {255,0,7} -> 7. */
  assert_int_equal(hc_plate_median(f, 3, &out), HC_OK);
  const uint8_t *p = hc_image_px(&out, 2, 1);
  assert_int_equal(p[0], 30);
  assert_int_equal(p[1], 50);
  assert_int_equal(p[2], 7);
  assert_int_equal(p[3], 255);
  hc_image_release(&out);
  /* Four frames, lower median: R {10,30,31,200} -> 30; G {0,9,50,50} -> 9. */
  assert_int_equal(hc_plate_median(f, 4, &out), HC_OK);
  assert_int_equal(hc_image_px(&out, 0, 0)[0], 30);
  assert_int_equal(hc_image_px(&out, 0, 0)[1], 9);
  hc_image_release(&out);
  for (int i = 0; i < 4; i++)
    hc_image_release(&f[i]);
}

static void test_median_rejects(void **state) {
  (void)state;
  hc_image f[2] = {0}, out;
  assert_int_equal(hc_plate_median(f, 0, &out), HC_E_EMPTY);
  assert_int_equal(hc_image_new(&f[0], 4, 4, 3), HC_OK);
  assert_int_equal(hc_image_new(&f[1], 5, 4, 3), HC_OK);
  assert_int_equal(hc_plate_median(f, 2, &out), HC_E_SIZE);
  hc_image_release(&f[0]);
  hc_image_release(&f[1]);
}

/* Spread by hand: plate (100,150,100); pixel (0,0) sees the plate three
 * times and (200,50,50) once: bins {0,0,0,349} (d = 0.682565), the lower
 * 75th percentile of 4 is rank 2 -> 0. Pixel (1,0) sees the plate once and
 * half of it three times: d = 0.231996 -> bin 118; bins {0,118,118,118} ->
 * 118; k = 2 -> 236. k = 3 saturates at 255. */
static void test_spread_by_hand(void **state) {
  (void)state;
  hc_image plate, f[4], out;
  uint32_t seed = 1;
  const hc_bgsub_params bg = {1, 0.5f, 4.0f, 0.06f, 0.0f}; /* pure angle */
  assert_int_equal(hc_image_new(&plate, 2, 1, 4), HC_OK);
  tu_fill(&plate, 100, 150, 100, 0, &seed);
  for (int i = 0; i < 4; i++) {
    assert_int_equal(hc_image_copy(&f[i], &plate), HC_OK);
    if (i == 3)
      tu_rect(&f[i], 0, 0, 1, 1, 200, 50, 50);
    if (i >= 1)
      tu_rect(&f[i], 1, 0, 2, 1, 50, 75, 50);
  }
  assert_int_equal(hc_plate_spread(f, 4, &plate, &bg, 2.0f, 0.75f, &out),
                   HC_OK);
  assert_int_equal(*hc_image_px(&out, 0, 0), 0);
  assert_int_equal(*hc_image_px(&out, 1, 0), 236);
  hc_image_release(&out);
  assert_int_equal(hc_plate_spread(f, 4, &plate, &bg, 3.0f, 0.75f, &out),
                   HC_OK);
  assert_int_equal(*hc_image_px(&out, 1, 0), 255);
  hc_image_release(&out);
  assert_int_equal(hc_plate_spread(f, 4, &plate, &bg, -1.0f, 0.75f, &out),
                   HC_E_INVAL);
  assert_int_equal(hc_plate_spread(f, 0, &plate, &bg, 2.0f, 0.75f, &out),
                   HC_E_INVAL);
  assert_int_equal(hc_plate_spread(f, 4, &plate, &bg, 2.0f, 1.5f, &out),
                   HC_E_INVAL);
  /* q = 0.25: rank floor(0.75) = 0 of {0,118,118,118} -> 0; q = 1: the
   * largest, 349 at (0,0), saturates at 255 with k = 2. */
  assert_int_equal(hc_plate_spread(f, 4, &plate, &bg, 2.0f, 0.25f, &out),
                   HC_OK);
  assert_int_equal(*hc_image_px(&out, 1, 0), 0);
  hc_image_release(&out);
  assert_int_equal(hc_plate_spread(f, 4, &plate, &bg, 2.0f, 1.0f, &out), HC_OK);
  assert_int_equal(*hc_image_px(&out, 0, 0), 255);
  assert_int_equal(*hc_image_px(&out, 1, 0), 236);
  hc_image_release(&out);
  for (int i = 0; i < 4; i++)
    hc_image_release(&f[i]);
  hc_image_release(&plate);
}

static void test_overlay_colours(void **state) {
  (void)state;
  hc_image frame, label, ground, out;
  assert_int_equal(hc_image_new(&frame, 4, 1, 4), HC_OK);
  assert_int_equal(hc_image_new(&label, 4, 1, 1), HC_OK);
  assert_int_equal(hc_image_new(&ground, 4, 1, 1), HC_OK);
  uint8_t *l = hc_image_row(&label, 0);
  l[0] = HC_FG;
  l[1] = HC_SHADOW;
  l[2] = HC_BG;
  l[3] = HC_BG;
  hc_image_row(&ground, 0)[2] = 255;
  assert_int_equal(hc_overlay(&frame, &label, &ground, NULL, &out), HC_OK);
  assert_int_equal(hc_image_px(&out, 0, 0)[2], 230); /* blue foreground */
  assert_int_equal(hc_image_px(&out, 1, 0)[0], 150); /* grey shadow */
  assert_int_equal(hc_image_px(&out, 2, 0)[0], 96);  /* red ground on black */
  assert_int_equal(hc_image_px(&out, 3, 0)[0], 0);   /* plain background */
  hc_image_release(&out);
  hc_image_release(&frame);
  hc_image_release(&label);
  hc_image_release(&ground);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_median_by_hand),
      cmocka_unit_test(test_median_rejects),
      cmocka_unit_test(test_spread_by_hand),
      cmocka_unit_test(test_overlay_colours),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
