/* The studio pipeline end to end on a generated studio frame: hand-known
 * masks, and the OpenCL and C reference paths giving the same output. */
#include "testutil.h"

#include <stdlib.h>
#include <string.h>

#include "../src/seg/bgsub.h"
#include "../src/seg/cleanplate.h"
#include "../src/seg/edge.h"
#include "../src/seg/green.h"
#include "../src/seg/ground.h"
#include "../src/seg/morph.h"
#include "../src/seg/pipeline.h"
#include "../src/seg/shadow.h"

enum { W = 121, H = 91 };
/* Actor [50,70) x [20,70); cast shadow [76,101) x [60,72) on the floor. */
static int in_actor(int x, int y) {
  return x >= 50 && x < 70 && y >= 20 && y < 70;
}
static int in_shadow(int x, int y) {
  return x >= 76 && x < 101 && y >= 60 && y < 72;
}

static void make_scene(hc_image *plate, hc_image *frame) {
  uint32_t seed = 2024;
  assert_int_equal(hc_image_new(plate, W, H, 4), HC_OK);
  tu_fill(plate, 55, 150, 65, 3, &seed);
  assert_int_equal(hc_image_copy(frame, plate), HC_OK);
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      uint8_t *p = hc_image_px(frame, x, y);
      if (in_actor(x, y))
        p[0] = 200, p[1] = 60, p[2] = 60;
      else if (in_shadow(x, y)) /* same chromaticity, half the light */
        p[0] = p[0] / 2, p[1] = p[1] / 2, p[2] = p[2] / 2;
    }
}

static void run(hc_cl *cl, const hc_seg_config *cfg, hc_image *mask) {
  hc_image plate, frame;
  make_scene(&plate, &frame);
  hc_pipeline *pl;
  assert_int_equal(hc_pipeline_new(&pl, cl, W, H, cfg), HC_OK);
  assert_int_equal(hc_pipeline_set_plate(pl, &plate), HC_OK);
  assert_int_equal(hc_image_new(mask, W, H, 1), HC_OK);
  assert_int_equal(hc_pipeline_run(pl, &frame, mask), HC_OK);
  assert_int_equal(hc_pipeline_uses_cl(pl), cl != NULL);
  hc_pipeline_release(pl);
  hc_image_release(&plate);
  hc_image_release(&frame);
}

/* Expected codes: actor 255, shadow `shadow_code`, the rest 0. */
static void expect_scene(const hc_image *m, int shadow_code) {
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      int want =
          in_actor(x, y) ? HC_FG : (in_shadow(x, y) ? shadow_code : HC_BG);
      if (*hc_image_px(m, x, y) != want)
        fail_msg("pixel (%d,%d) is %d, want %d", x, y, *hc_image_px(m, x, y),
                 want);
    }
}

/* Defaults (AGF + rgb shadows): the half-lit floor is still green, so AGF
 * already removes it (the paper's section 5.1 observation); only the actor
 * remains. AGF's 5x5 means reach 2 px across the actor's outline and the
 * paper notes both green filters "remove some border pixels", so the check
 * skips a 2-px band around the outline (at the corners the green majority
 * of the window wins). */
static void test_defaults_give_actor(void **state) {
  (void)state;
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  hc_image m;
  run(tu_cl(), &cfg, &m);
  long band_fg = 0;
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      int inner = x >= 52 && x < 68 && y >= 22 && y < 68;
      int outer = x >= 48 && x < 72 && y >= 18 && y < 72;
      uint8_t v = *hc_image_px(&m, x, y);
      if (inner)
        assert_int_equal(v, HC_FG);
      else if (!outer)
        assert_int_equal(v, HC_BG);
      else if (!in_actor(x, y))
        assert_int_equal(v, HC_BG); /* AGF only removes */
      else
        band_fg += v == HC_FG;
    }
  /* The actor's outer 2-px ring has 20 * 50 - 16 * 46 = 264 pixels; at
   * most the four 4x4 corner patches (64) may go. */
  assert_true(band_fg >= 264 - 64);
  hc_image_release(&m);
}

/* Without green filtering the shadow model must find the cast shadow. */
static void test_shadow_models_label_shadow(void **state) {
  (void)state;
  const hc_shadow_model models[] = {HC_SHADOW_RGB, HC_SHADOW_HSV,
                                    HC_SHADOW_C1C2C3, HC_SHADOW_NRGB};
  for (int i = 0; i < 4; i++) {
    hc_seg_config cfg;
    hc_seg_config_defaults(&cfg);
    cfg.green.mode = HC_GREEN_NONE;
    cfg.shadow.model = models[i];
    cfg.shadow.beta2 = 0.6f; /* hsv: V ratio of the shadow is 0.5 */
    cfg.shadow_label = 1;
    hc_image m;
    run(tu_cl(), &cfg, &m);
    expect_scene(&m, HC_SHADOW);
    hc_image_release(&m);
  }
}

/* Without a shadow model the shadow stays foreground; without the label
 * option removed shadow is written as background. */
static void test_shadow_off_and_label_off(void **state) {
  (void)state;
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  cfg.green.mode = HC_GREEN_NONE;
  cfg.shadow.model = HC_SHADOW_NONE;
  hc_image m;
  run(tu_cl(), &cfg, &m);
  expect_scene(&m, HC_FG);
  hc_image_release(&m);
  cfg.shadow.model = HC_SHADOW_RGB;
  run(tu_cl(), &cfg, &m);
  expect_scene(&m, HC_BG);
  hc_image_release(&m);
}

/* Without bgsub a frame starts as all foreground, written by the host
 * into the label that PoCL shares with the device. The new plane's zero
 * fill, still queued, used to land on it when the first device stage
 * (green) mapped the label, if nothing had synchronised the queue before
 * (the ground region's read does): an empty mask on OpenCL, a full one in
 * C. A purple frame on a green plate has no green screen and no shadow,
 * and the clean-up keeps a full mask full: all 255 on both paths. */
static void test_no_bgsub_starts_full(void **state) {
  (void)state;
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  cfg.bgsub.enabled = 0;
  cfg.ground.enabled = 0;
  /* 48 px wide: the device pitch equals the host stride, so the label is
   * shared (the scene's width is not a multiple of 8) */
  hc_image plate, frame, m;
  uint32_t seed = 3;
  assert_int_equal(hc_image_new(&plate, 48, 32, 3), HC_OK);
  assert_int_equal(hc_image_new(&frame, 48, 32, 3), HC_OK);
  assert_int_equal(hc_image_new(&m, 48, 32, 1), HC_OK);
  tu_fill(&plate, 40, 150, 50, 6, &seed);
  tu_fill(&frame, 90, 60, 120, 6, &seed);
  hc_cl *paths[2] = {NULL, tu_cl()};
  for (int k = 0; k < 2; k++) {
    hc_pipeline *pl;
    assert_int_equal(hc_pipeline_new(&pl, paths[k], 48, 32, &cfg), HC_OK);
    assert_int_equal(hc_pipeline_set_plate(pl, &plate), HC_OK);
    memset(m.data, 7, m.stride * 32);
    assert_int_equal(hc_pipeline_run(pl, &frame, &m), HC_OK);
    for (int y = 0; y < 32; y++)
      for (int x = 0; x < 48; x++)
        assert_int_equal(*hc_image_px(&m, x, y), HC_FG);
    hc_pipeline_release(pl);
  }
  hc_image_release(&plate);
  hc_image_release(&frame);
  hc_image_release(&m);
}

/* darktable/OpenCV practice: every configuration, both paths, same mask. */
static void test_cl_matches_ref(void **state) {
  (void)state;
  for (int g = 0; g < 3; g++)
    for (int s = 0; s < 10; s++) {
      hc_seg_config cfg;
      hc_seg_config_defaults(&cfg);
      cfg.green.mode = (hc_green_mode)g;
      cfg.shadow.model = (hc_shadow_model)(s % 5);
      cfg.edge.alpha = s < 5 ? 0 : 0.4f; /* the edge stage off and on */
      cfg.shadow_label = 1;
      hc_image a, b;
      run(NULL, &cfg, &a);
      run(tu_cl(), &cfg, &b);
      assert_int_equal(tu_mask_diff(&a, &b), 0);
      hc_image_release(&a);
      hc_image_release(&b);
    }
}

/* The debug capture marks what the green filter removed: in the default
 * run that is the half-lit floor (bgsub finds it, AGF calls it green) and
 * at most the actor's corner patches; nothing else. */
static void test_green_removed_capture(void **state) {
  (void)state;
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  hc_image plate, frame, mask;
  make_scene(&plate, &frame);
  hc_pipeline *pl;
  assert_int_equal(hc_pipeline_new(&pl, tu_cl(), W, H, &cfg), HC_OK);
  hc_pipeline_set_debug(pl, 1);
  assert_int_equal(hc_pipeline_set_plate(pl, &plate), HC_OK);
  assert_int_equal(hc_image_new(&mask, W, H, 1), HC_OK);
  assert_int_equal(hc_pipeline_run(pl, &frame, &mask), HC_OK);
  const hc_image *gr = hc_pipeline_green_removed(pl);
  assert_non_null(gr);
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      uint8_t v = *hc_image_px(gr, x, y);
      if (in_shadow(x, y))
        assert_int_equal(v, 255);
      else if (!in_actor(x, y))
        assert_int_equal(v, 0);
    }
  hc_pipeline_release(pl);
  hc_image_release(&plate);
  hc_image_release(&frame);
  hc_image_release(&mask);
}

static void test_rejects_bad_input(void **state) {
  (void)state;
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  hc_pipeline *pl;
  cfg.green.t = -1;
  assert_int_equal(hc_pipeline_new(&pl, NULL, W, H, &cfg), HC_E_INVAL);
  hc_seg_config_defaults(&cfg);
  assert_int_equal(hc_pipeline_new(&pl, NULL, W, H, &cfg), HC_OK);
  hc_image frame, mask;
  assert_int_equal(hc_image_new(&frame, W + 1, H, 4), HC_OK);
  assert_int_equal(hc_image_new(&mask, W, H, 1), HC_OK);
  /* No plate yet, then a frame of the wrong size. */
  assert_int_equal(hc_pipeline_run(pl, &frame, &mask), HC_E_INVAL);
  assert_int_equal(hc_pipeline_set_plate(pl, &frame), HC_E_SIZE);
  hc_image_release(&frame);
  hc_image_release(&mask);
  hc_pipeline_release(pl);
}

/* The scene's frame turned grey (R = G = B = its green) against the
 * colour plate is refused, naming why, on both paths and in frames in
 * flight; a grey plate takes grey frames: the actor (grey 60 on grey
 * ~150) is found. */
static void grey_frames(hc_cl *cl) {
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  cfg.green.mode = HC_GREEN_NONE;
  cfg.shadow.model = HC_SHADOW_NONE;
  hc_image plate, frame, mask;
  make_scene(&plate, &frame);
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      uint8_t *f = hc_image_px(&frame, x, y), *b = hc_image_px(&plate, x, y);
      f[0] = f[2] = f[1];
      b[0] = b[2] = b[1];
    }
  hc_image colour;
  make_scene(&colour, &mask);
  hc_image_release(&mask);
  assert_int_equal(hc_image_new(&mask, W, H, 1), HC_OK);
  hc_pipeline *pl;
  assert_int_equal(hc_pipeline_new(&pl, cl, W, H, &cfg), HC_OK);
  assert_int_equal(hc_pipeline_set_plate(pl, &colour), HC_OK);
  assert_int_equal(hc_pipeline_run(pl, &frame, &mask), HC_E_FORMAT);
  assert_non_null(strstr(hc_last_error(), "grey"));
  assert_int_equal(hc_pipeline_set_lanes(pl, 2), HC_OK);
  hc_image frames[2] = {frame, frame}, masks[2] = {mask, mask};
  hc_status st[2];
  assert_int_equal(hc_pipeline_run_many(pl, frames, masks, 2, st), HC_E_FORMAT);
  assert_int_equal(st[1], HC_E_FORMAT);
  assert_int_equal(hc_pipeline_set_plate(pl, &plate), HC_OK);
  assert_int_equal(hc_pipeline_run(pl, &frame, &mask), HC_OK);
  for (int y = 22; y < 68; y++)
    for (int x = 52; x < 68; x++)
      assert_int_equal(*hc_image_px(&mask, x, y), HC_FG);
  assert_int_equal(*hc_image_px(&mask, 10, 10), HC_BG);
  hc_pipeline_release(pl);
  hc_image_release(&colour);
  hc_image_release(&plate);
  hc_image_release(&frame);
  hc_image_release(&mask);
}

static void test_grey_frames(void **state) {
  (void)state;
  /* hc_image_is_grey by hand: a grey RGBA image (alpha free), the same
   * with only its last pixel's blue off by one, and a 1-channel one. */
  hc_image g, m;
  assert_int_equal(hc_image_new(&g, 5, 3, 4), HC_OK);
  for (int i = 0; i < 15; i++) {
    uint8_t *px = hc_image_px(&g, i % 5, i / 5);
    memset(px, 17 * i, 3);
    px[3] = (uint8_t)i;
  }
  assert_true(hc_image_is_grey(&g));
  hc_image_px(&g, 4, 2)[2]++;
  assert_false(hc_image_is_grey(&g));
  assert_int_equal(hc_image_new(&m, 5, 3, 1), HC_OK);
  assert_true(hc_image_is_grey(&m));
  hc_image_release(&g);
  hc_image_release(&m);
  grey_frames(tu_cl());
  grey_frames(NULL);
}

/* The frame as the device sees it: a page-aligned RGBA frame with rows of
 * exactly the device pitch is read in place (host-unified PoCL), one at an
 * odd address or with padded rows is copied; all three give the actor's
 * rectangle exactly, as the C path does, and none is written to. */
enum { VW = 128, VH = 64 };
static int in_block(int x, int y) {
  return x >= 40 && x < 72 && y >= 16 && y < 48;
}

/* The scene's pixels into a frame laid out with `stride` bytes per row at
 * `offset` bytes into `buf`. */
static hc_image frame_view(hc_image *buf, size_t stride, size_t offset,
                           const hc_image *plate) {
  hc_image f = {VW, VH, 4, stride, buf->data + offset};
  for (int y = 0; y < VH; y++)
    for (int x = 0; x < VW; x++) {
      uint8_t *d = hc_image_row(&f, y) + 4 * (size_t)x;
      memcpy(d, hc_image_px(plate, x, y), 4);
      if (in_block(x, y))
        d[0] = 200, d[1] = 60, d[2] = 60;
    }
  return f;
}

static void expect_block(const hc_image *m) {
  for (int y = 0; y < VH; y++)
    for (int x = 0; x < VW; x++)
      if (*hc_image_px(m, x, y) != (in_block(x, y) ? HC_FG : HC_BG))
        fail_msg("pixel (%d,%d) is %d", x, y, *hc_image_px(m, x, y));
}

static void run_view(hc_cl *cl, const hc_image *plate, const hc_image *f) {
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  cfg.green.mode = HC_GREEN_NONE;
  cfg.shadow.model = HC_SHADOW_NONE;
  hc_pipeline *pl;
  hc_image mask;
  assert_int_equal(hc_pipeline_new(&pl, cl, VW, VH, &cfg), HC_OK);
  assert_int_equal(hc_pipeline_set_plate(pl, plate), HC_OK);
  assert_int_equal(hc_image_new(&mask, VW, VH, 1), HC_OK);
  size_t bytes = f->stride * VH;
  uint8_t *copy = malloc(bytes);
  assert_non_null(copy);
  memcpy(copy, f->data, bytes);
  assert_int_equal(hc_pipeline_run(pl, f, &mask), HC_OK);
  assert_int_equal(hc_pipeline_uses_cl(pl), cl != NULL);
  assert_memory_equal(copy, f->data, bytes);
  expect_block(&mask);
  free(copy);
  hc_image_release(&mask);
  hc_pipeline_release(pl);
}

static void test_frame_in_place_or_copied(void **state) {
  (void)state;
  uint32_t seed = 77;
  hc_image plate, buf;
  assert_int_equal(hc_image_new(&plate, VW, VH, 4), HC_OK);
  tu_fill(&plate, 55, 150, 65, 3, &seed);
  /* room for the padded layout: rows of VW * 4 + 64 bytes */
  assert_int_equal(hc_image_new(&buf, VW + 16, VH + 1, 4), HC_OK);
  size_t tight = (size_t)VW * 4;
  const size_t stride[3] = {tight, tight, tight + 64}, offset[3] = {0, 4, 0};
  hc_cl *cl = tu_cl();
  for (int i = 0; i < 3; i++) {
    hc_image f = frame_view(&buf, stride[i], offset[i], &plate);
    /* Which path: only the tight, aligned frame becomes the device plane
     * (on a host-unified device). */
    hc_planes p;
    assert_int_equal(hc_planes_new(&p, cl, VW, VH), HC_OK);
    assert_int_equal(hc_planes_bind_frame(&p, &f), HC_OK);
    int in_place = i == 0 && hc_cl_host_unified(cl);
    assert_int_equal(p.frame_view != NULL, in_place);
    assert_int_equal(p.frame_d == p.frame_view, in_place);
    assert_non_null(p.frame_d);
    assert_int_equal(hc_planes_unbind_frame(&p), HC_OK);
    assert_null(p.frame_view);
    hc_planes_release(&p);
    run_view(cl, &plate, &f);
    run_view(NULL, &plate, &f);
  }
  hc_image_release(&plate);
  hc_image_release(&buf);
}

/* darktable's rule: an OpenCL failure in any stage falls back to the C
 * path for good, and the frame still comes out as the C path makes it
 * (the host frame plane, never needed before, is allocated then). */
static void test_fallback_to_c(void **state) {
  (void)state;
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  cfg.shadow_label = 1;
  cfg.edge.alpha = 0.4f;
  hc_image ref;
  run(NULL, &cfg, &ref);
  const char *stages[] = {"bgsub", "green", "shadow", "morph", "edge"};
  for (size_t i = 0; i < sizeof stages / sizeof stages[0]; i++) {
    hc_image plate, frame, mask;
    make_scene(&plate, &frame);
    hc_pipeline *pl;
    assert_int_equal(hc_pipeline_new(&pl, tu_cl(), W, H, &cfg), HC_OK);
    assert_int_equal(hc_pipeline_set_plate(pl, &plate), HC_OK);
    assert_int_equal(hc_image_new(&mask, W, H, 1), HC_OK);
    assert_int_equal(hc_pipeline_fail_next_cl(pl, stages[i]), HC_OK);
    assert_int_equal(hc_pipeline_run(pl, &frame, &mask), HC_OK);
    assert_false(hc_pipeline_uses_cl(pl));
    if (tu_mask_diff(&mask, &ref))
      fail_msg("after a failure in %s: %ld pixels differ from the C path",
               stages[i], tu_mask_diff(&mask, &ref));
    assert_int_equal(hc_pipeline_run(pl, &frame, &mask), HC_OK); /* again */
    assert_int_equal(tu_mask_diff(&mask, &ref), 0);
    hc_pipeline_release(pl);
    hc_image_release(&plate);
    hc_image_release(&frame);
    hc_image_release(&mask);
  }
  hc_pipeline *pl;
  assert_int_equal(hc_pipeline_new(&pl, tu_cl(), W, H, &cfg), HC_OK);
  assert_int_equal(hc_pipeline_fail_next_cl(pl, "sharpen"), HC_E_INVAL);
  hc_pipeline_release(pl);
  hc_image_release(&ref);
}

/* Device planes allocate the host frame only for the C path; before a
 * frame is set there, every C reference that reads it says so. */
static void test_c_path_needs_host_frame(void **state) {
  (void)state;
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  cfg.edge.alpha = 0.4f;
  hc_planes p;
  assert_int_equal(hc_planes_new(&p, tu_cl(), W, H), HC_OK);
  assert_null(p.frame.data);
#define NEEDS_FRAME(call)                                                      \
  do {                                                                         \
    assert_int_equal((call), HC_E_INVAL);                                      \
    assert_non_null(strstr(hc_last_error(), "host frame"));                    \
  } while (0)
  NEEDS_FRAME(hc_bgsub_ref(&p, &cfg.bgsub, NULL));
  NEEDS_FRAME(hc_green_ref(&p, &cfg.green));
  NEEDS_FRAME(hc_shadow_ref(&p, &cfg.shadow));
  NEEDS_FRAME(hc_cleanplate_ref(&p, &cfg.cleanplate));
  NEEDS_FRAME(hc_edge_ref(&p, &cfg.edge));
#undef NEEDS_FRAME
  /* The plate pass mask needs the plate alone. */
  uint8_t *bits = malloc(hc_planes_bytes(&p, 1) / 8);
  assert_non_null(bits);
  assert_int_equal(hc_green_plate_pass_ref(&p, 1.1f, 1.1f, bits), HC_OK);
  free(bits);
  hc_planes_release(&p);
}

/* The edge stage may split a blob or leave a small piece: it runs before
 * the components stage, whose area rules and keep-largest then hold on
 * the output. */
/* A big red block and an 8x8 one (64 pixels, under the default min-area
 * of 200) joined by a 2-pixel-wide bridge of pixels 20 % of the way from
 * the plate to the red (alpha 0.2), no opening (which would cut it) and
 * no closing. Without the edge stage the three are one blob and all stay;
 * with it (alpha > 0.4) the bridge, all outline, goes, and the small
 * block, now a blob of its own, must then meet the area rule: so the edge
 * stage has to run before the components stage. */
static void run_bridge(float edge_alpha, hc_image *m) {
  hc_image plate, frame;
  uint32_t seed = 5;
  assert_int_equal(hc_image_new(&plate, W, H, 4), HC_OK);
  tu_fill(&plate, 50, 150, 60, 0, &seed);
  assert_int_equal(hc_image_copy(&frame, &plate), HC_OK);
  tu_rect(&frame, 20, 20, 50, 60, 200, 60, 60); /* big: [20,50) x [20,60) */
  tu_rect(&frame, 62, 36, 70, 44, 200, 60, 60); /* small: [62,70) x [36,44) */
  /* the bridge [50,62) x [39,41): plate + 0.2 (red - plate) */
  tu_rect(&frame, 50, 39, 62, 41, 80, 132, 60);
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  cfg.green.mode = HC_GREEN_NONE;
  cfg.shadow.model = HC_SHADOW_NONE;
  cfg.edge.alpha = edge_alpha;
  cfg.morph.open_radius = cfg.morph.close_radius = 0;
  hc_pipeline *pl;
  assert_int_equal(hc_pipeline_new(&pl, tu_cl(), W, H, &cfg), HC_OK);
  assert_int_equal(hc_pipeline_set_plate(pl, &plate), HC_OK);
  assert_int_equal(hc_image_new(m, W, H, 1), HC_OK);
  assert_int_equal(hc_pipeline_run(pl, &frame, m), HC_OK);
  hc_pipeline_release(pl);
  hc_image_release(&plate);
  hc_image_release(&frame);
}

static long fg_in(const hc_image *m, int x0, int y0, int x1, int y1) {
  long n = 0;
  for (int y = y0; y < y1; y++)
    for (int x = x0; x < x1; x++)
      n += *hc_image_px(m, x, y) == HC_FG;
  return n;
}

static void test_edge_split_meets_area_rule(void **state) {
  (void)state;
  hc_image off, on;
  run_bridge(0, &off);
  run_bridge(0.4f, &on);
  assert_true(fg_in(&off, 50, 39, 62, 41) == 24);     /* the bridge is there */
  assert_true(fg_in(&off, 63, 37, 69, 43) == 36);     /* and the small block */
  assert_int_equal(fg_in(&on, 50, 30, W, 50), 0);     /* both gone */
  assert_true(fg_in(&on, 22, 22, 48, 58) == 26 * 36); /* the big one stays */
  hc_image_release(&off);
  hc_image_release(&on);
}

static void test_edge_before_components(void **state) {
  (void)state;
  const hc_stage *const *st;
  int n = hc_pipeline_stages(&st), edge = -1, comp = -1, morph = -1;
  for (int i = 0; i < n; i++) {
    if (st[i] == &hc_stage_edge)
      edge = i;
    if (st[i] == &hc_stage_components)
      comp = i;
    if (st[i] == &hc_stage_morph)
      morph = i;
  }
  assert_true(morph >= 0 && edge > morph && comp > edge);
}

/* ---- frames in flight ---------------------------------------------------- */

enum { NMOVE = 7 };
/* Frame k of a take: the plate with a red block [30 + 6k, 50 + 6k) x
 * [20, 70) (the actor walking right); `shade` shifts the room's green. */
static int in_mover(int k, int x, int y) {
  return x >= 30 + 6 * k && x < 50 + 6 * k && y >= 20 && y < 70;
}

static void make_take(hc_image *plate, hc_image frames[NMOVE], int shade) {
  uint32_t seed = 77u + (uint32_t)shade;
  assert_int_equal(hc_image_new(plate, W, H, 4), HC_OK);
  tu_fill(plate, 55, 150 + shade, 65, 3, &seed);
  for (int k = 0; k < NMOVE; k++) {
    assert_int_equal(hc_image_copy(&frames[k], plate), HC_OK);
    for (int y = 0; y < H; y++)
      for (int x = 0; x < W; x++)
        if (in_mover(k, x, y)) {
          uint8_t *p = hc_image_px(&frames[k], x, y);
          p[0] = 200, p[1] = 60, p[2] = 60;
        }
  }
}

/* The block's inside (2 px in from its outline, AGF's reach) is
 * foreground, everything 2 px or more outside it background. */
static void expect_mover(const hc_image *m, int k) {
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      int inner = in_mover(k, x - 2, y) && in_mover(k, x + 2, y) &&
                  in_mover(k, x, y - 2) && in_mover(k, x, y + 2);
      int near = in_mover(k, x - 1, y) || in_mover(k, x + 1, y) ||
                 in_mover(k, x, y - 1) || in_mover(k, x, y + 1);
      uint8_t v = *hc_image_px(m, x, y);
      if ((inner && v != HC_FG) || (!near && !in_mover(k, x, y) && v))
        fail_msg("frame %d: pixel (%d,%d) is %d", k, x, y, v);
    }
}

static void release_take(hc_image *plate, hc_image *frames, hc_image *masks) {
  hc_image_release(plate);
  for (int k = 0; k < NMOVE; k++) {
    hc_image_release(&frames[k]);
    hc_image_release(&masks[k]);
  }
}

/* Two takes in a row (the plate changes in between, while a lane made
 * for the first lives on), each segmented one frame at a time and then
 * with 2 and 3 frames in flight: the same masks, on the device and on the
 * C path, and each the block of its frame. */
static void lanes_match(hc_cl *cl) {
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  hc_pipeline *pl;
  assert_int_equal(hc_pipeline_new(&pl, cl, W, H, &cfg), HC_OK);
  for (int shade = 0; shade <= 20; shade += 20) {
    hc_image plate, frames[NMOVE], one[NMOVE], many[NMOVE];
    make_take(&plate, frames, shade);
    assert_int_equal(hc_pipeline_set_plate(pl, &plate), HC_OK);
    for (int k = 0; k < NMOVE; k++) {
      assert_int_equal(hc_image_new(&one[k], W, H, 1), HC_OK);
      assert_int_equal(hc_image_new(&many[k], W, H, 1), HC_OK);
      assert_int_equal(hc_pipeline_run(pl, &frames[k], &one[k]), HC_OK);
      expect_mover(&one[k], k);
    }
    for (int lanes = 2; lanes <= 3; lanes++) {
      /* Straight after the plate: its upload still queued, no plate
       * cache yet (hc_green_prepare and the finish in lanes_ready). */
      assert_int_equal(hc_pipeline_set_plate(pl, &plate), HC_OK);
      assert_int_equal(hc_pipeline_set_lanes(pl, lanes), HC_OK);
      assert_int_equal(hc_pipeline_lanes(pl), lanes);
      for (int k = 0; k < NMOVE; k++)
        memset(many[k].data, 7, many[k].stride * H);
      hc_status st[NMOVE];
      assert_int_equal(hc_pipeline_run_many(pl, frames, many, NMOVE, st),
                       HC_OK);
      for (int k = 0; k < NMOVE; k++) {
        assert_int_equal(st[k], HC_OK);
        if (tu_mask_diff(&many[k], &one[k]))
          fail_msg("%d in flight, frame %d: %ld pixels differ", lanes, k,
                   tu_mask_diff(&many[k], &one[k]));
      }
    }
    if (cl && shade) { /* the parent on the C path: its lanes follow */
      assert_int_equal(hc_pipeline_fail_next_cl(pl, "bgsub"), HC_OK);
      assert_int_equal(hc_pipeline_run(pl, &frames[0], &many[0]), HC_OK);
      assert_int_equal(hc_pipeline_run_many(pl, frames, many, NMOVE, NULL),
                       HC_OK);
      for (int k = 0; k < NMOVE; k++)
        assert_int_equal(tu_mask_diff(&many[k], &one[k]), 0);
    }
    release_take(&plate, frames, one); /* lane 1 lives on into take 2 */
    for (int k = 0; k < NMOVE; k++)
      hc_image_release(&many[k]);
  }
  assert_false(hc_pipeline_uses_cl(pl)); /* fell back above, or no device */
  hc_pipeline_release(pl);
}

/* A spread set after the lanes were made reaches them, and so does one
 * set back to all zero (the device reads the plane only while a byte is
 * nonzero). The movers are the plate at 60 % brightness, a difference of
 * about 0.2 (bin ~100): a spread of 255 everywhere hides them, zero shows
 * them again. Lanes and one frame at a time agree each time. */
static void test_spread_reaches_lanes(void **state) {
  (void)state;
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  cfg.green.mode = HC_GREEN_NONE;    /* a darker copy of the green plate */
  cfg.shadow.model = HC_SHADOW_NONE; /* and a shadow by every model */
  hc_pipeline *pl;
  assert_int_equal(hc_pipeline_new(&pl, tu_cl(), W, H, &cfg), HC_OK);
  hc_image plate, frames[NMOVE], one[NMOVE], many[NMOVE], spread;
  make_take(&plate, frames, 0);
  for (int k = 0; k < NMOVE; k++)
    for (int y = 0; y < H; y++)
      for (int x = 0; x < W; x++) {
        uint8_t *f = hc_image_px(&frames[k], x, y);
        const uint8_t *b = hc_image_px(&plate, x, y);
        for (int c = 0; c < 3; c++)
          f[c] = in_mover(k, x, y) ? (uint8_t)(b[c] * 6 / 10) : b[c];
      }
  assert_int_equal(hc_pipeline_set_plate(pl, &plate), HC_OK);
  assert_int_equal(hc_pipeline_set_lanes(pl, 2), HC_OK);
  assert_int_equal(hc_image_new(&spread, W, H, 1), HC_OK);
  for (int k = 0; k < NMOVE; k++) {
    assert_int_equal(hc_image_new(&one[k], W, H, 1), HC_OK);
    assert_int_equal(hc_image_new(&many[k], W, H, 1), HC_OK);
  }
  for (int pass = 0; pass < 3; pass++) {
    memset(spread.data, pass == 1 ? 255 : 0, spread.stride * H);
    /* the third pass clears it the other way: no plane at all */
    assert_int_equal(hc_pipeline_set_spread(pl, pass == 2 ? NULL : &spread),
                     HC_OK);
    assert_int_equal(hc_pipeline_run_many(pl, frames, many, NMOVE, NULL),
                     HC_OK);
    for (int k = 0; k < NMOVE; k++) {
      assert_int_equal(hc_pipeline_run(pl, &frames[k], &one[k]), HC_OK);
      assert_int_equal(tu_mask_diff(&many[k], &one[k]), 0);
      long fg = tu_count(&one[k], HC_FG);
      if (pass == 1 ? fg != 0 : fg < 16 * 46) /* the 20 x 50 block's inside */
        fail_msg("pass %d, frame %d: %ld foreground pixels", pass, k, fg);
    }
  }
  assert_true(hc_pipeline_uses_cl(pl));
  hc_pipeline_release(pl);
  release_take(&plate, frames, one);
  for (int k = 0; k < NMOVE; k++)
    hc_image_release(&many[k]);
  hc_image_release(&spread);
}

static void test_lanes_match_one_at_a_time(void **state) {
  (void)state;
  lanes_match(tu_cl());
  lanes_match(NULL);
}

/* Bad frames among good ones, in both lanes (frame 3 on the second
 * thread, 4 on the calling one): each status says what was wrong, the
 * call returns the earliest failure's, and every other frame is still
 * segmented. */
static void test_lanes_report_bad_frames(void **state) {
  (void)state;
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  hc_pipeline *pl;
  assert_int_equal(hc_pipeline_new(&pl, tu_cl(), W, H, &cfg), HC_OK);
  hc_image plate, frames[NMOVE], masks[NMOVE];
  make_take(&plate, frames, 0);
  assert_int_equal(hc_pipeline_set_plate(pl, &plate), HC_OK);
  hc_image_release(&frames[3]);
  assert_int_equal(hc_image_new(&frames[3], W - 1, H, 4), HC_OK);
  hc_image_release(&frames[4]);
  assert_int_equal(hc_image_new(&frames[4], W, H, 1), HC_OK);
  for (int k = 0; k < NMOVE; k++)
    assert_int_equal(hc_image_new(&masks[k], W, H, 1), HC_OK);
  assert_int_equal(hc_pipeline_set_lanes(pl, 2), HC_OK);
  hc_status st[NMOVE];
  assert_int_equal(hc_pipeline_run_many(pl, frames, masks, NMOVE, st),
                   HC_E_SIZE);
  assert_non_null(strstr(hc_last_error(), "120x91"));
  for (int k = 0; k < NMOVE; k++) {
    assert_int_equal(st[k], k == 3 ? HC_E_SIZE : k == 4 ? HC_E_FORMAT : HC_OK);
    if (k != 3 && k != 4)
      expect_mover(&masks[k], k);
  }
  assert_int_equal(hc_pipeline_run_many(pl, frames, masks, -1, NULL),
                   HC_E_INVAL);
  assert_int_equal(hc_pipeline_run_many(pl, frames, masks, 0, NULL), HC_OK);
  assert_int_equal(hc_pipeline_set_lanes(pl, 0), HC_E_INVAL);
  assert_int_equal(hc_pipeline_set_lanes(pl, HC_PIPELINE_MAX_LANES + 1),
                   HC_E_INVAL);
  assert_int_equal(hc_pipeline_lanes(pl), 2);
  hc_pipeline_release(pl);
  release_take(&plate, frames, masks);
}

/* A plate refused for its size changes nothing: with lanes that borrowed
 * the plate cache, the next frames in flight give the same masks. A plate
 * estimate that fails (a red frame: no screen to key) leaves no plate on
 * either path, so frames are refused instead of meeting a half-keyed
 * device plate; a new plate brings the same masks back. Under the
 * sanitizer build a lane reading a dropped cache shows as a
 * use-after-free. */
static void failed_plate_changes(hc_cl *cl) {
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  hc_pipeline *pl;
  assert_int_equal(hc_pipeline_new(&pl, cl, W, H, &cfg), HC_OK);
  hc_image plate, frames[NMOVE], first[NMOVE], again[NMOVE], small, red;
  make_take(&plate, frames, 0);
  for (int k = 0; k < NMOVE; k++) {
    assert_int_equal(hc_image_new(&first[k], W, H, 1), HC_OK);
    assert_int_equal(hc_image_new(&again[k], W, H, 1), HC_OK);
  }
  assert_int_equal(hc_pipeline_set_plate(pl, &plate), HC_OK);
  assert_int_equal(hc_pipeline_set_lanes(pl, 2), HC_OK);
  assert_int_equal(hc_pipeline_run_many(pl, frames, first, NMOVE, NULL), HC_OK);
  assert_int_equal(hc_image_new(&small, W - 1, H, 4), HC_OK);
  assert_int_equal(hc_pipeline_set_plate(pl, &small), HC_E_SIZE);
  assert_int_equal(hc_pipeline_run_many(pl, frames, again, NMOVE, NULL), HC_OK);
  for (int k = 0; k < NMOVE; k++)
    assert_int_equal(tu_mask_diff(&again[k], &first[k]), 0);
  uint32_t seed = 5;
  assert_int_equal(hc_image_new(&red, W, H, 4), HC_OK);
  tu_fill(&red, 200, 40, 40, 5, &seed);
  assert_int_equal(hc_pipeline_estimate_plate(pl, &red), HC_E_EMPTY);
  assert_int_equal(hc_pipeline_run(pl, &frames[0], &again[0]), HC_E_INVAL);
  hc_status st[NMOVE];
  assert_int_equal(hc_pipeline_run_many(pl, frames, again, NMOVE, st),
                   HC_E_INVAL);
  for (int k = 0; k < NMOVE; k++)
    assert_int_equal(st[k], HC_E_INVAL);
  assert_int_equal(hc_pipeline_set_plate(pl, &plate), HC_OK);
  assert_int_equal(hc_pipeline_run_many(pl, frames, again, NMOVE, NULL), HC_OK);
  for (int k = 0; k < NMOVE; k++)
    assert_int_equal(tu_mask_diff(&again[k], &first[k]), 0);
  assert_int_equal(hc_pipeline_uses_cl(pl), cl != NULL);
  hc_pipeline_release(pl);
  hc_image_release(&small);
  hc_image_release(&red);
  release_take(&plate, frames, first);
  for (int k = 0; k < NMOVE; k++)
    hc_image_release(&again[k]);
}

static void test_failed_plate_changes(void **state) {
  (void)state;
  failed_plate_changes(tu_cl());
  failed_plate_changes(NULL);
}

/* Tall, narrow frames: morphology's bit-plane rows are at least 256 px,
 * more scratch per pixel than a wide frame needs. The device path must
 * run them (not refuse them), one at a time and in a lane, with the C
 * path's masks: a 12 x 40 red block on a green plate, 8 x 2800 and
 * 40 x 3000. */
static void tall_frame(int w, int h) {
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  hc_image plate, frame[2], dev[2], ref;
  uint32_t seed = 11;
  assert_int_equal(hc_image_new(&plate, w, h, 4), HC_OK);
  tu_fill(&plate, 55, 150, 65, 3, &seed);
  for (int k = 0; k < 2; k++) {
    assert_int_equal(hc_image_copy(&frame[k], &plate), HC_OK);
    tu_rect(&frame[k], 0, h / 2 + 60 * k, w < 12 ? w : 12, h / 2 + 60 * k + 40,
            200, 60, 60);
    assert_int_equal(hc_image_new(&dev[k], w, h, 1), HC_OK);
  }
  assert_int_equal(hc_image_new(&ref, w, h, 1), HC_OK);
  hc_pipeline *pc, *pr;
  assert_int_equal(hc_pipeline_new(&pc, tu_cl(), w, h, &cfg), HC_OK);
  assert_int_equal(hc_pipeline_new(&pr, NULL, w, h, &cfg), HC_OK);
  assert_int_equal(hc_pipeline_set_plate(pc, &plate), HC_OK);
  assert_int_equal(hc_pipeline_set_plate(pr, &plate), HC_OK);
  assert_int_equal(hc_pipeline_set_lanes(pc, 2), HC_OK);
  assert_int_equal(hc_pipeline_run_many(pc, frame, dev, 2, NULL), HC_OK);
  assert_true(hc_pipeline_uses_cl(pc));
  for (int k = 0; k < 2; k++) {
    assert_int_equal(hc_pipeline_run(pr, &frame[k], &ref), HC_OK);
    assert_int_equal(tu_mask_diff(&dev[k], &ref), 0);
    assert_int_equal(*hc_image_px(&ref, 0, h / 2 + 60 * k + 20), HC_FG);
  }
  hc_pipeline_release(pc);
  hc_pipeline_release(pr);
  hc_image_release(&plate);
  hc_image_release(&ref);
  for (int k = 0; k < 2; k++) {
    hc_image_release(&frame[k]);
    hc_image_release(&dev[k]);
  }
}

static void test_tall_narrow_frames(void **state) {
  (void)state;
  tall_frame(8, 2800);
  tall_frame(40, 3000);
}

/* Lane planes read the lender's plate side and refuse to write it; a
 * lane needs a runtime of its own exactly when its lender has one; the
 * lane's device buffers are its runtime's, and all go with it. */
static void test_lane_planes_borrow(void **state) {
  (void)state;
  hc_planes owner, lane;
  assert_int_equal(hc_planes_new(&owner, tu_cl(), W, H), HC_OK);
  size_t owner_bytes = hc_cl_bytes_allocated(tu_cl());
  assert_int_equal(hc_planes_new_lane(&lane, &owner, NULL), HC_E_INVAL);
  assert_int_equal(hc_planes_new_lane(&lane, &owner, tu_cl()), HC_E_INVAL);
  hc_cl *sib;
  assert_int_equal(hc_cl_new_sibling(&sib, tu_cl()), HC_OK);
  assert_int_equal(hc_cl_bytes_allocated(sib), 0);
  assert_int_equal(hc_planes_new_lane(&lane, &owner, sib), HC_OK);
  assert_ptr_equal(lane.plate_d, owner.plate_d);
  assert_ptr_equal(lane.ground.data, owner.ground.data);
  /* scratch (the floor, at this size), aux and the block flags, plus the
   * label unless it is a view of host memory */
  size_t label = lane.label_shared ? 0 : hc_planes_bytes(&lane, 1);
  assert_int_equal(hc_cl_bytes_allocated(sib),
                   HC_PLANES_SCRATCH_MIN + HC_PLANES_AUX_BYTES +
                       hc_planes_flag_bytes(&lane) + label);
  assert_int_equal(hc_cl_bytes_allocated(tu_cl()), owner_bytes);
  hc_image plate;
  assert_int_equal(hc_image_new(&plate, W, H, 4), HC_OK);
  assert_int_equal(hc_planes_set_plate(&lane, &plate), HC_E_INVAL);
  assert_int_equal(hc_planes_set_spread(&lane, &lane.label), HC_E_INVAL);
  assert_int_equal(hc_planes_set_ground(&lane, &lane.label), HC_E_INVAL);
  assert_int_equal(hc_planes_fetch_plate(&lane), HC_E_INVAL);
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  assert_int_equal(hc_ground_cl(&lane, &cfg.ground), HC_E_INVAL);
  assert_int_equal(hc_cleanplate_cl(&lane, &cfg.cleanplate), HC_E_INVAL);
  hc_planes_release(&lane);
  assert_int_equal(hc_cl_bytes_allocated(sib), 0);
  hc_cl_release(sib);
  assert_int_equal(hc_cl_bytes_allocated(tu_cl()), owner_bytes);
  assert_int_equal(hc_planes_set_plate(&owner, &plate), HC_OK);
  hc_planes_release(&owner);
  hc_image_release(&plate);
}

/* Calls recorded for stage `name` in the pipeline's times; -1: no row. */
static int calls_of(const hc_pipeline *pl, const char *name) {
  const hc_stage_time *t;
  int n = hc_pipeline_times(pl, &t);
  for (int i = 0; i < n; i++)
    if (t[i].stage && !strcmp(t[i].stage, name))
      return t[i].calls;
  return -1;
}

/* The profile (--times) has rows for the plate side too: the ground
 * region once per plate, the clean-plate estimate once per frame. */
static void test_times_plate_side(void **state) {
  (void)state;
  hc_image plate, frame, mask;
  make_scene(&plate, &frame);
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  hc_pipeline *pl;
  assert_int_equal(hc_pipeline_new(&pl, NULL, W, H, &cfg), HC_OK);
  hc_pipeline_set_profile(pl, 1);
  assert_int_equal(hc_pipeline_set_plate(pl, &plate), HC_OK);
  assert_int_equal(calls_of(pl, "ground"), 1);
  assert_int_equal(calls_of(pl, "cleanplate"), 0);
  assert_int_equal(hc_image_new(&mask, W, H, 1), HC_OK);
  for (int i = 0; i < 2; i++) {
    assert_int_equal(hc_pipeline_estimate_plate(pl, &frame), HC_OK);
    assert_int_equal(hc_pipeline_run(pl, &frame, &mask), HC_OK);
  }
  assert_int_equal(calls_of(pl, "cleanplate"), 2);
  assert_int_equal(calls_of(pl, "ground"), 3);
  assert_int_equal(calls_of(pl, "bgsub"), 2);
  hc_pipeline_release(pl);
  hc_image_release(&plate);
  hc_image_release(&frame);
  hc_image_release(&mask);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_defaults_give_actor),
      cmocka_unit_test(test_shadow_models_label_shadow),
      cmocka_unit_test(test_shadow_off_and_label_off),
      cmocka_unit_test(test_no_bgsub_starts_full),
      cmocka_unit_test(test_cl_matches_ref),
      cmocka_unit_test(test_green_removed_capture),
      cmocka_unit_test(test_rejects_bad_input),
      cmocka_unit_test(test_grey_frames),
      cmocka_unit_test(test_frame_in_place_or_copied),
      cmocka_unit_test(test_c_path_needs_host_frame),
      cmocka_unit_test(test_fallback_to_c),
      cmocka_unit_test(test_edge_before_components),
      cmocka_unit_test(test_edge_split_meets_area_rule),
      cmocka_unit_test(test_lanes_match_one_at_a_time),
      cmocka_unit_test(test_spread_reaches_lanes),
      cmocka_unit_test(test_lanes_report_bad_frames),
      cmocka_unit_test(test_lane_planes_borrow),
      cmocka_unit_test(test_failed_plate_changes),
      cmocka_unit_test(test_tall_narrow_frames),
      cmocka_unit_test(test_times_plate_side),
  };
  return cmocka_run_group_tests(tests, NULL, tu_cl_teardown);
}
