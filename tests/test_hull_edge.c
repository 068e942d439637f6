/* Edge cases of the hull: the automatic box (cropped and stray cameras,
 * cost), degenerate rays of the image core, Embree's start states, far
 * world coordinates, and strong lens distortion. Generated rigs: a ring of
 * 8 cameras at radius 3 around a sphere of radius 0.5 at the origin. */
#include "testutil.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../src/core/timing.h"
#include "../src/hull/carve.h"
#include "../src/hull/cones.h"
#include "../src/hull/hull.h"

#define MAXC 200
static hc_view views[MAXC];
static hc_image masks[MAXC];

static void cross3(const double a[3], const double b[3], double o[3]) {
  o[0] = a[1] * b[2] - a[2] * b[1];
  o[1] = a[2] * b[0] - a[0] * b[2];
  o[2] = a[0] * b[1] - a[1] * b[0];
}

static void unit3(double a[3]) {
  double n = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  a[0] /= n, a[1] /= n, a[2] /= n;
}

/* Camera at C looking at T (x = z cross up, y = z cross x), w x h, focal
 * f, principal point at the image centre, no mask yet. */
static void cam_at(hc_view *v, int id, const double C[3], const double T[3],
                   int w, int h, double f, const double up[3]) {
  memset(v, 0, sizeof *v);
  v->id = id, v->width = w, v->height = h;
  double z[3] = {T[0] - C[0], T[1] - C[1], T[2] - C[2]}, x[3], y[3];
  unit3(z);
  cross3(z, up, x);
  unit3(x);
  cross3(z, x, y);
  double K[9] = {f, 0, (w - 1) / 2.0, 0, f, (h - 1) / 2.0, 0, 0, 1};
  memcpy(v->K, K, sizeof K);
  for (int k = 0; k < 3; k++)
    v->R[k] = x[k], v->R[3 + k] = y[k], v->R[6 + k] = z[k];
  for (int r = 0; r < 3; r++)
    v->t[r] =
        -(v->R[3 * r] * C[0] + v->R[3 * r + 1] * C[1] + v->R[3 * r + 2] * C[2]);
  memcpy(v->C, C, sizeof v->C);
}

/* Mask of the sphere (centre S, radius r) seen by v, pixel centres. */
static void sphere_mask(hc_image *m, const hc_view *v, const double S[3],
                        double r) {
  hc_image_release(m);
  assert_int_equal(hc_image_new(m, v->width, v->height, 1), HC_OK);
  double C[3] = {v->C[0] - S[0], v->C[1] - S[1], v->C[2] - S[2]};
  for (int py = 0; py < v->height; py++)
    for (int px = 0; px < v->width; px++) {
      double xc = (px - v->K[2]) / v->K[0], yc = (py - v->K[5]) / v->K[4], d[3];
      for (int k = 0; k < 3; k++)
        d[k] = v->R[k] * xc + v->R[3 + k] * yc + v->R[6 + k];
      unit3(d);
      double b = d[0] * C[0] + d[1] * C[1] + d[2] * C[2];
      double disc = b * b - (C[0] * C[0] + C[1] * C[1] + C[2] * C[2] - r * r);
      int in = disc > 0 && -b + sqrt(disc) > 0;
      *hc_image_px(m, px, py) = in ? HC_FG : HC_BG;
    }
}

static const double up_z[3] = {0, 0, 1}, up_y[3] = {0, 1, 0};
static const double origin[3] = {0, 0, 0};

/* The ring: 8 cameras, radius 3 around S, heights 0.5 +- 0.3. */
static void ring(const double S[3]) {
  for (int i = 0; i < 8; i++) {
    double a = 2 * M_PI * i / 8;
    double C[3] = {S[0] + 3 * cos(a), S[1] + 3 * sin(a),
                   S[2] + 0.5 + 0.3 * sin(3 * a)};
    cam_at(&views[i], i, C, S, 160, 120, 150, up_z);
  }
}

static void masks_for(int n, const double S[3], double r) {
  for (int i = 0; i < n; i++) {
    sphere_mask(&masks[i], &views[i], S, r);
    views[i].mask = &masks[i];
  }
}

static int teardown(void **state) {
  (void)state;
  for (int i = 0; i < MAXC; i++)
    hc_image_release(&masks[i]);
  return 0;
}

static void compute(int n, const hc_hull_opts *o, hc_hull_grid *g) {
  hc_hull *h;
  assert_int_equal(hc_hull_new(&h), HC_OK);
  hc_hull_stats st;
  assert_int_equal(hc_hull_compute(h, views, n, o, g, &st), HC_OK);
  hc_hull_free(h);
}

static hc_hull_opts opts_box(double lo0, double lo1, double lo2, double hi0,
                             double hi1, double hi2) {
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  o.have_box = 1;
  double lo[3] = {lo0, lo1, lo2}, hi[3] = {hi0, hi1, hi2};
  memcpy(o.lo, lo, sizeof lo);
  memcpy(o.hi, hi, sizeof hi);
  return o;
}

/* The automatic box on two rings (a sphere at the origin and an
 * off-centre one) as vertex enumeration of the frusta's polytope gave
 * before it became clipping; and at 192 cameras (enumeration: 6 s) it
 * stays cheap. */
static void test_box_values(void **state) {
  (void)state;
  static const double want[2][6] = {
      {-0.52939349498905486, -0.53621442387482543, -0.53133619062918502,
       0.52939349498905486, 0.53850455211747461, 0.51496574162087749},
      {-0.12421272624507589, -0.6318951711773334, -0.32793857127846598,
       0.72421272624507593, 0.23351299773885414, 0.51737858648415447}};
  double S[3] = {0.3, -0.2, 0.1};
  for (int r = 0; r < 2; r++) {
    ring(r ? S : origin);
    masks_for(8, r ? S : origin, r ? 0.4 : 0.5);
    double lo[3], hi[3];
    assert_int_equal(hc_hull_common_view(views, 8, lo, hi), HC_OK);
    for (int k = 0; k < 3; k++)
      assert_true(fabs(lo[k] - want[r][k]) < 1e-9 &&
                  fabs(hi[k] - want[r][3 + k]) < 1e-9);
  }
  int n = 192;
  for (int i = 0; i < n; i++) { /* a Fibonacci sphere of cameras */
    double z = 1 - (2 * i + 1.0) / n, a = i * M_PI * (3 - sqrt(5));
    double C[3] = {3 * sqrt(1 - z * z) * cos(a), 3 * sqrt(1 - z * z) * sin(a),
                   3 * z};
    cam_at(&views[i], i, C, origin, 160, 120, 150, fabs(z) > 0.9 ? up_y : up_z);
  }
  masks_for(n, origin, 0.5);
  double lo[3], hi[3];
  uint64_t t0 = hc_now_ns();
  assert_int_equal(hc_hull_common_view(views, n, lo, hi), HC_OK);
  /* Printed, not asserted (tests hold no wall-clock limits): the vertex
   * enumeration this replaced took seconds here. */
  print_message("box of %d cameras: %.1f ms\n", n,
                (double)(hc_now_ns() - t0) / 1e6);
  for (int k = 0; k < 3; k++)
    assert_true(lo[k] < -0.5 && lo[k] > -0.56 && hi[k] > 0.5 && hi[k] < 0.56);
}

/* A camera close to the sphere sees only its top (the silhouette runs
 * off the bottom of its image): it cannot bound the actor below, and the
 * automatic box must still hold the whole sphere (z down to -0.5). */
static void test_box_cropped_camera(void **state) {
  (void)state;
  ring(origin);
  double C[3] = {1.5, 0.2, 0.6}, T[3] = {0, 0, 0.45};
  cam_at(&views[8], 8, C, T, 160, 120, 150, up_z);
  masks_for(9, origin, 0.5);
  double lo[3], hi[3];
  assert_int_equal(hc_hull_common_view(views, 9, lo, hi), HC_OK);
  assert_true(lo[2] <= -0.5 && hi[2] >= 0.5);
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  o.cells = 48;
  hc_hull_grid g;
  compute(9, &o, &g);
  double glo[3], ghi[3];
  hc_grid_extent(&g, glo, ghi);
  assert_true(glo[2] + g.voxel <= -0.5);
  hc_grid_release(&g);
}

/* A ninth camera looking away from the ring (an empty silhouette, the
 * actor behind it) cannot see the common region: it is left out of the
 * box and the hull is the ring's. An empty silhouette in a camera that
 * does see the region still carves everything. */
static void test_box_camera_looking_away(void **state) {
  (void)state;
  ring(origin);
  double C[3] = {4, 0, 0.5}, T[3] = {8, 0, 0.5};
  cam_at(&views[8], 8, C, T, 160, 120, 150, up_z);
  masks_for(9, origin, 0.5);
  double lo[3], hi[3], rlo[3], rhi[3];
  assert_int_equal(hc_hull_common_view(views, 8, rlo, rhi), HC_OK);
  assert_int_equal(hc_hull_common_view(views, 9, lo, hi), HC_OK);
  for (int k = 0; k < 3; k++)
    assert_true(fabs(lo[k] - rlo[k]) < 1e-9 && fabs(hi[k] - rhi[k]) < 1e-9);
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  o.cells = 48;
  for (int core = 0; core < 2; core++) {
    o.core = core ? HC_CORE_EMBREE : HC_CORE_IMAGE;
    hc_hull_grid g;
    compute(9, &o, &g);
    assert_true(hc_grid_count(&g) > 1000);
    hc_grid_release(&g);
  }
  /* Camera 0 sees the region but its silhouette is empty. */
  memset(masks[0].data, HC_BG, (size_t)masks[0].stride * masks[0].height);
  assert_int_equal(hc_hull_common_view(views, 9, lo, hi), HC_E_EMPTY);
  hc_hull_grid g;
  compute(9, &o, &g);
  assert_int_equal(hc_grid_count(&g), 0);
  hc_grid_release(&g);
}

/* Two cameras looking away, each with a foreground block: tested one at
 * a time, each met the region that still held the other's planes, so
 * neither was left out and the box (and silently the hull) was empty.
 * Both are left out; one alone still is, and without strays the box is
 * the ring's. */
static void test_box_two_strays(void **state) {
  (void)state;
  ring(origin);
  masks_for(8, origin, 0.5);
  double rlo[3], rhi[3], lo[3], hi[3];
  assert_int_equal(hc_hull_common_view(views, 8, rlo, rhi), HC_OK);
  double C8[3] = {4, 0, 0.5}, T8[3] = {8, 0, 0.5};
  double C9[3] = {0, 4, 0.5}, T9[3] = {0, 8, 0.5};
  cam_at(&views[8], 8, C8, T8, 160, 120, 150, up_z);
  cam_at(&views[9], 9, C9, T9, 160, 120, 150, up_z);
  for (int c = 8; c < 10; c++) {
    hc_image_release(&masks[c]);
    assert_int_equal(hc_image_new(&masks[c], 160, 120, 1), HC_OK);
    memset(masks[c].data, HC_BG, (size_t)masks[c].stride * 120);
    for (int y = 40; y < 60; y++)
      memset(hc_image_px(&masks[c], 50, y), HC_FG, 20);
    views[c].mask = &masks[c];
  }
  for (int n = 9; n <= 10; n++) {
    assert_int_equal(hc_hull_common_view(views, n, lo, hi), HC_OK);
    for (int k = 0; k < 3; k++)
      assert_true(fabs(lo[k] - rlo[k]) < 1e-9 && fabs(hi[k] - rhi[k]) < 1e-9);
  }
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  o.cells = 48;
  hc_hull_grid g;
  compute(10, &o, &g);
  assert_true(hc_grid_count(&g) > 1000);
  hc_grid_release(&g);
}

/* A camera below the sphere looking sideways, all foreground but a
 * central hole (its silhouette on every border): the actor may reach
 * behind it, where it gets no vote, so it must not bound the box with
 * "in front of me" (that cut the box at x = -0.064). */
static void test_box_border_camera_no_front(void **state) {
  (void)state;
  ring(origin);
  masks_for(8, origin, 0.5);
  double rlo[3], rhi[3], lo[3], hi[3];
  assert_int_equal(hc_hull_common_view(views, 8, rlo, rhi), HC_OK);
  double C[3] = {0, 0, -1.5}, T[3] = {1, 0, -1.5 + 1.0 / 33};
  cam_at(&views[8], 8, C, T, 160, 120, 150, up_z);
  hc_image_release(&masks[8]);
  assert_int_equal(hc_image_new(&masks[8], 160, 120, 1), HC_OK);
  for (int y = 0; y < 120; y++)
    for (int x = 0; x < 160; x++)
      *hc_image_px(&masks[8], x, y) =
          abs(x - 80) < 20 && abs(y - 60) < 20 ? HC_BG : HC_FG;
  views[8].mask = &masks[8];
  assert_int_equal(hc_hull_common_view(views, 9, lo, hi), HC_OK);
  for (int k = 0; k < 3; k++)
    assert_true(fabs(lo[k] - rlo[k]) < 1e-9 && fabs(hi[k] - rhi[k]) < 1e-9);
}

/* A camera straight above the sphere: the grid's centre column (x = y =
 * 0, a symmetric box with an odd node count) runs through its centre. It
 * projects to one point, the image centre, inside the silhouette: the
 * column keeps the ring's interval, as in the Embree core. */
static void test_column_through_centre(void **state) {
  (void)state;
  ring(origin);
  double C[3] = {0, 0, 3};
  cam_at(&views[8], 8, C, origin, 160, 120, 150, up_y);
  masks_for(9, origin, 0.5);
  hc_hull_opts o = opts_box(-0.6, -0.6, -1, 0.6, 0.6, 1);
  o.voxel = 0.02;
  hc_hull_grid g;
  compute(9, &o, &g);
  assert_int_equal(g.axis, 2);
  int iu = (int)lround(-g.origin[g.u] / g.voxel);
  int iw = (int)lround(-g.origin[g.w] / g.voxel);
  double X[3];
  hc_grid_node(&g, iu, iw, 0, X);
  assert_true(X[0] == 0 && X[1] == 0);
  int c = iw * g.n[g.u] + iu;
  assert_int_equal(g.col[c + 1] - g.col[c], 1);
  double s = g.origin[2] + g.end[2 * g.col[c]] * g.voxel;
  double e = g.origin[2] + g.end[2 * g.col[c] + 1] * g.voxel;
  assert_true(s < -0.49 && s > -0.6 && e > 0.49 && e < 0.6);
  /* Embree's column (the ray passes the cone's apex inside it). */
  o.core = HC_CORE_EMBREE;
  hc_hull_grid b;
  compute(9, &o, &b);
  assert_int_equal(b.col[c + 1] - b.col[c], 1);
  for (int i = 0; i < 2; i++)
    assert_true(fabs(b.end[2 * b.col[c] + i] - g.end[2 * g.col[c] + i]) < 1e-3);
  hc_grid_release(&b);
  hc_grid_release(&g);
}

/* Barrel distortion k1 = -0.2: r (1 - 0.2 r^2) folds at r^2 = 5/3. A
 * point 60 degrees off the axis (r^2 = 3) would land at r_d = 0.69,
 * inside the image: it lies outside the lens's view and gets no vote. */
static void test_project_past_fold(void **state) {
  (void)state;
  double C[3] = {0, 0, 0}, T[3] = {1, 0, 0};
  cam_at(&views[0], 0, C, T, 160, 120, 150, up_z);
  views[0].dist[0] = -0.2;
  views[0].fold_r2 = hc_view_fold_r2(views[0].dist);
  assert_true(fabs(views[0].fold_r2 - 5.0 / 3) < 1e-9);
  hc_image_release(&masks[0]);
  assert_int_equal(hc_image_new(&masks[0], 160, 120, 1), HC_OK);
  memset(masks[0].data, HC_BG, masks[0].stride * 120);
  views[0].mask = &masks[0];
  double a = M_PI / 3, X[3] = {cos(a), sin(a), 0}, u, v;
  assert_int_equal(hc_view_project(&views[0], X, &u, &v), 0);
  assert_int_equal(hc_view_vote(&views[0], X), 1);
  double Y[3] = {1, 0.2, 0.1};
  assert_int_equal(hc_view_project(&views[0], Y, &u, &v), 1);
  assert_int_equal(hc_view_vote(&views[0], Y), 0);
}

/* Strong barrel distortion (k1 = -0.6, image corners at r = 1.8 where
 * it cannot be inverted): the cones and the box still build, the outline
 * of the image border clamped to the invertible region. */
static void test_cone_strong_distortion(void **state) {
  (void)state;
  ring(origin);
  for (int i = 0; i < 8; i++) {
    views[i].K[0] = views[i].K[4] = 160 / 3.6; /* corners at r = 1.8 */
    views[i].dist[0] = -0.6;
    views[i].fold_r2 = hc_view_fold_r2(views[i].dist);
  }
  masks_for(8, origin, 0.5);
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  o.cells = 32;
  hc_hull_grid g;
  compute(8, &o, &g);
  assert_true(hc_grid_count(&g) > 100);
  hc_grid_release(&g);
}

/* Inside nodes where a and b differ (same grid). */
static long grid_diff(const hc_hull_grid *a, const hc_hull_grid *b) {
  long d = 0;
  for (int iw = 0; iw < a->n[a->w]; iw++)
    for (int iu = 0; iu < a->n[a->u]; iu++)
      for (int k = 0; k < a->n[a->axis]; k++)
        d += hc_grid_inside(a, iu, iw, k) != hc_grid_inside(b, iu, iw, k);
  return d;
}

/* Barrel k1 = -0.15, k2 = -0.05 with a small tangential p1 or p2 (as
 * real calibrations have) at f = 120: the fold's image is no longer a
 * circle and a few border pixels lay past it, so the image and Embree
 * cores failed every frame. The border moves in; both agree with
 * carving. */
static void test_tangential_border(void **state) {
  (void)state;
  static const double p[2][2] = {{0.001, 0}, {0, 0.001}};
  for (int t = 0; t < 2; t++) {
    ring(origin);
    for (int i = 0; i < 8; i++) {
      views[i].K[0] = views[i].K[4] = 120;
      double d[5] = {-0.15, -0.05, p[t][0], p[t][1], 0};
      memcpy(views[i].dist, d, sizeof d);
      views[i].fold_r2 = hc_view_fold_r2(views[i].dist);
    }
    masks_for(8, origin, 0.5);
    double x, y;
    for (int i = 0; i <= 64; i++) {
      double f = i / 64.0;
      double pu[4] = {-0.5 + f * 160, -0.5 + f * 160, -0.5, 159.5};
      double pw[4] = {-0.5, 119.5, -0.5 + f * 120, -0.5 + f * 120};
      for (int k = 0; k < 4; k++)
        assert_int_equal(hc_view_undistort(&views[0], pu[k], pw[k], &x, &y),
                         HC_OK);
    }
    hc_hull_opts o = opts_box(-0.6, -0.6, -0.6, 0.6, 0.6, 0.6);
    o.cells = 40;
    hc_hull_grid g[3];
    for (int core = 0; core < 2; core++) {
      o.core = core ? HC_CORE_EMBREE : HC_CORE_IMAGE;
      compute(8, &o, &g[core]);
    }
    assert_int_equal(hc_grid_setup(&g[2], o.lo, o.hi, 40, 0), HC_OK);
    assert_int_equal(hc_carve(views, 8, &g[2], 2), HC_OK);
    long inside = hc_grid_count(&g[2]);
    assert_true(inside > 1000);
    for (int core = 0; core < 2; core++)
      assert_true(grid_diff(&g[core], &g[2]) < inside / 50);
    for (int i = 0; i < 3; i++)
      hc_grid_release(&g[i]);
  }
}

/* Tangential p1 = 0.01 and no radial fold: the camera-space point (0,
 * -33.3, 1), 88 degrees off the axis, is past the tangential fold and
 * would land at the image centre; it is not projected. */
static void test_project_past_tangential_fold(void **state) {
  (void)state;
  double C[3] = {0, 0, 0}, T[3] = {0, 0, 1};
  cam_at(&views[0], 0, C, T, 160, 120, 150, up_y);
  views[0].dist[2] = 0.01;
  views[0].fold_r2 = hc_view_fold_r2(views[0].dist);
  double xc[3] = {0, -1 / 0.03, 1}, X[3], u, v;
  for (int k = 0; k < 3; k++)
    X[k] = views[0].R[k] * xc[0] + views[0].R[3 + k] * xc[1] +
           views[0].R[6 + k] * xc[2];
  assert_int_equal(hc_view_project(&views[0], X, &u, &v), 0);
  double near[3] = {0.1, -0.2, 1};
  assert_int_equal(hc_view_project(&views[0], near, &u, &v), 1);
}

/* k1 = -0.2, k2 = 0.018 / 1.001: d r_d / d r dips to -0.001 only near
 * s = r^2 = 3.34, between two steps of a geometric scan. The fold is
 * the first root of 1 - 0.6 s + 5 k2 s^2. */
static void test_fold_narrow(void **state) {
  (void)state;
  double k[5] = {-0.2, 0.018 / 1.001, 0, 0, 0};
  double a = 5 * k[1], b = -0.6;
  double want = (-b - sqrt(b * b - 4 * a)) / (2 * a);
  assert_true(fabs(hc_view_fold_r2(k) - want) < 1e-9);
  double k2[5] = {-0.5, 0.1, 0, 0, 0}; /* 1 - 1.5 s + 0.5 s^2: 1 and 2 */
  assert_true(fabs(hc_view_fold_r2(k2) - 1) < 1e-12);
  double k3[5] = {0.1, 0.01, 0, 0, 0}; /* never folds */
  assert_true(isinf(hc_view_fold_r2(k3)));
  double k4[5] = {0, 0, 0, 0, -1e-3}; /* 1 - 7e-3 s^3 */
  assert_true(fabs(hc_view_fold_r2(k4) - cbrt(1 / 7e-3)) < 1e-9);
}

/* Inside nodes of the grid's plane of columns iu where a and b differ. */
static long plane_diff(const hc_hull_grid *a, const hc_hull_grid *b, int iu) {
  long d = 0;
  for (int iw = 1; iw < a->n[a->w] - 1; iw++)
    for (int k = 1; k < a->n[a->axis] - 1; k++)
      d += hc_grid_inside(a, iu, iw, k) != hc_grid_inside(b, iu, iw, k);
  return d;
}

/* A camera straight above, principal point on a pixel crack (72 wide):
 * the grid's columns at x = 0 all project onto the crack, so their ray
 * planes hold every outline edge along it. A sphere mask with 5 % of its
 * pixels flipped (fixed seed) gives many such edges. Carving puts a point
 * on the crack into the pixel at +x; the image core breaks the tie the
 * same way for every edge (it lost or doubled crossings: 23 of the
 * plane's nodes differed, now 2: ties at single nodes). */
static void test_rays_in_edge_planes(void **state) {
  (void)state;
  double C[3] = {0, 0, 3};
  cam_at(&views[0], 0, C, origin, 72, 49, 60, up_y);
  sphere_mask(&masks[0], &views[0], origin, 0.6);
  unsigned long r = 5;
  for (int y = 0; y < 49; y++)
    for (int x = 0; x < 72; x++) {
      r = r * 6364136223846793005ul + 1442695040888963407ul;
      if ((r >> 33) % 100 < 5)
        *hc_image_px(&masks[0], x, y) ^= HC_FG ^ HC_BG;
    }
  views[0].mask = &masks[0];
  hc_hull_opts o = opts_box(-0.8, -0.8, -2, 0.8, 0.8, 2);
  o.cells = 48;
  hc_hull_grid g, ref;
  compute(1, &o, &g);
  assert_int_equal(hc_grid_setup(&ref, o.lo, o.hi, o.cells, 0), HC_OK);
  assert_int_equal(hc_carve(views, 1, &ref, 1), HC_OK);
  assert_int_equal(g.axis, 2);
  int iu = (int)lround(-g.origin[g.u] / g.voxel);
  double X[3];
  hc_grid_node(&g, iu, 1, 0, X);
  assert_true(X[0] == 0);
  long d = plane_diff(&g, &ref, iu);
  print_message("image core: %ld nodes of the x = 0 plane differ\n", d);
  assert_true(d <= 10);
  hc_grid_release(&ref);
  hc_grid_release(&g);
}

/* Columns of a and b whose intervals differ by more than tol (node units)
 * or in number. */
static int cols_diff(const hc_hull_grid *a, const hc_hull_grid *b, double tol) {
  int d = 0;
  for (int c = 0; c < a->ncols; c++) {
    int n = a->col[c + 1] - a->col[c], bad = n != b->col[c + 1] - b->col[c];
    for (int i = 0; !bad && i < 2 * n; i++)
      bad = fabs(a->end[2 * a->col[c] + i] - b->end[2 * b->col[c] + i]) > tol;
    d += bad;
  }
  return d;
}

/* The ring moved to (1e5, -2e5, 0): float cone vertices and ray origins
 * in world coordinates are 0.016 apart there (most of Embree's columns
 * differed); relative to the box's centre both cores give the intervals
 * they give at the origin. */
static void test_far_from_origin(void **state) {
  (void)state;
  const double S[3] = {1e5, -2e5, 0};
  hc_hull_grid g[2][2];
  for (int far = 0; far < 2; far++) {
    const double *c = far ? S : origin;
    ring(c);
    masks_for(8, c, 0.5);
    hc_hull_opts o = opts_box(c[0] - 0.6, c[1] - 0.6, c[2] - 0.6, c[0] + 0.6,
                              c[1] + 0.6, c[2] + 0.6);
    o.cells = 40;
    for (int core = 0; core < 2; core++) {
      o.core = core ? HC_CORE_EMBREE : HC_CORE_IMAGE;
      compute(8, &o, &g[far][core]);
    }
  }
  for (int core = 0; core < 2; core++) {
    assert_int_equal(g[0][core].ncols, g[1][core].ncols);
    int d = cols_diff(&g[0][core], &g[1][core], 0.01);
    print_message("core %d: %d of %d columns differ far away\n", core, d,
                  g[0][core].ncols);
    assert_true(d <= g[0][core].ncols / 200);
  }
  assert_int_equal(cols_diff(&g[1][0], &g[1][1], 0.01), 0);
  for (int i = 0; i < 4; i++)
    hc_grid_release(&g[i / 2][i % 2]);
}

/* A pixel checkerboard at 320x240 (38400 loops, 153600 points) in one
 * camera: its cone is refused, naming the camera and the counts, and the
 * frame fails in both cores instead of building gigabytes of edges. */
static void test_outline_limit(void **state) {
  (void)state;
  ring(origin);
  masks_for(8, origin, 0.5);
  double C[3] = {0, -3, 0.5};
  cam_at(&views[8], 8, C, origin, 320, 240, 300, up_z);
  hc_image_release(&masks[8]);
  assert_int_equal(hc_image_new(&masks[8], 320, 240, 1), HC_OK);
  for (int y = 0; y < 240; y++)
    for (int x = 0; x < 320; x++)
      *hc_image_px(&masks[8], x, y) = (x + y) % 2 ? HC_FG : HC_BG;
  views[8].mask = &masks[8];
  double lo[3] = {-0.6, -0.6, -0.6}, hi[3] = {0.6, 0.6, 0.6};
  hc_cone c;
  assert_int_equal(hc_cone_build(&c, &views[8], lo, hi, 0.5), HC_E_INVAL);
  assert_non_null(strstr(hc_last_error(), "camera 8"));
  assert_non_null(strstr(hc_last_error(), "153600 points in 38400 loops"));
  hc_cone_release(&c);
  hc_hull_opts o = opts_box(-0.6, -0.6, -0.6, 0.6, 0.6, 0.6);
  o.cells = 32;
  for (int core = 0; core < 2; core++) {
    o.core = core ? HC_CORE_EMBREE : HC_CORE_IMAGE;
    hc_hull *h;
    assert_int_equal(hc_hull_new(&h), HC_OK);
    hc_hull_stats st;
    hc_hull_grid g;
    assert_int_equal(hc_hull_compute(h, views, 9, &o, &g, &st), HC_E_INVAL);
    hc_hull_free(h);
  }
  /* A real outline stays far below the limits. */
  assert_int_equal(hc_cone_build(&c, &views[0], lo, hi, 0.5), HC_OK);
  assert_true(c.raw_points > 100 && c.raw_points < HC_CONE_MAX_POINTS / 100);
  hc_cone_release(&c);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_box_values),
      cmocka_unit_test(test_box_cropped_camera),
      cmocka_unit_test(test_box_camera_looking_away),
      cmocka_unit_test(test_box_two_strays),
      cmocka_unit_test(test_box_border_camera_no_front),
      cmocka_unit_test(test_column_through_centre),
      cmocka_unit_test(test_project_past_fold),
      cmocka_unit_test(test_cone_strong_distortion),
      cmocka_unit_test(test_tangential_border),
      cmocka_unit_test(test_project_past_tangential_fold),
      cmocka_unit_test(test_fold_narrow),
      cmocka_unit_test(test_outline_limit),
      cmocka_unit_test(test_rays_in_edge_planes),
      cmocka_unit_test(test_far_from_origin),
  };
  return cmocka_run_group_tests(tests, NULL, teardown);
}
