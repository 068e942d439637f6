/* Cone building corner cases (cones.h): the traced loops' count and
 * carved area worked out by hand, and the cone's triangles. */
#include "testutil.h"

#include <math.h>
#include <string.h>

#include "../src/hull/cones.h"

/* w x h mask, background except the foreground rectangle x0..x1, y0..y1
 * (inclusive; empty when x1 < x0). */
static void mask_rect(hc_image *m, int w, int h, int x0, int x1, int y0,
                      int y1) {
  assert_int_equal(hc_image_new(m, w, h, 1), HC_OK);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++)
      *hc_image_px(m, x, y) =
          x >= x0 && x <= x1 && y >= y0 && y <= y1 ? HC_FG : HC_BG;
}

static void loops_of(const hc_image *m, int *nloops, double *area) {
  hc_loops l;
  assert_int_equal(hc_trace_loops(m, &l), HC_OK);
  *nloops = l.nloops;
  *area = hc_loops_area(&l);
  hc_loops_release(&l);
}

/* Camera at the origin looking along +z, f = 100, centre of the image. */
static void view_of(hc_view *v, const hc_image *m) {
  memset(v, 0, sizeof *v);
  v->width = m->width, v->height = m->height;
  double K[9] = {100, 0, (m->width - 1) / 2.0, 0, 100, (m->height - 1) / 2.0, 0,
                 0,   1},
         R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  memcpy(v->K, K, sizeof K);
  memcpy(v->R, R, sizeof R);
  v->mask = m;
}

static void test_empty_silhouette(void **state) {
  (void)state;
  hc_image m;
  mask_rect(&m, 5, 4, 0, -1, 0, -1);
  int n;
  double a;
  loops_of(&m, &n, &a);
  /* Everything is carved: one loop, the image border, 5 x 4 = 20 px. */
  assert_int_equal(n, 1);
  assert_true(a == 20);
  hc_view v;
  view_of(&v, &m);
  hc_cone c;
  double lo[3] = {-1, -1, 4}, hi[3] = {1, 1, 6};
  assert_int_equal(hc_cone_build(&c, &v, lo, hi, 0.5), HC_OK);
  assert_int_equal(c.sees, 1);
  assert_true(c.ntri >= 4 * 2); /* at least the 4 border edges, 2 each */
  /* Clipped to the box's depth 4..6 with 5 % margin: 3.8 .. 6.3. */
  for (int i = 1; i < c.nvtx; i++)
    assert_true(c.vtx[3 * i + 2] + c.org[2] > 3.79 &&
                c.vtx[3 * i + 2] + c.org[2] < 6.31);
  hc_cone_release(&c);
  hc_image_release(&m);
}

static void test_full_frame(void **state) {
  (void)state;
  hc_image m;
  mask_rect(&m, 6, 5, 0, 5, 0, 4);
  int n;
  double a;
  loops_of(&m, &n, &a);
  assert_int_equal(n, 0); /* nothing carved: no loop */
  assert_true(a == 0);
  hc_view v;
  view_of(&v, &m);
  hc_cone c;
  double lo[3] = {-1, -1, 4}, hi[3] = {1, 1, 6};
  assert_int_equal(hc_cone_build(&c, &v, lo, hi, 0.5), HC_OK);
  assert_int_equal(c.ntri, 0);
  hc_cone_release(&c);
  hc_image_release(&m);
}

static void test_touching_border(void **state) {
  (void)state;
  hc_image m;
  /* Foreground columns 0..2 of 6, all rows: carved 3 x 4 = 12 px in one
   * loop, which runs along the image border on three sides. */
  mask_rect(&m, 6, 4, 0, 2, 0, 3);
  int n;
  double a;
  loops_of(&m, &n, &a);
  assert_int_equal(n, 1);
  assert_true(a == 12);
  hc_image_release(&m);
  /* Foreground touching the top only (columns 2..3, rows 0..1 of 6x4):
   * carved 24 - 4 = 20 px, one loop. */
  mask_rect(&m, 6, 4, 2, 3, 0, 1);
  loops_of(&m, &n, &a);
  assert_int_equal(n, 1);
  assert_true(a == 20);
  hc_image_release(&m);
}

static void test_holes(void **state) {
  (void)state;
  hc_image m;
  /* 9x9, foreground square 2..6 with a background hole at (4, 4): the
   * outer carved region has two boundaries (image border, square), the
   * hole one: 3 loops, carved 81 - 25 + 1 = 57 px. */
  mask_rect(&m, 9, 9, 2, 6, 2, 6);
  *hc_image_px(&m, 4, 4) = HC_BG;
  int n;
  double a;
  loops_of(&m, &n, &a);
  assert_int_equal(n, 3);
  assert_true(a == 57);
  hc_image_release(&m);
}

/* Tracing works on the rectangle around the kept pixels; the image
 * border loop must still run along the image's own sides, with a point
 * at least every 16 px there. A 300 x 200 image, foreground 10 x 10 at
 * (150, 100) with a 2 x 2 hole: carved 60000 - 100 + 4, three loops. */
static void test_small_island(void **state) {
  (void)state;
  hc_image m;
  mask_rect(&m, 300, 200, 150, 159, 100, 109);
  for (int y = 104; y < 106; y++)
    for (int x = 154; x < 156; x++)
      *hc_image_px(&m, x, y) = HC_BG;
  hc_loops l;
  assert_int_equal(hc_trace_loops(&m, &l), HC_OK);
  assert_int_equal(l.nloops, 3);
  assert_true(fabs(hc_loops_area(&l) - 59904) < 1e-9);
  int border = 0;
  for (int i = 0, p0 = 0; i < l.nloops; p0 = l.loop_end[i++])
    for (int p = p0; p < l.loop_end[i]; p++) {
      int q = p + 1 < l.loop_end[i] ? p + 1 : p0;
      double x = l.pts[2 * p], y = l.pts[2 * p + 1];
      int on = x == -0.5 || x == 299.5 || y == -0.5 || y == 199.5;
      border += on;
      if (!on) /* else: on the island, inside 149.5 .. 160.5 */
        assert_true(x >= 149.5 && x <= 160.5 && y >= 99.5 && y <= 110.5);
      else
        assert_true(hypot(l.pts[2 * q] - x, l.pts[2 * q + 1] - y) <= 16);
    }
  assert_true(border >= 2 * (300 + 200) / 16); /* the whole perimeter */
  hc_loops_release(&l);
  hc_image_release(&m);
}

static void test_sees_nothing(void **state) {
  (void)state;
  hc_image m;
  mask_rect(&m, 8, 6, 2, 5, 1, 4);
  hc_view v;
  view_of(&v, &m);
  hc_cone c;
  /* The box lies behind the camera (z < 0): no triangles, no vote. */
  double lo[3] = {-1, -1, -6}, hi[3] = {1, 1, -4};
  assert_int_equal(hc_cone_build(&c, &v, lo, hi, 0.5), HC_OK);
  assert_int_equal(c.sees, 0);
  assert_int_equal(c.ntri, 0);
  hc_cone_release(&c);
  /* No silhouette at all: no vote either. */
  v.mask = NULL;
  double lo2[3] = {-1, -1, 4}, hi2[3] = {1, 1, 6};
  assert_int_equal(hc_cone_build(&c, &v, lo2, hi2, 0.5), HC_OK);
  assert_int_equal(c.ntri, 0);
  hc_cone_release(&c);
  /* Bad tolerance. */
  v.mask = &m;
  assert_int_equal(hc_cone_build(&c, &v, lo2, hi2, 0), HC_E_INVAL);
  assert_int_equal(hc_cone_build(&c, &v, lo2, hi2, 1.5), HC_E_INVAL);
  hc_image_release(&m);
}

/* hc_cone_keeps (the cone's own cross-section) against the pixel vote.
 * A pixel-aligned rectangle with a hole: the simplified outline is the
 * crack boundary itself (corners only), so both agree at every point off
 * the cracks. A disc: the outline is simplified within 0.5 px of the
 * cracks, and a point's pixel centre is within 0.71 px of it, so they
 * agree at every point more than 1.21 px from the disc's staircase edge
 * (tested: farther than 1.3 px from the circle of radius 12). */
static void test_keeps(void **state) {
  (void)state;
  hc_image m;
  mask_rect(&m, 60, 40, 20, 39, 10, 29);
  *hc_image_px(&m, 30, 20) = HC_BG; /* a 1-pixel hole */
  hc_view v;
  view_of(&v, &m);
  double lo[3] = {-1, -1, 4}, hi[3] = {1, 1, 6};
  hc_cone c;
  assert_int_equal(hc_cone_build(&c, &v, lo, hi, 0.5), HC_OK);
  /* three 4-corner loops: the image border (the carved background), the
   * rectangle (kept) and the hole (carved) */
  assert_int_equal(c.nseg, 12);
  uint32_t seed = 7;
  for (int i = 0; i < 20000; i++) {
    double u = tu_randi(&seed, -2000, 61999) / 1000.0 + 1e-4;
    double pv = tu_randi(&seed, -2000, 41999) / 1000.0 + 1e-4;
    double z = 4 + tu_randi(&seed, 0, 2000) / 1000.0;
    double X[3] = {(u - v.K[2]) / 100 * z, (pv - v.K[5]) / 100 * z, z};
    assert_int_equal(hc_cone_keeps(&c, &v, X), hc_view_vote(&v, X));
  }
  /* Behind the camera: no vote. */
  double B[3] = {0, 0, -5};
  assert_int_equal(hc_cone_keeps(&c, &v, B), 1);
  hc_cone_release(&c);
  hc_image_release(&m);
  assert_int_equal(hc_image_new(&m, 61, 41, 1), HC_OK);
  for (int y = 0; y < 41; y++)
    for (int x = 0; x < 61; x++)
      *hc_image_px(&m, x, y) = hypot(x - 30, y - 20) < 12 ? HC_FG : HC_BG;
  view_of(&v, &m);
  assert_int_equal(hc_cone_build(&c, &v, lo, hi, 0.5), HC_OK);
  long tested = 0;
  for (int i = 0; i < 20000; i++) {
    double u = tu_randi(&seed, 0, 60000) / 1000.0;
    double pv = tu_randi(&seed, 0, 40000) / 1000.0;
    if (fabs(hypot(u - 30, pv - 20) - 12) < 1.3)
      continue;
    double X[3] = {(u - v.K[2]) / 100 * 5, (pv - v.K[5]) / 100 * 5, 5};
    assert_int_equal(hc_cone_keeps(&c, &v, X), hc_view_vote(&v, X));
    tested++;
  }
  assert_true(tested > 15000);
  hc_cone_release(&c);
  hc_image_release(&m);
}

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_empty_silhouette),
                                     cmocka_unit_test(test_full_frame),
                                     cmocka_unit_test(test_touching_border),
                                     cmocka_unit_test(test_holes),
                                     cmocka_unit_test(test_sees_nothing),
                                     cmocka_unit_test(test_keeps),
                                     cmocka_unit_test(test_small_island)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
