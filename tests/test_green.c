/* Green filtering: half rounding, hand-worked pixels for eq. 1 and for
 * eqs. 2-4 on uniform patches and at the image border, label codes and
 * padding left alone, bad parameters, the OpenCL path against the C
 * reference on dense and sparse foreground, and the plate pass mask that
 * the OpenCL path keeps per plate (by hand, and rebuilt on a new plate). */
#include "testutil.h"

#include <math.h>
#include <string.h>

#include "../src/seg/cleanplate.h"
#include "../src/seg/green.h"
#include "../src/seg/plate_cache.h"

static const hc_green_params agf = {HC_GREEN_AGF, 20, 20, 1.1f, 1.1f, 0.25f};
static const hc_green_params bgf = {HC_GREEN_BGF, 20, 20, 1.1f, 1.1f, 0.25f};

static void test_half_round_by_hand(void **state) {
  (void)state;
  /* 1/3 lies in [1/4, 1/2), half step 2^-12: 1365.33 steps -> 1365. */
  assert_true(hc_half_round(1.0f / 3.0f) == 1365.0f / 4096.0f);
  assert_true(hc_half_round(-1.0f / 3.0f) == -1365.0f / 4096.0f);
  /* Ties to even: 1 + 2^-11 lies halfway between 1 (even) and 1 + 2^-10;
   * 1 + 3 * 2^-11 halfway between 1 + 2^-10 (odd) and 1 + 2^-9. */
  assert_true(hc_half_round(1.0f + 0x1p-11f) == 1.0f);
  assert_true(hc_half_round(1.0f + 3 * 0x1p-11f) == 1.0f + 0x1p-9f);
  /* Largest half 65504; 65520 is halfway to 2^16 and goes to infinity. */
  assert_true(hc_half_round(65519.0f) == 65504.0f);
  assert_true(isinf(hc_half_round(65520.0f)));
  /* Subnormals are multiples of 2^-24: 0.5 and 1.5 steps tie to 0 and 2. */
  assert_true(hc_half_round(0x1p-25f) == 0.0f);
  assert_true(hc_half_round(3 * 0x1p-25f) == 0x1p-23f);
  assert_true(isnan(hc_half_round(NAN)));
}

#ifdef __FLT16_MAX__
static int same_half(float x) {
  float want = (float)(_Float16)x, got = hc_half_round(x);
  return (isnan(want) && isnan(got)) || want == got;
}

/* The compiler's own conversion agrees over a spread of bit patterns and
 * around every half and every midpoint between halves. */
static void test_half_round_vs_float16(void **state) {
  (void)state;
  for (uint64_t u = 0; u < 0x100000000ull; u += 4093) {
    uint32_t b = (uint32_t)u;
    float x;
    memcpy(&x, &b, sizeof x);
    assert_true(same_half(x));
  }
  for (uint32_t h = 0; h < 0x7c00; h++) {
    uint16_t hb = (uint16_t)h, hn = (uint16_t)(h + 1);
    _Float16 a, c;
    memcpy(&a, &hb, sizeof a);
    memcpy(&c, &hn, sizeof c);
    float mid = ((float)a + (float)c) * 0.5f; /* exact in float */
    float pts[6] = {(float)a,           nextafterf((float)a, 1e9f), mid,
                    nextafterf(mid, 0), nextafterf(mid, 1e9f),      -mid};
    for (int i = 0; i < 6; i++)
      assert_true(same_half(pts[i]));
  }
}
#endif

static void test_factor_by_hand(void **state) {
  (void)state;
  /* 201/101 = 1.990099; step 2^-10: 2037.86 -> 2038/1024 = 1.990234. */
  assert_true(hc_green_factor(200, 100) == 2038.0f / 1024.0f);
  /* Black and saturated channels stay finite: 1/1, 256/1, 1/256. */
  assert_true(hc_green_factor(0, 0) == 1.0f);
  assert_true(hc_green_factor(255, 0) == 256.0f);
  assert_true(hc_green_factor(0, 255) == 1.0f / 256.0f);
}

/* A division up to 3 ulp off rounds to the same half for every factor a
 * camera can produce (the argument in green.c). */
static void test_factor_robust_to_division(void **state) {
  (void)state;
  for (int a = 1; a <= 256; a++)
    for (int b = 1; b <= 256; b++) {
      float q = (float)a / (float)b, want = hc_half_round(q);
      float lo = q, hi = q;
      for (int k = 0; k < 3; k++) {
        lo = nextafterf(lo, 0.0f);
        hi = nextafterf(hi, 1e9f);
        assert_true(hc_half_round(lo) == want);
        assert_true(hc_half_round(hi) == want);
      }
    }
}

static void test_agf_factor_by_hand(void **state) {
  (void)state;
  /* Plate factor 2: (1 - 0.5) pf < 2 < (1 + 0.5) pf, i.e. 4/3 < pf < 4. */
  assert_true(hc_green_agf_factor(3.9f, 2.0f, 1.1f, 0.25f));
  assert_false(hc_green_agf_factor(4.0f, 2.0f, 1.1f, 0.25f)); /* 2 < 2 no */
  assert_true(hc_green_agf_factor(1.34f, 2.0f, 1.1f, 0.25f));
  assert_false(hc_green_agf_factor(1.33f, 2.0f, 1.1f, 0.25f));
  /* Eq. 3: both factors must exceed alpha. pf 1.09, pb 1.2 pass eq. 4
   * (0.7 * 1.09 = 0.763 < 1.2 < 1.3 * 1.09 = 1.417), so alpha decides. */
  assert_false(hc_green_agf_factor(1.09f, 1.2f, 1.1f, 0.25f));
  assert_true(hc_green_agf_factor(1.09f, 1.2f, 1.0f, 0.25f));
  assert_false(hc_green_agf_factor(1.2f, 1.1f, 1.1f, 0.25f)); /* pb = alpha */
}

/* Runs `g` on the given images on one path and returns the label. */
static void run_green(hc_cl *cl, const hc_image *frame, const hc_image *plate,
                      const hc_image *label, const hc_green_params *g,
                      hc_image *out) {
  hc_planes p;
  assert_int_equal(hc_planes_new(&p, cl, frame->width, frame->height), HC_OK);
  assert_int_equal(hc_planes_set_frame(&p, frame), HC_OK);
  assert_int_equal(hc_planes_set_plate(&p, plate), HC_OK);
  assert_int_equal(hc_planes_set_label(&p, label), HC_OK);
  if (cl && g->mode == HC_GREEN_AGF) {
    /* The first frame on a plate runs without the plate cache, the second
     * builds and uses it (plate_cache.h): both must agree. */
    assert_int_equal(hc_green_cl(&p, g), HC_OK);
    assert_int_equal(hc_planes_fetch_label(&p), HC_OK);
    hc_image first;
    assert_int_equal(hc_image_copy(&first, &p.label), HC_OK);
    assert_int_equal(hc_planes_set_label(&p, label), HC_OK);
    assert_int_equal(hc_green_cl(&p, g), HC_OK);
    assert_int_equal(hc_planes_fetch_label(&p), HC_OK);
    assert_true(p.plate_cache && p.plate_cache->green_valid);
    assert_int_equal(tu_mask_diff(&first, &p.label), 0);
    /* With block flags as bgsub_cl leaves them, exact or a superset. */
    for (int extra = 0; extra < 2; extra++) {
      assert_int_equal(hc_planes_set_label(&p, label), HC_OK);
      tu_push_flags(&p, extra);
      assert_int_equal(hc_green_cl(&p, g), HC_OK);
      assert_int_equal(hc_planes_fetch_label(&p), HC_OK);
      assert_int_equal(tu_mask_diff(&first, &p.label), 0);
    }
    hc_image_release(&first);
  } else if (cl) {
    assert_int_equal(hc_green_cl(&p, g), HC_OK);
    assert_int_equal(hc_planes_fetch_label(&p), HC_OK);
  } else {
    assert_int_equal(hc_green_ref(&p, g), HC_OK);
  }
  assert_int_equal(hc_image_copy(out, &p.label), HC_OK);
  hc_planes_release(&p);
}

/* Row of hand-picked pixels, tau1 = tau2 = 20 (eq. 1 is strict). */
static void run_bgf_row(hc_cl *cl) {
  static const uint8_t px[9][3] = {
      {100, 121, 100}, /* G-R 21, G-B 21: removed */
      {100, 120, 100}, /* G-R 20: kept */
      {101, 121, 100}, /* G-R 20, G-B 21: kept */
      {100, 121, 101}, /* G-R 21, G-B 20: kept */
      {0, 255, 0},     /* 255, 255: removed */
      {255, 255, 255}, /* grey: kept */
      {100, 121, 100}, /* green but shadow (50): stays 50 */
      {0, 255, 0},     /* green but background (0): stays 0 */
      {80, 60, 90},    /* G below R and B: kept */
  };
  static const uint8_t lab_in[9] = {255, 255, 255, 255, 255, 255, 50, 0, 255};
  static const uint8_t want[9] = {0, 255, 255, 255, 0, 255, 50, 0, 255};
  hc_image frame, plate, label, out;
  assert_int_equal(hc_image_new(&frame, 9, 1, 4), HC_OK);
  assert_int_equal(hc_image_new(&plate, 9, 1, 4), HC_OK);
  assert_int_equal(hc_image_new(&label, 9, 1, 1), HC_OK);
  tu_fill(&plate, 60, 160, 70, 0, NULL);
  for (int x = 0; x < 9; x++) {
    tu_rect(&frame, x, 0, x + 1, 1, px[x][0], px[x][1], px[x][2]);
    *hc_image_px(&label, x, 0) = lab_in[x];
  }
  run_green(cl, &frame, &plate, &label, &bgf, &out);
  for (int x = 0; x < 9; x++)
    assert_int_equal(*hc_image_px(&out, x, 0), want[x]);
  hc_image_release(&out);
  hc_image_release(&frame);
  hc_image_release(&plate);
  hc_image_release(&label);
}

static void test_bgf_row_ref(void **state) {
  (void)state;
  run_bgf_row(NULL);
}
static void test_bgf_row_cl(void **state) {
  (void)state;
  run_bgf_row(tu_cl());
}

/* Uniform frame and plate, all foreground: every 5x5 mean equals the pixel
 * factor (25 equal halves sum exactly; 25v * 0.04f rounds back to v), so
 * the whole image is removed or kept. Returns 1 when removed. */
static int uniform_removed(hc_cl *cl, int w, int h, const uint8_t f[3],
                           const uint8_t b[3], const hc_green_params *g) {
  hc_image frame, plate, label, out;
  assert_int_equal(hc_image_new(&frame, w, h, 4), HC_OK);
  assert_int_equal(hc_image_new(&plate, w, h, 4), HC_OK);
  assert_int_equal(hc_image_new(&label, w, h, 1), HC_OK);
  tu_fill(&frame, f[0], f[1], f[2], 0, NULL);
  tu_fill(&plate, b[0], b[1], b[2], 0, NULL);
  memset(label.data, HC_FG, label.stride * (size_t)h);
  run_green(cl, &frame, &plate, &label, g, &out);
  long removed = tu_count(&out, HC_BG);
  assert_true(removed == 0 || removed == (long)w * h);
  hc_image_release(&out);
  hc_image_release(&frame);
  hc_image_release(&plate);
  hc_image_release(&label);
  return removed > 0;
}

typedef struct {
  uint8_t f[3], b[3];
  int removed;
} uniform_case;

/* alpha 1.1, t 0.25. phi = (G+1)/(R+1) and (G+1)/(B+1), worked by hand;
 * half rounding matters only where a case sits on a bound (noted). */
static const uniform_case agf_cases[] = {
    /* Green reflection: frame slightly less green than the plate.
     * F: 151/61 = 2.475, 151/71 = 2.127; B: 161/61 = 2.639, 161/71 = 2.268.
     * pB/pF = 161/151 = 1.066 inside 1 -+ 0.25*2.639 and 1 -+ 0.25*2.268. */
    {{60, 150, 70}, {60, 160, 70}, 1},
    /* Darker green (weak shadow on the screen). F: 111/41 = 2.707,
     * 111/51 = 2.176; B: 171/61 = 2.803, 171/71 = 2.408; ratios 1.035 and
     * 1.107 inside 1 -+ 0.701 and 1 -+ 0.602. */
    {{40, 110, 50}, {60, 170, 70}, 1},
    /* Greenish-grey actor pixel: F 141/121 = 1.165, 141/126 = 1.119 pass
     * eq. 3, but B 201/41 = 4.902 gives pB/pF = 4.21 > 1 + 1.23: kept. */
    {{120, 140, 125}, {40, 200, 50}, 0},
    /* Green reflection on bright cloth (BGF removes it, see below):
     * F 131/101 = 1.297, B 201/31 = 6.484, ratio 5.0 > 1 + 1.62: kept. */
    {{100, 130, 105}, {30, 200, 40}, 0},
    /* Eq. 3 at alpha: 112/101 = 1.10891 -> half 1136/1024 = 1.109375 > 1.1
     * (frame = plate, ratio 1): removed; 111/101 = 1.09901 -> half
     * 1125/1024 = 1.098633 < 1.1: kept. */
    {{100, 111, 100}, {100, 111, 100}, 1},
    {{100, 110, 100}, {100, 110, 100}, 0},
    /* Green plate, grey frame: F 106/101 = 1.05 < 1.1: kept. */
    {{100, 105, 100}, {60, 160, 70}, 0},
    /* Plate 200/100 = 2 for both factors: removed iff 4/3 < pF < 4.
     * 135/100 -> half 1382/1024 = 1.349609; 1.5 * 1.349609 = 2.024 > 2. */
    {{99, 134, 99}, {99, 199, 99}, 1},
    /* 133/100 -> half 1362/1024 = 1.330078; 1.5 * 1.330078 = 1.995 < 2. */
    {{99, 132, 99}, {99, 199, 99}, 0},
    /* 100/26 = 3.84615 -> half 1969/512 = 3.845703; 0.5 * 3.8457 < 2. */
    {{25, 99, 25}, {99, 199, 99}, 1},
    /* 100/25 = 4 exactly: 0.5 * 4 = 2 is not < 2 (eq. 4 is strict). */
    {{24, 99, 24}, {99, 199, 99}, 0},
};

/* 11x6 (every window clamped) and 37x23 (interior fast loads), and 1x1. */
static void run_agf_uniform(hc_cl *cl) {
  for (size_t i = 0; i < sizeof agf_cases / sizeof agf_cases[0]; i++) {
    const uniform_case *c = &agf_cases[i];
    assert_int_equal(uniform_removed(cl, 11, 6, c->f, c->b, &agf), c->removed);
    assert_int_equal(uniform_removed(cl, 37, 23, c->f, c->b, &agf), c->removed);
    assert_int_equal(uniform_removed(cl, 1, 1, c->f, c->b, &agf), c->removed);
  }
  /* BGF on the bright-cloth reflection: G-R 30, G-B 25 > 20: removed. */
  const uint8_t f[3] = {100, 130, 105}, b[3] = {30, 200, 40};
  assert_int_equal(uniform_removed(cl, 11, 6, f, b, &bgf), 1);
  /* Mode none changes nothing. */
  hc_green_params none = agf;
  none.mode = HC_GREEN_NONE;
  assert_int_equal(
      uniform_removed(cl, 11, 6, agf_cases[0].f, agf_cases[0].b, &none), 0);
}

static void test_agf_uniform_ref(void **state) {
  (void)state;
  run_agf_uniform(NULL);
}
static void test_agf_uniform_cl(void **state) {
  (void)state;
  run_agf_uniform(tu_cl());
}

/* Green screen everywhere (both modes remove every foreground pixel), with
 * labels 0, 50 and 255 mixed: only 255 changes. */
static void run_label_codes(hc_cl *cl, const hc_green_params *g) {
  uint32_t seed = 4242;
  int w = 29, h = 13;
  hc_image frame, plate, label, out;
  assert_int_equal(hc_image_new(&frame, w, h, 4), HC_OK);
  assert_int_equal(hc_image_new(&plate, w, h, 4), HC_OK);
  assert_int_equal(hc_image_new(&label, w, h, 1), HC_OK);
  tu_fill(&plate, 60, 170, 70, 4, &seed);
  tu_fill(&frame, 60, 160, 70, 4, &seed);
  static const uint8_t codes[3] = {HC_BG, HC_SHADOW, HC_FG};
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++)
      *hc_image_px(&label, x, y) = codes[tu_randi(&seed, 0, 2)];
  run_green(cl, &frame, &plate, &label, g, &out);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      uint8_t in = *hc_image_px(&label, x, y);
      assert_int_equal(*hc_image_px(&out, x, y), in == HC_FG ? HC_BG : in);
    }
  assert_true(tu_count(&label, HC_SHADOW) > 50);
  hc_image_release(&out);
  hc_image_release(&frame);
  hc_image_release(&plate);
  hc_image_release(&label);
}

static void test_label_codes(void **state) {
  (void)state;
  run_label_codes(NULL, &agf);
  run_label_codes(NULL, &bgf);
  run_label_codes(tu_cl(), &agf);
  run_label_codes(tu_cl(), &bgf);
}

/* Padding columns of the device label (x >= width) are not image data:
 * set them to 255 on green pixels and check they survive. */
static void test_padding_untouched(void **state) {
  (void)state;
  hc_cl *cl = tu_cl();
  const hc_green_params *modes[2] = {&agf, &bgf};
  for (int m = 0; m < 2; m++) {
    int w = 11, h = 3;
    hc_planes p;
    assert_int_equal(hc_planes_new(&p, cl, w, h), HC_OK);
    hc_image green;
    assert_int_equal(hc_image_new(&green, w, h, 4), HC_OK);
    tu_fill(&green, 0, 255, 0, 0, NULL);
    assert_int_equal(hc_planes_set_frame(&p, &green), HC_OK);
    assert_int_equal(hc_planes_set_plate(&p, &green), HC_OK);
    uint8_t raw[16 * 3];
    size_t n = (size_t)p.pitch * (size_t)h;
    assert_int_equal(p.pitch, 16);
    memset(raw, HC_FG, n);
    assert_int_equal(hc_cl_write(cl, p.label_d, 0, n, raw), HC_OK);
    assert_int_equal(hc_green_cl(&p, modes[m]), HC_OK);
    assert_int_equal(hc_cl_read(cl, p.label_d, 0, n, raw), HC_OK);
    for (int y = 0; y < h; y++)
      for (int x = 0; x < p.pitch; x++)
        assert_int_equal(raw[y * p.pitch + x], x < w ? HC_BG : HC_FG);
    hc_image_release(&green);
    hc_planes_release(&p);
  }
}

/* Noisy green screen with a gradient; the frame has solid blobs and
 * "reflection" blobs halfway between a colour and the screen, so many
 * pixels sit near the bounds. Labels are mostly foreground. */
static void make_scene(int w, int h, uint32_t seed, hc_image *frame,
                       hc_image *plate, hc_image *label) {
  assert_int_equal(hc_image_new(frame, w, h, 4), HC_OK);
  assert_int_equal(hc_image_new(plate, w, h, 4), HC_OK);
  assert_int_equal(hc_image_new(label, w, h, 1), HC_OK);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      uint8_t *b = hc_image_px(plate, x, y), *f = hc_image_px(frame, x, y);
      int r = 30 + x * 80 / w, g = 90 + y * 110 / h, bl = 40 + (x + y) % 60;
      b[0] = tu_clamp8(r + tu_randi(&seed, -15, 15));
      b[1] = tu_clamp8(g + tu_randi(&seed, -15, 15));
      b[2] = tu_clamp8(bl + tu_randi(&seed, -15, 15));
      f[0] = tu_clamp8(b[0] + tu_randi(&seed, -12, 12));
      f[1] = tu_clamp8(b[1] + tu_randi(&seed, -30, 12));
      f[2] = tu_clamp8(b[2] + tu_randi(&seed, -12, 12));
      b[3] = f[3] = 255;
      int u = tu_randi(&seed, 0, 9);
      *hc_image_px(label, x, y) = u == 0 ? HC_BG : (u == 1 ? HC_SHADOW : HC_FG);
    }
  for (int i = 0; i < 30; i++) {
    int x0 = tu_randi(&seed, -5, w - 5), y0 = tu_randi(&seed, -5, h - 5);
    int x1 = x0 + tu_randi(&seed, 3, 30), y1 = y0 + tu_randi(&seed, 3, 30);
    int c[3] = {tu_randi(&seed, 0, 255), tu_randi(&seed, 0, 255),
                tu_randi(&seed, 0, 255)};
    int mix = i % 2; /* odd blobs: reflection, half screen colour */
    for (int y = y0 < 0 ? 0 : y0; y < y1 && y < h; y++)
      for (int x = x0 < 0 ? 0 : x0; x < x1 && x < w; x++) {
        uint8_t *f = hc_image_px(frame, x, y);
        for (int k = 0; k < 3; k++)
          f[k] = (uint8_t)(mix ? (f[k] + c[k] + 1) / 2 : c[k]);
      }
  }
}

static void test_cl_matches_ref(void **state) {
  (void)state;
  hc_green_params agf_tight = agf, bgf_odd = bgf;
  agf_tight.t = 0.1f;
  agf_tight.alpha1 = 1.3f;
  bgf_odd.tau1 = 5;
  bgf_odd.tau2 = 30;
  const hc_green_params *modes[4] = {&agf, &agf_tight, &bgf, &bgf_odd};
  const int sizes[3][2] = {{203, 97}, {8, 5}, {3, 2}};
  for (int s = 0; s < 3; s++) {
    int w = sizes[s][0], h = sizes[s][1];
    hc_image frame, plate, label, ref, dev;
    make_scene(w, h, 2024u + (uint32_t)s, &frame, &plate, &label);
    long fg = tu_count(&label, HC_FG);
    for (int m = 0; m < 4; m++) {
      run_green(NULL, &frame, &plate, &label, modes[m], &ref);
      run_green(tu_cl(), &frame, &plate, &label, modes[m], &dev);
      assert_int_equal(tu_mask_diff(&ref, &dev), 0);
      if (s == 0) { /* both decisions occur often on the big scene */
        long kept = tu_count(&ref, HC_FG);
        assert_true(kept > fg / 20 && kept < fg - fg / 20);
      }
      hc_image_release(&ref);
      hc_image_release(&dev);
    }
    hc_image_release(&frame);
    hc_image_release(&plate);
    hc_image_release(&label);
  }
}

/* Screen-coloured plate (99, 199, 99): both factors 200/100 = 2, so eq. 4
 * removes a pixel iff 4/3 < pF < 4 (pF > alpha follows). Frame: grey
 * (100, 100, 100), factors 101/101 = 1, except lines of green (24, 99, 24),
 * factors 100/25 = 4 (all exact halves), on the left and right columns
 * (cols) or the top and bottom rows. With the border replicated, the window
 * of x = 0 holds columns 0, 0, 0, 1, 2: pF = (3*4 + 2*1)/5 = 2.8, removed;
 * x = 1: 0, 0, 1, 2, 3: (8 + 3)/5 = 2.2, removed; x = 2: (4 + 4)/5 = 1.6,
 * removed; x = 3: 1, kept. The same from the far side and for rows. */
static void run_agf_border(hc_cl *cl, int w, int h, int cols) {
  hc_image frame, plate, label, out;
  assert_int_equal(hc_image_new(&frame, w, h, 4), HC_OK);
  assert_int_equal(hc_image_new(&plate, w, h, 4), HC_OK);
  assert_int_equal(hc_image_new(&label, w, h, 1), HC_OK);
  tu_fill(&plate, 99, 199, 99, 0, NULL);
  tu_fill(&frame, 100, 100, 100, 0, NULL);
  if (cols) {
    tu_rect(&frame, 0, 0, 1, h, 24, 99, 24);
    tu_rect(&frame, w - 1, 0, w, h, 24, 99, 24);
  } else {
    tu_rect(&frame, 0, 0, w, 1, 24, 99, 24);
    tu_rect(&frame, 0, h - 1, w, h, 24, 99, 24);
  }
  memset(label.data, HC_FG, label.stride * (size_t)h);
  run_green(cl, &frame, &plate, &label, &agf, &out);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      int d = cols ? x : y, n = cols ? w : h;
      int edge = d < 3 || d >= n - 3;
      assert_int_equal(*hc_image_px(&out, x, y), edge ? HC_BG : HC_FG);
    }
  hc_image_release(&out);
  hc_image_release(&frame);
  hc_image_release(&plate);
  hc_image_release(&label);
}

/* 37x23: the first and last 8-pixel blocks clamp their windows, the ones
 * between load whole rows; 23 rows end in a part strip of 7. 64x17: the
 * last block clamps although the width is a multiple of 8. */
static void test_agf_border(void **state) {
  (void)state;
  const int sizes[3][2] = {{37, 23}, {64, 17}, {12, 9}};
  for (int s = 0; s < 3; s++)
    for (int cols = 0; cols < 2; cols++) {
      run_agf_border(NULL, sizes[s][0], sizes[s][1], cols);
      run_agf_border(tu_cl(), sizes[s][0], sizes[s][1], cols);
    }
}

/* Sparse foreground, as after background subtraction: the device works
 * out factors only for window rows that a foreground pixel needs. */
static void sparse_labels(hc_image *label, int mode, uint32_t *seed) {
  for (int y = 0; y < label->height; y++)
    for (int x = 0; x < label->width; x++) {
      int fg = mode < 8 ? y % 8 == mode /* one row per 8-row strip */
                        : tu_randi(seed, 0, 29) == 0; /* scattered pixels */
      *hc_image_px(label, x, y) = fg ? HC_FG : HC_BG;
    }
  if (mode == 8) /* and a few solid blocks, some on the border */
    for (int i = 0; i < 4; i++) {
      int x0 = tu_randi(seed, -3, label->width - 2);
      int y0 = tu_randi(seed, -3, label->height - 2);
      for (int y = y0 < 0 ? 0 : y0; y < y0 + 6 && y < label->height; y++)
        for (int x = x0 < 0 ? 0 : x0; x < x0 + 9 && x < label->width; x++)
          *hc_image_px(label, x, y) = HC_FG;
    }
}

static void test_cl_matches_ref_sparse(void **state) {
  (void)state;
  const int sizes[4][2] = {{37, 23}, {203, 97}, {64, 17}, {5, 3}};
  uint32_t seed = 77;
  for (int s = 0; s < 4; s++) {
    int w = sizes[s][0], h = sizes[s][1];
    hc_image frame, plate, label, ref, dev;
    make_scene(w, h, 99u + (uint32_t)s, &frame, &plate, &label);
    /* A grey stripe of plate (no screen there) clears the pass mask over
     * it and two pixels either side. */
    tu_rect(&plate, w / 4, 0, w / 2, h, 128, 128, 128);
    for (int mode = 0; mode <= 8; mode++) {
      sparse_labels(&label, mode, &seed);
      run_green(NULL, &frame, &plate, &label, &agf, &ref);
      run_green(tu_cl(), &frame, &plate, &label, &agf, &dev);
      assert_int_equal(tu_mask_diff(&ref, &dev), 0);
      if (s == 1) /* the scene removes some foreground and keeps some */
        assert_true(tu_count(&ref, HC_FG) > 0 &&
                    tu_count(&ref, HC_FG) < tu_count(&label, HC_FG));
      hc_image_release(&ref);
      hc_image_release(&dev);
    }
    hc_image_release(&frame);
    hc_image_release(&plate);
    hc_image_release(&label);
  }
}

/* Bits of the plate pass mask of p (one per pixel of each device row). */
static void read_pass(hc_planes *p, uint8_t *bits, size_t n) {
  assert_non_null(p->plate_cache);
  assert_true(p->plate_cache->green_valid);
  assert_int_equal(n, hc_plate_cache_green_bytes(p));
  assert_int_equal(hc_cl_read(p->cl, p->plate_cache->green_pass_d, 0, n, bits),
                   HC_OK);
}

/* Two frames of green on p, each from an all-foreground label. */
static void green_twice(hc_planes *p, const hc_green_params *g) {
  for (int i = 0; i < 2; i++) {
    memset(p->label.data, HC_FG, p->label.stride * (size_t)p->height);
    assert_int_equal(hc_planes_push_label(p), HC_OK);
    assert_int_equal(hc_green_cl(p, g), HC_OK);
    assert_int_equal(hc_planes_fetch_label(p), HC_OK);
  }
}

/* Plate grey (99, 99, 99) left of column 10, screen (49, 99, 49) from it:
 * factors 100/100 = 1 and 100/50 = 2 (exact halves). A window holding k
 * screen columns has both means (5 + 5k) * 0.04 = 1 + k/5: k = 0 fails
 * alpha 1.1, k >= 1 passes, so the mask is set from x = 8 (window 6..10)
 * and clear in the padding (x >= 21). Frame = plate: eq. 4 holds wherever
 * eq. 3 does, so exactly the masked pixels become background. */
static void test_plate_pass_by_hand(void **state) {
  (void)state;
  int w = 21, h = 11;
  hc_planes p;
  assert_int_equal(hc_planes_new(&p, tu_cl(), w, h), HC_OK);
  hc_image plate;
  assert_int_equal(hc_image_new(&plate, w, h, 4), HC_OK);
  tu_fill(&plate, 99, 99, 99, 0, NULL);
  tu_rect(&plate, 10, 0, w, h, 49, 99, 49);
  assert_int_equal(hc_planes_set_frame(&p, &plate), HC_OK);
  assert_int_equal(hc_planes_set_plate(&p, &plate), HC_OK);
  green_twice(&p, &agf);
  uint8_t bits[24 * 11 / 8];
  read_pass(&p, bits, sizeof bits);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < p.pitch; x++) {
      int i = y * p.pitch + x, on = bits[i / 8] >> (i % 8) & 1;
      assert_int_equal(on, x >= 8 && x < w);
      if (x < w)
        assert_int_equal(*hc_image_px(&p.label, x, y), on ? HC_BG : HC_FG);
    }
  hc_image_release(&plate);
  hc_planes_release(&p);
}

/* A new plate drops the mask and the next frames rebuild it; so do new
 * alphas. Screen (49, 99, 49): both factors 2; grey: both 1. */
static void test_plate_pass_rebuilt(void **state) {
  (void)state;
  int w = 16, h = 4;
  hc_planes p;
  assert_int_equal(hc_planes_new(&p, tu_cl(), w, h), HC_OK);
  hc_image screen, grey;
  assert_int_equal(hc_image_new(&screen, w, h, 4), HC_OK);
  assert_int_equal(hc_image_new(&grey, w, h, 4), HC_OK);
  tu_fill(&screen, 49, 99, 49, 0, NULL);
  tu_fill(&grey, 99, 99, 99, 0, NULL);
  uint8_t bits[16 * 4 / 8];
  assert_int_equal(hc_planes_set_frame(&p, &screen), HC_OK);
  assert_int_equal(hc_planes_set_plate(&p, &screen), HC_OK);
  green_twice(&p, &agf);
  read_pass(&p, bits, sizeof bits);
  for (size_t i = 0; i < sizeof bits; i++)
    assert_int_equal(bits[i], 0xff);
  assert_int_equal(tu_count(&p.label, HC_BG), w * h);
  /* Grey plate: nothing passes, nothing is removed. */
  assert_int_equal(hc_planes_set_plate(&p, &grey), HC_OK);
  assert_null(p.plate_cache);
  green_twice(&p, &agf);
  read_pass(&p, bits, sizeof bits);
  for (size_t i = 0; i < sizeof bits; i++)
    assert_int_equal(bits[i], 0);
  assert_int_equal(tu_count(&p.label, HC_FG), w * h);
  /* Screen again, then alpha2 = 2 (not < 2): the mask clears. */
  assert_int_equal(hc_planes_set_plate(&p, &screen), HC_OK);
  green_twice(&p, &agf);
  read_pass(&p, bits, sizeof bits);
  assert_int_equal(bits[0], 0xff);
  hc_green_params strict = agf;
  strict.alpha2 = 2.0f;
  green_twice(&p, &strict);
  read_pass(&p, bits, sizeof bits);
  for (size_t i = 0; i < sizeof bits; i++)
    assert_int_equal(bits[i], 0);
  assert_int_equal(tu_count(&p.label, HC_FG), w * h);
  /* A plate estimated on the device drops it too (whatever the estimate
   * returns: it rewrites the device plate). */
  green_twice(&p, &agf);
  assert_non_null(p.plate_cache);
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  hc_cleanplate_cl(&p, &cfg.cleanplate);
  assert_null(p.plate_cache);
  hc_image_release(&screen);
  hc_image_release(&grey);
  hc_planes_release(&p);
}

/* The device's plate pass mask bit for bit against its C reference, on
 * the random plates of make_scene with a grey stripe (some bits set, some
 * clear), odd sizes and padding included. */
static void test_plate_pass_matches_ref(void **state) {
  (void)state;
  const int sizes[3][2] = {{37, 23}, {203, 97}, {5, 3}};
  for (int s = 0; s < 3; s++) {
    int w = sizes[s][0], h = sizes[s][1];
    hc_image frame, plate, label;
    make_scene(w, h, 7u + (uint32_t)s, &frame, &plate, &label);
    tu_rect(&plate, w / 4, 0, w / 2, h, 128, 128, 128);
    hc_planes p;
    assert_int_equal(hc_planes_new(&p, tu_cl(), w, h), HC_OK);
    assert_int_equal(hc_planes_set_frame(&p, &frame), HC_OK);
    assert_int_equal(hc_planes_set_plate(&p, &plate), HC_OK);
    green_twice(&p, &agf);
    size_t n = hc_plate_cache_green_bytes(&p);
    uint8_t *dev = malloc(n), *ref = malloc(n);
    read_pass(&p, dev, n);
    assert_int_equal(hc_green_plate_pass_ref(&p, agf.alpha1, agf.alpha2, ref),
                     HC_OK);
    int set = 0;
    for (size_t i = 0; i < n; i++) {
      assert_int_equal(dev[i], ref[i]);
      set += __builtin_popcount(ref[i]);
    }
    if (s < 2)
      assert_true(set > 0 && set < w * h);
    free(dev);
    free(ref);
    hc_planes_release(&p);
    hc_image_release(&frame);
    hc_image_release(&plate);
    hc_image_release(&label);
  }
}

static void test_bad_params(void **state) {
  (void)state;
  hc_green_params bad[7];
  for (int i = 0; i < 7; i++)
    bad[i] = i < 4 ? agf : bgf;
  bad[0].mode = (hc_green_mode)7;
  bad[1].alpha1 = 0.0f;
  bad[2].alpha2 = NAN;
  bad[3].t = 4.0f;
  bad[4].tau1 = 300.0f;
  bad[5].tau2 = NAN;
  bad[6].tau1 = -256.0f;
  hc_planes pr, pc;
  assert_int_equal(hc_planes_new(&pr, NULL, 5, 4), HC_OK);
  assert_int_equal(hc_planes_new(&pc, tu_cl(), 5, 4), HC_OK);
  for (int i = 0; i < 7; i++) {
    assert_int_equal(hc_green_ref(&pr, &bad[i]), HC_E_INVAL);
    assert_int_equal(hc_green_cl(&pc, &bad[i]), HC_E_INVAL);
  }
  hc_green_params t0 = agf;
  t0.t = 0.0f;
  assert_int_equal(hc_green_check(&t0), HC_E_INVAL);
  /* The OpenCL path needs device planes. */
  assert_int_equal(hc_green_cl(&pr, &agf), HC_E_INVAL);
  assert_int_equal(hc_green_check(&agf), HC_OK);
  hc_planes_release(&pr);
  hc_planes_release(&pc);
}

static void test_stage(void **state) {
  (void)state;
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  assert_string_equal(hc_stage_green.name, "green");
  assert_true(hc_stage_green.enabled(&cfg)); /* default agf */
  cfg.green.mode = HC_GREEN_NONE;
  assert_false(hc_stage_green.enabled(&cfg));
  cfg.green.mode = HC_GREEN_AGF;
  hc_planes p;
  assert_int_equal(hc_planes_new(&p, tu_cl(), 6, 6), HC_OK);
  hc_image green;
  assert_int_equal(hc_image_new(&green, 6, 6, 4), HC_OK);
  tu_fill(&green, 60, 160, 70, 0, NULL);
  assert_int_equal(hc_planes_set_frame(&p, &green), HC_OK);
  assert_int_equal(hc_planes_set_plate(&p, &green), HC_OK);
  memset(p.label.data, HC_FG, p.label.stride * 6);
  assert_int_equal(hc_stage_green.process(&p, &cfg), HC_OK);
  assert_int_equal(tu_count(&p.label, HC_BG), 36);
  memset(p.label.data, HC_FG, p.label.stride * 6);
  assert_int_equal(hc_planes_push_label(&p), HC_OK);
  assert_int_equal(hc_stage_green.process_cl(&p, &cfg), HC_OK);
  assert_int_equal(hc_planes_fetch_label(&p), HC_OK);
  assert_int_equal(tu_count(&p.label, HC_BG), 36);
  hc_image_release(&green);
  hc_planes_release(&p);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_half_round_by_hand),
#ifdef __FLT16_MAX__
      cmocka_unit_test(test_half_round_vs_float16),
#endif
      cmocka_unit_test(test_factor_by_hand),
      cmocka_unit_test(test_factor_robust_to_division),
      cmocka_unit_test(test_agf_factor_by_hand),
      cmocka_unit_test(test_bgf_row_ref),
      cmocka_unit_test(test_bgf_row_cl),
      cmocka_unit_test(test_agf_uniform_ref),
      cmocka_unit_test(test_agf_uniform_cl),
      cmocka_unit_test(test_label_codes),
      cmocka_unit_test(test_padding_untouched),
      cmocka_unit_test(test_cl_matches_ref),
      cmocka_unit_test(test_agf_border),
      cmocka_unit_test(test_cl_matches_ref_sparse),
      cmocka_unit_test(test_plate_pass_by_hand),
      cmocka_unit_test(test_plate_pass_rebuilt),
      cmocka_unit_test(test_plate_pass_matches_ref),
      cmocka_unit_test(test_bad_params),
      cmocka_unit_test(test_stage),
  };
  return cmocka_run_group_tests(tests, NULL, tu_cl_teardown);
}
