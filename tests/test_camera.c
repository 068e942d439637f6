/* Camera models and the rig writer: hand-worked projections, distortion,
 * round trips pinhole and equirectangular, the rig YAML. */
#include "testutil.h"

#include <math.h>
#include <string.h>
#include <unistd.h>

#include "../src/geom/camera.h"
#include "../src/geom/rig.h"

/* cmocka 1.1 has no assert_double_equal. */
static void near_at(double a, double b, double eps, int line) {
  if (!(fabs(a - b) <= eps))
    fail_msg("line %d: %.17g != %.17g (tolerance %g)", line, a, b, eps);
}
#define assert_double_equal(a, b, eps) near_at((a), (b), (eps), __LINE__)

static void make_cam(hc_pinhole *c, double k1, double k2, double p1,
                     double p2) {
  memset(c, 0, sizeof *c);
  c->width = 640;
  c->height = 480;
  c->fx = c->fy = 600;
  c->cx = 320;
  c->cy = 240;
  c->k1 = k1;
  c->k2 = k2;
  c->p1 = p1;
  c->p2 = p2;
  double eye[3] = {3, 0, 1}, at[3] = {0, 0, 1}, up[3] = {0, 0, 1};
  assert_int_equal(hc_pose_look_at(c->R, c->t, eye, at, up), HC_OK);
}

static void test_look_at_by_hand(void **state) {
  (void)state;
  hc_pinhole c;
  make_cam(&c, 0, 0, 0, 0);
  /* Looking along -x with z up: right = f x up = +y, down = f x right = -z.
   * (0, 0.5, 1): X_cam = (0.5, 0, 3): u = 320 + 600 * 0.5 / 3 = 420. */
  double a[3] = {0, 0.5, 1}, b[3] = {0, 0, 1.6}, u, v;
  assert_true(hc_pinhole_project(&c, a, &u, &v));
  assert_double_equal(u, 420, 1e-9);
  assert_double_equal(v, 240, 1e-9);
  /* (0, 0, 1.6): y_cam = -0.6, v = 240 - 600 * 0.2 = 120. */
  assert_true(hc_pinhole_project(&c, b, &u, &v));
  assert_double_equal(u, 320, 1e-9);
  assert_double_equal(v, 120, 1e-9);
  /* Behind the camera. */
  double behind[3] = {5, 0, 1};
  assert_false(hc_pinhole_project(&c, behind, &u, &v));
  /* Centre C = -R^T t is the eye. */
  double C[3];
  hc_pose_center(c.R, c.t, C);
  assert_double_equal(C[0], 3, 1e-12);
  assert_double_equal(C[2], 1, 1e-12);
  double up[3] = {0, 0, 1}, R[9], t[3];
  assert_int_equal(hc_pose_look_at(R, t, C, C, up), HC_E_INVAL);
  double over[3] = {3, 0, 5};
  assert_int_equal(hc_pose_look_at(R, t, C, over, up), HC_E_INVAL);
}

static void test_distortion_by_hand(void **state) {
  (void)state;
  hc_pinhole c;
  make_cam(&c, 0.1, 0, 0, 0);
  double xd, yd;
  /* r^2 = 0.25: 1 + 0.1 * 0.25 = 1.025. */
  hc_pinhole_distort(&c, 0.5, 0, &xd, &yd);
  assert_double_equal(xd, 0.5125, 1e-12);
  assert_double_equal(yd, 0, 1e-12);
  /* k1 .1, k2 .01, p1 .01, p2 .02 at (.5, .2): r^2 = .29,
   * radial 1.029841; x: .5149205 + .002 + .0158; y: .2059682 + .0037 + .004 */
  make_cam(&c, 0.1, 0.01, 0.01, 0.02);
  hc_pinhole_distort(&c, 0.5, 0.2, &xd, &yd);
  assert_double_equal(xd, 0.5327205, 1e-12);
  assert_double_equal(yd, 0.2136682, 1e-12);
  double x, y;
  assert_int_equal(hc_pinhole_undistort(&c, xd, yd, &x, &y), HC_OK);
  assert_double_equal(x, 0.5, 1e-12);
  assert_double_equal(y, 0.2, 1e-12);
  /* k1 = -1 folds over at r = 1/sqrt(3) (max of r - r^3 = 0.385):
   * a distorted radius of 0.5 has no inverse. */
  make_cam(&c, -1, 0, 0, 0);
  assert_int_equal(hc_pinhole_undistort(&c, 0.5, 0, &x, &y), HC_E_INVAL);
}

/* Every 7th pixel of a distorted camera: pixel -> ray -> point -> pixel. */
static void test_pinhole_round_trip(void **state) {
  (void)state;
  hc_pinhole c;
  make_cam(&c, -0.2, 0.05, 0.001, -0.002);
  double C[3], worst = 0;
  hc_pose_center(c.R, c.t, C);
  for (int v = 0; v < c.height; v += 7)
    for (int u = 0; u < c.width; u += 7) {
      double d[3], X[3], pu, pv;
      assert_int_equal(hc_pinhole_unproject(&c, u, v, d), HC_OK);
      assert_double_equal(d[0] * d[0] + d[1] * d[1] + d[2] * d[2], 1, 1e-12);
      for (int k = 0; k < 3; k++)
        X[k] = C[k] + 2.5 * d[k];
      assert_true(hc_pinhole_project(&c, X, &pu, &pv));
      worst = fmax(worst, fabs(pu - u) + fabs(pv - v));
    }
  assert_true(worst < 1e-7);
  /* World <-> camera frames invert each other. */
  double X[3] = {0.3, -1.2, 2.0}, Xc[3], Y[3];
  hc_pose_to_cam(c.R, c.t, X, Xc);
  hc_pose_to_world(c.R, c.t, Xc, Y);
  for (int k = 0; k < 3; k++)
    assert_double_equal(X[k], Y[k], 1e-12);
}

static void test_equirect_by_hand(void **state) {
  (void)state;
  hc_equirect e = {400, 200, {1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, -1.6}, 1.6};
  double d[3];
  /* y = H/2: alpha = pi/2, horizontal; x = W/2: theta = pi -> (-1, 0, 0). */
  hc_equirect_ray(&e, 200, 100, d);
  assert_double_equal(d[0], -1, 1e-12);
  assert_double_equal(d[1], 0, 1e-12);
  assert_double_equal(d[2], 0, 1e-12);
  /* x = 3W/4: theta = pi/2 -> +y; x = W/4: theta = 3 pi/2 -> -y. */
  hc_equirect_ray(&e, 300, 100, d);
  assert_double_equal(d[1], 1, 1e-12);
  hc_equirect_ray(&e, 100, 100, d);
  assert_double_equal(d[1], -1, 1e-12);
  /* y = 0: zenith; y = H: nadir. */
  hc_equirect_ray(&e, 17, 0, d);
  assert_double_equal(d[2], 1, 1e-12);
  hc_equirect_ray(&e, 17, 200, d);
  assert_double_equal(d[2], -1, 1e-12);
  /* A ground point at horizontal distance 4 m from a camera 1.6 m up is
   * seen at tan(alpha) = 4 / 1.6 (eq. 39 holds; eq. 24's h sin(alpha)
   * would give 1.49 m). */
  double X[3] = {0, 4, 0}, x, y;
  assert_true(hc_equirect_project(&e, X, &x, &y));
  double alpha = M_PI * (e.height - y) / e.height;
  assert_double_equal(1.6 * tan(alpha), 4, 1e-9);
  assert_double_equal(x, 300, 1e-9);
}

/* pixel -> ray -> pixel over the whole image, with a yawed and tilted
 * camera (R not the identity). */
static void test_equirect_round_trip(void **state) {
  (void)state;
  double a = 0.7, b = 0.2;
  hc_equirect e = {360, 181, {0}, {0.5, -1, -1.6}, 1.6};
  double Rz[9] = {cos(a), -sin(a), 0, sin(a), cos(a), 0, 0, 0, 1};
  double Rx[9] = {1, 0, 0, 0, cos(b), -sin(b), 0, sin(b), cos(b)};
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      for (int k = 0; k < 3; k++)
        e.R[3 * i + j] += Rx[3 * i + k] * Rz[3 * k + j];
  double worst = 0;
  for (int y = 0; y < e.height; y++)
    for (int x = 0; x < e.width; x++) {
      double d[3], px, py;
      hc_equirect_ray(&e, x + 0.5, y + 0.5, d);
      hc_equirect_pixel(&e, d, &px, &py);
      worst = fmax(worst, fabs(px - (x + 0.5)) + fabs(py - (y + 0.5)));
      assert_true(px >= 0 && px < e.width && py >= 0 && py <= e.height);
    }
  assert_true(worst < 1e-9);
}

static char *slurp(const char *path) {
  FILE *f = fopen(path, "rb");
  assert_non_null(f);
  static char buf[1 << 16];
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  buf[n] = 0;
  fclose(f);
  return buf;
}

static void test_rig_write(void **state) {
  (void)state;
  char dir[] = "/tmp/hc_rig_XXXXXX", path[64];
  assert_non_null(mkdtemp(dir));
  snprintf(path, sizeof path, "%s/rig.yml", dir);
  hc_pinhole c;
  make_cam(&c, 0.1, 0.01, 0.001, 0.002);
  hc_equirect e = {2048, 1024, {1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, -1.6}, 1.6};
  hc_rig_camera rc[2];
  hc_rig_from_pinhole(&rc[0], 0, &c);
  hc_rig_from_equirect(&rc[1], 1, &e);
  assert_int_equal(hc_rig_write(path, rc, 2), HC_OK);
  const char *s = slurp(path);
  assert_true(strncmp(s, "%YAML:1.0\n---\n", 14) == 0);
  assert_non_null(strstr(s, "camera_count: 2\n"));
  assert_non_null(strstr(s, "      model: pinhole\n"));
  assert_non_null(strstr(s, "      model: equirectangular\n"));
  assert_non_null(strstr(s, "      K: !!opencv-matrix\n         rows: 3\n"
                            "         cols: 3\n         dt: d\n"
                            "         data: [ 600, 0, 320, 0, 600, 240, 0, "
                            "0, 1 ]\n"));
  assert_non_null(strstr(s, "data: [ 0.10000000000000001, "
                            "0.01, 0.001, 0.002, 0 ]"));
  assert_non_null(strstr(s, "      t: !!opencv-matrix\n         rows: 3\n"
                            "         cols: 1\n"));
  assert_non_null(strstr(s, "      height: 1.6000000000000001\n"));
  assert_non_null(strstr(s, "image_width: 2048\n      image_height: 1024\n"));
  unlink(path);
  rmdir(dir);
  assert_int_equal(hc_rig_write("/nonexistent/dir/rig.yml", rc, 2), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "/nonexistent/dir/rig.yml"));
  assert_int_equal(hc_rig_write(path, rc, 0), HC_E_INVAL);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_look_at_by_hand),
      cmocka_unit_test(test_distortion_by_hand),
      cmocka_unit_test(test_pinhole_round_trip),
      cmocka_unit_test(test_equirect_by_hand),
      cmocka_unit_test(test_equirect_round_trip),
      cmocka_unit_test(test_rig_write),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
