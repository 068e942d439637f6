/* Calibration parsers and the rig reader on small hand-written files. */
#include "testutil.h"

#include <math.h>
#include <string.h>
#include <unistd.h>

#include "../src/geom/calib.h"
#include "../src/geom/rig_read.h"

static char dir[] = "/tmp/hc_calib_XXXXXX";
static char path[512];

static const char *write_file(const char *name, const char *text) {
  snprintf(path, sizeof path, "%s/%s", dir, name);
  tu_write_text(path, text);
  return path;
}

static void test_tsinghua(void **state) {
  (void)state;
  const char *p = write_file("CalibParams.txt",
                             "0\n900 -0.5 512\n0 901 384\n0 0 1\n-0.04 0.1\n"
                             "1 0 0 0\n0 1 0 0\n0 0 1 0\n\n"
                             "7\n800 0 500\n0 800 400\n0 0 1\n0 0\n"
                             "0 0 1 -2\n0 1 0 0.5\n-1 0 0 3\n");
  hc_rig_camera *c;
  int n;
  assert_int_equal(hc_calib_read(HC_CALIB_TSINGHUA, p, &c, &n, NULL), HC_OK);
  assert_int_equal(n, 2);
  assert_int_equal(c[1].id, 7);
  assert_true(c[0].K[1] == -0.5 && c[0].K[4] == 901 && c[0].dist[1] == 0.1);
  /* Principal point 512, 384 with centres at i + 0.5 -> 511.5, 383.5. */
  assert_true(c[0].K[2] == 511.5 && c[0].K[5] == 383.5);
  assert_true(c[1].R[2] == 1 && c[1].R[6] == -1 && c[1].t[0] == -2 &&
              c[1].t[2] == 3);
  hc_calib_set_size(HC_CALIB_TSINGHUA, &c[1], 1024, 768);
  assert_int_equal(hc_rig_validate(&c[1]), HC_OK);
  free(c);
  /* One number short: malformed. */
  p = write_file("bad.txt", "0\n900 0 512\n0 901 384\n0 0 1\n-0.04\n"
                            "1 0 0 0\n0 1 0 0\n0 0 1 0\n");
  assert_int_equal(hc_calib_read(HC_CALIB_TSINGHUA, p, &c, &n, NULL),
                   HC_E_FORMAT);
  p = write_file("bad2.txt", "0\n900 x 512\n");
  assert_int_equal(hc_calib_read(HC_CALIB_TSINGHUA, p, &c, &n, NULL),
                   HC_E_FORMAT);
}

static void test_middlebury(void **state) {
  (void)state;
  const char *p = write_file(
      "m_par.txt", "1\nimg0001.png 3310.4 0 316.73 0 3325.5 200.55 0 0 1 "
                   "1 0 0 0 1 0 0 0 1 -0.01 -0.03 0.67\n");
  hc_rig_camera *c;
  char *names;
  int n;
  assert_int_equal(hc_calib_read(HC_CALIB_MIDDLEBURY, p, &c, &n, &names),
                   HC_OK);
  assert_int_equal(n, 1);
  assert_string_equal(names, "img0001.png");
  assert_true(c[0].K[0] == 3310.4 && c[0].K[5] == 200.55 && c[0].t[2] == 0.67);
  free(c);
  free(names);
  p = write_file("m_bad.txt", "2\nimg0001.png 1 2 3\n");
  assert_int_equal(hc_calib_read(HC_CALIB_MIDDLEBURY, p, &c, &n, &names),
                   HC_E_FORMAT);
}

/* A header with junk after the count, a camera line with more than 21
 * values and cameras past the header's count were taken (the extra
 * cameras dropped); each is refused at its line. */
static void test_middlebury_strict(void **state) {
  (void)state;
  const char *cam = "img.png 100 0 50 0 100 40 0 0 1 1 0 0 0 1 0 0 0 1 0 0 1";
  static const char *const bad[][2] = {
      {"1junk\n%s\n", ":1:"},
      {"1 2\n%s\n", ":1:"},
      {"1\n%s 7\n", ":2:"},
      {"1\n%s x\n", ":2:"},
      {"1\n%s\n%s\n", ":3:"},
      {"1\n\n%s\n\n%s\n", ":5:"},
      {"2\n%s\n", "1 cameras, header says 2"},
  };
  char text[512], *names;
  hc_rig_camera *c;
  int n;
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    snprintf(text, sizeof text, bad[i][0], cam, cam);
    const char *p = write_file("m_strict.txt", text);
    if (hc_calib_read(HC_CALIB_MIDDLEBURY, p, &c, &n, &names) != HC_E_FORMAT)
      fail_msg("accepted: %s", text);
    if (!strstr(hc_last_error(), bad[i][1]))
      fail_msg("'%s': no '%s' in '%s'", text, bad[i][1], hc_last_error());
  }
  /* Blank lines and trailing spaces are fine. */
  snprintf(text, sizeof text, "2 \n%s \n\n%s\r\n\n", cam, cam);
  const char *p = write_file("m_strict.txt", text);
  assert_int_equal(hc_calib_read(HC_CALIB_MIDDLEBURY, p, &c, &n, &names),
                   HC_OK);
  assert_int_equal(n, 2);
  assert_int_equal(c[1].id, 1);
  free(c);
  free(names);
}

static void test_nerf(void **state) {
  (void)state;
  /* Camera at (0, -4, 0) looking at the origin along +y, OpenGL axes:
   * x right, y up (= world z), z backwards (= world -y). */
  const char *p = write_file(
      "transforms.json", "{\"camera_angle_x\": 1.5707963267948966, \"frames\": "
                         "[{\"file_path\": \"./r_0\", \"transform_matrix\": "
                         "[[1,0,0,0],[0,0,-1,-4],[0,1,0,0],[0,0,0,1]]}]}");
  hc_rig_camera *c;
  char *names;
  int n;
  assert_int_equal(hc_calib_read(HC_CALIB_NERF, p, &c, &n, &names), HC_OK);
  assert_int_equal(n, 1);
  assert_string_equal(names, "./r_0");
  hc_calib_set_size(HC_CALIB_NERF, &c[0], 800, 800);
  /* 90 degrees over 800 px: fx = 400 / tan(45) = 400. */
  assert_true(fabs(c[0].K[0] - 400) < 1e-9 && c[0].K[2] == 400);
  assert_int_equal(hc_rig_validate(&c[0]), HC_OK);
  /* OpenCV camera: z forward = world +y, y down = world -z; the origin
   * is 4 in front: X_cam = R 0 + t = (0, 0, 4). */
  assert_true(fabs(c[0].R[7] - 1) < 1e-12 && fabs(c[0].R[5] + 1) < 1e-12);
  assert_true(fabs(c[0].t[2] - 4) < 1e-12 && fabs(c[0].t[0]) < 1e-12);
  free(c);
  free(names);
  /* A whole number of radians is a number: 1 rad over 800 px. */
  p = write_file("t_int.json", "{\"camera_angle_x\": 1, \"frames\": "
                               "[{\"file_path\": \"./r_0\", "
                               "\"transform_matrix\": [[1,0,0,0],[0,0,-1,-4],"
                               "[0,1,0,0],[0,0,0,1]]}]}");
  assert_int_equal(hc_calib_read(HC_CALIB_NERF, p, &c, &n, &names), HC_OK);
  hc_calib_set_size(HC_CALIB_NERF, &c[0], 800, 800);
  assert_true(fabs(c[0].K[0] - 400 / tan(0.5)) < 1e-9);
  free(c);
  free(names);
  p = write_file("t_bad.json", "{\"frames\": []}");
  assert_int_equal(hc_calib_read(HC_CALIB_NERF, p, &c, &n, &names),
                   HC_E_FORMAT);
  /* A frame that is a list, not an object: OpenCV throws once the frame
   * buffers exist (the sanitizer build's leak check sees them freed). */
  p = write_file("t_list.json", "{\"camera_angle_x\": 1, \"frames\": "
                                "[[1, 2, 3]]}");
  assert_int_equal(hc_calib_read(HC_CALIB_NERF, p, &c, &n, &names),
                   HC_E_FORMAT);
  assert_int_equal(n, 0);
}

static void test_pmatrix(void **state) {
  (void)state;
  /* K = [500 1 320; 0 510 240; 0 0 1], R = rotation by 90 deg about z
   * (rows (0 1 0) (-1 0 0) (0 0 1)), t = (0.1, -0.2, 3); P = K [R | t],
   * multiplied out by hand and scaled by -2 (P is up to scale). */
  double K[9] = {500, 1, 320, 0, 510, 240, 0, 0, 1};
  double R[9] = {0, 1, 0, -1, 0, 0, 0, 0, 1}, t[3] = {0.1, -0.2, 3};
  char text[1024];
  int o = 0;
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 4; c++) {
      double v = 0;
      for (int k = 0; k < 3; k++)
        v += K[3 * r + k] * (c < 3 ? R[3 * k + c] : t[k]);
      o += snprintf(text + o, sizeof text - (size_t)o, "%.17g ", -2 * v);
    }
  const char *p = write_file("P.txt", text);
  hc_rig_camera *cams;
  int n;
  assert_int_equal(hc_calib_read(HC_CALIB_PMATRIX, p, &cams, &n, NULL), HC_OK);
  assert_int_equal(n, 1);
  for (int i = 0; i < 9; i++) {
    assert_true(fabs(cams[0].K[i] - K[i]) < 1e-9);
    assert_true(fabs(cams[0].R[i] - R[i]) < 1e-12);
  }
  for (int i = 0; i < 3; i++)
    assert_true(fabs(cams[0].t[i] - t[i]) < 1e-12);
  free(cams);
  /* The same camera 3 m away in mm, as DLT gives it (unit Frobenius
   * norm): det of the left 3x3 is ~1e-13, yet P is far from singular. */
  double t2[3] = {100, -200, 3000}, Pn[12], fro = 0;
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 4; c++) {
      double v = 0;
      for (int k = 0; k < 3; k++)
        v += K[3 * r + k] * (c < 3 ? R[3 * k + c] : t2[k]);
      Pn[4 * r + c] = v;
      fro += v * v;
    }
  for (int i = 0; i < 12; i++)
    Pn[i] /= sqrt(fro);
  double K2[9], R2[9], tt[3];
  assert_int_equal(hc_calib_decompose_p(Pn, K2, R2, tt), HC_OK);
  for (int i = 0; i < 9; i++) {
    assert_true(fabs(K2[i] - K[i]) < 1e-6);
    assert_true(fabs(R2[i] - R[i]) < 1e-9);
  }
  for (int i = 0; i < 3; i++)
    assert_true(fabs(tt[i] - t2[i]) < 1e-6);
  /* Rank 2 at any scale is still singular. */
  const double P2[12] = {1e-3, 0, 0, 0, 0, 1e-3, 0, 0, 1e-3, 1e-3, 0, 1};
  assert_int_equal(hc_calib_decompose_p(P2, K2, R2, tt), HC_E_FORMAT);
  p = write_file("P_bad.txt", "1 2 3 4 5 6 7 8 9 10 11 12 13");
  assert_int_equal(hc_calib_read(HC_CALIB_PMATRIX, p, &cams, &n, NULL),
                   HC_E_FORMAT);
  p = write_file("P_sing.txt", "1 0 0 0 1 0 0 0 1 0 0 0");
  assert_int_equal(hc_calib_read(HC_CALIB_PMATRIX, p, &cams, &n, NULL),
                   HC_E_FORMAT);
}

/* The rig reader: a written rig round-trips; bad ones name camera and
 * field. */
static void test_rig_read(void **state) {
  (void)state;
  hc_pinhole p = {.width = 64,
                  .height = 48,
                  .fx = 50,
                  .fy = 51,
                  .cx = 32,
                  .cy = 24,
                  .k1 = 0.01};
  double eye[3] = {2, 0, 1}, at[3] = {0, 0, 1}, up[3] = {0, 0, 1};
  assert_int_equal(hc_pose_look_at(p.R, p.t, eye, at, up), HC_OK);
  hc_rig_camera w[2];
  hc_rig_from_pinhole(&w[0], 3, &p);
  hc_rig_from_pinhole(&w[1], 4, &p);
  snprintf(path, sizeof path, "%s/rig.yml", dir);
  assert_int_equal(hc_rig_write(path, w, 2), HC_OK);
  hc_rig_camera *r;
  int n;
  assert_int_equal(hc_rig_load(path, &r, &n), HC_OK);
  assert_int_equal(n, 2);
  /* Values equal (%.17g round-trips; -0 may come back as 0). */
  assert_int_equal(r[1].id, 4);
  assert_int_equal(r[1].width, 64);
  for (int i = 0; i < 9; i++)
    assert_true(r[1].K[i] == w[1].K[i] && r[1].R[i] == w[1].R[i]);
  for (int i = 0; i < 3; i++)
    assert_true(r[1].t[i] == w[1].t[i]);
  assert_true(r[1].dist[0] == 0.01);
  free(r);
  w[1].K[4] = 0; /* singular K */
  assert_int_equal(hc_rig_write(path, w, 2), HC_OK);
  assert_int_equal(hc_rig_load(path, &r, &n), HC_E_FORMAT);
  assert_non_null(strstr(hc_last_error(), "camera 4"));
  assert_non_null(strstr(hc_last_error(), "'K'"));
  w[1].K[4] = 51;
  w[1].R[1] *= 1.01; /* R[0][1] = 1 here: no longer orthonormal */
  assert_int_equal(hc_rig_write(path, w, 2), HC_OK);
  assert_int_equal(hc_rig_load(path, &r, &n), HC_E_FORMAT);
  assert_non_null(strstr(hc_last_error(), "'R'"));
  /* A coefficient of 1e308 is finite, but the fold search's polynomial
   * overflowed on it and gave a camera that never votes. */
  w[1].R[1] /= 1.01;
  w[1].dist[1] = 1e308;
  assert_int_equal(hc_rig_write(path, w, 2), HC_OK);
  assert_int_equal(hc_rig_load(path, &r, &n), HC_E_FORMAT);
  assert_non_null(strstr(hc_last_error(), "'distortion' coefficient 1"));
  w[1].dist[1] = -HC_RIG_MAX_DISTORTION; /* the limit itself is allowed */
  assert_int_equal(hc_rig_write(path, w, 2), HC_OK);
  assert_int_equal(hc_rig_load(path, &r, &n), HC_OK);
  free(r);
  const char *bad = write_file("m.yml", "%YAML:1.0\n---\ncameras:\n   -\n"
                                        "      id: 9\n      model: fisheye\n");
  assert_int_equal(hc_rig_load(bad, &r, &n), HC_E_FORMAT);
  assert_non_null(strstr(hc_last_error(), "camera 9"));
  assert_non_null(strstr(hc_last_error(), "fisheye"));
  bad = write_file("f.yml", "%YAML:1.0\n---\ncameras:\n   -\n      id: 2\n"
                            "      model: pinhole\n      image_width: 4\n"
                            "      image_height: 4\n");
  assert_int_equal(hc_rig_load(bad, &r, &n), HC_E_FORMAT);
  assert_non_null(strstr(hc_last_error(), "'K' missing"));
  /* A corrupt size is refused before OpenCV allocates it (2e9 columns of
   * doubles: the sanitizer build's allocator aborted on it). */
  bad = write_file("k.yml", "%YAML:1.0\n---\ncameras:\n   -\n      id: 2\n"
                            "      model: pinhole\n      image_width: 4\n"
                            "      image_height: 4\n      K: !!opencv-matrix\n"
                            "         rows: 3\n         cols: 2000000000\n"
                            "         dt: d\n         data: [ 1, 0, 2, 0, 1, 2,"
                            " 0, 0, 1 ]\n");
  assert_int_equal(hc_rig_load(bad, &r, &n), HC_E_FORMAT);
  assert_non_null(strstr(hc_last_error(), "'K' must be a 3x3 matrix"));
}

static int setup(void **state) {
  (void)state;
  return mkdtemp(dir) ? 0 : -1;
}
static int teardown(void **state) {
  (void)state;
  const char *names[] = {"CalibParams.txt", "bad.txt",    "bad2.txt",
                         "m_par.txt",       "m_bad.txt",  "m_strict.txt",
                         "transforms.json", "t_int.json", "t_bad.json",
                         "P.txt",           "P_bad.txt",  "P_sing.txt",
                         "rig.yml",         "m.yml",      "f.yml",
                         "t_list.json",     "k.yml"};
  for (size_t i = 0; i < sizeof names / sizeof *names; i++) {
    snprintf(path, sizeof path, "%s/%s", dir, names[i]);
    unlink(path);
  }
  rmdir(dir);
  return 0;
}

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_tsinghua),
                                     cmocka_unit_test(test_middlebury),
                                     cmocka_unit_test(test_middlebury_strict),
                                     cmocka_unit_test(test_nerf),
                                     cmocka_unit_test(test_pmatrix),
                                     cmocka_unit_test(test_rig_read)};
  return cmocka_run_group_tests(tests, setup, teardown);
}
