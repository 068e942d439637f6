/* Morphological clean-up and component filtering: hand-drawn masks with
 * hand-derived results, the OpenCL path against the C reference, and the
 * run-length component filter against a plain breadth-first oracle. */
#include "testutil.h"

#include <string.h>

#include "../src/core/timing.h"
#include "../src/seg/morph.h"

/* Masks drawn as text: '#' foreground 255, 's' shadow 50, '.' background. */
static uint8_t art_value(char c) {
  return c == '#' ? HC_FG : (c == 's' ? HC_SHADOW : HC_BG);
}

static void art_planes(hc_planes *p, hc_cl *cl, const char *const *rows,
                       int h) {
  int w = (int)strlen(rows[0]);
  hc_image m;
  assert_int_equal(hc_image_new(&m, w, h, 1), HC_OK);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++)
      *hc_image_px(&m, x, y) = art_value(rows[y][x]);
  assert_int_equal(hc_planes_new(p, cl, w, h), HC_OK);
  assert_int_equal(hc_planes_set_label(p, &m), HC_OK);
  hc_image_release(&m);
}

static void check_art(const hc_planes *p, const char *const *rows) {
  for (int y = 0; y < p->height; y++)
    for (int x = 0; x < p->width; x++)
      if (*hc_image_px(&p->label, x, y) != art_value(rows[y][x]))
        fail_msg("pixel (%d, %d) is %d, expected '%c'", x, y,
                 *hc_image_px(&p->label, x, y), rows[y][x]);
}

/* Morphology on both paths must give the expected drawing. */
static void morph_case(const char *const *in, const char *const *out, int h,
                       int open_r, int close_r) {
  hc_morph_params m = {1, open_r, close_r, 0, 0, 0};
  for (int cl = 0; cl < 2; cl++) {
    hc_planes p;
    art_planes(&p, cl ? tu_cl() : NULL, in, h);
    if (cl) {
      assert_int_equal(hc_morph_cl(&p, &m), HC_OK);
      assert_int_equal(hc_planes_fetch_label(&p), HC_OK);
    } else {
      assert_int_equal(hc_morph_ref(&p, &m), HC_OK);
    }
    check_art(&p, out);
    hc_planes_release(&p);
  }
}

/* clang-format off */
static const char *const blank9[] = {
    "...........",
    "...........",
    "...........",
    "...........",
    "...........",
    "...........",
    "...........",
    "...........",
    "...........",
};
/* clang-format on */

/* A lone pixel has no 3x3 square inside it: erosion removes it and there
 * is nothing left to dilate. It was 255, not 50, so it becomes 0. */
static void test_isolated_pixel(void **state) {
  (void)state;
  /* clang-format off */
  static const char *const in[] = {
      "...........",
      "...........",
      "...........",
      "...........",
      ".....#.....",
      "...........",
      "...........",
      "...........",
      "...........",
  };
  /* clang-format on */
  morph_case(in, blank9, 9, 1, 0);
  morph_case(in, blank9, 9, 1, 1);
}

/* A 3x3 block erodes to its centre and dilates back; closing it dilates to
 * 5x5 and erodes back: unchanged either way. A 2x2 block does not survive
 * the opening. */
static void test_block_kept(void **state) {
  (void)state;
  /* clang-format off */
  static const char *const in[] = {
      "...........",
      "...........",
      "...........",
      "....###....",
      "....###....",
      "....###....",
      "...........",
      ".##........",
      ".##........",
  };
  static const char *const out[] = {
      "...........",
      "...........",
      "...........",
      "....###....",
      "....###....",
      "....###....",
      "...........",
      "...........",
      "...........",
  };
  /* clang-format on */
  morph_case(in, out, 9, 1, 1);
}

/* Two 3x4 blocks with a 1-pixel gap (x = 5): they survive the opening; the
 * closing dilates them to one x 1..9, y 2..7 rectangle and erodes that to
 * x 2..8, y 3..6: the gap is closed. The shadow pixel in the gap becomes
 * foreground, the one far away stays 50. */
static void test_gap_closed(void **state) {
  (void)state;
  /* clang-format off */
  static const char *const in[] = {
      "s............",
      ".............",
      ".............",
      "..###.###....",
      "..###s###....",
      "..###.###....",
      "..###.###....",
      ".............",
      ".............",
  };
  static const char *const out[] = {
      "s............",
      ".............",
      ".............",
      "..#######....",
      "..#######....",
      "..#######....",
      "..#######....",
      ".............",
      ".............",
  };
  /* clang-format on */
  morph_case(in, out, 9, 1, 1);
  morph_case(in, out, 9, 0, 1);
}

/* The border rule: pixels outside the image are ignored by both
 * operations (the window is cut at the border). */
static void test_border_rule(void **state) {
  (void)state;
  /* clang-format off */
  static const char *const full[] = {
      "#########",
      "#########",
      "#########",
      "#########",
      "#########",
      "#########",
      "#########",
  };
  static const char *const ring[] = {
      ".........",
      ".#######.",
      ".#######.",
      ".#######.",
      ".#######.",
      ".#######.",
      ".........",
  };
  /* clang-format on */
  /* Outside is ignored: a full frame survives opening and closing, and a
   * silhouette cut by the border keeps its border pixels. */
  morph_case(full, full, 7, 1, 0);
  morph_case(full, full, 7, 0, 1);
  morph_case(full, full, 7, 1, 1);
  /* A one-pixel gap between a silhouette and the border is closed like any
   * other gap: the dilation fills the ring, and the erosion, seeing no
   * background outside, keeps it. */
  morph_case(ring, full, 7, 0, 1);
  /* Opening the ring's block keeps it (its 3x3 squares fit inside). */
  morph_case(ring, ring, 7, 1, 0);
  static const char *const edge[] = {
      "###......", "###......", "###......", "###......",
      "###......", ".........", ".........",
  };
  /* A 3-wide bar on the left edge survives an opening of radius 1 (its
   * 3x3 squares fit, cut at the border) and a closing of radius 1. */
  morph_case(edge, edge, 7, 1, 1);
}

/* Both radii 0: the label is left exactly as it was. */
static void test_radii_zero(void **state) {
  (void)state;
  /* clang-format off */
  static const char *const in[] = {
      "s..#.......",
      "...........",
      "...........",
      "...........",
      ".....#.....",
      "........ss.",
      "...........",
      "...........",
      "..........#",
  };
  /* clang-format on */
  morph_case(in, in, 9, 0, 0);
}

static void test_bad_radius(void **state) {
  (void)state;
  hc_morph_params bad[3] = {
      {1, -1, 1, 0, 0, 0}, {1, 1, 16, 0, 0, 0}, {1, 16, 0, 0, 0, 0}};
  for (int i = 0; i < 3; i++) {
    hc_planes p;
    art_planes(&p, tu_cl(), blank9, 9);
    assert_int_equal(hc_morph_ref(&p, &bad[i]), HC_E_INVAL);
    assert_int_equal(hc_morph_cl(&p, &bad[i]), HC_E_INVAL);
    /* The label upload is asynchronous and nothing above waited for it. */
    assert_int_equal(hc_cl_finish(tu_cl()), HC_OK);
    hc_planes_release(&p);
  }
}

/* Random rectangles, salt and shadow blobs. */
static void random_label(hc_image *m, uint32_t *seed, int nrect) {
  int w = m->width, h = m->height;
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      int r = tu_randi(seed, 0, 99);
      *hc_image_px(m, x, y) = r < 6 ? HC_FG : (r < 9 ? HC_SHADOW : HC_BG);
    }
  for (int i = 0; i < nrect; i++) {
    int x0 = tu_randi(seed, 0, w - 1), y0 = tu_randi(seed, 0, h - 1);
    int x1 = x0 + tu_randi(seed, 1, 25), y1 = y0 + tu_randi(seed, 1, 25);
    int v = tu_randi(seed, 0, 3) ? HC_FG
                                 : (tu_randi(seed, 0, 1) ? HC_SHADOW : HC_BG);
    tu_rect(m, x0, y0, x1 < w ? x1 : w, y1 < h ? y1 : h, v, 0, 0);
  }
}

/* Both paths on label m must give the same mask. */
static void compare_morph_on(const hc_image *m, int open_r, int close_r) {
  hc_planes pr, pc;
  assert_int_equal(hc_planes_new(&pr, NULL, m->width, m->height), HC_OK);
  assert_int_equal(hc_planes_new(&pc, tu_cl(), m->width, m->height), HC_OK);
  assert_int_equal(hc_planes_set_label(&pr, m), HC_OK);
  assert_int_equal(hc_planes_set_label(&pc, m), HC_OK);
  hc_morph_params prm = {1, open_r, close_r, 0, 0, 0};
  assert_int_equal(hc_morph_ref(&pr, &prm), HC_OK);
  assert_int_equal(hc_morph_cl(&pc, &prm), HC_OK);
  assert_int_equal(hc_planes_fetch_label(&pc), HC_OK);
  assert_int_equal(tu_mask_diff(&pr.label, &pc.label), 0);
  hc_planes_release(&pr);
  hc_planes_release(&pc);
}

static void compare_morph(int w, int h, int open_r, int close_r,
                          uint32_t seed) {
  hc_image m;
  assert_int_equal(hc_image_new(&m, w, h, 1), HC_OK);
  random_label(&m, &seed, w * h / 300 + 2);
  compare_morph_on(&m, open_r, close_r);
  hc_image_release(&m);
}

/* Slanted foreground stripes 1..16 pixels wide with gaps of 1..16 (both
 * change from row to row), salted with shadow: edges at every x, so every
 * word and work-item boundary meets foreground on one side only. */
static void compare_stripes(int w, int h, int open_r, int close_r) {
  hc_image m;
  assert_int_equal(hc_image_new(&m, w, h, 1), HC_OK);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      int on = 1 + y % 16, period = on + 1 + (y / 3) % 16;
      int fg = (x + 5 * y) % period < on;
      *hc_image_px(&m, x, y) =
          fg ? HC_FG : ((x * 7 + y) % 5 == 0 ? HC_SHADOW : HC_BG);
    }
  compare_morph_on(&m, open_r, close_r);
  hc_image_release(&m);
}

static void test_morph_cl_matches_ref(void **state) {
  (void)state;
  compare_morph(37, 23, 1, 1, 1);
  compare_morph(203, 97, 1, 1, 2);
  compare_morph(203, 97, 2, 3, 3);
  compare_morph(203, 97, 0, 2, 4);
  compare_morph(203, 97, 3, 0, 5);
  compare_morph(203, 97, 9, 15, 6);
  compare_morph(64, 40, 15, 15, 7);
  compare_morph(1, 1, 1, 1, 8);
  compare_morph(9, 200, 2, 1, 9);
  compare_morph(200, 3, 1, 2, 10);
}

/* The OpenCL path works on 64-pixel words: these 70-wide cases put the
 * action on the boundary between pixel 63 (word 0) and 64 (word 1), next
 * to the last word's 6 pixels. A 2-pixel gap at x = 63..64 between two
 * 3-row bars is closed by a radius-1 closing (dilation fills 63 from 62
 * and 64 from 65; erosion keeps them, their 3x3 windows now all
 * foreground); the right bar touches the border and keeps its x = 69 (the
 * outside is ignored). The shadow pixel in the gap becomes 255, the one at
 * (64, 0) stays 50. Both bars are 3 rows tall, so the opening keeps them. */
static void test_word_boundary_gap(void **state) {
  (void)state;
  /* clang-format off */
  static const char *const gap2[] = {
      "................................................................s.....",
      "......................................................................",
      "........................................................#######..#####",
      "........................................................#######s.#####",
      "........................................................#######..#####",
      "......................................................................",
      "......................................................................",
  };
  static const char *const gap2_out[] = {
      "................................................................s.....",
      "......................................................................",
      "........................................................##############",
      "........................................................##############",
      "........................................................##############",
      "......................................................................",
      "......................................................................",
  };
  /* A 3-pixel gap (x = 63..65) is not closed: 64 has no foreground
   * neighbour in its row, so it stays background after the dilation, and
   * the erosion takes 63 and 65 back. */
  static const char *const gap3[] = {
      "......................................................................",
      "......................................................................",
      "........................................................#######...####",
      "........................................................#######...####",
      "........................................................#######...####",
      "......................................................................",
      "......................................................................",
  };
  /* clang-format on */
  morph_case(gap2, gap2_out, 7, 0, 1);
  morph_case(gap2, gap2_out, 7, 1, 1);
  morph_case(gap3, gap3, 7, 0, 1);
  morph_case(gap3, gap3, 7, 1, 1);
}

/* Opening across the word boundary: the 3x3 block at x = 62..64 erodes to
 * its centre (63, 3) and dilates back; the 2x2 block at x = 63..64, rows
 * 6..7, holds no 3x3 window and goes. A closing then dilates the block to
 * 5x5 and erodes it back (row 0 and x = 60 are background inside the
 * image, so nothing is left over). */
static void test_word_boundary_opening(void **state) {
  (void)state;
  /* clang-format off */
  static const char *const blocks[] = {
      "......................................................................",
      "......................................................................",
      "..............................................................###.....",
      "..............................................................###.....",
      "..............................................................###.....",
      "......................................................................",
      "...............................................................##.....",
      "...............................................................##.....",
      "......................................................................",
  };
  static const char *const blocks_out[] = {
      "......................................................................",
      "......................................................................",
      "..............................................................###.....",
      "..............................................................###.....",
      "..............................................................###.....",
      "......................................................................",
      "......................................................................",
      "......................................................................",
      "......................................................................",
  };
  /* clang-format on */
  morph_case(blocks, blocks_out, 9, 1, 0);
  morph_case(blocks, blocks_out, 9, 1, 1);
}

/* Every window cut at the border holds only foreground in a full image, so
 * any opening and closing leave it full, however the width splits into
 * words (1, 64, 65 and 257 pixels: one word, exactly one, one plus one
 * pixel, four words plus a pixel in a second work-item). An image with no
 * foreground keeps its shadow pixels and stays without foreground. */
static void test_full_and_empty(void **state) {
  (void)state;
  static const int widths[] = {1, 64, 65, 257};
  for (int i = 0; i < 4; i++)
    for (int r = 0; r <= HC_MORPH_MAX_RADIUS; r += 5) {
      hc_morph_params m = {1, r, HC_MORPH_MAX_RADIUS - r, 0, 0, 0};
      for (int fill = 0; fill < 2; fill++) {
        hc_image in;
        assert_int_equal(hc_image_new(&in, widths[i], 9, 1), HC_OK);
        for (int y = 0; y < 9; y++)
          for (int x = 0; x < widths[i]; x++)
            *hc_image_px(&in, x, y) =
                fill ? HC_FG : ((x + y) % 3 ? HC_BG : HC_SHADOW);
        hc_planes p;
        assert_int_equal(hc_planes_new(&p, tu_cl(), widths[i], 9), HC_OK);
        assert_int_equal(hc_planes_set_label(&p, &in), HC_OK);
        assert_int_equal(hc_morph_cl(&p, &m), HC_OK);
        assert_int_equal(hc_planes_fetch_label(&p), HC_OK);
        assert_int_equal(tu_mask_diff(&p.label, &in), 0);
        hc_planes_release(&p);
        hc_image_release(&in);
      }
    }
}

/* Every radius the parameters allow, on widths that are no multiple of 8
 * or 64, and on sizes around the 64-pixel words and the 256-pixel
 * work-items of the OpenCL path; random labels and stripes. */
/* The last operation writes only the 64-pixel words that change: a lone
 * foreground pixel, in each of the four words of a work-item in turn (and
 * in the next work-item), is the only change an opening makes to a mask
 * that is otherwise background, shadow and a 5x5 block. Opening (r = 1)
 * removes the pixel and keeps the block and the shadow, on both paths. */
static void test_morph_single_word_changes(void **state) {
  (void)state;
  const int xs[] = {10, 70, 140, 200, 300, 511};
  for (int k = 0; k < 6; k++)
    for (int cl = 0; cl < 2; cl++) {
      hc_image m;
      assert_int_equal(hc_image_new(&m, 512, 9, 1), HC_OK);
      memset(m.data, HC_BG, m.stride * 9);
      *hc_image_px(&m, 33, 1) = HC_SHADOW;
      for (int y = 2; y < 7; y++)
        for (int x = 400; x < 405; x++)
          *hc_image_px(&m, x, y) = HC_FG;
      *hc_image_px(&m, xs[k], 4) = HC_FG;
      hc_planes p;
      assert_int_equal(hc_planes_new(&p, cl ? tu_cl() : NULL, 512, 9), HC_OK);
      assert_int_equal(hc_planes_set_label(&p, &m), HC_OK);
      hc_morph_params mp = {1, 1, 0, 0, 0, 0};
      if (cl) {
        assert_int_equal(hc_morph_cl(&p, &mp), HC_OK);
        assert_int_equal(hc_planes_fetch_label(&p), HC_OK);
      } else {
        assert_int_equal(hc_morph_ref(&p, &mp), HC_OK);
      }
      *hc_image_px(&m, xs[k], 4) = HC_BG; /* what the opening must give */
      if (tu_mask_diff(&p.label, &m))
        fail_msg("%s, pixel at x = %d: %ld pixels wrong", cl ? "OpenCL" : "C",
                 xs[k], tu_mask_diff(&p.label, &m));
      hc_planes_release(&p);
      hc_image_release(&m);
    }
}

static void test_morph_cl_all_radii(void **state) {
  (void)state;
  for (int r = 0; r <= HC_MORPH_MAX_RADIUS; r++) {
    compare_morph(130, 41, r, HC_MORPH_MAX_RADIUS - r, 100 + (uint32_t)r);
    compare_morph(67, 29, r, r, 200 + (uint32_t)r);
  }
  static const int sizes[][2] = {{1, 37},  {37, 1},  {63, 20},  {64, 20},
                                 {65, 20}, {255, 9}, {256, 9},  {257, 9},
                                 {513, 7}, {1, 2},   {300, 31}, {2, 1}};
  static const int radii[][2] = {{1, 1}, {15, 15}, {9, 2}, {0, 12}, {14, 0}};
  for (int i = 0; i < 12; i++)
    for (int j = 0; j < 5; j++)
      compare_morph(sizes[i][0], sizes[i][1], radii[j][0], radii[j][1],
                    (uint32_t)(300 + 5 * i + j));
  for (int r = 0; r <= HC_MORPH_MAX_RADIUS; r++) {
    compare_stripes(520, 40, r, HC_MORPH_MAX_RADIUS - r);
    compare_stripes(253, 37, r, r);
  }
}

/* ---- components ------------------------------------------------------- */

static void comp_case(const char *const *in, const char *const *out, int h,
                      int min_area, int hole_area, int keep) {
  hc_morph_params m = {1, 0, 0, hole_area, min_area, keep};
  hc_planes p;
  art_planes(&p, NULL, in, h);
  assert_int_equal(hc_components_ref(&p, &m), HC_OK);
  check_art(&p, out);
  hc_planes_release(&p);
}

/* Hole of 5 x 2 = 10 pixels: filled when hole_area is 11 (10 < 11), kept
 * when it is 10. The ring itself (28 - 10 = 18 pixels) stays. */
static void test_hole_area(void **state) {
  (void)state;
  /* clang-format off */
  static const char *const in[] = {
      ".............",
      ".............",
      "..#######....",
      "..#.....#....",
      "..#.....#....",
      "..#######....",
      ".............",
  };
  static const char *const filled[] = {
      ".............",
      ".............",
      "..#######....",
      "..#######....",
      "..#######....",
      "..#######....",
      ".............",
  };
  /* clang-format on */
  comp_case(in, filled, 7, 0, 11, 0);
  comp_case(in, in, 7, 0, 10, 0);
}

/* A background region reaching the top border is no hole, however large
 * hole_area is. One whose only way out is diagonal still is a hole, since
 * holes are 4-connected: the missing ring corner at (9, 4) touches the
 * inner 3x3 only at its corner (10, 5). */
static void test_border_and_diagonal_holes(void **state) {
  (void)state;
  /* clang-format off */
  static const char *const in[] = {
      "...#...#.......",
      "...#...#.......",
      "...#####.......",
      "...............",
      "..........####.",
      ".........#...#.",
      ".........#...#.",
      ".........#...#.",
      ".........#####.",
  };
  static const char *const out[] = {
      "...#...#.......",
      "...#...#.......",
      "...#####.......",
      "...............",
      "..........####.",
      ".........#####.",
      ".........#####.",
      ".........#####.",
      ".........#####.",
  };
  /* clang-format on */
  comp_case(in, out, 9, 0, 1000, 0);
}

/* Plus sign of 5 pixels removed with min_area 6, 2x3 block of 6 kept; two
 * 2x2 blocks meeting at a corner are one 8-connected component of 8. */
static void test_small_components(void **state) {
  (void)state;
  /* clang-format off */
  static const char *const in[] = {
      "..#.......##..",
      ".###......##..",
      "..#.......##..",
      "..............",
      "...##.........",
      "...##.........",
      ".....##.......",
      ".....##.......",
  };
  static const char *const out[] = {
      "..........##..",
      "..........##..",
      "..........##..",
      "..............",
      "...##.........",
      "...##.........",
      ".....##.......",
      ".....##.......",
  };
  /* clang-format on */
  comp_case(in, out, 8, 6, 0, 0);
  comp_case(in, in, 8, 5, 0, 0);
}

/* Components of 30 (5x6), 20 (4x5) and 12 (3x4): keep_largest 1 keeps the
 * 30, 2 keeps the 30 and the 20. */
static void test_keep_largest(void **state) {
  (void)state;
  /* clang-format off */
  static const char *const in[] = {
      "#####..####.....",
      "#####..####..###",
      "#####..####..###",
      "#####..####..###",
      "#####..####..###",
      "#####...........",
  };
  static const char *const one[] = {
      "#####...........",
      "#####...........",
      "#####...........",
      "#####...........",
      "#####...........",
      "#####...........",
  };
  static const char *const two[] = {
      "#####..####.....",
      "#####..####.....",
      "#####..####.....",
      "#####..####.....",
      "#####..####.....",
      "#####...........",
  };
  /* clang-format on */
  comp_case(in, one, 6, 0, 0, 1);
  comp_case(in, two, 6, 0, 0, 2);
  comp_case(in, in, 6, 0, 0, 3);
  /* A tie keeps the component met first in raster order. */
  /* clang-format off */
  static const char *const tie[] = {
      "....##",
      "##..##",
      "##....",
  };
  static const char *const tie1[] = {
      "....##",
      "....##",
      "......",
  };
  /* clang-format on */
  comp_case(tie, tie1, 3, 0, 0, 1);
}

/* Shadow pixels are not foreground: they do not count in a component's
 * area (the 4-pixel block with 4 shadow neighbours goes with min_area 5,
 * the shadow stays), and a hole made of shadow is filled. */
static void test_shadow_pixels(void **state) {
  (void)state;
  /* clang-format off */
  static const char *const in[] = {
      "ss.......s",
      "##.#####..",
      "##.#sss#..",
      "ss.#s.s#..",
      "...#####..",
  };
  static const char *const out[] = {
      "ss.......s",
      "...#####..",
      "...#####..",
      "ss.#####..",
      "...#####..",
  };
  /* clang-format on */
  comp_case(in, out, 5, 5, 100, 0);
}

/* Removal comes first: the speck inside the 5x5 hole goes (min_area 2), so
 * the hole has 25 pixels and hole_area 25 does not fill it. */
static void test_order(void **state) {
  (void)state;
  /* clang-format off */
  static const char *const in[] = {
      "#######",
      "#.....#",
      "#.....#",
      "#..#..#",
      "#.....#",
      "#.....#",
      "#######",
  };
  static const char *const out[] = {
      "#######",
      "#.....#",
      "#.....#",
      "#.....#",
      "#.....#",
      "#.....#",
      "#######",
  };
  /* clang-format on */
  comp_case(in, out, 7, 2, 25, 0);
}

/* Filling a hole joins what it separated, and keep_largest counts the
 * joined component: the 7x7 ring (24) with its 1-px wide annulus (16)
 * is 40 pixels, less than the 6x7 block (42), but the annulus also joins
 * the inner 3x3 (9), so the filled square has 49 and wins. Two 3x3 blocks
 * meeting only at a corner are one 8-connected component of 18, more than
 * the 4x4 (16) on the right. */
static void test_fill_joins_for_keep(void **state) {
  (void)state;
  /* clang-format off */
  static const char *const ring[] = {
      "#######..######",
      "#.....#..######",
      "#.###.#..######",
      "#.###.#..######",
      "#.###.#..######",
      "#.....#..######",
      "#######..######",
      "...............",
  };
  static const char *const square[] = {
      "#######........",
      "#######........",
      "#######........",
      "#######........",
      "#######........",
      "#######........",
      "#######........",
      "...............",
  };
  static const char *const corner[] = {
      "###.......####.",
      "###.......####.",
      "###.......####.",
      "...###....####.",
      "...###.........",
      "...###.........",
  };
  static const char *const corner_kept[] = {
      "###............",
      "###............",
      "###............",
      "...###.........",
      "...###.........",
      "...###.........",
  };
  /* clang-format on */
  comp_case(ring, square, 8, 0, 100, 1);
  comp_case(corner, corner_kept, 6, 0, 0, 1);
  comp_case(corner, corner_kept, 6, 17, 100, 1); /* 16 < 17 goes anyway */
}

static void test_comp_bad_params(void **state) {
  (void)state;
  hc_morph_params bad[3] = {
      {1, 1, 1, -1, 0, 0}, {1, 1, 1, 0, -1, 0}, {1, 1, 1, 0, 0, -1}};
  for (int i = 0; i < 3; i++) {
    hc_planes p;
    art_planes(&p, NULL, blank9, 9);
    assert_int_equal(hc_components_ref(&p, &bad[i]), HC_E_INVAL);
    hc_planes_release(&p);
  }
}

/* Oracle: breadth-first labelling over pixels, explicit queue. */
static int oracle_fill(hc_image *m, int32_t *id, int32_t *q, int x, int y,
                       int fg, int eight, int label, int *border) {
  int w = m->width, h = m->height, head = 0, tail = 0;
  id[y * w + x] = label;
  q[tail++] = y * w + x;
  *border = 0;
  while (head < tail) {
    int px = q[head] % w, py = q[head++] / w;
    *border |= px == 0 || py == 0 || px == w - 1 || py == h - 1;
    for (int dy = -1; dy <= 1; dy++)
      for (int dx = -1; dx <= 1; dx++) {
        int nx = px + dx, ny = py + dy;
        if ((!eight && dx && dy) || nx < 0 || ny < 0 || nx >= w || ny >= h ||
            id[ny * w + nx] || (*hc_image_px(m, nx, ny) == HC_FG) != fg)
          continue;
        id[ny * w + nx] = label;
        q[tail++] = ny * w + nx;
      }
  }
  return tail; /* q[0..tail) holds the component */
}

static void oracle_pass(hc_image *m, int fg, int eight, int limit, int mode,
                        uint8_t v) {
  int w = m->width, h = m->height, label = 0, border;
  int32_t *id = calloc((size_t)w * h, 4), *q = malloc((size_t)w * h * 4);
  int32_t *area = calloc((size_t)w * h + 1, 4);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      if (id[y * w + x] || (*hc_image_px(m, x, y) == HC_FG) != fg)
        continue;
      int n = oracle_fill(m, id, q, x, y, fg, eight, ++label, &border);
      area[label] = n;
      int paint =
          mode == 0 ? n < limit : (mode == 1 ? !border && n < limit : 0);
      for (int i = 0; paint && i < n; i++)
        *hc_image_px(m, q[i] % w, q[i] / w) = v;
    }
  if (mode == 2) { /* keep the `limit` largest, ties by first met */
    for (int k = 0; k < limit && k < label; k++) {
      int b = 0;
      for (int l = 1; l <= label; l++)
        if (area[l] > (b ? area[b] : 0))
          b = l;
      area[b] = -area[b];
    }
    for (int i = 0; i < w * h; i++)
      if (id[i] && area[id[i]] > 0)
        *hc_image_px(m, i % w, i / w) = HC_BG;
  }
  free(id);
  free(q);
  free(area);
}

static void oracle(hc_image *m, const hc_morph_params *p) {
  oracle_pass(m, 1, 1, p->min_area, 0, HC_BG);
  oracle_pass(m, 0, 0, p->hole_area, 1, HC_FG);
  if (p->keep_largest > 0)
    oracle_pass(m, 1, 1, p->keep_largest, 2, HC_BG);
}

static void compare_components(int w, int h, const hc_morph_params *prm,
                               uint32_t seed) {
  hc_image m, want;
  assert_int_equal(hc_image_new(&m, w, h, 1), HC_OK);
  random_label(&m, &seed, w * h / 200 + 2);
  assert_int_equal(hc_image_copy(&want, &m), HC_OK);
  oracle(&want, prm);
  hc_planes p;
  assert_int_equal(hc_planes_new(&p, NULL, w, h), HC_OK);
  assert_int_equal(hc_planes_set_label(&p, &m), HC_OK);
  assert_int_equal(hc_components_ref(&p, prm), HC_OK);
  assert_int_equal(tu_mask_diff(&p.label, &want), 0);
  assert_int_equal(tu_mask_diff(&m, &want) > 0, 1); /* it did something */
  hc_planes_release(&p);
  hc_image_release(&m);
  hc_image_release(&want);
}

static void test_components_match_oracle(void **state) {
  (void)state;
  hc_morph_params a = {1, 0, 0, 400, 200, 0}; /* the defaults */
  hc_morph_params b = {1, 0, 0, 30, 8, 3};
  hc_morph_params c = {1, 0, 0, 5, 0, 1};
  compare_components(37, 23, &b, 21);
  compare_components(203, 97, &a, 22);
  compare_components(203, 97, &b, 23);
  compare_components(203, 97, &c, 24);
  compare_components(640, 480, &a, 25);
  compare_components(640, 480, &b, 26);
  compare_components(1, 200, &b, 27);
  compare_components(200, 1, &b, 28);
}

/* 1920x1080 random mask: correct against the oracle; the time is printed
 * (not asserted: machines and sanitizers differ). */
static void test_components_1080p(void **state) {
  (void)state;
  hc_morph_params prm = {1, 0, 0, 400, 200, 2};
  compare_components(1920, 1080, &prm, 31);
  hc_image m;
  uint32_t seed = 32;
  assert_int_equal(hc_image_new(&m, 1920, 1080, 1), HC_OK);
  random_label(&m, &seed, 1920 * 1080 / 200);
  hc_planes p;
  assert_int_equal(hc_planes_new(&p, NULL, 1920, 1080), HC_OK);
  assert_int_equal(hc_planes_set_label(&p, &m), HC_OK);
  uint64_t t0 = hc_now_ns();
  assert_int_equal(hc_components_ref(&p, &prm), HC_OK);
  printf("components 1920x1080 (noisy): %.2f ms\n",
         (double)(hc_now_ns() - t0) / 1e6);
  hc_planes_release(&p);
  hc_image_release(&m);
}

static void test_stages(void **state) {
  (void)state;
  hc_seg_config cfg;
  hc_seg_config_defaults(&cfg);
  assert_string_equal(hc_stage_morph.name, "morph");
  assert_non_null(hc_stage_morph.process_cl);
  assert_null(hc_stage_components.process_cl);
  assert_true(hc_stage_morph.enabled(&cfg));
  assert_true(hc_stage_components.enabled(&cfg));
  cfg.morph.enabled = 0;
  assert_false(hc_stage_morph.enabled(&cfg));
  assert_false(hc_stage_components.enabled(&cfg));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_isolated_pixel),
      cmocka_unit_test(test_block_kept),
      cmocka_unit_test(test_gap_closed),
      cmocka_unit_test(test_border_rule),
      cmocka_unit_test(test_radii_zero),
      cmocka_unit_test(test_bad_radius),
      cmocka_unit_test(test_morph_cl_matches_ref),
      cmocka_unit_test(test_word_boundary_gap),
      cmocka_unit_test(test_word_boundary_opening),
      cmocka_unit_test(test_full_and_empty),
      cmocka_unit_test(test_morph_cl_all_radii),
      cmocka_unit_test(test_morph_single_word_changes),
      cmocka_unit_test(test_hole_area),
      cmocka_unit_test(test_border_and_diagonal_holes),
      cmocka_unit_test(test_small_components),
      cmocka_unit_test(test_keep_largest),
      cmocka_unit_test(test_shadow_pixels),
      cmocka_unit_test(test_order),
      cmocka_unit_test(test_fill_joins_for_keep),
      cmocka_unit_test(test_comp_bad_params),
      cmocka_unit_test(test_components_match_oracle),
      cmocka_unit_test(test_components_1080p),
      cmocka_unit_test(test_stages),
  };
  return cmocka_run_group_tests(tests, NULL, tu_cl_teardown);
}
