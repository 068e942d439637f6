/* Mesh preview (src/hull/preview.h) and vertex colour (src/hull/colour.h)
 * on generated cubes and cameras. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "../src/hull/colour.h"
#include "../src/hull/preview.h"

/* Cube of half size h around c, every face an s x s grid of quads (two
 * triangles each, counter-clockwise seen from outside), vertices shared
 * along the edges: closed and consistently oriented. */
static void make_cube(hc_mesh *m, const double c[3], double h, int s) {
  int n1 = s + 1, *id = malloc((size_t)n1 * n1 * n1 * sizeof *id);
  assert_non_null(id);
  for (int i = 0; i < n1 * n1 * n1; i++)
    id[i] = -1;
  for (int a = 0; a < 3; a++)
    for (int side = 0; side < 2; side++) {
      int u = (a + 1) % 3, w = (a + 2) % 3, q[4];
      for (int iw = 0; iw < s; iw++)
        for (int iu = 0; iu < s; iu++) {
          int du[4] = {0, 1, 1, 0}, dw[4] = {0, 0, 1, 1};
          for (int k = 0; k < 4; k++) {
            int g[3];
            g[a] = side ? s : 0, g[u] = iu + du[k], g[w] = iw + dw[k];
            int *slot = &id[(g[2] * n1 + g[1]) * n1 + g[0]];
            if (*slot < 0)
              assert_int_equal(
                  hc_mesh_add_vertex(m, c[0] - h + 2 * h * g[0] / s,
                                     c[1] - h + 2 * h * g[1] / s,
                                     c[2] - h + 2 * h * g[2] / s, slot),
                  HC_OK);
            q[k] = *slot;
          }
          /* e_u x e_w = +e_a: counter-clockwise from the + side */
          if (side) {
            assert_int_equal(hc_mesh_add_face(m, q[0], q[1], q[2]), HC_OK);
            assert_int_equal(hc_mesh_add_face(m, q[0], q[2], q[3]), HC_OK);
          } else {
            assert_int_equal(hc_mesh_add_face(m, q[0], q[2], q[1]), HC_OK);
            assert_int_equal(hc_mesh_add_face(m, q[0], q[3], q[2]), HC_OK);
          }
        }
    }
  free(id);
}

static void look_at_camera(hc_rig_camera *rc, int id, const double eye[3],
                           const double up[3], int w, int h, double f) {
  hc_pinhole p = {.width = w,
                  .height = h,
                  .fx = f,
                  .fy = f,
                  .cx = (w - 1) / 2.0,
                  .cy = (h - 1) / 2.0};
  double at[3] = {0, 0, 0};
  assert_int_equal(hc_pose_look_at(p.R, p.t, eye, at, up), HC_OK);
  hc_rig_from_pinhole(rc, id, &p);
}

static void test_cube_mesh(void **state) {
  (void)state;
  hc_mesh m = {0};
  double c[3] = {0, 0, 0};
  make_cube(&m, c, 0.5, 4);
  /* 6 faces x 16 quads x 2 = 192 triangles; 5^3 - 3^3 = 98 vertices. */
  assert_int_equal(m.nf, 192);
  assert_int_equal(m.nv, 98);
  assert_int_equal(hc_mesh_check_closed(&m), 0);
  assert_true(fabs(hc_mesh_volume(&m) - 1) < 1e-6);
  hc_mesh_release(&m);
}

/* Convex hull (monotone chain, counter-clockwise in (u, v)) of n points. */
static int convex_hull(double (*p)[2], int n, double (*h)[2]) {
  for (int i = 1; i < n; i++) /* sort by u, then v */
    for (int j = i;
         j > 0 && (p[j][0] < p[j - 1][0] ||
                   (p[j][0] == p[j - 1][0] && p[j][1] < p[j - 1][1]));
         j--) {
      double t0 = p[j][0], t1 = p[j][1];
      p[j][0] = p[j - 1][0], p[j][1] = p[j - 1][1];
      p[j - 1][0] = t0, p[j - 1][1] = t1;
    }
  int k = 0;
  for (int pass = 0; pass < 2; pass++) {
    int start = k;
    for (int ii = 0; ii < n; ii++) {
      int i = pass ? n - 1 - ii : ii;
      while (k >= start + 2 &&
             (h[k - 1][0] - h[k - 2][0]) * (p[i][1] - h[k - 2][1]) -
                     (h[k - 1][1] - h[k - 2][1]) * (p[i][0] - h[k - 2][0]) <=
                 0)
        k--;
      h[k][0] = p[i][0], h[k][1] = p[i][1], k++;
    }
    k--; /* the last point starts the other chain */
  }
  return k;
}

/* Signed distance of (x, y) to the convex polygon (positive inside). */
static double poly_dist(double (*h)[2], int n, double x, double y) {
  double d = INFINITY;
  for (int i = 0; i < n; i++) {
    const double *a = h[i], *b = h[(i + 1) % n];
    double ex = b[0] - a[0], ey = b[1] - a[1], l = sqrt(ex * ex + ey * ey);
    d = fmin(d, (ex * (y - a[1]) - ey * (x - a[0])) / l);
  }
  return d;
}

static int is_bg(const hc_image *im, int x, int y) {
  const uint8_t *p = hc_image_px(im, x, y);
  return p[0] == HC_PREVIEW_BG && p[1] == HC_PREVIEW_BG &&
         p[2] == HC_PREVIEW_BG;
}

/* The silhouette of a cube is the convex hull of its 8 projected corners:
 * every pixel centre more than 0.5 px inside it is drawn, every one more
 * than 0.5 px outside is background, and the drawn count is the polygon's
 * area within half a pixel along its perimeter. */
static void test_preview_coverage(void **state) {
  (void)state;
  hc_mesh m = {0};
  double c[3] = {0, 0, 0}, eye[3] = {3, 1.5, 1.2}, up[3] = {0, 0, 1};
  make_cube(&m, c, 0.5, 1);
  hc_rig_camera rc;
  look_at_camera(&rc, 7, eye, up, 161, 121, 150);
  hc_preview_view pv;
  assert_int_equal(hc_preview_from_rig(&pv, &rc, 0, 0), HC_OK);
  hc_image im;
  assert_int_equal(hc_mesh_preview(&m, &pv, &im), HC_OK);
  assert_int_equal(im.width, 161);
  assert_int_equal(im.channels, 3);
  hc_pinhole p = {
      .width = 161, .height = 121, .fx = 150, .fy = 150, .cx = 80, .cy = 60};
  memcpy(p.R, rc.R, sizeof p.R);
  memcpy(p.t, rc.t, sizeof p.t);
  double pts[8][2], hull[16][2];
  for (int i = 0; i < 8; i++) {
    double X[3] = {i & 1 ? 0.5 : -0.5, i & 2 ? 0.5 : -0.5, i & 4 ? 0.5 : -0.5};
    assert_true(hc_pinhole_project(&p, X, &pts[i][0], &pts[i][1]));
  }
  int nh = convex_hull(pts, 8, hull);
  assert_int_equal(nh, 6); /* a general view of a cube: a hexagon */
  double area = 0, perim = 0;
  for (int i = 0; i < nh; i++) {
    const double *a = hull[i], *b = hull[(i + 1) % nh];
    area += a[0] * b[1] - a[1] * b[0];
    perim += hypot(b[0] - a[0], b[1] - a[1]);
  }
  area /= 2;
  assert_true(area > 1000); /* the cube is well resolved */
  long drawn = 0;
  for (int y = 0; y < im.height; y++)
    for (int x = 0; x < im.width; x++) {
      double d = poly_dist(hull, nh, x, y);
      int bg = is_bg(&im, x, y);
      drawn += !bg;
      if (d > 0.5)
        assert_false(bg);
      else if (d < -0.5)
        assert_true(bg);
    }
  assert_true(fabs(drawn - area) <= 0.5 * perim);
  /* Headlight: the face most facing the eye (+x: eye direction (3, 1.5,
   * 1.2) / 3.56 has cosines 0.84, 0.42, 0.34 with +x, +y, +z) is the
   * brightest, then +y, then +z. Sampled at the face centres. */
  double fc[3][3] = {{0.5, 0, 0}, {0, 0.5, 0}, {0, 0, 0.5}};
  int lum[3];
  for (int k = 0; k < 3; k++) {
    double u, v;
    assert_true(hc_pinhole_project(&p, fc[k], &u, &v));
    lum[k] = *hc_image_px(&im, (int)floor(u + 0.5), (int)floor(v + 0.5));
  }
  /* 200 (0.15 + 0.85 cos): about 173, 101, 88 */
  assert_true(lum[0] > 160 && lum[0] < 185);
  assert_true(lum[1] > lum[2] + 5 && lum[0] > lum[1] + 50);
  hc_image_release(&im);
  /* Half size: K scaled, the area a quarter (within the boundary band). */
  assert_int_equal(hc_preview_from_rig(&pv, &rc, 81, 61), HC_OK);
  assert_int_equal(hc_mesh_preview(&m, &pv, &im), HC_OK);
  long half = 0;
  for (int y = 0; y < im.height; y++)
    for (int x = 0; x < im.width; x++)
      half += !is_bg(&im, x, y);
  assert_true(fabs(half - area / 4) <= 0.25 * perim + 4);
  hc_image_release(&im);
  hc_mesh_release(&m);
}

/* Orbit: the camera looks at the cube's centre from every azimuth, so the
 * centre pixel is drawn and the corners are background. */
static void test_preview_orbit(void **state) {
  (void)state;
  hc_mesh m = {0};
  double c[3] = {10, -4, 2};
  make_cube(&m, c, 0.3, 2);
  for (int az = 0; az < 360; az += 45) {
    hc_preview_view pv;
    assert_int_equal(hc_preview_orbit(&pv, &m, NULL, NULL, az, 20, 64, 48),
                     HC_OK);
    hc_image im;
    assert_int_equal(hc_mesh_preview(&m, &pv, &im), HC_OK);
    assert_false(is_bg(&im, 32, 24));
    assert_true(is_bg(&im, 0, 0) && is_bg(&im, 63, 47));
    hc_image_release(&im);
  }
  /* Rig orbit: up from the cameras (here -y of a camera looking along
   * +x with world z up). */
  hc_rig_camera rc;
  double eye[3] = {15, -4, 2}, up[3] = {0, 0, 1};
  look_at_camera(&rc, 0, eye, up, 64, 48, 60);
  hc_preview_view pv;
  assert_int_equal(hc_preview_orbit_rig(&pv, &m, &rc, 1, 0, 64, 48), HC_OK);
  double C[3];
  hc_pose_center(pv.R, pv.t, C);
  assert_true(C[0] > 10.5 && C[2] > 2); /* on the first camera's side, above */
  /* Bad parameters. */
  assert_int_equal(hc_preview_orbit(&pv, &m, NULL, NULL, 0, 90, 64, 48),
                   HC_E_INVAL);
  assert_int_equal(hc_preview_orbit(&pv, &m, NULL, NULL, 0, 20, 0, 48),
                   HC_E_INVAL);
  hc_mesh_release(&m);
}

/* Colours: red camera head-on to +x (5, 0, 0), green oblique (4, 3, 0)
 * seeing +x (dot about 0.76) and +y (about 0.58), blue above (0, 0, 5)
 * seeing only +z; nothing sees -x, -y, -z (every dot is negative). With a
 * blocker cube between the red camera and the +x face, the +x face goes
 * to the next camera that sees it: green. */
static hc_view views[3];
static hc_image cimg[3];

static void colour_rig(void) {
  double eyes[3][3] = {{5, 0, 0}, {4, 3, 0}, {0, 0, 5}};
  double ups[3][3] = {{0, 0, 1}, {0, 0, 1}, {0, 1, 0}};
  uint8_t col[3][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}};
  for (int k = 0; k < 3; k++) {
    hc_rig_camera rc;
    look_at_camera(&rc, 10 + k, eyes[k], ups[k], 160, 120, 100);
    assert_int_equal(hc_view_from_rig(&views[k], &rc, NULL), HC_OK);
    assert_int_equal(hc_image_new(&cimg[k], 160, 120, 3), HC_OK);
    for (int y = 0; y < 120; y++)
      for (int x = 0; x < 160; x++)
        memcpy(hc_image_px(&cimg[k], x, y), col[k], 3);
  }
}

/* Colour of the vertex at p, which must exist. */
static const uint8_t *colour_at(const hc_mesh *m, double x, double y,
                                double z) {
  for (int i = 0; i < m->nv; i++) {
    const float *v = m->v + 3 * (size_t)i;
    if (fabs(v[0] - x) + fabs(v[1] - y) + fabs(v[2] - z) < 1e-6)
      return m->rgb + 3 * (size_t)i;
  }
  fail_msg("no vertex at (%g, %g, %g)", x, y, z);
  return NULL;
}

static void expect(const uint8_t *rgb, int r, int g, int b) {
  assert_int_equal(rgb[0], r);
  assert_int_equal(rgb[1], g);
  assert_int_equal(rgb[2], b);
}

static void check_faces(const hc_mesh *m, int blocked) {
  for (int i = 1; i < 4; i++) /* interior vertices: 3 x 3 per face */
    for (int j = 1; j < 4; j++) {
      double a = -0.5 + 0.25 * i, b = -0.5 + 0.25 * j;
      if (blocked)
        expect(colour_at(m, 0.5, a, b), 0, 255, 0);
      else
        expect(colour_at(m, 0.5, a, b), 255, 0, 0);
      expect(colour_at(m, a, 0.5, b), 0, 255, 0);
      expect(colour_at(m, a, b, 0.5), 0, 0, 255);
      expect(colour_at(m, -0.5, a, b), 128, 128, 128);
      expect(colour_at(m, a, -0.5, b), 128, 128, 128);
      expect(colour_at(m, a, b, -0.5), 128, 128, 128);
    }
}

static void test_colour(void **state) {
  (void)state;
  colour_rig();
  hc_mesh m = {0};
  double c[3] = {0, 0, 0}, cb[3] = {3, 0, 0};
  make_cube(&m, c, 0.5, 4);
  hc_colour_stats st;
  assert_int_equal(hc_mesh_colour(&m, views, cimg, 3, 2, &st), HC_OK);
  check_faces(&m, 0);
  assert_int_equal(st.coloured + st.unseen, m.nv);
  /* The blocker: a cube of half size 0.3 at (3, 0, 0) covers every ray
   * from the +x face to the red camera (at x = 2.7 the ray from (0.5, y,
   * z) is within 0.51 |y|, |z| <= 0.26 of the axis) and none to green. */
  make_cube(&m, cb, 0.3, 2);
  assert_int_equal(hc_mesh_colour(&m, views, cimg, 3, 1, &st), HC_OK);
  check_faces(&m, 1);
  expect(colour_at(&m, 3.3, 0, 0), 255, 0, 0); /* the blocker faces red */
  /* One ray per coloured vertex, two for the 9 blocked +x ones at least. */
  assert_true(st.rays >= st.coloured + 9);
  /* Colour files: PLY with red/green/blue, OBJ with v x y z r g b. */
  char ply[] = "/tmp/hc_colour_XXXXXX";
  int fd = mkstemp(ply);
  assert_true(fd >= 0);
  close(fd);
  assert_int_equal(hc_mesh_save_ply(&m, ply), HC_OK);
  FILE *f = fopen(ply, "rb");
  char buf[4096];
  size_t len = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[len] = 0;
  assert_non_null(strstr(buf, "property uchar red\nproperty uchar green\n"
                              "property uchar blue\n"));
  assert_int_equal(hc_mesh_save_obj(&m, ply), HC_OK);
  f = fopen(ply, "r");
  len = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[len] = 0;
  float x, y, z, r, g, b;
  /* first vertex: a corner of the first cube (-x face): grey 128/255 */
  assert_int_equal(sscanf(strchr(buf, '\n') + 1, "v %f %f %f %f %f %f", &x, &y,
                          &z, &r, &g, &b),
                   6);
  assert_true(fabs(r - 128 / 255.0) < 1e-3);
  unlink(ply);
  /* Bad input: an image of the wrong size. */
  hc_image small;
  assert_int_equal(hc_image_new(&small, 10, 10, 3), HC_OK);
  hc_image imgs[3] = {small, cimg[1], cimg[2]};
  assert_int_equal(hc_mesh_colour(&m, views, imgs, 3, 1, &st), HC_E_SIZE);
  hc_image_release(&small);
  for (int k = 0; k < 3; k++)
    hc_image_release(&cimg[k]);
  hc_mesh_release(&m);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_cube_mesh), cmocka_unit_test(test_preview_coverage),
      cmocka_unit_test(test_preview_orbit), cmocka_unit_test(test_colour)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
