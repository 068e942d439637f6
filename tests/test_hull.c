/* Both ray cores (image-space and Embree) against analytic shapes and against
 * voxel carving, on generated cameras and masks, and against a synthetic studio
 * take's ground-truth occupancy. */
#include "testutil.h"

#include <math.h>
#include <string.h>

#include "../src/synth/take.h"
#include "../src/synth/truth.h"

#include "../src/hull/carve.h"
#include "../src/hull/frame.h"
#include "../src/hull/hull.h"
#include "../src/hull/mcubes.h"

#define NCAM 12
static hc_rig_camera rig[NCAM];
static hc_view views[NCAM];
static hc_image masks[NCAM];

/* The test cameras' intrinsics: 160x120, f = 200, centred. */
static hc_pinhole test_pinhole(void) {
  return (hc_pinhole){.width = 160,
                      .height = 120,
                      .fx = 200,
                      .fy = 200,
                      .cx = 79.5,
                      .cy = 59.5};
}

/* 12 cameras on two rings (radius 4, heights 0 and +-2) looking at the
 * origin, 160x120, f = 200. */
static void make_cameras(void) {
  for (int c = 0; c < NCAM; c++) {
    double a = 2 * M_PI * c / 6 + (c >= 6 ? 0.5 : 0);
    double eye[3] = {4 * cos(a), 4 * sin(a), c >= 6 ? 2.0 : -1.0};
    double at[3] = {0, 0, 0}, up[3] = {0, 0, 1};
    hc_pinhole p = test_pinhole();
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
        double d[3];
        hc_pinhole p = test_pinhole();
        memcpy(p.R, rig[c].R, sizeof p.R);
        memcpy(p.t, rig[c].t, sizeof p.t);
        assert_int_equal(hc_pinhole_unproject(&p, x, y, d), HC_OK);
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

/* The ray core under test: each hull test runs once per core (prestate). */
static hc_hull_core core_of(void **state) {
  return *state ? *(const hc_hull_core *)*state : HC_CORE_IMAGE;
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
  double r = 0.8;
  sphere_masks(r, 0);
  hc_hull *h;
  assert_int_equal(hc_hull_new(&h), HC_OK);
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  o.core = core_of(state);
  o.cells = 64;
  hc_hull_grid g;
  hc_hull_stats st;
  assert_int_equal(hc_hull_compute(h, views, NCAM, &o, &g, &st), HC_OK);
  /* Common view: the silhouettes' frusta hold the sphere: the box covers
   * [-r, r]^3 and is not much larger (12 views). */
  for (int d = 0; d < 3; d++) {
    double lo = g.origin[d] + g.voxel,
           hi = g.origin[d] + (g.n[d] - 2) * g.voxel;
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

/* Ray cores and carving at the same nodes: they may differ only next
 * to the surface (the cones are simplified within 0.5 px, carving rounds
 * to pixel centres): below 2 % of the inside nodes. */
static void test_against_carving_with_holes(void **state) {
  sphere_masks(0.9, 1);
  hc_hull *h;
  assert_int_equal(hc_hull_new(&h), HC_OK);
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  o.core = core_of(state);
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

static int cmp_edge(const void *a, const void *b) {
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return x < y ? -1 : x > y;
}

/* Independent of hc_mesh_check_closed: undirected edges (low, high index)
 * tagged with their direction, sorted. Watertight and consistently
 * oriented: every edge occurs exactly twice, once each way. Returns the
 * number of edges; *bad counts those that break the rule. */
static long edge_check(const hc_mesh *m, long *bad) {
  size_t ne = 3 * (size_t)m->nf;
  uint64_t *e = malloc(ne * sizeof *e);
  assert_non_null(e);
  for (int i = 0; i < m->nf; i++)
    for (int k = 0; k < 3; k++) {
      uint64_t a = (uint64_t)m->f[3 * i + k];
      uint64_t b = (uint64_t)m->f[3 * i + (k + 1) % 3];
      e[3 * (size_t)i + k] = (a < b ? a << 32 | b : b << 32 | a) << 1 | (a > b);
    }
  qsort(e, ne, sizeof *e, cmp_edge);
  long edges = 0;
  *bad = 0;
  for (size_t i = 0; i < ne;) {
    size_t j = i;
    while (j < ne && e[j] >> 1 == e[i] >> 1)
      j++;
    /* two uses: (edge << 1 | 0) then (edge << 1 | 1) after sorting */
    if (j - i != 2 || (e[i] & 1) != 0 || (e[i + 1] & 1) != 1)
      (*bad)++;
    edges++;
    i = j;
  }
  free(e);
  return edges;
}

/* The sphere hull's mesh is a closed, consistently oriented surface of
 * one piece without handles: every edge shared by exactly two triangles
 * with opposite orientations, the signed volume positive, and the Euler
 * characteristic V - E + F = 2 (genus 0), at several resolutions. (The
 * genus caught columns dropped whole when a camera without hits on a ray
 * was decided by the pixel lookup instead of its cone: hc_cone_keeps.) */
static void test_sphere_watertight(void **state) {
  sphere_masks(0.8, 0);
  hc_hull *h;
  assert_int_equal(hc_hull_new(&h), HC_OK);
  int cells[4] = {16, 24, 57, 96};
  for (int i = 0; i < 4; i++) {
    hc_hull_opts o;
    hc_hull_opts_default(&o);
    o.core = core_of(state);
    o.cells = cells[i];
    hc_hull_grid g;
    hc_hull_stats st;
    assert_int_equal(hc_hull_compute(h, views, NCAM, &o, &g, &st), HC_OK);
    hc_mesh m = {0};
    assert_int_equal(hc_mcubes(&g, &m), HC_OK);
    long bad, edges = edge_check(&m, &bad);
    assert_true(m.nf > 100);
    assert_int_equal(bad, 0);
    assert_int_equal(2 * edges, 3L * m.nf); /* closed: E = 3F / 2 */
    assert_int_equal(m.nv - edges + m.nf, 2);
    assert_true(hc_mesh_volume(&m) > 0);
    for (int k = 0; k < m.nf; k++) /* no degenerate index triples */
      assert_true(m.f[3 * k] != m.f[3 * k + 1] &&
                  m.f[3 * k + 1] != m.f[3 * k + 2] &&
                  m.f[3 * k] != m.f[3 * k + 2]);
    hc_mesh_release(&m);
    hc_grid_release(&g);
  }
  hc_hull_free(h);
}

/* A small studio take from the synth library, in memory: 8 cameras
 * (ring of 3.4 m, alternately 1.0 and 2.3 m high), 320x180, one frame,
 * no noise. The hull of its ground-truth masks (255 = actor) against the
 * actor's ground-truth occupancy (1 cm voxels, inside when the centre is
 * in a solid). */
static void take_views(hc_take *t, hc_rig_camera *rc, hc_image *gt) {
  for (int c = 0; c < t->ncam; c++) {
    hc_image rgb;
    assert_int_equal(hc_take_render(t, c, 0, &rgb, &gt[c]), HC_OK);
    hc_image_release(&rgb);
    assert_int_equal(t->views[c].model, HC_CAM_PINHOLE);
    hc_rig_from_pinhole(&rc[c], c, &t->views[c].pin);
  }
}

/* Distance in voxels from GT voxel (i, j, k) to the nearest empty one,
 * searched up to r (r + 1 when none is that close). */
static int occ_depth(const hc_occ *g, int i, int j, int k, int r) {
  int best = r + 1;
  for (int dz = -r; dz <= r; dz++)
    for (int dy = -r; dy <= r; dy++)
      for (int dx = -r; dx <= r; dx++) {
        int x = i + dx, y = j + dy, z = k + dz;
        int in = x >= 0 && y >= 0 && z >= 0 && x < g->nx && y < g->ny &&
                 z < g->nz && g->v[((size_t)z * g->ny + y) * g->nx + x];
        int d = (int)ceil(sqrt(dx * dx + dy * dy + dz * dz));
        if (!in && d < best)
          best = d;
      }
  return best;
}

static void test_synth_take(void **state) {
  char *argv[] = {"synth", "studio", "--out", "/tmp/unused"};
  hc_synth_opts so;
  int help;
  assert_int_equal(hc_synth_parse(4, argv, &so, &help), HC_OK);
  so.width = 320, so.height = 180, so.cameras = 8, so.frames = 1;
  so.noise = 0, so.lights = 1, so.quiet = 1;
  hc_take *t;
  assert_int_equal(hc_take_new(&t, &so), HC_OK);
  hc_rig_camera rc[8];
  hc_image gt[8];
  take_views(t, rc, gt);
  hc_occ occ;
  assert_int_equal(hc_occ_build(&occ, hc_take_prims(t, 0), t->nprims, 0.01),
                   HC_OK);
  /* The hull at 1 cm: its columns lie within 0.71 cm of any point. */
  hc_hull *h;
  assert_int_equal(hc_hull_new(&h), HC_OK);
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  o.core = core_of(state);
  o.voxel = 0.01;
  hc_hull_grid g;
  hc_hull_stats st;
  hc_view v[8];
  for (int c = 0; c < 8; c++)
    assert_int_equal(hc_view_from_rig(&v[c], &rc[c], &gt[c]), HC_OK);
  assert_int_equal(hc_hull_compute(h, v, 8, &o, &g, &st), HC_OK);
  /* Containment: the visual hull holds the actor, up to how far the
   * discrete silhouettes cut into it. A mask pixel is the actor when the
   * ray through its centre hits it, so the silhouette may miss up to half
   * a pixel of the actor's outline; the cones are simplified within 0.5
   * px; together one pixel, 1.7 cm at 3.4 m and 2.2 cm at the far side
   * (4.3 m, f = 193 px). The nearest column adds up to 0.71 cm. So every
   * GT voxel the hull misses lies within 3 cm (3 voxels) of the actor's
   * surface, and only where an outline passes: less than half of the two
   * outer layers (where the 1-2 voxel cut can reach), and under 10 % of
   * the volume. Measured: 5.5 % of the voxels, 13 % of the two outer
   * layers, none deeper than 2 voxels. */
  long gt_in = 0, missed = 0, deep = 0, outer = 0;
  for (int k = 0; k < occ.nz; k++)
    for (int j = 0; j < occ.ny; j++)
      for (int i = 0; i < occ.nx; i++) {
        if (!occ.v[((size_t)k * occ.ny + j) * occ.nx + i])
          continue;
        double X[3] = {occ.origin[0] + (i + 0.5) * occ.voxel,
                       occ.origin[1] + (j + 0.5) * occ.voxel,
                       occ.origin[2] + (k + 0.5) * occ.voxel};
        gt_in++;
        int depth = occ_depth(&occ, i, j, k, 3);
        outer += depth <= 2;
        if (!hc_grid_inside_point(&g, X)) {
          missed++;
          deep += depth > 3;
        }
      }
  /* Extra volume: 8 views of a human carve less than the body: every
   * limb's cross-section becomes a polygon around it (about 6 % more for
   * a round limb seen from 4 directions), and regions that no view
   * separates (between the legs and arms, under the chin) stay: bounded
   * by 1.5x here (measured 1.12x). */
  long hull_in = hc_grid_count(&g);
  print_message("take: GT %ld voxels, hull %ld (%.3fx), missed %ld (%.2f %%)"
                "\n",
                gt_in, hull_in, (double)hull_in / gt_in, missed,
                100.0 * missed / gt_in);
  assert_true(gt_in > 20000); /* a 1.75 m actor at 1 cm */
  assert_int_equal(deep, 0);
  assert_true(2 * missed < outer);
  assert_true(missed * 10 < gt_in);
  assert_true(hull_in > gt_in && 2 * hull_in < 3 * gt_in);
  hc_grid_release(&g);
  hc_hull_free(h);
  hc_occ_release(&occ);
  for (int c = 0; c < 8; c++)
    hc_image_release(&gt[c]);
  hc_take_free(t);
}

/* Columns of a and b that differ in count or by more than 1e-3 nodes. */
static long grids_differ(const hc_hull_grid *a, const hc_hull_grid *b) {
  assert_int_equal(a->ncols, b->ncols);
  long differ = 0;
  for (int c = 0; c < a->ncols; c++) {
    int n = a->col[c + 1] - a->col[c];
    if (n != b->col[c + 1] - b->col[c]) {
      differ++;
      continue;
    }
    for (int i = 0; i < 2 * n; i++)
      differ +=
          fabs(a->end[2 * a->col[c] + i] - b->end[2 * b->col[c] + i]) > 1e-3;
  }
  return differ;
}

/* Both cores on the current views with options o: the same intervals. */
static void cores_agree(hc_hull_opts o) {
  hc_hull *h;
  assert_int_equal(hc_hull_new(&h), HC_OK);
  hc_hull_grid a, b;
  hc_hull_stats st;
  o.core = HC_CORE_IMAGE;
  assert_int_equal(hc_hull_compute(h, views, NCAM, &o, &a, &st), HC_OK);
  o.core = HC_CORE_EMBREE;
  assert_int_equal(hc_hull_compute(h, views, NCAM, &o, &b, &st), HC_OK);
  assert_true(a.col[a.ncols] > 500);
  assert_int_equal(grids_differ(&a, &b), 0);
  hc_grid_release(&a);
  hc_grid_release(&b);
  hc_hull_free(h);
}

/* The image core and the Embree core cast the same simplified cones: the
 * same intervals on every column, the ends equal within Embree's float
 * precision (hit distances of a few metres in float: ~1e-6 m, 1e-4 node
 * units at grid 48; allowed 1e-3). */
static void test_image_matches_embree(void **state) {
  (void)state;
  sphere_masks(0.9, 1);
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  o.cells = 48;
  cores_agree(o);
}

/* The image core leaves a camera's image-border loop out where the whole
 * box lies inside that camera's image (hc_cone_box_in_view) and keeps it
 * elsewhere. A box of 1.7 x 1.7 x 1.4 m through the sphere (r 0.9): from
 * 4 m away with f = 200 its nearest corners land about 60 px from the
 * image centre, against the image's half-height of 60, so some cameras
 * hold it whole (4 of 12) and some do not (checked below). Both kinds
 * must give Embree's intervals. */
static void test_image_border_loop_policy(void **state) {
  (void)state;
  sphere_masks(0.9, 1);
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  o.cells = 48, o.have_box = 1;
  double lo[3] = {-0.85, -0.85, -0.7}, hi[3] = {0.85, 0.85, 0.7};
  memcpy(o.lo, lo, sizeof lo);
  memcpy(o.hi, hi, sizeof hi);
  /* The image core asks about the grid's node extent (the box plus its
   * padding), so count the cameras on that. */
  hc_hull_grid g;
  assert_int_equal(hc_grid_setup(&g, lo, hi, o.cells, 0), HC_OK);
  double glo[3], ghi[3];
  hc_grid_extent(&g, glo, ghi);
  hc_grid_release(&g);
  int inside = 0;
  for (int c = 0; c < NCAM; c++) {
    hc_cone cone;
    assert_int_equal(hc_cone_build(&cone, &views[c], lo, hi, 0.5), HC_OK);
    inside += hc_cone_box_in_view(&cone, &views[c], glo, ghi);
    hc_cone_release(&cone);
  }
  assert_true(inside > 0 && inside < NCAM);
  cores_agree(o);
}

/* One camera at the origin looking along +z, the rays' own axis (its
 * centre lies inside the grid's column rectangle: every angle around it
 * holds columns), 101x101, f = 100, principal point 50: the foreground
 * square of pixels 40..60 has its outline at x, y = +-10.5 px =
 * +-0.105 normalised, the image border at +-50.5 px = +-0.505. Box
 * x, y in [-1, 1], z in [1, 5] at voxel 0.25: 11 x 11 x 19 nodes,
 * origin (-1.25, -1.25, 0.75), rays along z (the longest side), node k at
 * z = 0.75 + 0.25 k.
 * - Column (0.5, 0): x = 0.5 / z. Outside the image (kept) for
 *   z < 0.5 / 0.505 = 0.990 (k < 0.960: no node), carved up to
 *   z = 0.5 / 0.105 = 4.7619 (k = 16.0476), kept inside the square up to
 *   the end: one interval [16.0476, 17.5] (the last node is padding).
 * - Column (0.5, 0.5): the same, y = x.
 * - Column (-0.75, 0.25): in the image from z = 0.75 / 0.505 = 1.4851
 *   (k = 2.9406), in the square only beyond z = 7.14: one interval
 *   [0.5, 2.9406]. */
static void test_axis_camera(void **state) {
  hc_image m;
  assert_int_equal(hc_image_new(&m, 101, 101, 1), HC_OK);
  for (int y = 0; y < 101; y++)
    for (int x = 0; x < 101; x++)
      *hc_image_px(&m, x, y) =
          x >= 40 && x <= 60 && y >= 40 && y <= 60 ? HC_FG : HC_BG;
  hc_view v;
  memset(&v, 0, sizeof v);
  v.width = v.height = 101;
  double K[9] = {100, 0, 50, 0, 100, 50, 0, 0, 1};
  memcpy(v.K, K, sizeof K);
  v.R[0] = v.R[4] = v.R[8] = 1;
  v.mask = &m;
  hc_hull *h;
  assert_int_equal(hc_hull_new(&h), HC_OK);
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  o.core = core_of(state);
  o.have_box = 1, o.voxel = 0.25;
  double lo[3] = {-1, -1, 1}, hi[3] = {1, 1, 5};
  memcpy(o.lo, lo, sizeof lo);
  memcpy(o.hi, hi, sizeof hi);
  hc_hull_grid g;
  hc_hull_stats st;
  assert_int_equal(hc_hull_compute(h, &v, 1, &o, &g, &st), HC_OK);
  assert_int_equal(g.axis, 2);
  assert_int_equal(g.n[0], 11);
  assert_int_equal(g.n[2], 19);
  static const int iu[3] = {7, 7, 2}, iw[3] = {5, 7, 6};
  static const double s[3] = {16.0476, 16.0476, 0.5},
                      e[3] = {17.5, 17.5, 2.9406};
  for (int i = 0; i < 3; i++) {
    int c = iw[i] * g.n[g.u] + iu[i]; /* u = x, w = y for axis z */
    assert_int_equal(g.col[c + 1] - g.col[c], 1);
    assert_true(fabs(g.end[2 * g.col[c]] - s[i]) < 1e-3);
    assert_true(fabs(g.end[2 * g.col[c] + 1] - e[i]) < 1e-3);
  }
  hc_grid_release(&g);
  hc_hull_free(h);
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
  static hc_hull_core image = HC_CORE_IMAGE, embree = HC_CORE_EMBREE;
  const struct CMUnitTest tests[] = {
      cmocka_unit_test_prestate(test_sphere, &image),
      cmocka_unit_test_prestate(test_sphere, &embree),
      cmocka_unit_test_prestate(test_sphere_watertight, &image),
      cmocka_unit_test_prestate(test_sphere_watertight, &embree),
      cmocka_unit_test_prestate(test_synth_take, &image),
      cmocka_unit_test_prestate(test_synth_take, &embree),
      cmocka_unit_test_prestate(test_against_carving_with_holes, &image),
      cmocka_unit_test_prestate(test_against_carving_with_holes, &embree),
      cmocka_unit_test_prestate(test_axis_camera, &image),
      cmocka_unit_test_prestate(test_axis_camera, &embree),
      cmocka_unit_test(test_image_matches_embree),
      cmocka_unit_test(test_image_border_loop_policy),
      cmocka_unit_test(test_cone_cases),
      cmocka_unit_test(test_bad_parameters)};
  return cmocka_run_group_tests(tests, setup, teardown);
}
