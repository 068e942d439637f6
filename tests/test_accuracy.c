/* Mesh accuracy against masks (src/hull/accuracy.h) on a hand-placed
 * camera: triangles with a vertex near the camera plane, vertices that
 * project to NaN, and the radius it accepts. */
#include "testutil.h"

#include <math.h>
#include <string.h>

#include "../src/hull/accuracy.h"

enum { W = 64, H = 48 };

/* At the origin looking down +z, f = 100, centred; mask all foreground. */
static void make_view(hc_view *v, hc_image *mask) {
  assert_int_equal(hc_image_new(mask, W, H, 1), HC_OK);
  memset(mask->data, HC_FG, mask->stride * H);
  memset(v, 0, sizeof *v);
  v->width = W;
  v->height = H;
  const double K[9] = {100, 0, 31.5, 0, 100, 23.5, 0, 0, 1};
  const double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  memcpy(v->K, K, sizeof K);
  memcpy(v->R, R, sizeof R);
  v->mask = mask;
}

static void add_vertices(hc_mesh *m, const double (*p)[3], int n) {
  int id;
  for (int i = 0; i < n; i++)
    assert_int_equal(hc_mesh_add_vertex(m, p[i][0], p[i][1], p[i][2], &id),
                     HC_OK);
}

/* C lies 1e-12 in front of the camera: it projects to u = 1e14, and the
 * triangle covers the whole image. (int)floor(1e14) used to leave its
 * box empty, so nothing was drawn. */
static void test_vertex_near_camera_plane(void **state) {
  (void)state;
  hc_view v;
  hc_image mask, im;
  make_view(&v, &mask);
  hc_mesh m = {0};
  const double p[3][3] = {{-1, -1, 1}, {-1, 1, 1}, {1, 0, 1e-12}};
  add_vertices(&m, p, 3);
  assert_int_equal(hc_mesh_add_face(&m, 0, 1, 2), HC_OK);
  assert_int_equal(hc_accuracy_raster(&m, &v, &im), HC_OK);
  assert_int_equal(tu_count(&im, HC_FG), W * H);
  hc_image_release(&im);
  hc_view_accuracy a;
  assert_int_equal(hc_accuracy_views(&m, &v, 1, 2, &a), HC_OK);
  assert_int_equal(a.mesh_px, W * H);
  assert_float_equal(a.iou, 1, 0);
  hc_mesh_release(&m);
  hc_image_release(&mask);
}

/* Turned about y: (inf, 0, 0) lies in front (z_cam = +inf) but projects
 * to NaN (inf / inf), which passed every range check and overflowed the
 * pixel arithmetic. It is not seen, and a triangle with it not drawn. */
static void test_nan_projection_not_seen(void **state) {
  (void)state;
  hc_view v;
  hc_image mask, im;
  make_view(&v, &mask);
  double c = cos(0.1), s = sin(0.1);
  const double R[9] = {c, 0, -s, 0, 1, 0, s, 0, c};
  memcpy(v.R, R, sizeof R);
  hc_mesh m = {0};
  const double p[3][3] = {{0, 0, 1}, {INFINITY, 0, 0}, {0.1, 0.1, 1}};
  add_vertices(&m, p, 3);
  assert_int_equal(hc_mesh_add_face(&m, 0, 1, 2), HC_OK);
  hc_view_accuracy a;
  assert_int_equal(hc_accuracy_views(&m, &v, 1, 2, &a), HC_OK);
  assert_int_equal(a.vertices, 2);
  assert_int_equal(a.vertices_in, 2);
  assert_int_equal(a.mesh_px, 0);
  assert_int_equal(hc_accuracy_raster(&m, &v, &im), HC_OK);
  assert_int_equal(tu_count(&im, HC_FG), 0);
  hc_image_release(&im);
  hc_mesh_release(&m);
  hc_image_release(&mask);
}

static void test_radius_checked(void **state) {
  (void)state;
  hc_view v;
  hc_image mask;
  make_view(&v, &mask);
  hc_mesh m = {0};
  hc_view_accuracy a;
  const double bad[] = {NAN, -1, 1e5, INFINITY, HC_ACCURACY_MAX_RADIUS + 0.5};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
    assert_int_equal(hc_accuracy_views(&m, &v, 1, bad[i], &a), HC_E_INVAL);
  assert_int_equal(hc_accuracy_views(&m, &v, 1, 0, &a), HC_OK);
  assert_int_equal(hc_accuracy_views(&m, &v, 1, HC_ACCURACY_MAX_RADIUS, &a),
                   HC_OK);
  hc_image_release(&mask);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_vertex_near_camera_plane),
      cmocka_unit_test(test_nan_projection_not_seen),
      cmocka_unit_test(test_radius_checked),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
