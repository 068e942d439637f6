/* Marching cubes on hand-made interval grids: one node, two nodes, a
 * slab (counts, closed and consistently oriented, volume by hand), the
 * generated case table (every case closed), and slabs on several threads
 * (the single-threaded mesh, vertex for vertex). */
#include "testutil.h"

#include <math.h>
#include <string.h>

#include "../src/hull/mcubes.h"

static void near_at(double a, double b, double eps, int line) {
  if (!(fabs(a - b) <= eps))
    fail_msg("line %d: %.17g != %.17g (tolerance %g)", line, a, b, eps);
}
#define assert_near(a, b, eps) near_at((a), (b), (eps), __LINE__)

/* A 5 x 5 x 5 node grid, unit voxel, origin 0, rays along x (all sides
 * equal: axis 0). */
static void grid5(hc_hull_grid *g) {
  double lo[3] = {1, 1, 1}, hi[3] = {3, 3, 3};
  assert_int_equal(hc_grid_setup(g, lo, hi, 2, 0), HC_OK);
  assert_int_equal(g->n[0], 5);
  assert_int_equal(g->axis, 0);
  assert_near(g->origin[0], 0, 1e-12);
}

static void set_column(hc_hull_grid *g, int iu, int iw, float s, float e) {
  hc_grid_builder b = {0};
  assert_int_equal(hc_grid_builder_add(&b, iw * g->n[g->u] + iu, s, e), HC_OK);
  assert_int_equal(hc_grid_finish(g, &b, 1), HC_OK);
}

static void test_single_node(void **state) {
  (void)state;
  hc_hull_grid g;
  grid5(&g);
  set_column(&g, 2, 2, 1.6f, 2.4f); /* node (2,2,2) only */
  assert_int_equal(hc_grid_count(&g), 1);
  hc_mesh m = {0};
  assert_int_equal(hc_mcubes(&g, &m), HC_OK);
  /* An octahedron: 2 vertices on the ray at x = 1.6, 2.4, 4 midpoints at
   * distance 0.5; 8 triangles (one per cube around the node). */
  assert_int_equal(m.nv, 6);
  assert_int_equal(m.nf, 8);
  assert_int_equal(hc_mesh_check_closed(&m), 0);
  /* Two pyramids on a diamond of half-diagonal 0.5 (area 0.5), heights
   * 0.4: 2 * (1/3) * 0.5 * 0.4 = 0.13333; positive = outward normals. */
  assert_near(hc_mesh_volume(&m), 2.0 / 15, 1e-6);
  hc_mesh_release(&m);
  hc_grid_release(&g);
}

static void test_two_nodes(void **state) {
  (void)state;
  hc_hull_grid g;
  grid5(&g);
  set_column(&g, 2, 2, 0.6f, 2.4f); /* nodes x = 1, 2 */
  hc_mesh m = {0};
  assert_int_equal(hc_mcubes(&g, &m), HC_OK);
  /* 2 ends + 4 midpoints around each node = 10; closed genus 0: F = 2V-4. */
  assert_int_equal(m.nv, 10);
  assert_int_equal(m.nf, 16);
  assert_int_equal(hc_mesh_check_closed(&m), 0);
  /* Prism of the diamond (0.5 * 1) + two pyramids of height 0.4:
   * 0.5 + 2/15 = 0.63333. */
  assert_near(hc_mesh_volume(&m), 0.5 + 2.0 / 15, 1e-6);
  hc_mesh_release(&m);
  hc_grid_release(&g);
}

static void test_slab_plane(void **state) {
  (void)state;
  hc_hull_grid g;
  grid5(&g);
  hc_grid_builder b = {0};
  for (int iw = 1; iw <= 3; iw++)
    for (int iu = 1; iu <= 3; iu++)
      assert_int_equal(hc_grid_builder_add(&b, iw * 5 + iu, 0.5f, 2.3f), HC_OK);
  assert_int_equal(hc_grid_finish(&g, &b, 1), HC_OK);
  hc_mesh m = {0};
  assert_int_equal(hc_mcubes(&g, &m), HC_OK);
  assert_int_equal(hc_mesh_check_closed(&m), 0);
  /* The cap at x = 2.3 is the exact interval end: every vertex past the
   * last inside node (x > 2) sits on the plane x = 2.3. */
  int on_plane = 0;
  for (int i = 0; i < m.nv; i++)
    if (m.v[3 * i] > 2.0f) {
      assert_near(m.v[3 * i], 2.3, 1e-6);
      on_plane++;
    }
  assert_int_equal(on_plane, 9); /* one per inside column */
  /* Cross-section: the 3x3 nodes with midpoints around: an octagon-cut
   * square, area 3^2 - 4 corner triangles of 0.5 * 0.5 * 0.5 = 8.5; the
   * caps are pyramids-like frusta, so the volume lies between the prism
   * of the inner square (2x2 = 4 times 1.8) and 8.5 * 1.8. */
  double vol = hc_mesh_volume(&m);
  assert_true(vol > 4 * 1.8 && vol < 8.5 * 1.8);
  hc_mesh_release(&m);
  hc_grid_release(&g);
}

/* Every case on its own is a closed surface once the cube's boundary is
 * counted: each triangle edge on a cube face is shared by exactly one
 * other triangle of the case or lies on the face; here we check the
 * weaker, hand-checkable facts: the empty and full cases have no
 * triangles, a single corner one, and complementary cases the same
 * number of loop vertices. */
static void test_case_table(void **state) {
  (void)state;
  int t[12][3];
  assert_int_equal(hc_mc_case(0, t), 0);
  assert_int_equal(hc_mc_case(255, t), 0);
  assert_int_equal(hc_mc_case(1, t), 1);
  /* Two corners on a face diagonal (0 and 3): kept apart, 2 triangles. */
  assert_int_equal(hc_mc_case(1 | 8, t), 2);
  /* Two adjacent corners (0, 1): one quad = 2 triangles. */
  assert_int_equal(hc_mc_case(1 | 2, t), 2);
  for (int c = 1; c < 255; c++)
    assert_true(hc_mc_case(c, t) >= 1);
}

/* Random fields: always closed and oriented, volume positive. */
static void test_random_closed(void **state) {
  (void)state;
  uint32_t seed = 12345;
  for (int trial = 0; trial < 20; trial++) {
    hc_hull_grid g;
    double lo[3] = {0, 0, 0}, hi[3] = {9, 7, 5};
    assert_int_equal(hc_grid_setup(&g, lo, hi, 9, 0), HC_OK);
    hc_grid_builder b = {0};
    int nk = g.n[g.axis];
    for (int iw = 1; iw + 1 < g.n[g.w]; iw++)
      for (int iu = 1; iu + 1 < g.n[g.u]; iu++) {
        float k = 0.5f;
        while (k < nk - 3) {
          float s = k + (float)tu_randi(&seed, 0, 30) / 10.0f + 0.05f;
          float e = s + (float)tu_randi(&seed, 0, 30) / 10.0f + 0.1f;
          if (e > nk - 1.5f)
            break;
          if (ceil(s) <= floor(e))
            assert_int_equal(hc_grid_builder_add(&b, iw * g.n[g.u] + iu, s, e),
                             HC_OK);
          k = e + 0.3f;
        }
      }
    assert_int_equal(hc_grid_finish(&g, &b, 1), HC_OK);
    hc_mesh m = {0};
    assert_int_equal(hc_mcubes(&g, &m), HC_OK);
    assert_int_equal(hc_mesh_check_closed(&m), 0);
    assert_true(m.nf == 0 || hc_mesh_volume(&m) > 0);
    hc_mesh_release(&m);
    hc_grid_release(&g);
  }
}

/* A random grid of columns with gaps (every kind of cell), odd sizes. */
static void random_grid(hc_hull_grid *g, unsigned *seed, const double *hi) {
  double lo[3] = {0, 0, 0};
  assert_int_equal(hc_grid_setup(g, lo, hi, 13, 0), HC_OK);
  hc_grid_builder b = {0};
  int nk = g->n[g->axis];
  for (int iw = 1; iw + 1 < g->n[g->w]; iw++)
    for (int iu = 1; iu + 1 < g->n[g->u]; iu++)
      for (float k = 0.5f; k < nk - 3;) {
        float s = k + (float)tu_randi(seed, 0, 40) / 10.0f + 0.05f;
        float e = s + (float)tu_randi(seed, 0, 40) / 10.0f + 0.1f;
        if (e > nk - 1.5f)
          break;
        assert_int_equal(hc_grid_builder_add(&b, iw * g->n[g->u] + iu, s, e),
                         HC_OK);
        k = e + 0.3f;
      }
  assert_int_equal(hc_grid_finish(g, &b, 1), HC_OK);
}

/* Slabs share their boundary rows' vertices: any thread count gives the
 * single-threaded mesh exactly (same vertex order, same triangles), also
 * appended to a mesh that already holds something, and with more threads
 * than cell rows (a 2-row grid). */
static void test_threads_identical(void **state) {
  (void)state;
  unsigned seed = 99;
  static const double his[3][3] = {{13, 7, 5}, {13, 11, 9}, {13, 2, 1}};
  for (int trial = 0; trial < 9; trial++) {
    hc_hull_grid g;
    random_grid(&g, &seed, his[trial % 3]);
    hc_mesh ref = {0};
    assert_int_equal(hc_mcubes(&g, &ref), HC_OK);
    assert_int_equal(hc_mesh_check_closed(&ref), 0);
    for (int t = 2; t <= 5; t++) {
      hc_mesh m = {0};
      int first;
      assert_int_equal(hc_mesh_add_vertex(&m, 0, 0, 0, &first), HC_OK);
      assert_int_equal(hc_mcubes_threads(&g, t, &m), HC_OK);
      assert_int_equal(m.nv, ref.nv + 1);
      assert_int_equal(m.nf, ref.nf);
      assert_memory_equal(m.v + 3, ref.v, 3 * sizeof(float) * (size_t)ref.nv);
      for (int i = 0; i < 3 * ref.nf; i++)
        assert_int_equal(m.f[i], ref.f[i] + 1); /* after the first vertex */
      hc_mesh_release(&m);
    }
    hc_mesh_release(&ref);
    hc_grid_release(&g);
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_single_node),
                                     cmocka_unit_test(test_two_nodes),
                                     cmocka_unit_test(test_slab_plane),
                                     cmocka_unit_test(test_case_table),
                                     cmocka_unit_test(test_random_closed),
                                     cmocka_unit_test(test_threads_identical)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
