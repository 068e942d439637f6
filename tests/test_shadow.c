/* Cast-shadow removal: hand-worked quantities and decisions for every model,
 * the dark / ground / label restrictions, and the OpenCL path against the C
 * reference on generated scenes. */
#include "testutil.h"

#include <math.h>
#include <string.h>

#include "../src/seg/shadow.h"

static const hc_shadow_model models[4] = {HC_SHADOW_RGB, HC_SHADOW_HSV,
                                          HC_SHADOW_C1C2C3, HC_SHADOW_NRGB};

static hc_shadow_params params_for(hc_shadow_model m) {
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  cfg.shadow.model = m;
  return cfg.shadow;
}

/* Plate, frame (RGBA), label and ground (1 channel) of one test case. */
typedef struct scene {
  hc_image plate, frame, label, ground;
} scene;

static void scene_new(scene *s, int w, int h) {
  assert_int_equal(hc_image_new(&s->plate, w, h, 4), HC_OK);
  assert_int_equal(hc_image_new(&s->frame, w, h, 4), HC_OK);
  assert_int_equal(hc_image_new(&s->label, w, h, 1), HC_OK);
  assert_int_equal(hc_image_new(&s->ground, w, h, 1), HC_OK);
  memset(s->label.data, HC_FG, s->label.stride * (size_t)h);
  memset(s->ground.data, 255, s->ground.stride * (size_t)h);
}

static void scene_free(scene *s) {
  hc_image_release(&s->plate);
  hc_image_release(&s->frame);
  hc_image_release(&s->label);
  hc_image_release(&s->ground);
}

/* Uniform plate colour b and frame colour f over the whole scene. */
static void scene_uniform(scene *s, const int b[3], const int f[3]) {
  tu_fill(&s->plate, b[0], b[1], b[2], 0, NULL);
  tu_fill(&s->frame, f[0], f[1], f[2], 0, NULL);
}

/* Runs the stage on the reference path (cl NULL) or the OpenCL path and
 * leaves the resulting label plane in out. */
static void run_path(hc_cl *cl, const scene *sc, const hc_shadow_params *prm,
                     hc_image *out) {
  hc_planes p;
  assert_int_equal(hc_planes_new(&p, cl, sc->plate.width, sc->plate.height),
                   HC_OK);
  assert_int_equal(hc_planes_set_plate(&p, &sc->plate), HC_OK);
  assert_int_equal(hc_planes_set_frame(&p, &sc->frame), HC_OK);
  assert_int_equal(hc_planes_set_label(&p, &sc->label), HC_OK);
  assert_int_equal(hc_planes_set_ground(&p, &sc->ground), HC_OK);
  if (cl) {
    assert_int_equal(hc_shadow_cl(&p, prm), HC_OK);
    assert_int_equal(hc_planes_fetch_label(&p), HC_OK);
    /* The same with block flags as bgsub_cl leaves them, exact or a
     * superset. */
    hc_image first;
    assert_int_equal(hc_image_copy(&first, &p.label), HC_OK);
    for (int extra = 0; extra < 2; extra++) {
      assert_int_equal(hc_planes_set_label(&p, &sc->label), HC_OK);
      tu_push_flags(&p, extra);
      assert_int_equal(hc_shadow_cl(&p, prm), HC_OK);
      assert_int_equal(hc_planes_fetch_label(&p), HC_OK);
      assert_int_equal(tu_mask_diff(&first, &p.label), 0);
    }
    hc_image_release(&first);
  } else {
    assert_int_equal(hc_shadow_ref(&p, prm), HC_OK);
  }
  assert_int_equal(hc_image_copy(out, &p.label), HC_OK);
  hc_planes_release(&p);
}

/* Both paths; every pixel must come out as expect. */
static void expect_uniform(const scene *sc, const hc_shadow_params *prm,
                           uint8_t expect) {
  hc_cl *paths[2] = {NULL, tu_cl()};
  for (int i = 0; i < 2; i++) {
    hc_image out;
    run_path(paths[i], sc, prm, &out);
    long n = (long)out.width * out.height;
    if (tu_count(&out, expect) != n)
      fail_msg("model %d, %s path: %ld of %ld pixels are %d", (int)prm->model,
               i ? "cl" : "ref", tu_count(&out, expect), n, expect);
    hc_image_release(&out);
  }
}

/* The hand-worked colours: plate (120, 160, 110) and the frame at half of it
 * (60, 80, 55); a colour change (80, 60, 55); a brighter frame at 1.5 times
 * the plate (180, 240, 165). */
static const int plate_c[3] = {120, 160, 110};
static const int shade_c[3] = {60, 80, 55};
static const int change_c[3] = {80, 60, 55};
static const int bright_c[3] = {180, 240, 165};

static void expect_case(hc_shadow_model m, const int f[3], uint8_t expect) {
  scene sc;
  scene_new(&sc, 11, 7);
  scene_uniform(&sc, plate_c, f);
  hc_shadow_params prm = params_for(m);
  expect_uniform(&sc, &prm, expect);
  scene_free(&sc);
}

/* rgb's upper bound on the mean factors: the half-lit frame has factors
 * 61/121, 81/161, 56/111 = 0.504, 0.503, 0.505: a shadow below ratio_hi 0.6,
 * kept as foreground below 0.5. */
static void test_rgb_ratio_hi(void **state) {
  (void)state;
  scene sc;
  scene_new(&sc, 11, 7);
  scene_uniform(&sc, plate_c, shade_c);
  hc_shadow_params prm = params_for(HC_SHADOW_RGB);
  prm.ratio_hi = 0.6f;
  expect_uniform(&sc, &prm, HC_SHADOW);
  prm.ratio_hi = 0.5f;
  expect_uniform(&sc, &prm, HC_FG);
  prm.ratio_hi = prm.ratio_lo; /* empty range */
  assert_int_equal(hc_shadow_validate(&prm), HC_E_INVAL);
  scene_free(&sc);
}

static void test_quantities_by_hand(void **state) {
  (void)state;
  /* Eq. 6 guarded: (60 + 1) / (120 + 1) = 0.504132; black plate: 11. */
  assert_float_equal(hc_shadow_factor(60, 120), 0.504132f, 1e-6f);
  assert_float_equal(hc_shadow_factor(10, 0), 11.0f, 1e-6f);
  /* atan(0.75) = 0.643501, atan(4/3) = 0.927295, atan(0.6875) = 0.602287;
   * atan(x / 0) = pi/2; atan(0 / 0) taken as 0. */
  assert_float_equal(hc_shadow_atan_ratio(120, 160), 0.643501f, 1e-6f);
  assert_float_equal(hc_shadow_atan_ratio(160, 120), 0.927295f, 1e-6f);
  assert_float_equal(hc_shadow_atan_ratio(110, 160), 0.602287f, 1e-6f);
  assert_float_equal(hc_shadow_atan_ratio(1, 0), 1.570796f, 1e-6f);
  assert_float_equal(hc_shadow_atan_ratio(0, 0), 0.0f, 0.0f);
  assert_float_equal(hc_shadow_atan_ratio(7, 7), 0.785398f, 1e-6f);
  /* HSV of the plate: V 160, S 50/160 = 0.3125, H = 60 * (110-120)/50 + 120
   * = 108 degrees; the half-bright frame has the same H and S. */
  const uint8_t pl[3] = {120, 160, 110}, sh[3] = {60, 80, 55};
  float h[3];
  hc_shadow_hsv(pl, h);
  assert_float_equal(h[0], 108.0f, 1e-4f);
  assert_float_equal(h[1], 0.3125f, 1e-6f);
  assert_float_equal(h[2], 160.0f, 0.0f);
  hc_shadow_hsv(sh, h);
  assert_float_equal(h[0], 108.0f, 1e-4f);
  assert_float_equal(h[1], 0.3125f, 1e-6f);
  /* Red side: (80, 60, 55): H = 60 * 5 / 25 = 12; (80, 55, 60): -12 + 360;
   * blue max (10, 20, 40): 60 * (10 - 20) / 30 + 240 = 220; grey: 0, 0. */
  const uint8_t r1[3] = {80, 60, 55}, r2[3] = {80, 55, 60},
                bl[3] = {10, 20, 40}, gr[3] = {90, 90, 90}, k[3] = {0, 0, 0};
  hc_shadow_hsv(r1, h);
  assert_float_equal(h[0], 12.0f, 1e-4f);
  hc_shadow_hsv(r2, h);
  assert_float_equal(h[0], 348.0f, 1e-4f);
  hc_shadow_hsv(bl, h);
  assert_float_equal(h[0], 220.0f, 1e-4f);
  hc_shadow_hsv(gr, h);
  assert_float_equal(h[0], 0.0f, 0.0f);
  assert_float_equal(h[1], 0.0f, 0.0f);
  hc_shadow_hsv(k, h);
  assert_float_equal(h[1], 0.0f, 0.0f);
  /* Circular hue distance: 350 vs 10 is 20 degrees, 108 vs 12 is 96. */
  assert_float_equal(hc_shadow_hue_diff(350, 10), 20.0f, 1e-4f);
  assert_float_equal(hc_shadow_hue_diff(108, 12), 96.0f, 1e-4f);
  /* c1c2c3 of the plate: the three atans above. */
  float c[3];
  hc_shadow_c1c2c3(pl, c);
  assert_float_equal(c[0], 0.643501f, 1e-6f);
  assert_float_equal(c[1], 0.927295f, 1e-6f);
  assert_float_equal(c[2], 0.602287f, 1e-6f);
  /* Normalised: 120 / 390 = 0.307692, 110 / 390 = 0.282051; black: 0. */
  float nr, nb;
  hc_shadow_nrgb(pl, &nr, &nb);
  assert_float_equal(nr, 0.307692f, 1e-6f);
  assert_float_equal(nb, 0.282051f, 1e-6f);
  hc_shadow_nrgb(k, &nr, &nb);
  assert_float_equal(nr + nb, 0.0f, 0.0f);
}

static void test_half_by_hand(void **state) {
  (void)state;
  /* In [0.5, 1) halves are 2^-11 = 0.00048828 apart: 0.504132 lies 0.000226
   * above 0.50390625 (8 steps) and 0.000262 below the next: 0.50390625. */
  assert_float_equal(hc_half_round(0.504132f), 0.50390625f, 0.0f);
  /* 1/3 -> 0x3555 = 1365 / 4096 = 0.333251953125. */
  assert_float_equal(hc_half_round(1.0f / 3.0f), 0.333251953125f, 0.0f);
  /* Ties to even: 1 + 2^-11 lies halfway between 1 and 1 + 2^-10 -> 1;
   * 1 + 3 * 2^-11 between 1 + 2^-10 and 1 + 2^-9 -> 1 + 2^-9. */
  assert_float_equal(hc_half_round(1.00048828125f), 1.0f, 0.0f);
  assert_float_equal(hc_half_round(1.00146484375f), 1.001953125f, 0.0f);
  /* Largest half 65504; 65520 is the tie with 65536 (odd vs even): inf. */
  assert_float_equal(hc_half_round(65519.0f), 65504.0f, 0.0f);
  assert_true(isinf(hc_half_round(65520.0f)));
  /* Subnormal halves are multiples of 2^-24: 2^-25 ties to 0, 3 * 2^-25 to
   * 2^-23; the sign is kept. */
  assert_float_equal(hc_half_round(ldexpf(1, -25)), 0.0f, 0.0f);
  assert_float_equal(hc_half_round(ldexpf(3, -25)), ldexpf(1, -23), 0.0f);
  assert_float_equal(hc_half_round(-0.504132f), -0.50390625f, 0.0f);
}

/* Every model calls the half-bright frame a shadow:
 * rgb: factors 61/121 = 0.5041, 81/161 = 0.5031, 56/111 = 0.5045 (5x5 means
 *   of a uniform image are the same), pairwise differences <= 0.0014 < 0.08,
 *   all in [0.25, 1);
 * hsv: V ratio 81/161 = 0.503 in [0.3, 0.95], S rise 0 <= 0.15, H 108 = 108;
 * c1c2c3: eq. 9 factors as for rgb, all in [0.25, 0.9); the ratios R/G etc.
 *   are those of the plate, differences 0 < 0.06;
 * nrgb: eq. 9 as above; r = 60/195 = 120/390, b = 55/195 = 110/390: 0. */
static void test_half_bright_is_shadow(void **state) {
  (void)state;
  for (int i = 0; i < 4; i++)
    expect_case(models[i], shade_c, HC_SHADOW);
}

/* The colour change (80, 60, 55) is foreground in every model:
 * rgb: factors 81/121 = 0.669, 61/161 = 0.379: |c^R - c^G| = 0.29 > 0.08;
 * hsv: H 12 against 108: 96 > 20 degrees;
 * c1c2c3: eq. 9 passes (0.669, 0.379, 0.505), but c1 = atan(80/60) = 0.9273
 *   against atan(120/160) = 0.6435: 0.284 > 0.06;
 * nrgb: eq. 9 passes, r = 80/195 = 0.410 against 0.308: 0.103 > 0.03. */
static void test_colour_change_is_not(void **state) {
  (void)state;
  for (int i = 0; i < 4; i++)
    expect_case(models[i], change_c, HC_FG);
}

/* A frame brighter than the plate is never shadow:
 * rgb: factors 181/121 = 1.496, 241/161 = 1.497, 166/111 = 1.495: equal,
 *   but not < 1; hsv: V ratio 241/161 = 1.497 > 0.95;
 * c1c2c3, nrgb: eq. 9 fails, c^k >= 0.9 (chromaticity alone would pass). */
static void test_brighter_is_not(void **state) {
  (void)state;
  for (int i = 0; i < 4; i++)
    expect_case(models[i], bright_c, HC_FG);
}

/* HSV specifics. Hue is skipped when a saturation is below 0.1: plate grey
 * (100, 100, 100) with S 0, frame (50, 45, 45) (H 0, S 0.1; V ratio 51/101
 * = 0.505, S rise 0.1 <= 0.15): shadow. Saturation rise: plate (100, 90, 90)
 * (S 0.1), frame (50, 30, 30) (S 0.4, same hue 0): 0.3 > 0.15: not. */
static void test_hsv_rules(void **state) {
  (void)state;
  hc_shadow_params prm = params_for(HC_SHADOW_HSV);
  const uint8_t grey[3] = {100, 100, 100}, f1[3] = {50, 45, 45};
  const uint8_t b2[3] = {100, 90, 90}, f2[3] = {50, 30, 30};
  assert_true(hc_shadow_hsv_fits(f1, grey, &prm));
  assert_false(hc_shadow_hsv_fits(f2, b2, &prm));
  /* Hue across 0: plate (100, 60, 70) H = 60 * -10/40 + 360 = 345, frame
   * (50, 35, 30) H = 60 * 5/20 = 15: 30 degrees apart > 20: not. With
   * tau_H = 35: V ratio 51/101, S 0.4 vs 0.4: shadow. */
  const uint8_t b3[3] = {100, 60, 70}, f3[3] = {50, 35, 30};
  assert_false(hc_shadow_hsv_fits(f3, b3, &prm));
  prm.tau_H = 35;
  assert_true(hc_shadow_hsv_fits(f3, b3, &prm));
}

/* The 5x5 window with its replicated border, on rgb: a single colour-change
 * pixel (80, 60, 55) in the half-bright shadow. Half-rounded factors: shadow
 * (0.50390625, 0.50292969, 0.50439453), odd pixel (0.66943, 0.37891, 0.50439).
 * Inside (5, 3): 24 shadow + 1 odd: R (12.09375 + 0.66943) / 25 = 0.51053,
 *   G (12.07031 + 0.37891) / 25 = 0.49797: differences <= 0.0126: shadow.
 * Corner (0, 0): the clamped window holds the odd pixel 3 x 3 = 9 times:
 *   R (8.0625 + 6.0249) / 25 = 0.56350, G (8.04688 + 3.41016) / 25 = 0.45828:
 *   |R - G| = 0.105 > 0.08: stays foreground.
 * Per-pixel nrgb rejects both (r 0.410 vs 0.308). c1c2c3: the odd pixel
 * passes eq. 9 (0.669, 0.379, 0.505) and has differences (0.2838, 0.2838, 0)
 * (c3: 55/80 = 110/160), the shadow pixels 0: mean 0.2838 / 25 = 0.011 <
 * 0.06 inside (shadow), 9 * 0.2838 / 25 = 0.102 > 0.06 at the corner. */
static void test_window_by_hand(void **state) {
  (void)state;
  scene sc;
  scene_new(&sc, 11, 7);
  scene_uniform(&sc, plate_c, shade_c);
  tu_rect(&sc.frame, 5, 3, 6, 4, change_c[0], change_c[1], change_c[2]);
  tu_rect(&sc.frame, 0, 0, 1, 1, change_c[0], change_c[1], change_c[2]);
  const struct {
    hc_shadow_model m;
    uint8_t mid, corner;
  } want[3] = {{HC_SHADOW_RGB, HC_SHADOW, HC_FG},
               {HC_SHADOW_NRGB, HC_FG, HC_FG},
               {HC_SHADOW_C1C2C3, HC_SHADOW, HC_FG}};
  for (int i = 0; i < 3; i++) {
    hc_shadow_params prm = params_for(want[i].m);
    hc_cl *paths[2] = {NULL, tu_cl()};
    for (int j = 0; j < 2; j++) {
      hc_image out;
      run_path(paths[j], &sc, &prm, &out);
      assert_int_equal(*hc_image_px(&out, 5, 3), want[i].mid);
      assert_int_equal(*hc_image_px(&out, 0, 0), want[i].corner);
      assert_int_equal(*hc_image_px(&out, 10, 6), HC_SHADOW);
      hc_image_release(&out);
    }
  }
  scene_free(&sc);
}

/* The right border of a 17-pixel row (pitch 24): the last column x = 16
 * has the colour change, the rest is the half-bright shadow; every row is
 * the same, so the 5x5 means are the means over 5 columns. rgb factors
 * (half): shadow (0.50391, 0.50293, 0.50439), odd (0.66943, 0.37891,
 * 0.50439). The window of x = 15 is columns 13, 14, 15, 16, 16 (clamped,
 * never the padding at 17): R (3 * 0.50391 + 2 * 0.66943) / 5 = 0.57012,
 * G (3 * 0.50293 + 2 * 0.37891) / 5 = 0.45332: 0.117 > 0.08, foreground.
 * x = 14 (columns 12..16, one odd): R 0.53701, G 0.47813, B 0.50439:
 * differences 0.059, 0.033, 0.026 < 0.08: shadow. x = 16 (three odd): R
 * 0.60322, G 0.42852: foreground. */
static void test_right_border_by_hand(void **state) {
  (void)state;
  scene sc;
  scene_new(&sc, 17, 5);
  scene_uniform(&sc, plate_c, shade_c);
  tu_rect(&sc.frame, 16, 0, 17, 5, change_c[0], change_c[1], change_c[2]);
  hc_shadow_params prm = params_for(HC_SHADOW_RGB);
  hc_cl *paths[2] = {NULL, tu_cl()};
  for (int j = 0; j < 2; j++) {
    hc_image out;
    run_path(paths[j], &sc, &prm, &out);
    for (int y = 0; y < 5; y++)
      for (int x = 0; x < 17; x++)
        assert_int_equal(*hc_image_px(&out, x, y), x < 15 ? HC_SHADOW : HC_FG);
    hc_image_release(&out);
  }
  scene_free(&sc);
}

/* Too dark: plate (48, 40, 32), frame (24, 20, 16) would be a shadow in
 * every model (factors 25/49, 21/41, 17/33 = 0.510, 0.512, 0.515; H 30 and
 * S 1/3 on both; same chromaticity), but max 24 < dark 25. At (25, 20, 15)
 * on (50, 40, 30), max 25 >= 25: shadow (factors 0.510, 0.512, 0.516; H 30,
 * S 0.4 on both; same ratios). With dark = 0 the first one is shadow too. */
static void test_dark_excluded(void **state) {
  (void)state;
  const int b1[3] = {48, 40, 32}, f1[3] = {24, 20, 16};
  const int b2[3] = {50, 40, 30}, f2[3] = {25, 20, 15};
  scene sc;
  scene_new(&sc, 9, 5);
  for (int i = 0; i < 4; i++) {
    hc_shadow_params prm = params_for(models[i]);
    scene_uniform(&sc, b1, f1);
    expect_uniform(&sc, &prm, HC_FG);
    prm.dark = 0;
    expect_uniform(&sc, &prm, HC_SHADOW);
    prm.dark = 25;
    scene_uniform(&sc, b2, f2);
    expect_uniform(&sc, &prm, HC_SHADOW);
  }
  scene_free(&sc);
}

/* Ground rows y >= 3 (and one hole at (4, 5)): only there shadow is
 * removed, unless inside_ground is 0. */
static void test_ground_region(void **state) {
  (void)state;
  scene sc;
  scene_new(&sc, 13, 7);
  scene_uniform(&sc, plate_c, shade_c);
  memset(sc.ground.data, 0, sc.ground.stride * 3);
  *hc_image_px(&sc.ground, 4, 5) = 0;
  hc_cl *paths[2] = {NULL, tu_cl()};
  for (int i = 0; i < 4; i++)
    for (int j = 0; j < 2; j++) {
      hc_shadow_params prm = params_for(models[i]);
      hc_image out;
      run_path(paths[j], &sc, &prm, &out);
      for (int y = 0; y < 7; y++)
        for (int x = 0; x < 13; x++) {
          int ground = *hc_image_px(&sc.ground, x, y) == 255;
          assert_int_equal(*hc_image_px(&out, x, y),
                           ground ? HC_SHADOW : HC_FG);
        }
      hc_image_release(&out);
      prm.inside_ground = 0;
      run_path(paths[j], &sc, &prm, &out);
      assert_int_equal(tu_count(&out, HC_SHADOW), 13 * 7);
      hc_image_release(&out);
    }
  scene_free(&sc);
}

/* Background (0) and already-shadow (50) pixels are never touched, even
 * with a perfect shadow colour; HC_SHADOW_NONE touches nothing at all. */
static void test_only_foreground_changes(void **state) {
  (void)state;
  scene sc;
  scene_new(&sc, 17, 5);
  scene_uniform(&sc, plate_c, shade_c);
  const uint8_t codes[3] = {HC_BG, HC_SHADOW, HC_FG};
  for (int y = 0; y < 5; y++)
    for (int x = 0; x < 17; x++)
      *hc_image_px(&sc.label, x, y) = codes[(x + y) % 3];
  hc_cl *paths[2] = {NULL, tu_cl()};
  for (int i = 0; i < 5; i++)
    for (int j = 0; j < 2; j++) {
      hc_shadow_params prm = params_for(i < 4 ? models[i] : HC_SHADOW_NONE);
      hc_image out;
      run_path(paths[j], &sc, &prm, &out);
      for (int y = 0; y < 5; y++)
        for (int x = 0; x < 17; x++) {
          uint8_t in = *hc_image_px(&sc.label, x, y);
          uint8_t want = in == HC_FG && i < 4 ? HC_SHADOW : in;
          assert_int_equal(*hc_image_px(&out, x, y), want);
        }
      hc_image_release(&out);
    }
  scene_free(&sc);
}

/* A studio-like scene: textured plate, shadows of random depth with noise,
 * colour blobs, brighter and very dark patches; labels mostly foreground
 * with background and shadow codes mixed in; ground the lower two thirds
 * with holes. */
static void scene_random(scene *sc, int w, int h, uint32_t seed) {
  scene_new(sc, w, h);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      uint8_t *q = hc_image_px(&sc->plate, x, y);
      q[0] = tu_clamp8(30 + (x * 5) % 90 + tu_randi(&seed, -5, 5));
      q[1] = tu_clamp8(90 + y * 2 + tu_randi(&seed, -5, 5));
      q[2] = tu_clamp8(40 + (x + y) % 60 + tu_randi(&seed, -5, 5));
      q[3] = 255;
      int r = tu_randi(&seed, 0, 9);
      *hc_image_px(&sc->label, x, y) =
          r < 7 ? HC_FG : (r < 9 ? HC_BG : HC_SHADOW);
      *hc_image_px(&sc->ground, x, y) =
          y >= h / 3 && tu_randi(&seed, 0, 19) ? 255 : 0;
    }
  hc_image_release(&sc->frame);
  assert_int_equal(hc_image_copy(&sc->frame, &sc->plate), HC_OK);
  int blobs = 4 + w * h / 100;
  for (int i = 0; i < blobs; i++) {
    int x0 = tu_randi(&seed, 0, w - 1), y0 = tu_randi(&seed, 0, h - 1);
    int x1 = x0 + tu_randi(&seed, 1, 24), y1 = y0 + tu_randi(&seed, 1, 16);
    int kind = tu_randi(&seed, 0, 9);
    int scale = kind < 6 ? tu_randi(&seed, 20, 95) : (kind < 8 ? 130 : 8);
    int col[3] = {tu_randi(&seed, 0, 255), tu_randi(&seed, 0, 255),
                  tu_randi(&seed, 0, 255)};
    for (int y = y0; y < y1 && y < h; y++)
      for (int x = x0; x < x1 && x < w; x++) {
        uint8_t *f = hc_image_px(&sc->frame, x, y);
        const uint8_t *b = hc_image_px(&sc->plate, x, y);
        for (int k = 0; k < 3; k++)
          f[k] = kind == 9
                     ? (uint8_t)col[k]
                     : tu_clamp8(b[k] * scale / 100 + tu_randi(&seed, -3, 3));
      }
  }
}

/* Runs both paths on sc with prm and fails unless their masks are the
 * same; the reference's mask in *ref (the caller releases it). */
static void paths_agree(const scene *sc, const hc_shadow_params *prm,
                        hc_image *ref) {
  hc_image c;
  run_path(NULL, sc, prm, ref);
  run_path(tu_cl(), sc, prm, &c);
  long d = tu_mask_diff(ref, &c);
  if (d)
    fail_msg("%dx%d model %d inside_ground %d: %ld pixels differ",
             sc->frame.width, sc->frame.height, (int)prm->model,
             prm->inside_ground, d);
  hc_image_release(&c);
}

/* Both paths agree pixel for pixel: the kernels repeat the reference's
 * float operations in its order (no contraction, own atan, the same half
 * rounding), so no tolerance is needed on PoCL. Odd sizes, a 1x1 image,
 * a width that is a multiple of 8, widths below the 12-pixel fast path and
 * widths of 8k + 1 and 8k + 2, where the last windows must clamp before
 * the padding. */
static void test_cl_matches_ref(void **state) {
  (void)state;
  const int sizes[9][2] = {{37, 23}, {1, 1},   {5, 3}, {16, 9},  {11, 40},
                           {17, 13}, {42, 19}, {9, 7}, {203, 97}};
  long shadows[4] = {0}, kept[4] = {0};
  for (int s = 0; s < 9; s++) {
    scene sc;
    scene_random(&sc, sizes[s][0], sizes[s][1], 1234u + 77u * (uint32_t)s);
    for (int i = 0; i < 8; i++) {
      hc_shadow_params prm = params_for(models[i % 4]);
      prm.inside_ground = i < 4;
      if (i == 4) /* rgb everywhere, with an upper bound on the factors */
        prm.ratio_hi = 0.8f;
      hc_image r;
      paths_agree(&sc, &prm, &r);
      shadows[i % 4] +=
          tu_count(&r, HC_SHADOW) - tu_count(&sc.label, HC_SHADOW);
      kept[i % 4] += tu_count(&r, HC_FG);
      hc_image_release(&r);
    }
    scene_free(&sc);
  }
  /* Not vacuous: for every model many pixels change and many stay. */
  for (int i = 0; i < 4; i++) {
    assert_true(shadows[i] > 3000);
    assert_true(kept[i] > 3000);
  }
}

/* Sparse foreground, as after background subtraction: the device works
 * out a window row only when one of its 8-pixel tile's rows needs it and
 * keeps it for the next rows, so a row it skipped or a stale ring slot
 * would give a different mask here, where most rows of a tile have no
 * eligible pixel. One pixel in 23 is foreground, plus whole columns at
 * x = 8k + 3 on tile rows 7 and 8 (the last of one tile, the first of the
 * next). rgb and c1c2c3 opened wide enough that about half the candidates
 * turn shadow. */
static void test_sparse_tiles(void **state) {
  (void)state;
  const int sizes[3][2] = {{203, 97}, {64, 17}, {29, 9}};
  long shadows = 0, kept = 0;
  for (int s = 0; s < 3; s++) {
    scene sc;
    scene_random(&sc, sizes[s][0], sizes[s][1], 999u + 31u * (uint32_t)s);
    uint32_t seed = 5u + (uint32_t)s;
    for (int y = 0; y < sc.label.height; y++)
      for (int x = 0; x < sc.label.width; x++) {
        int fg = tu_randi(&seed, 0, 22) == 0 ||
                 (x % 8 == 3 && (y % 8 == 7 || y % 8 == 0));
        *hc_image_px(&sc.label, x, y) = fg ? HC_FG : HC_BG;
      }
    for (int i = 0; i < 4; i++) {
      hc_shadow_params prm =
          params_for(i % 2 ? HC_SHADOW_C1C2C3 : HC_SHADOW_RGB);
      prm.inside_ground = i < 2;
      prm.tau_C = 0.3f;
      prm.tau_cand = 1.0f;
      prm.tau_c1c2c3 = 0.2f;
      hc_image r;
      paths_agree(&sc, &prm, &r);
      shadows += tu_count(&r, HC_SHADOW);
      kept += tu_count(&r, HC_FG);
      hc_image_release(&r);
    }
    scene_free(&sc);
  }
  assert_true(shadows > 500);
  assert_true(kept > 500);
}

/* The reference's 5x5 mean of channel k at (x, y), recomputed here in its
 * order (half-rounded inputs, replicated border, rows left to right, then
 * top to bottom): rgb factors or c1c2c3 differences. */
static float input_at(const scene *sc, int c123, int x, int y, int k) {
  const uint8_t *f = hc_image_px(&sc->frame, x, y);
  const uint8_t *b = hc_image_px(&sc->plate, x, y);
  float cf[3], cb[3];
  hc_shadow_c1c2c3(f, cf);
  hc_shadow_c1c2c3(b, cb);
  return hc_half_round(c123 ? fabsf(cf[k] - cb[k])
                            : hc_shadow_factor(f[k], b[k]));
}

static int clampi(int v, int lo, int hi) {
  return v < lo ? lo : (v > hi ? hi : v);
}

static float mean_at(const scene *sc, int c123, int x, int y, int k) {
  int w = sc->frame.width, h = sc->frame.height;
  float sum = 0.0f;
  for (int dy = -2; dy <= 2; dy++) {
    int yy = clampi(y + dy, 0, h - 1);
    float r = input_at(sc, c123, clampi(x - 2, 0, w - 1), yy, k);
    for (int dx = -1; dx <= 2; dx++)
      r += input_at(sc, c123, clampi(x + dx, 0, w - 1), yy, k);
    sum += r;
  }
  return sum / 25.0f;
}

/* Runs both paths with prm; pixel (x, y) must come out as want on the
 * reference, and the whole masks must agree. */
static void expect_at(const scene *sc, const hc_shadow_params *prm, int x,
                      int y, uint8_t want) {
  hc_image r, c;
  run_path(NULL, sc, prm, &r);
  run_path(tu_cl(), sc, prm, &c);
  if (*hc_image_px(&r, x, y) != want || tu_mask_diff(&r, &c))
    fail_msg("model %d at (%d, %d): ref %d (want %d), %ld pixels differ",
             (int)prm->model, x, y, *hc_image_px(&r, x, y), want,
             tu_mask_diff(&r, &c));
  hc_image_release(&r);
  hc_image_release(&c);
}

/* The device computes the 5x5 means on the fly; they equal the reference's
 * to the bit. A mask alone only notices a difference near a threshold, so
 * each pixel's own means become the thresholds, exactly and one float
 * above: rgb with ratio_lo = its smallest mean (shadow; one float above:
 * not) and ratio_hi = its largest (not; one float above: shadow);
 * c1c2c3 with tau_c1c2c3 = its largest mean (not; above: shadow). A
 * one-ulp difference on the device flips that pixel in one of the runs.
 * The other tests are opened wide (tau_C 0.99, ratio_hi 1; eq. 9 with
 * [0, 1), which every darker channel passes). 25 x 6 (pitch 32): windows
 * clamped at x = 0..1, 23..24 and in every row; the block at x = 8 loads
 * its rows unclamped, those at 0, 16 (short by one pixel) and 24 clamped. */
static void test_window_means_exact(void **state) {
  (void)state;
  scene sc;
  scene_new(&sc, 25, 6);
  uint32_t seed = 4321u;
  for (int y = 0; y < 6; y++)
    for (int x = 0; x < 25; x++) {
      uint8_t *b = hc_image_px(&sc.plate, x, y),
              *f = hc_image_px(&sc.frame, x, y);
      int scale = tu_randi(&seed, 40, 85);
      for (int k = 0; k < 3; k++) {
        b[k] = (uint8_t)tu_randi(&seed, 60, 250);
        f[k] = (uint8_t)(b[k] * scale / 100 + tu_randi(&seed, -8, 8));
      }
      b[3] = f[3] = 255;
    }
  for (int y = 0; y < 6; y++)
    for (int x = 0; x < 25; x++) {
      float m[3], c[3];
      for (int k = 0; k < 3; k++) {
        m[k] = mean_at(&sc, 0, x, y, k);
        c[k] = mean_at(&sc, 1, x, y, k);
      }
      float lo = fminf(m[0], fminf(m[1], m[2]));
      float hi = fmaxf(m[0], fmaxf(m[1], m[2]));
      float cmax = fmaxf(c[0], fmaxf(c[1], c[2]));
      assert_true(hi < 1.0f && cmax > 0.0f);
      hc_shadow_params prm = params_for(HC_SHADOW_RGB);
      prm.tau_C = 0.99f;
      prm.ratio_hi = 1.0f;
      prm.ratio_lo = lo;
      expect_at(&sc, &prm, x, y, HC_SHADOW);
      prm.ratio_lo = nextafterf(lo, 1.0f);
      expect_at(&sc, &prm, x, y, HC_FG);
      prm.ratio_lo = 0.0f;
      prm.ratio_hi = hi;
      expect_at(&sc, &prm, x, y, HC_FG);
      prm.ratio_hi = nextafterf(hi, 1.0f);
      expect_at(&sc, &prm, x, y, HC_SHADOW);
      prm = params_for(HC_SHADOW_C1C2C3);
      prm.ratio_lo = 0.0f;
      prm.tau_cand = 1.0f;
      prm.tau_c1c2c3 = cmax;
      expect_at(&sc, &prm, x, y, HC_FG);
      prm.tau_c1c2c3 = nextafterf(cmax, 1.0f);
      expect_at(&sc, &prm, x, y, HC_SHADOW);
    }
  scene_free(&sc);
}

/* Label and ground bytes other than the codes (1, 127, 128, 254 next to
 * 255 in the same 8-pixel block): only a label of exactly 255 in a ground
 * of exactly 255 is eligible, on both paths. The device skips blocks by a
 * byte test (on 64-pixel spans for hsv and nrgb, on 8 x 8 tiles for rgb
 * and c1c2c3) that may let extra blocks through but must never drop one. 64 x 5
 * is one whole span per row; 150 x 11 (pitch 152) has two whole spans and a
 * short one per row. */
static void test_odd_label_bytes(void **state) {
  (void)state;
  static const uint8_t lab[7] = {0, 1, 50, 127, 128, 254, 255};
  static const uint8_t gr[5] = {0, 1, 127, 254, 255};
  const int sizes[2][2] = {{64, 5}, {150, 11}};
  for (int s = 0; s < 2; s++) {
    scene sc;
    scene_new(&sc, sizes[s][0], sizes[s][1]);
    scene_uniform(&sc, plate_c, shade_c);
    uint32_t seed = 77u + (uint32_t)s;
    for (int y = 0; y < sc.label.height; y++)
      for (int x = 0; x < sc.label.width; x++) {
        *hc_image_px(&sc.label, x, y) = lab[tu_randi(&seed, 0, 6)];
        *hc_image_px(&sc.ground, x, y) = gr[tu_randi(&seed, 0, 4)];
      }
    for (int i = 0; i < 8; i++) {
      hc_shadow_params prm = params_for(models[i % 4]);
      prm.inside_ground = i < 4;
      hc_image r, c;
      run_path(NULL, &sc, &prm, &r);
      run_path(tu_cl(), &sc, &prm, &c);
      assert_int_equal(tu_mask_diff(&r, &c), 0);
      long want = 0; /* the half-bright frame: every eligible pixel */
      for (int y = 0; y < sc.label.height; y++)
        for (int x = 0; x < sc.label.width; x++)
          want += *hc_image_px(&sc.label, x, y) == HC_FG &&
                  (!prm.inside_ground || *hc_image_px(&sc.ground, x, y) == 255);
      assert_int_equal(tu_count(&c, HC_SHADOW),
                       want + tu_count(&sc.label, HC_SHADOW));
      hc_image_release(&r);
      hc_image_release(&c);
    }
    scene_free(&sc);
  }
}

/* ---- edge band ---- */

/* Pixel (t, u) of a 16x16 scene in line coordinates: t from the shadow
 * side's border inwards, u across. */
static uint8_t *band_px(hc_image *im, hc_shadow_side side, int t, int u) {
  int n = im->width - 1;
  switch (side) {
  case HC_SHADOW_SIDE_DOWN:
    return hc_image_px(im, u, n - t);
  case HC_SHADOW_SIDE_UP:
    return hc_image_px(im, u, t);
  case HC_SHADOW_SIDE_LEFT:
    return hc_image_px(im, t, u);
  default:
    return hc_image_px(im, n - t, u);
  }
}

/* Three kinds of line, by u. A (u < 8): 10 road pixels, a 3-pixel band of
 * shade at t = 10..12 (the cast shadow), car body, a 1-pixel hole at 14,
 * shade again at 15 (a dark window inside the car). B (u 8..11): the blob
 * starts at the image border with shade at t = 0..2. C (u >= 12): 5 road
 * pixels from the border, shade at 5..6, then car body. Shade is half the
 * plate (nrgb: a shadow); body is brighter (never shadow). */
static void band_scene(scene *sc, hc_shadow_side side) {
  scene_new(sc, 16, 16);
  scene_uniform(sc, plate_c, bright_c);
  for (int u = 0; u < 16; u++)
    for (int t = 0; t < 16; t++) {
      int road, shade;
      if (u < 8) {
        road = t < 10 || t == 14;
        shade = (t >= 10 && t <= 12) || t == 15;
      } else if (u < 12) {
        road = 0;
        shade = t <= 2;
      } else {
        road = t < 5;
        shade = t == 5 || t == 6;
      }
      const int *c = road ? plate_c : (shade ? shade_c : bright_c);
      uint8_t *f = band_px(&sc->frame, side, t, u);
      for (int k = 0; k < 3; k++)
        f[k] = (uint8_t)c[k];
      *band_px(&sc->label, side, t, u) = road ? HC_BG : HC_FG;
    }
}

/* Worked out from the layout: d counts from the last road run of at least
 * gap pixels (1 at the first blob pixel); shade with 1 <= d <= reach is
 * shadow. A: the band at d = 1..3; the window at d = 6, or d = 1 when the
 * 1-pixel hole counts as an edge (gap 1). B: no edge before it. C: the
 * 5-pixel road run is an edge only for gap <= 5, then d = 1, 2. */
static uint8_t band_expect(int t, int u, int reach, int gap) {
  if (u < 8) {
    if (t < 10 || t == 14)
      return HC_BG;
    if (t >= 10 && t <= 12)
      return t - 9 <= reach ? HC_SHADOW : HC_FG;
    return t == 15 && gap == 1 && reach >= 1 ? HC_SHADOW : HC_FG;
  }
  if (u < 12)
    return HC_FG;
  if (t < 5)
    return HC_BG;
  return (t == 5 || t == 6) && gap <= 5 && t - 4 <= reach ? HC_SHADOW : HC_FG;
}

/* The row of line position t on line u (band_px). */
static int band_row(hc_shadow_side side, int t, int u) {
  return side == HC_SHADOW_SIDE_DOWN ? 15 - t
                                     : (side == HC_SHADOW_SIDE_UP ? t : u);
}

static void test_band_by_hand(void **state) {
  (void)state;
  /* reach, gap, reach at the top row (-1: constant) */
  const int cases[6][3] = {{3, 8, -1}, {2, 8, -1}, {3, 1, -1},
                           {1, 5, -1}, {3, 8, 0},  {3, 1, 1}};
  hc_cl *paths[2] = {NULL, tu_cl()};
  for (int side = 0; side < 4; side++) {
    scene sc;
    band_scene(&sc, (hc_shadow_side)side);
    for (int c = 0; c < 6; c++) {
      hc_shadow_params prm = params_for(HC_SHADOW_NRGB);
      prm.reach = cases[c][0];
      prm.gap = cases[c][1];
      prm.reach_top = cases[c][2];
      prm.side = (hc_shadow_side)side;
      for (int i = 0; i < 2; i++) {
        hc_image out;
        run_path(paths[i], &sc, &prm, &out);
        for (int u = 0; u < 16; u++)
          for (int t = 0; t < 16; t++) {
            int y = band_row(prm.side, t, u);
            int r = prm.reach_top < 0
                        ? prm.reach
                        : prm.reach_top + (prm.reach - prm.reach_top) * y / 15;
            uint8_t want = band_expect(t, u, r, prm.gap);
            uint8_t got = *band_px(&out, prm.side, t, u);
            if (got != want)
              fail_msg("side %d reach %d gap %d %s: t %d u %d is %d, not %d",
                       side, prm.reach, prm.gap, i ? "cl" : "ref", t, u, got,
                       want);
          }
        hc_image_release(&out);
      }
    }
    /* reach 0: the colour model alone, the whole shade is shadow. */
    hc_shadow_params off = params_for(HC_SHADOW_NRGB);
    off.side = (hc_shadow_side)side;
    hc_image out;
    run_path(NULL, &sc, &off, &out);
    assert_int_equal(tu_count(&out, HC_SHADOW), 8 * 4 + 4 * 3 + 4 * 2);
    hc_image_release(&out);
    scene_free(&sc);
  }
}

/* Both paths agree with the band on, for every model and side, on the
 * random scenes (odd widths and heights, a width of 8k + 1); the band
 * must turn some shadow back and keep some. */
static void test_band_cl_matches_ref(void **state) {
  (void)state;
  const int sizes[4][2] = {{37, 23}, {1, 1}, {17, 40}, {203, 97}};
  long reverted = 0, kept = 0;
  for (int s = 0; s < 4; s++) {
    scene sc;
    scene_random(&sc, sizes[s][0], sizes[s][1], 4321u + 31u * (uint32_t)s);
    for (int i = 0; i < 16; i++) {
      hc_shadow_params prm = params_for(models[i % 4]);
      prm.side = (hc_shadow_side)(i / 4);
      prm.reach = 2 + i % 3 + 4 * (s % 2);
      prm.reach_top = s % 2 ? i % 3 : -1; /* growing band on odd sizes */
      prm.gap = 1 + s % 2;
      hc_image r, c, none;
      run_path(NULL, &sc, &prm, &r);
      run_path(tu_cl(), &sc, &prm, &c);
      long d = tu_mask_diff(&r, &c);
      if (d)
        fail_msg("%dx%d model %d side %d: %ld pixels differ", sizes[s][0],
                 sizes[s][1], (int)prm.model, (int)prm.side, d);
      prm.reach = 0;
      run_path(NULL, &sc, &prm, &none);
      reverted += tu_count(&none, HC_SHADOW) - tu_count(&r, HC_SHADOW);
      kept += tu_count(&r, HC_SHADOW);
      hc_image_release(&r);
      hc_image_release(&c);
      hc_image_release(&none);
    }
    scene_free(&sc);
  }
  assert_true(reverted > 3000);
  assert_true(kept > 3000);
}

/* The reach by row, worked out: 16 at the bottom of 240 rows, 0 at the
 * top; row 119 gets 16 * 119 / 239 = 7.97 -> 7. */
static void test_band_reach_by_row(void **state) {
  (void)state;
  assert_int_equal(hc_shadow_band_reach(16, 0, 0, 240), 0);
  assert_int_equal(hc_shadow_band_reach(16, 0, 239, 240), 16);
  assert_int_equal(hc_shadow_band_reach(16, 0, 119, 240), 7);
  assert_int_equal(hc_shadow_band_reach(16, -1, 0, 240), 16);
  assert_int_equal(hc_shadow_band_reach(4, 10, 0, 240), 10); /* shrinking */
  assert_int_equal(hc_shadow_band_reach(4, 10, 239, 240), 4);
  assert_int_equal(hc_shadow_band_reach(5, 0, 0, 1), 5); /* one row */
}

static void test_bad_params(void **state) {
  (void)state;
  for (int i = 0; i < 4; i++) {
    hc_shadow_params ok = params_for(models[i]);
    assert_int_equal(hc_shadow_validate(&ok), HC_OK);
  }
  assert_int_equal(hc_shadow_validate(NULL), HC_E_INVAL);
  hc_shadow_params b = params_for(HC_SHADOW_RGB);
  b.model = (hc_shadow_model)7;
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b.model = (hc_shadow_model)-1;
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b = params_for(HC_SHADOW_RGB);
  b.tau_C = 0;
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b = params_for(HC_SHADOW_RGB);
  b.dark = NAN;
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b.dark = 300;
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b = params_for(HC_SHADOW_RGB);
  b.ratio_lo = 1;
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b = params_for(HC_SHADOW_HSV);
  b.beta1 = 0.96f; /* above beta2 */
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b = params_for(HC_SHADOW_HSV);
  b.tau_H = 200;
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b = params_for(HC_SHADOW_C1C2C3);
  b.tau_c1c2c3 = 0;
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b = params_for(HC_SHADOW_C1C2C3);
  b.tau_cand = 0.2f; /* below ratio_lo: no candidate could exist */
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b = params_for(HC_SHADOW_NRGB);
  b.tau_b = -0.1f;
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b = params_for(HC_SHADOW_HSV);
  b.reach = -1;
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b.reach = HC_SHADOW_REACH_MAX + 1;
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b = params_for(HC_SHADOW_HSV);
  b.gap = 0;
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b = params_for(HC_SHADOW_HSV);
  b.reach_top = -2;
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b.reach_top = HC_SHADOW_REACH_MAX + 1;
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  b = params_for(HC_SHADOW_HSV);
  b.side = (hc_shadow_side)4;
  assert_int_equal(hc_shadow_validate(&b), HC_E_INVAL);
  /* Rejected parameters leave the labels alone; the OpenCL path needs
   * device planes; no planes at all is an error, not a crash. */
  scene sc;
  scene_new(&sc, 9, 4);
  scene_uniform(&sc, plate_c, shade_c);
  hc_planes p;
  assert_int_equal(hc_planes_new(&p, NULL, 9, 4), HC_OK);
  assert_int_equal(hc_planes_set_plate(&p, &sc.plate), HC_OK);
  assert_int_equal(hc_planes_set_frame(&p, &sc.frame), HC_OK);
  assert_int_equal(hc_planes_set_label(&p, &sc.label), HC_OK);
  assert_int_equal(hc_planes_set_ground(&p, &sc.ground), HC_OK);
  assert_int_equal(hc_shadow_ref(&p, &b), HC_E_INVAL);
  assert_int_equal(tu_count(&p.label, HC_FG), 9 * 4);
  hc_shadow_params good = params_for(HC_SHADOW_RGB);
  assert_int_equal(hc_shadow_cl(&p, &good), HC_E_INVAL);
  assert_int_equal(hc_shadow_ref(NULL, &good), HC_E_INVAL);
  assert_int_equal(hc_shadow_ref(&p, NULL), HC_E_INVAL);
  hc_planes_release(&p);
  scene_free(&sc);
}

/* The stage is on for every model but none and runs the reference. */
static void test_stage(void **state) {
  (void)state;
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  assert_string_equal(hc_stage_shadow.name, "shadow");
  assert_true(hc_stage_shadow.enabled(&cfg));
  assert_non_null(hc_stage_shadow.process_cl);
  cfg.shadow.model = HC_SHADOW_NONE;
  assert_false(hc_stage_shadow.enabled(&cfg));
  cfg.shadow.model = HC_SHADOW_NRGB;
  scene sc;
  scene_new(&sc, 6, 6);
  scene_uniform(&sc, plate_c, shade_c);
  hc_planes p;
  assert_int_equal(hc_planes_new(&p, NULL, 6, 6), HC_OK);
  assert_int_equal(hc_planes_set_plate(&p, &sc.plate), HC_OK);
  assert_int_equal(hc_planes_set_frame(&p, &sc.frame), HC_OK);
  assert_int_equal(hc_planes_set_label(&p, &sc.label), HC_OK);
  assert_int_equal(hc_planes_set_ground(&p, &sc.ground), HC_OK);
  assert_int_equal(hc_stage_shadow.process(&p, &cfg), HC_OK);
  assert_int_equal(tu_count(&p.label, HC_SHADOW), 36);
  hc_planes_release(&p);
  scene_free(&sc);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_quantities_by_hand),
      cmocka_unit_test(test_rgb_ratio_hi),
      cmocka_unit_test(test_half_by_hand),
      cmocka_unit_test(test_half_bright_is_shadow),
      cmocka_unit_test(test_colour_change_is_not),
      cmocka_unit_test(test_brighter_is_not),
      cmocka_unit_test(test_hsv_rules),
      cmocka_unit_test(test_window_by_hand),
      cmocka_unit_test(test_right_border_by_hand),
      cmocka_unit_test(test_dark_excluded),
      cmocka_unit_test(test_ground_region),
      cmocka_unit_test(test_only_foreground_changes),
      cmocka_unit_test(test_cl_matches_ref),
      cmocka_unit_test(test_window_means_exact),
      cmocka_unit_test(test_sparse_tiles),
      cmocka_unit_test(test_odd_label_bytes),
      cmocka_unit_test(test_band_by_hand),
      cmocka_unit_test(test_band_cl_matches_ref),
      cmocka_unit_test(test_band_reach_by_row),
      cmocka_unit_test(test_bad_params),
      cmocka_unit_test(test_stage),
  };
  return cmocka_run_group_tests(tests, NULL, tu_cl_teardown);
}
