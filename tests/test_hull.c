/* The Embree hull against analytic shapes and against voxel carving, on
 * generated cameras and masks. */
#include "testutil.h"

#include <math.h>
#include <string.h>

#include "../src/hull/carve.h"
#include "../src/hull/hull.h"
#include "../src/hull/mcubes.h"

#define NCAM 12
static hc_rig_camera rig[NCAM];
static hc_view views[NCAM];
static hc_image masks[NCAM];

/* 12 cameras on two rings (radius 4, heights 0 and +-2) looking at the
 * origin, 160x120, f = 200. */
static void make_cameras(void) {
  for (int c = 0; c < NCAM; c++) {
    double a = 2 * M_PI * c / 6 + (c >= 6 ? 0.5 : 0);
    double eye[3] = {4 * cos(a), 4 * sin(a), c >= 6 ? 2.0 : -1.0};
    double at[3] = {0, 0, 0}, up[3] = {0, 0, 1};
    hc_pinhole p = {.width = 160, .height = 120, .fx = 200, .fy = 200,
                    .cx = 79.5, .cy = 59.5};
    assert_int_equal(hc_pose_look_at(p.R, p.t, eye, at, up), HC_OK);
    hc_rig_from_pinhole(&rig[c], c, &p);
  }
}

/* Mask of a sphere (centre 0, radius r) with an optional square hole of
 * the image cut out (a background window in the silhouette). */
static void sphere_masks(double r, int hole) {
  for (int c = 0; c < NCAM; c++) {
    hc_image_release(&masks[c]);
    assert_int_equal(hc_image_new(&masks[c], 160, 120, 1), HC_OK);
    assert_int_equal(hc_view_from_rig(&views[c], &rig[c], NULL), HC_OK);
    double C[3];
    memcpy(C, views[c].C, sizeof C);
    for (int y = 0; y < 120; y++)
      for (int x = 0; x < 160; x++) {
        double d[3], h[9];
        hc_pinhole p = {.width = 160, .height = 120, .fx = 200, .fy = 200,
                        .cx = 79.5, .cy = 59.5};
        memcpy(p.R, rig[c].R, sizeof p.R);
        memcpy(p.t, rig[c].t, sizeof p.t);
        assert_int_equal(hc_pinhole_unproject(&p, x, y, d), HC_OK);
        (void)h;
        /* distance of the ray from the centre */
        double tc = -(C[0] * d[0] + C[1] * d[1] + C[2] * d[2]);
        double q[3] = {C[0] + tc * d[0], C[1] + tc * d[1], C[2] + tc * d[2]};
        int in = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] < r * r;
        if (hole && x >= 76 && x < 84 && y >= 56 && y < 64)
          in = 0;
        *hc_image_px(&masks[c], x, y) = in ? HC_FG : HC_BG;
      }
    assert_int_equal(hc_view_from_rig(&views[c], &rig[c], &masks[c]), HC_OK);
  }
}

static int setup(void **state) {
  (void)state;
  make_cameras();
  return 0;
}
static int teardown(void **state) {
  (void)state;
  for (int c = 0; c < NCAM; c++)
    hc_image_release(&masks[c]);
  return 0;
}

static void test_sphere(void **state) {
  (void)state;
  double r = 0.8;
  sphere_masks(r, 0);
  hc_hull *h;
  assert_int_equal(hc_hull_new(&h), HC_OK);
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  o.cells = 64;
  hc_hull_grid g;
  hc_hull_stats st;
  assert_int_equal(hc_hull_compute(h, views, NCAM, &o, &g, &st), HC_OK);
  /* Common view: the silhouettes' frusta hold the sphere: the box covers
   * [-r, r]^3 and is not much larger (12 views). */
  for (int d = 0; d < 3; d++) {
    double lo = g.origin[d] + g.voxel, hi = g.origin[d] + (g.n[d] - 2) * g.voxel;
    assert_true(lo <= -r && hi >= r && lo > -1.6 * r && hi < 1.6 * r);
  }
  /* Central ray (through the node nearest the axis): the hull interval
   * holds the chord [-r, r] within a pixel's footprint (1/200 * 4.8 m =
   * 0.024) plus the cone overshoot of 12 views (< 0.25 r). */
  int iu = (int)floor(-g.origin[g.u] / g.voxel + 0.5);
  int iw = (int)floor(-g.origin[g.w] / g.voxel + 0.5);
  int c = iw * g.n[g.u] + iu;
  assert_int_equal(g.col[c + 1] - g.col[c], 1);
  double s = g.origin[g.axis] + g.end[2 * g.col[c]] * g.voxel;
  double e = g.origin[g.axis] + g.end[2 * g.col[c] + 1] * g.voxel;
  double ru = g.origin[g.u] + iu * g.voxel, rw = g.origin[g.w] + iw * g.voxel;
  double half = sqrt(r * r - ru * ru - rw * rw);
  assert_true(s <= -half + 0.03 && s > -half - 0.25 * r);
  assert_true(e >= half - 0.03 && e < half + 0.25 * r);
  /* Mesh volume: the hull of 12 views holds the sphere (4.19 r^3 / 2.14)
   * and exceeds it by less than 30 % (cones of 12 views; measured 1.1x). */
  hc_mesh m = {0};
  assert_int_equal(hc_mcubes(&g, &m), HC_OK);
  assert_int_equal(hc_mesh_check_closed(&m), 0);
  double vs = 4.0 / 3 * M_PI * r * r * r, vol = hc_mesh_volume(&m);
  assert_true(vol > 0.97 * vs && vol < 1.3 * vs);
  hc_mesh_release(&m);
  hc_grid_release(&g);
  hc_hull_free(h);
}

/* Embree hull and carving at the same nodes: they may differ only next
 * to the surface (the cones are simplified within 0.5 px, carving rounds
 * to pixel centres): below 2 % of the inside nodes. */
static void test_against_carving_with_holes(void **state) {
  (void)state;
  sphere_masks(0.9, 1);
  hc_hull *h;
  assert_int_equal(hc_hull_new(&h), HC_OK);
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  o.cells = 48;
  hc_hull_grid g, k;
  hc_hull_stats st;
  assert_int_equal(hc_hull_compute(h, views, NCAM, &o, &g, &st), HC_OK);
  double lo[3], hi[3];
  assert_int_equal(hc_hull_common_view(views, NCAM, lo, hi), HC_OK);
  assert_int_equal(hc_grid_setup(&k, lo, hi, 48, 0), HC_OK);
  assert_int_equal(hc_carve(views, NCAM, &k, 2), HC_OK);
  assert_int_equal(k.ncols, g.ncols);
  long diff = 0, inside = hc_grid_count(&k);
  for (int iw = 0; iw < g.n[g.w]; iw++)
    for (int iu = 0; iu < g.n[g.u]; iu++)
      for (int z = 0; z < g.n[g.axis]; z++)
        diff += hc_grid_inside(&g, iu, iw, z) != hc_grid_inside(&k, iu, iw, z);
  assert_true(inside > 1000);
  assert_true(diff < inside / 50);
  /* The holes bore a tunnel through the centre: the centre is outside. */
  double O[3] = {0, 0, 0};
  assert_false(hc_grid_inside_point(&g, O));
  assert_false(hc_grid_inside_point(&k, O));
  hc_grid_release(&g);
  hc_grid_release(&k);
  hc_hull_free(h);
}

/* Cone corner cases. */
static void test_cone_cases(void **state) {
  (void)state;
  hc_image m;
  assert_int_equal(hc_image_new(&m, 7, 5, 1), HC_OK);
  hc_loops l;
  /* Full frame: nothing carved, no loop. */
  memset(m.data, HC_FG, m.stride * 5);
  assert_int_equal(hc_trace_loops(&m, &l), HC_OK);
  assert_int_equal(l.nloops, 0);
  hc_loops_release(&l);
  /* Empty silhouette: one loop, the image border, area 7 x 5 = 35. */
  memset(m.data, HC_BG, m.stride * 5);
  assert_int_equal(hc_trace_loops(&m, &l), HC_OK);
  assert_int_equal(l.nloops, 1);
  assert_true(fabs(hc_loops_area(&l) - 35) < 1e-9);
  hc_loops_release(&l);
  /* Silhouette touching the left border (x < 3): the carved region is
   * x >= 3: 4 x 5 = 20 pixels, one loop along three image sides. */
  for (int y = 0; y < 5; y++)
    memset(hc_image_row(&m, y), HC_FG, 3);
  assert_int_equal(hc_trace_loops(&m, &l), HC_OK);
  assert_int_equal(l.nloops, 1);
  assert_true(fabs(hc_loops_area(&l) - 20) < 1e-9);
  hc_loops_release(&l);
  /* A foreground island with a 1-pixel hole: carved area = 35 - 9 + 1. */
  memset(m.data, HC_BG, m.stride * 5);
  for (int y = 1; y < 4; y++)
    memset(hc_image_row(&m, y) + 2, HC_FG, 3);
  *hc_image_px(&m, 3, 2) = HC_BG;
  assert_int_equal(hc_trace_loops(&m, &l), HC_OK);
  assert_int_equal(l.nloops, 3);
  assert_true(fabs(hc_loops_area(&l) - 27) < 1e-9);
  hc_loops_release(&l);
  /* A camera that sees nothing of the box (box behind it): no triangles. */
  make_cameras();
  hc_view v;
  assert_int_equal(hc_view_from_rig(&v, &rig[0], NULL), HC_OK);
  hc_image big;
  assert_int_equal(hc_image_new(&big, 160, 120, 1), HC_OK);
  memset(big.data, HC_BG, big.stride * 120);
  v.mask = &big;
  double lo[3], hi[3];
  for (int d = 0; d < 3; d++) /* a box around 2 C: behind the camera */
    lo[d] = 2 * v.C[d] - 0.1, hi[d] = 2 * v.C[d] + 0.1;
  hc_cone c;
  assert_int_equal(hc_cone_build(&c, &v, lo, hi, 0.5), HC_OK);
  assert_int_equal(c.sees, 0);
  assert_int_equal(c.ntri, 0);
  hc_cone_release(&c);
  /* Bad tolerance rejected. */
  assert_int_equal(hc_cone_build(&c, &v, lo, hi, 1.5), HC_E_INVAL);
  hc_image_release(&big);
  hc_image_release(&m);
}

static void test_bad_parameters(void **state) {
  (void)state;
  hc_hull_grid g;
  double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1}, bad[3] = {-1, 1, 1};
  assert_int_equal(hc_grid_setup(&g, lo, hi, 1, 0), HC_E_INVAL);
  assert_int_equal(hc_grid_setup(&g, lo, bad, 16, 0), HC_E_INVAL);
  assert_int_equal(hc_grid_setup(&g, lo, hi, 16, -1), HC_OK);
  hc_grid_release(&g);
  hc_hull *h;
  assert_int_equal(hc_hull_new(&h), HC_OK);
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  hc_hull_stats st;
  assert_int_equal(hc_hull_compute(h, views, 0, &o, &g, &st), HC_E_INVAL);
  hc_hull_free(h);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_sphere),
      cmocka_unit_test(test_against_carving_with_holes),
      cmocka_unit_test(test_cone_cases),
      cmocka_unit_test(test_bad_parameters)};
  return cmocka_run_group_tests(tests, setup, teardown);
}
