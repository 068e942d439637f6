/* Edge refinement: hand-worked outlines with known alphas, discs whose
 * pixels mix actor and screen by their exact coverage, and the OpenCL path
 * against the C reference. */
#include "testutil.h"

#include <string.h>

#include "../src/seg/edge.h"

static const int RED[3] = {200, 0, 0}, GREEN[3] = {0, 200, 0};

/* c = a RED + (1 - a) GREEN, a in tenths. */
static void mix(uint8_t *px, int tenths) {
  for (int k = 0; k < 3; k++)
    px[k] = (uint8_t)((RED[k] * tenths + GREEN[k] * (10 - tenths)) / 10);
  px[3] = 255;
}

/* Frame and plate (RGBA) and label images of one size. */
static void new_images(int w, int h, hc_image *frame, hc_image *plate,
                       hc_image *lab) {
  assert_int_equal(hc_image_new(frame, w, h, 4), HC_OK);
  assert_int_equal(hc_image_new(plate, w, h, 4), HC_OK);
  assert_int_equal(hc_image_new(lab, w, h, 1), HC_OK);
}

static void release_images(hc_image *frame, hc_image *plate, hc_image *lab) {
  hc_image_release(frame);
  hc_image_release(plate);
  hc_image_release(lab);
}

/* Planes on one path (cl NULL: host only) holding the three images. */
static void images_planes(hc_planes *p, hc_cl *cl, const hc_image *frame,
                          const hc_image *plate, const hc_image *lab) {
  assert_int_equal(hc_planes_new(p, cl, frame->width, frame->height), HC_OK);
  assert_int_equal(hc_planes_set_frame(p, frame), HC_OK);
  assert_int_equal(hc_planes_set_plate(p, plate), HC_OK);
  assert_int_equal(hc_planes_set_label(p, lab), HC_OK);
}

/* Frame, plate (GREEN) and label planes from per-column alphas (tenths) and
 * labels; every row alike. */
static void columns_planes(hc_planes *p, hc_cl *cl, const int *tenths,
                           const uint8_t *label, int w, int h) {
  hc_image frame, plate, lab;
  new_images(w, h, &frame, &plate, &lab);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      mix(hc_image_px(&frame, x, y), tenths[x]);
      mix(hc_image_px(&plate, x, y), 0);
      *hc_image_px(&lab, x, y) = label[x];
    }
  images_planes(p, cl, &frame, &plate, &lab);
  release_images(&frame, &plate, &lab);
}

static void run_edge(hc_planes *p, const hc_edge_params *e) {
  if (p->cl) {
    assert_int_equal(hc_edge_cl(p, e), HC_OK);
    assert_int_equal(hc_planes_fetch_label(p), HC_OK);
  } else {
    assert_int_equal(hc_edge_ref(p, e), HC_OK);
  }
}

/* The stage with e on the C path into out[0], on the device into out[1]. */
static void edge_both_paths(const hc_image *frame, const hc_image *plate,
                            const hc_image *lab, const hc_edge_params *e,
                            hc_image out[2]) {
  for (int cl = 0; cl < 2; cl++) {
    hc_planes p;
    images_planes(&p, cl ? tu_cl() : NULL, frame, plate, lab);
    run_edge(&p, e);
    assert_int_equal(hc_image_copy(&out[cl], &p.label), HC_OK);
    hc_planes_release(&p);
  }
}

static void check_columns(const hc_planes *p, const uint8_t *want) {
  for (int y = 0; y < p->height; y++)
    for (int x = 0; x < p->width; x++)
      if (*hc_image_px(&p->label, x, y) != want[x])
        fail_msg("%s: pixel (%d, %d) is %d, expected %d",
                 p->cl ? "OpenCL" : "C", x, y, *hc_image_px(&p->label, x, y),
                 want[x]);
}

enum { W = 24, H = 16 };

/* The stage with e on both paths over columns_planes(tenths, label) must
 * give the columns want. */
static void columns_case(const int *tenths, const uint8_t *label,
                         const uint8_t *want, hc_edge_params e) {
  for (int cl = 0; cl < 2; cl++) {
    hc_planes p;
    columns_planes(&p, cl ? tu_cl() : NULL, tenths, label, W, H);
    run_edge(&p, &e);
    check_columns(&p, want);
    hc_planes_release(&p);
  }
}
#define F HC_FG
#define B HC_BG
#define S HC_SHADOW

/* Columns 0-9 and 14-23 solid red actor. Column 10 (a = 0.6) was called
 * background: its alpha against the plate and the solid red to its left is
 * (c - B).(F - B) / |F - B|^2 = 0.6 > 0.4, so it becomes foreground. Column
 * 13 (a = 0.3) was called foreground and becomes background. Column 11
 * (a = 0.3, background) has no foreground in its 3x3 neighbourhood before
 * the stage, so it is not on the outline and stays; column 12 (the plate
 * colour, a = 0) stays background. */
static void test_hand_worked_outline(void **state) {
  (void)state;
  int tenths[W];
  uint8_t label[W], want[W];
  for (int x = 0; x < W; x++) {
    tenths[x] = 10;
    label[x] = want[x] = F;
  }
  tenths[10] = 6, label[10] = B, want[10] = F;
  tenths[11] = 3, label[11] = B, want[11] = B;
  tenths[12] = 0, label[12] = B, want[12] = B;
  tenths[13] = 3, label[13] = F, want[13] = B;
  columns_case(tenths, label, want, (hc_edge_params){0.4f, 3, 20});
}

/* The threshold decides: at alpha 0.65 column 10 (a = 0.6) stays
 * background, at 0.25 column 13 (a = 0.3) stays foreground. */
static void test_threshold(void **state) {
  (void)state;
  int tenths[W];
  uint8_t label[W], want_hi[W], want_lo[W];
  for (int x = 0; x < W; x++) {
    tenths[x] = 10;
    label[x] = want_hi[x] = want_lo[x] = F;
  }
  tenths[10] = 6, label[10] = want_hi[10] = B, want_lo[10] = F;
  tenths[11] = 0, label[11] = want_hi[11] = want_lo[11] = B;
  tenths[12] = 0, label[12] = want_hi[12] = want_lo[12] = B;
  tenths[13] = 3, label[13] = F, want_hi[13] = B, want_lo[13] = F;
  columns_case(tenths, label, want_hi, (hc_edge_params){0.65f, 3, 20});
  columns_case(tenths, label, want_lo, (hc_edge_params){0.25f, 3, 20});
}

/* Nothing is decided without contrast (the plate is the actor's colour), or
 * without solid foreground nearby (a one-pixel line has none), and shadow
 * is never decided again. */
static void test_keeps_label(void **state) {
  (void)state;
  int tenths[W];
  uint8_t label[W];
  for (int x = 0; x < W; x++)
    tenths[x] = 0, label[x] = B;
  tenths[5] = 10, label[5] = F; /* a line: no pixel of it is solid */
  tenths[6] = 6;                /* a = 0.6, but no solid F within reach */
  columns_case(tenths, label, label, (hc_edge_params){0.4f, 3, 20});
  /* Solid red actor on a red plate: |F - B| = 0 < contrast, and with
   * contrast 0 there is no alpha at all (0 / 0): kept either way. */
  for (int x = 0; x < W; x++)
    tenths[x] = 10, label[x] = x < 12 ? F : B;
  for (int cl = 0; cl < 2; cl++) {
    hc_planes p;
    columns_planes(&p, cl ? tu_cl() : NULL, tenths, label, W, H);
    hc_image red;
    assert_int_equal(hc_image_new(&red, W, H, 4), HC_OK);
    tu_fill(&red, RED[0], RED[1], RED[2], 0, NULL);
    assert_int_equal(hc_planes_set_plate(&p, &red), HC_OK);
    hc_image_release(&red);
    run_edge(&p, &(hc_edge_params){0.4f, 3, 20});
    check_columns(&p, label);
    run_edge(&p, &(hc_edge_params){0.4f, 3, 0});
    check_columns(&p, label);
    hc_planes_release(&p);
  }
  /* Shadow on the outline stays shadow, at a = 0 and at a = 0.6. */
  uint8_t want[W];
  for (int x = 0; x < W; x++) {
    tenths[x] = x < 10 ? 10 : 0;
    label[x] = want[x] = x < 10 ? F : B;
  }
  label[10] = want[10] = S;
  for (int y = 0; y < 2; y++) {
    tenths[10] = y ? 6 : 0;
    columns_case(tenths, label, want, (hc_edge_params){0.4f, 3, 20});
  }
}

/* Discs of red on green whose pixels mix the two by their exact coverage
 * (16 x 16 samples per pixel), with seeded noise of +-3. The label starts
 * as "any coverage" (the outline a pixel too far out, as a per-pixel key
 * leaves it); afterwards it must match coverage > 0.4 on all but a few
 * outline pixels, and the OpenCL path must match the C reference. One disc
 * is cut by the image border. */
typedef struct {
  float cx, cy, r;
} disc;

static float coverage(const disc *d, int nd, int x, int y) {
  int in = 0;
  for (int sy = 0; sy < 16; sy++)
    for (int sx = 0; sx < 16; sx++) {
      float px = (float)x + ((float)sx + 0.5f) / 16.0f;
      float py = (float)y + ((float)sy + 0.5f) / 16.0f;
      for (int i = 0; i < nd; i++) {
        float dx = px - d[i].cx, dy = py - d[i].cy;
        if (dx * dx + dy * dy < d[i].r * d[i].r) {
          in++;
          break;
        }
      }
    }
  return (float)in / 256.0f;
}

static void test_discs_and_paths(void **state) {
  (void)state;
  enum { DW = 203, DH = 97 }; /* not a multiple of 8 */
  const disc d[] = {
      {50.3f, 48.7f, 30.2f}, {140.6f, 40.1f, 22.7f}, {195.2f, 80.4f, 19.9f}};
  hc_image frame, plate, lab, want;
  new_images(DW, DH, &frame, &plate, &lab);
  assert_int_equal(hc_image_new(&want, DW, DH, 1), HC_OK);
  uint32_t seed = 0x2545f491u;
  long outline = 0;
  for (int y = 0; y < DH; y++)
    for (int x = 0; x < DW; x++) {
      float a = coverage(d, 3, x, y);
      uint8_t *f = hc_image_px(&frame, x, y), *b = hc_image_px(&plate, x, y);
      for (int k = 0; k < 3; k++) {
        float c = a * (float)RED[k] + (1 - a) * (float)GREEN[k];
        f[k] = tu_clamp8((int)(c + 0.5f) + tu_randi(&seed, -3, 3));
        b[k] = (uint8_t)GREEN[k];
      }
      f[3] = b[3] = 255;
      *hc_image_px(&lab, x, y) = a > 0 ? HC_FG : HC_BG;
      *hc_image_px(&want, x, y) = a > 0.4f ? HC_FG : HC_BG;
      outline += a > 0 && a < 1;
    }
  long before = tu_mask_diff(&lab, &want);
  hc_image out[2];
  hc_edge_params e = {0.4f, 3, 40};
  edge_both_paths(&frame, &plate, &lab, &e, out);
  long after = tu_mask_diff(&out[0], &want);
  print_message("outline %ld, wrong before %ld, after %ld\n", outline, before,
                after);
  /* Most outline pixels are wrong before (coverage in (0, 0.4]); the
   * noise, +-3 against a contrast of 283, moves an alpha by at most 0.03. */
  assert_true(before > outline / 4);
  if (after > outline / 50)
    fail_msg("%ld of %ld outline pixels wrong after refinement (%ld before)",
             after, outline, before);
  assert_int_equal(tu_mask_diff(&out[0], &out[1]), 0);
  hc_image_release(&out[0]);
  hc_image_release(&out[1]);
  release_images(&frame, &plate, &lab);
  hc_image_release(&want);
}

/* A horizontal outline runs through the first and last columns: rows 0-7
 * solid red actor, row 8 (a = 0.3) called foreground becomes background,
 * row 9 (a = 0.6) called background becomes foreground (its solid
 * foreground, rows 6-7, is red; with window 1 it reaches none and stays),
 * rows 10-15 the plate. Every column is decided, the image's first and
 * last among them. */
static void test_outline_through_the_sides(void **state) {
  (void)state;
  enum { RW = 13, RH = 16 }; /* not a multiple of 8 */
  hc_image frame, plate, lab;
  new_images(RW, RH, &frame, &plate, &lab);
  for (int y = 0; y < RH; y++)
    for (int x = 0; x < RW; x++) {
      mix(hc_image_px(&frame, x, y),
          y < 8 ? 10 : (y == 8 ? 3 : (y == 9 ? 6 : 0)));
      mix(hc_image_px(&plate, x, y), 0);
      *hc_image_px(&lab, x, y) = y <= 8 ? F : B;
    }
  for (int cl = 0; cl < 2; cl++)
    for (int r = 1; r <= 3; r++) {
      hc_planes p;
      images_planes(&p, cl ? tu_cl() : NULL, &frame, &plate, &lab);
      run_edge(&p, &(hc_edge_params){0.4f, r, 20});
      for (int y = 0; y < RH; y++)
        for (int x = 0; x < RW; x++) {
          /* window 1 at row 9 reaches rows 8-10, none of them solid */
          int want = y < 8 || (y == 9 && r > 1) ? F : B;
          if (*hc_image_px(&p.label, x, y) != want)
            fail_msg("%s, window %d: (%d, %d) is %d, expected %d",
                     cl ? "OpenCL" : "C", r, x, y, *hc_image_px(&p.label, x, y),
                     want);
        }
      hc_planes_release(&p);
    }
  release_images(&frame, &plate, &lab);
}

/* Random scenes, OpenCL against the C reference bit for bit: blobs of
 * random colours (some cut by the border, some shadow) on a noisy plate,
 * every window 1..8, thresholds and contrasts from the whole range
 * (contrast 0 too), widths below and not a multiple of 8, single rows and
 * columns. */
static void random_scene(int w, int h, uint32_t *seed, hc_image *frame,
                         hc_image *plate, hc_image *lab) {
  new_images(w, h, frame, plate, lab);
  int pr = tu_randi(seed, 0, 255), pg = tu_randi(seed, 0, 255),
      pb = tu_randi(seed, 0, 255);
  tu_fill(plate, pr, pg, pb, 6, seed);
  assert_int_equal(hc_image_copy(frame, plate), HC_OK);
  memset(lab->data, HC_BG, lab->stride * (size_t)h);
  int nb = tu_randi(seed, 1, 5);
  for (int k = 0; k < nb; k++) {
    int cx = tu_randi(seed, -4, w + 3), cy = tu_randi(seed, -4, h + 3);
    int rad = tu_randi(seed, 1, 12), code = tu_randi(seed, 0, 3) ? F : S;
    int cr = tu_randi(seed, 0, 255), cg = tu_randi(seed, 0, 255),
        cb = tu_randi(seed, 0, 255);
    for (int y = 0; y < h; y++)
      for (int x = 0; x < w; x++) {
        int d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
        if (d2 > rad * rad)
          continue;
        uint8_t *f = hc_image_px(frame, x, y);
        /* the rim mixes blob and what was there */
        int a = d2 > (rad - 1) * (rad - 1) ? tu_randi(seed, 0, 10) : 10;
        f[0] = (uint8_t)((cr * a + f[0] * (10 - a)) / 10);
        f[1] = (uint8_t)((cg * a + f[1] * (10 - a)) / 10);
        f[2] = (uint8_t)((cb * a + f[2] * (10 - a)) / 10);
        if (a >= 3 || tu_randi(seed, 0, 1))
          *hc_image_px(lab, x, y) = (uint8_t)code;
      }
  }
}

static void test_random_paths_agree(void **state) {
  (void)state;
  const int sizes[][2] = {{1, 1},   {7, 1},  {1, 9},    {13, 5},
                          {31, 17}, {64, 3}, {203, 97}, {300, 41}};
  uint32_t seed = 0x9e3779b9u;
  long changed = 0;
  for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++)
    for (int r = 1; r <= HC_EDGE_MAX_WINDOW; r++) {
      int w = sizes[s][0], h = sizes[s][1];
      hc_image frame, plate, lab, out[2];
      random_scene(w, h, &seed, &frame, &plate, &lab);
      hc_edge_params e = {(float)tu_randi(&seed, 1, 999) / 1000.0f, r,
                          (float)tu_randi(&seed, 0, 3) * 20.0f};
      edge_both_paths(&frame, &plate, &lab, &e, out);
      long d = tu_mask_diff(&out[0], &out[1]);
      if (d)
        fail_msg("%dx%d, window %d, alpha %g, contrast %g: %ld pixels differ",
                 w, h, r, e.alpha, e.contrast, d);
      changed += tu_mask_diff(&out[0], &lab);
      hc_image_release(&out[0]);
      hc_image_release(&out[1]);
      release_images(&frame, &plate, &lab);
    }
  assert_true(changed > 100); /* the scenes give the stage work to do */
}

static void test_bad_params(void **state) {
  (void)state;
  const hc_edge_params bad[] = {
      {0.4f, 0, 20},   {0.4f, HC_EDGE_MAX_WINDOW + 1, 20},
      {1.0f, 3, 20},   {-0.1f, 3, 20},
      {0.4f, 3, 256},  {0.4f, 3, -1},
      {0.0004f, 3, 20}}; /* alpha steps are 0.001 */
  int tenths[W] = {0};
  uint8_t label[W] = {0};
  for (int cl = 0; cl < 2; cl++) {
    hc_planes p;
    columns_planes(&p, cl ? tu_cl() : NULL, tenths, label, W, H);
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
      assert_int_equal(cl ? hc_edge_cl(&p, &bad[i]) : hc_edge_ref(&p, &bad[i]),
                       HC_E_INVAL);
    hc_planes_release(&p);
  }
  /* Device planes allocate the host frame only for the C path: before a
   * frame is set there, the C path says so instead of reading nothing. */
  hc_planes p;
  assert_int_equal(hc_planes_new(&p, tu_cl(), W, H), HC_OK);
  assert_null(p.frame.data);
  assert_int_equal(hc_edge_ref(&p, &(hc_edge_params){0.4f, 3, 20}), HC_E_INVAL);
  hc_planes_release(&p);
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  assert_false(hc_stage_edge.enabled(&cfg)); /* off by default */
  assert_int_equal(hc_seg_config_validate(&cfg), HC_OK);
  cfg.edge.alpha = 0.4f;
  assert_true(hc_stage_edge.enabled(&cfg));
  cfg.edge.window = 9;
  assert_int_equal(hc_seg_config_validate(&cfg), HC_E_INVAL);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_hand_worked_outline),
      cmocka_unit_test(test_threshold),
      cmocka_unit_test(test_keeps_label),
      cmocka_unit_test(test_discs_and_paths),
      cmocka_unit_test(test_outline_through_the_sides),
      cmocka_unit_test(test_random_paths_agree),
      cmocka_unit_test(test_bad_params),
  };
  return cmocka_run_group_tests(tests, NULL, tu_cl_teardown);
}
