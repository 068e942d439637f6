/* Synthetic takes: primitives by hand, the ground truth against
 * independent recomputation (occupancy projection, shadow rays), sudden
 * illumination change, determinism, the option parser, the output folder
 * (an earlier take, failures before and while writing). */
#include "testutil.h"

#include <dirent.h>
#include <math.h>
#include <signal.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../src/core/png.h"
#include "../src/core/timing.h"
#include "../src/shim/opencv_shim.h"
#include "../src/synth/floorgrid.h"
#include "../src/synth/take.h"
#include "../src/synth/truth.h"

static void near_at(double a, double b, double eps, int line) {
  if (!(fabs(a - b) <= eps))
    fail_msg("line %d: %.17g != %.17g (tolerance %g)", line, a, b, eps);
}
#define assert_near(a, b, eps) near_at((a), (b), (eps), __LINE__)

static const float I3[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};

static void test_prims_by_hand(void **state) {
  (void)state;
  hc_prim c, e, b;
  float a0[3] = {0, 0, 0}, a1[3] = {0, 0, 1}, t, n[3];
  hc_prim_capsule(&c, a0, a1, 0.5f);
  /* Side: from (2, 0, .5) along -x the surface x = .5 is 1.5 away. */
  float o1[3] = {2, 0, 0.5f}, d1[3] = {-1, 0, 0};
  assert_true(hc_prim_intersect(&c, o1, d1, 0, 100, &t, n));
  assert_near(t, 1.5, 1e-6);
  assert_near(n[0], 1, 1e-6);
  /* Top cap: from (0, 0, 3) down, the cap's top is z = 1.5. */
  float o2[3] = {0, 0, 3}, d2[3] = {0, 0, -2};
  assert_true(hc_prim_intersect(&c, o2, d2, 0, 100, &t, n));
  assert_near(t, 0.75, 1e-6); /* d has length 2 */
  assert_near(n[2], 1, 1e-6);
  assert_false(hc_prim_intersect(&c, o2, d2, 0, 0.7f, &t, n)); /* tmax */
  float c0[3] = {0, 0, 0}, rad[3] = {1, 2, 3};
  hc_prim_ellipsoid(&e, c0, I3, rad);
  float o3[3] = {0, 5, 0}, d3[3] = {0, -1, 0};
  assert_true(hc_prim_intersect(&e, o3, d3, 0, 100, &t, n));
  assert_near(t, 3, 1e-6);
  assert_near(n[1], 1, 1e-6);
  /* Box turned 45 degrees about z: its edge lies at x = sqrt(2). */
  float s = sqrtf(0.5f), ax[3][3] = {{s, s, 0}, {-s, s, 0}, {0, 0, 1}};
  float h[3] = {1, 1, 1}, o4[3] = {5, 0, 0}, d4[3] = {-1, 0, 0};
  hc_prim_box(&b, c0, ax, h);
  assert_true(hc_prim_intersect(&b, o4, d4, 0, 100, &t, n));
  assert_near(t, 5 - sqrt(2), 1e-5);
  double in[3] = {0.9, 0, 2.9}, out[3] = {0.9, 0, 3.1};
  assert_true(hc_prim_inside(&e, in) == 0); /* .81 + 2.9^2/9 > 1 */
  double in2[3] = {0.5, 1, 1.5};            /* .25 + .25 + .25 */
  assert_true(hc_prim_inside(&e, in2));
  assert_false(hc_prim_inside(&c, out));
  double in3[3] = {0.4, 0, 1.2};
  assert_true(hc_prim_inside(&c, in3));
  float lo[3], hi[3];
  hc_prim_bounds(&b, lo, hi);
  assert_near(hi[0], sqrt(2), 1e-6);
  assert_near(hi[2], 1, 1e-6);
}

/* hc_occ_hit4 (primary-ray packets from one origin) against
 * hc_prim_intersect lane by lane: the same hits, and the same distances
 * and normals bit for bit (hc_prim_normal), each lane with its own range. */
static void check_hit4(const hc_occ_origin *q, const float d4[3][4],
                       float tmax) {
  float lo[4], hi[4], t4[4], t[4], n[4][3];
  int want = 0;
  for (int r = 0; r < 4; r++) {
    float dr[3] = {d4[0][r], d4[1][r], d4[2][r]};
    lo[r] = r == 3 ? 0.3f : 0;
    hi[r] = tmax * (1 + 0.5f * (float)r);
    want |= hc_prim_intersect(q->p, q->o, dr, lo[r], hi[r], &t[r], n[r]) << r;
  }
  assert_int_equal(hc_occ_hit4(q, d4, lo, hi, t4), want);
  for (int r = 0; r < 4; r++) {
    float dr[3] = {d4[0][r], d4[1][r], d4[2][r]}, nr[3];
    if (!(want >> r & 1))
      continue;
    hc_prim_normal(q->p, q->o, dr, t4[r], nr);
    assert_memory_equal(&t4[r], &t[r], sizeof(float));
    assert_memory_equal(nr, n[r], sizeof nr);
  }
}

/* Shadow rays ask hc_prim_occludes: by hand (the cases above), then the
 * same answer as hc_prim_intersect on random rays through random solids
 * (rays from inside and past tmax included). */
static void test_prim_occludes(void **state) {
  (void)state;
  hc_prim c, e, b;
  float a0[3] = {0, 0, 0}, a1[3] = {0, 0, 1}, c0[3] = {0, 0, 0};
  float rad[3] = {1, 2, 3}, h[3] = {1, 1, 1}, t, n[3];
  hc_prim_capsule(&c, a0, a1, 0.5f);
  hc_prim_ellipsoid(&e, c0, I3, rad);
  hc_prim_box(&b, c0, I3, h);
  float o2[3] = {0, 0, 3}, d2[3] = {0, 0, -2};
  assert_true(hc_prim_occludes(&c, o2, d2, 0, 100));
  assert_false(hc_prim_occludes(&c, o2, d2, 0, 0.7f)); /* cap at t 0.75 */
  float o3[3] = {0, 5, 0}, d3[3] = {0, 1, 0};          /* away from it */
  assert_false(hc_prim_occludes(&e, o3, d3, 0, 100));
  float o4[3] = {0, 0, 0}, d4[3] = {1, 0, 0}; /* from inside: no entry */
  assert_false(hc_prim_occludes(&b, o4, d4, 0, 100));
  hc_rng g;
  hc_rng_init(&g, 7, 1);
  int hits = 0;
  for (int i = 0; i < 20000; i++) {
    hc_prim p;
    float u[3], v[3], o[3], d[3];
    for (int k = 0; k < 3; k++) {
      u[k] = hc_rng_uniform(&g, -1, 1);
      v[k] = hc_rng_uniform(&g, -1, 1);
      o[k] = hc_rng_uniform(&g, -3, 3);
    }
    for (int k = 0; k < 3; k++) /* roughly at the solid: about half hit */
      d[k] = u[k] + hc_rng_uniform(&g, -1, 1) - o[k];
    float r3[3] = {0.2f + fabsf(v[0]), 0.2f + fabsf(v[1]), 0.2f + fabsf(v[2])};
    if (i % 3 == 0)
      hc_prim_capsule(&p, u, v, 0.1f + 0.5f * fabsf(u[0]));
    else if (i % 3 == 1)
      hc_prim_ellipsoid(&p, u, I3, r3);
    else
      hc_prim_box(&p, u, I3, r3);
    float tmax = hc_rng_uniform(&g, 0.2f, 1.5f);
    int want = hc_prim_intersect(&p, o, d, 0, tmax, &t, n);
    assert_int_equal(hc_prim_occludes(&p, o, d, 0, tmax), want);
    hits += want;
    /* The 4-lane test from one origin (penumbra samples): d and three
     * nearby directions, each lane against hc_prim_occludes. */
    float d4[3][4];
    int bits = 0;
    hc_occ_origin q;
    hc_occ_origin_init(&q, &p, o);
    for (int r = 0; r < 4; r++) {
      float dr[3];
      for (int k = 0; k < 3; k++)
        dr[k] = d4[k][r] = d[k] + (r ? hc_rng_uniform(&g, -0.3f, 0.3f) : 0);
      bits |= hc_prim_occludes(&p, o, dr, 0, tmax) << r;
    }
    assert_int_equal(hc_occ_test4(&q, (const float(*)[4])d4, 0, tmax), bits);
    check_hit4(&q, d4, tmax);
  }
  print_message("occludes: %d of 20000 random rays blocked\n", hits);
  assert_true(hits > 2000 && hits < 18000); /* both answers exercised */
}

/* Standing figure: 1.75 m head top, feet 2 mm above the floor. */
static void test_figure(void **state) {
  (void)state;
  hc_figure_pose ps = {{1, 2, 0}, 0.3f, 1.75f, 0, 0, 0};
  hc_prim p[HC_PART_COUNT];
  hc_figure_build(&ps, HC_OUTFIT_DEFAULT, 0, p);
  hc_aabb b;
  hc_aabb_of_prims(&b, p, HC_PART_COUNT);
  assert_near(b.lo[2], 0.002, 1e-6);
  assert_near(b.hi[2], 1.75, 0.003);
  assert_true(fabs(0.5 * (b.lo[0] + b.hi[0]) - 1) < 0.15);
  assert_int_equal(hc_outfit_parse("greenish"), HC_OUTFIT_GREENISH);
  assert_int_equal(hc_motion_parse("arms"), HC_MOTION_ARMS);
  assert_int_equal(hc_outfit_parse("plaid"), -1);
}

/* About 4/3 pi 0.1^3 / 0.01^3 = 4189 voxels; the file reads back. */
static void test_occupancy(void **state) {
  (void)state;
  hc_prim e;
  float c[3] = {0.003f, -0.2f, 1.0f}, r[3] = {0.1f, 0.1f, 0.1f};
  hc_prim_ellipsoid(&e, c, I3, r);
  hc_occ g, h;
  assert_int_equal(hc_occ_build(&g, &e, 1, 0.01), HC_OK);
  long n = 0;
  for (size_t i = 0; i < (size_t)g.nx * g.ny * g.nz; i++)
    n += g.v[i];
  assert_true(labs(n - 4189) < 120);
  double at[3] = {0.003, -0.2, 1.0}, off[3] = {0.2, -0.2, 1.0};
  assert_int_equal(hc_occ_at_point(&g, at), 1);
  assert_int_equal(hc_occ_at_point(&g, off), 0);
  char dir[] = "/tmp/hc_occ_XXXXXX", path[64];
  assert_non_null(mkdtemp(dir));
  snprintf(path, sizeof path, "%s/a.occ", dir);
  assert_int_equal(hc_occ_write(&g, path), HC_OK);
  assert_int_equal(hc_occ_read(&h, path), HC_OK);
  assert_int_equal(h.nx, g.nx);
  assert_int_equal(h.nz, g.nz);
  assert_near(h.origin[2], g.origin[2], 0);
  assert_memory_equal(h.v, g.v, (size_t)g.nx * g.ny * g.nz);
  hc_occ_release(&h);
  FILE *f = fopen(path, "wb");
  fputs("HCOCC 2\n1 1 1\n0 0 0 1\n", f);
  fclose(f);
  assert_int_equal(hc_occ_read(&h, path), HC_E_FORMAT);
  unlink(path);
  rmdir(dir);
  hc_occ_release(&g);
}

/* Writes head and then n bytes of v to path. */
static void write_occ(const char *path, const char *head, size_t n, int v) {
  FILE *f = fopen(path, "wb");
  assert_non_null(f);
  fputs(head, f);
  for (size_t i = 0; i < n; i++)
    fputc(v, f);
  assert_int_equal(fclose(f), 0);
}

/* What hc_occ_read refuses: a NaN origin, an infinite or absurd voxel, a
 * size %d would wrap (4294967358 read as 62), bytes after the voxels,
 * voxels other than 0/1; and a header promising 512 Mi voxels in a short
 * file fails on the file size, before allocating. */
static void test_occupancy_read_checks(void **state) {
  (void)state;
  char dir[] = "/tmp/hc_occ_XXXXXX", path[64];
  assert_non_null(mkdtemp(dir));
  snprintf(path, sizeof path, "%s/b.occ", dir);
  hc_occ g;
  write_occ(path, "HCOCC 1\n2 1 1\n0.5 -1 0 0.01\n", 2, 1);
  assert_int_equal(hc_occ_read(&g, path), HC_OK);
  assert_int_equal(g.nx, 2);
  hc_occ_release(&g);
  static const struct {
    const char *head;
    size_t n;
    int v;
    const char *why;
  } bad[] = {
      {"HCOCC 1\n1 1 1\nnan 0 0 1\n", 1, 1, "line 3"},
      {"HCOCC 1\n1 1 1\n0 0 0 inf\n", 1, 1, "line 3"},
      {"HCOCC 1\n1 1 1\n0 0 0 1e-300\n", 1, 1, "line 3"},
      {"HCOCC 1\n1 1 1\n1e300 0 0 1\n", 1, 1, "beyond"},
      {"HCOCC 1\n4294967358 1 1\n0 0 0 1\n", 62, 0, "line 2"},
      {"HCOCC 1\n1 1 1 1\n0 0 0 1\n", 1, 0, "line 2"},
      {"HCOCC 1\n1 1 1\n0 0 0 1\n", 2, 0, "2 bytes of voxel data"},
      {"HCOCC 1\n1 1 1\n0 0 0 1\n", 0, 0, "0 bytes of voxel data"},
      {"HCOCC 1\n1 1 1\n0 0 0 1\n", 1, 2, "voxel 0 is 2"},
      {"HCOCC 1\n512 1024 1024\n0 0 0 0.01\n", 8, 0, "the header says"},
      {"HCOCC 10\n1 1 1\n0 0 0 1\n", 1, 0, "not an HCOCC 1"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    write_occ(path, bad[i].head, bad[i].n, bad[i].v);
    assert_int_equal(hc_occ_read(&g, path), HC_E_FORMAT);
    if (!strstr(hc_last_error(), bad[i].why))
      fail_msg("case %zu: '%s' lacks '%s'", i, hc_last_error(), bad[i].why);
    assert_null(g.v);
  }
  unlink(path);
  rmdir(dir);
}

/* ---- independent ray casting, double precision ------------------------ */

static double dot3(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Entry root of a t^2 + 2 b t + c = 0 if > tmin, or INFINITY (all rays
 * here start outside the solids). */
static double first_root(double a, double b, double c, double tmin) {
  double h = b * b - a * c;
  if (h < 0 || a == 0)
    return INFINITY;
  double t0 = (-b - sqrt(h)) / a;
  return t0 > tmin ? t0 : INFINITY;
}

static double sphere_t(const double o[3], const double d[3], const float c[3],
                       double r, double tmin) {
  double oc[3] = {o[0] - c[0], o[1] - c[1], o[2] - c[2]};
  return first_root(dot3(d, d), dot3(oc, d), dot3(oc, oc) - r * r, tmin);
}

/* Capsule in its own frame: axis w (unit), the cylinder x^2 + y^2 = r^2
 * for 0 <= z <= L, plus two spheres. */
static double capsule_t(const hc_prim *p, const double o[3], const double d[3],
                        double tmin) {
  double w[3] = {p->b[0] - p->a[0], p->b[1] - p->a[1], p->b[2] - p->a[2]};
  double L = sqrt(dot3(w, w)), best = INFINITY;
  if (L > 0) {
    for (int k = 0; k < 3; k++)
      w[k] /= L;
    double oa[3] = {o[0] - p->a[0], o[1] - p->a[1], o[2] - p->a[2]};
    double oz = dot3(oa, w), dz = dot3(d, w), op[3], dp[3];
    for (int k = 0; k < 3; k++) { /* parts perpendicular to the axis */
      op[k] = oa[k] - oz * w[k];
      dp[k] = d[k] - dz * w[k];
    }
    double t = first_root(dot3(dp, dp), dot3(op, dp),
                          dot3(op, op) - (double)p->r * p->r, tmin);
    double z = oz + t * dz;
    if (isfinite(t) && z >= 0 && z <= L)
      best = t;
  }
  best = fmin(best, sphere_t(o, d, p->a, p->r, tmin));
  return fmin(best, sphere_t(o, d, p->b, p->r, tmin));
}

static double frame_t(const hc_prim *p, const double o[3], const double d[3],
                      double tmin) {
  double lo[3], ld[3];
  for (int i = 0; i < 3; i++) {
    lo[i] = 0;
    ld[i] = 0;
    for (int k = 0; k < 3; k++) {
      lo[i] += p->ax[i][k] * (o[k] - p->a[k]);
      ld[i] += p->ax[i][k] * d[k];
    }
  }
  if (p->type == HC_PRIM_ELLIPSOID) {
    for (int i = 0; i < 3; i++) {
      lo[i] /= p->half[i];
      ld[i] /= p->half[i];
    }
    return first_root(dot3(ld, ld), dot3(lo, ld), dot3(lo, lo) - 1, tmin);
  }
  double tn = -INFINITY, tf = INFINITY;
  for (int i = 0; i < 3; i++) {
    double a = (-p->half[i] - lo[i]) / ld[i], b = (p->half[i] - lo[i]) / ld[i];
    tn = fmax(tn, fmin(a, b));
    tf = fmin(tf, fmax(a, b));
  }
  return tn <= tf && tn > tmin ? tn : INFINITY;
}

static double solid_t(const hc_prim *p, const double o[3], const double d[3],
                      double tmin) {
  return p->type == HC_PRIM_CAPSULE ? capsule_t(p, o, d, tmin)
                                    : frame_t(p, o, d, tmin);
}

static double nearest_t(const hc_prim *p, int n, const double o[3],
                        const double d[3], double tmin) {
  double best = INFINITY;
  for (int i = 0; i < n; i++)
    best = fmin(best, solid_t(&p[i], o, d, tmin));
  return best;
}

/* The room's exit distance / the ground plane and static solids; *floor:
 * the point lies on the floor (the ground). */
static double background_t(const hc_take *t, const double o[3],
                           const double d[3], int *floor) {
  if (t->o.take == HC_TAKE_OUTDOOR) {
    double g = d[2] < 0 ? -o[2] / d[2] : INFINITY;
    g = g < t->ground.range ? g : INFINITY;
    double s = nearest_t(t->statics, t->nstatic, o, d, 0);
    *floor = g < s;
    return fmin(g, s);
  }
  double hi[3] = {t->room.hx, t->room.hy, t->room.hz};
  double lo[3] = {-t->room.hx, -t->room.hy, 0}, best = INFINITY;
  *floor = 0;
  for (int a = 0; a < 3; a++) {
    double u =
        d[a] != 0 ? ((d[a] > 0 ? hi[a] : lo[a]) - o[a]) / d[a] : INFINITY;
    if (u < best) {
      best = u;
      *floor = a == 2 && d[a] < 0;
    }
  }
  return best;
}

static void view_ray(const hc_synth_view *v, int x, int y, double C[3],
                     double d[3]) {
  if (v->model == HC_CAM_EQUIRECT) {
    hc_pose_center(v->eq.R, v->eq.t, C);
    hc_equirect_ray(&v->eq, x + 0.5, y + 0.5, d);
  } else {
    hc_pose_center(v->pin.R, v->pin.t, C);
    assert_int_equal(hc_pinhole_unproject(&v->pin, x, y, d), HC_OK);
  }
}

/* What one pixel's ray meets, from first principles: an actor, or the
 * background (none: the sky), on the floor or not, and whether the ray
 * from that point to the centre of some light is blocked by an actor. */
typedef struct ray_truth {
  int actor, bg, floor, shadow;
} ray_truth;

static ray_truth ray_truth_of(const hc_take *t, int f, const double C[3],
                              const double d[3]) {
  ray_truth r = {0, 0, 0, 0};
  const hc_prim *p = hc_take_prims(t, f);
  double ta = nearest_t(p, t->nprims, C, d, 0);
  double tb = background_t(t, C, d, &r.floor);
  r.actor = ta < tb;
  r.bg = !r.actor && isfinite(tb);
  if (!r.bg)
    return r;
  double P[3] = {C[0] + tb * d[0], C[1] + tb * d[1], C[2] + tb * d[2]};
  const hc_lighting *L = &t->light[f];
  for (int l = 0; l < L->n && !r.shadow; l++) {
    const hc_light *q = &L->l[l];
    double w[3];
    for (int k = 0; k < 3; k++)
      w[k] = q->directional ? q->pos[k] : q->pos[k] - P[k];
    double s = nearest_t(p, t->nprims, P, w, 1e-9);
    r.shadow = q->directional ? isfinite(s) : s < 1;
  }
  return r;
}

/* The expected label: 50 only for a shadow on the floor. */
static int expected_label(const hc_take *t, int f, const double C[3],
                          const double d[3]) {
  ray_truth r = ray_truth_of(t, f, C, d);
  if (r.actor)
    return HC_FG;
  return r.bg && r.floor && r.shadow ? HC_SHADOW : HC_BG;
}

/* 1 when the 3x3 neighbourhood of (x, y) is not all one label: a pixel
 * whose footprint straddles an edge may go either way. */
static int on_edge(const hc_image *m, int x, int y, int fg_only) {
  int c = *hc_image_px(m, x, y);
  for (int dy = -1; dy <= 1; dy++)
    for (int dx = -1; dx <= 1; dx++) {
      int v = *hc_image_px_clamped(m, x + dx, y + dy);
      if (fg_only ? (v == HC_FG) != (c == HC_FG) : v != c)
        return 1;
    }
  return 0;
}

static void small_opts(hc_synth_opts *o, int take, int w, int h, int cams,
                       int frames) {
  char *argv[] = {"synth", take == HC_TAKE_STUDIO ? "studio" : "outdoor",
                  "--out", "/tmp/unused"};
  int help;
  assert_int_equal(hc_synth_parse(4, argv, o, &help), HC_OK);
  o->width = w;
  o->height = h;
  o->cameras = cams;
  o->frames = frames;
  o->cloud_start = frames / 3;
  o->cloud_end = frames / 3 + 1;
}

/* Every label against the independent recomputation (255: the ray meets
 * an actor first; 50: it meets the floor where the ray to a light's
 * centre is blocked by an actor; 0 else): differences only on label
 * edges (float rendering vs double here, shadow rays that start 1 mm off
 * the surface), and few of those. */
static void check_labels(hc_take *t) {
  long bad = 0, edge = 0, total = 0;
  for (int c = 0; c < t->ncam; c++)
    for (int f = 0; f < t->nframes; f++) {
      hc_image rgb, gt;
      assert_int_equal(hc_take_render(t, c, f, &rgb, &gt), HC_OK);
      for (int y = 0; y < gt.height; y++)
        for (int x = 0; x < gt.width; x++) {
          double C[3], d[3];
          view_ray(&t->views[c], x, y, C, d);
          int want = expected_label(t, f, C, d), got = *hc_image_px(&gt, x, y);
          int e = on_edge(&gt, x, y, 0);
          edge += e;
          total += got != HC_BG;
          if (want != got) {
            bad++;
            if (!e)
              fail_msg("cam %d frame %d (%d, %d): label %d, expected %d", c, f,
                       x, y, got, want);
          }
        }
      hc_image_release(&rgb);
      hc_image_release(&gt);
    }
  print_message("labels: %ld differ, all on %ld edge pixels (%ld labelled)\n",
                bad, edge, total);
  assert_true(total > 0);
  assert_true(bad * 50 <= edge);
}

static void test_studio_labels(void **state) {
  (void)state;
  hc_synth_opts o;
  small_opts(&o, HC_TAKE_STUDIO, 160, 120, 4, 3);
  o.dist[0] = -0.15; /* with lens distortion */
  o.dist[1] = 0.03;
  hc_take *t;
  assert_int_equal(hc_take_new(&t, &o), HC_OK);
  check_labels(t);
  hc_take_free(t);
}

static void test_outdoor_labels(void **state) {
  (void)state;
  hc_synth_opts o;
  small_opts(&o, HC_TAKE_OUTDOOR, 320, 160, 2, 3);
  o.people = 3;
  hc_take *t;
  assert_int_equal(hc_take_new(&t, &o), HC_OK);
  check_labels(t);
  hc_take_free(t);
}

/* Does the ray cross an occupied voxel? Steps of a quarter voxel through
 * the grid's box. */
static int occ_ray(const hc_occ *g, const double C[3], const double d[3]) {
  double t0 = 0, t1 = INFINITY;
  int dim[3] = {g->nx, g->ny, g->nz};
  for (int a = 0; a < 3; a++) {
    double lo = g->origin[a], hi = lo + dim[a] * g->voxel;
    double u = (lo - C[a]) / d[a], v = (hi - C[a]) / d[a];
    t0 = fmax(t0, fmin(u, v));
    t1 = fmin(t1, fmax(u, v));
  }
  for (double t = t0; t <= t1; t += 0.25 * g->voxel) {
    double X[3] = {C[0] + t * d[0], C[1] + t * d[1], C[2] + t * d[2]};
    if (hc_occ_at_point(g, X))
      return 1;
  }
  return 0;
}

/* The actor's pixels are the projection of the occupancy grid, up to the
 * pixels on the silhouette's edge. */
static void test_mask_is_occupancy_projection(void **state) {
  (void)state;
  hc_synth_opts o;
  small_opts(&o, HC_TAKE_STUDIO, 160, 120, 4, 3);
  o.motion = HC_MOTION_ARMS;
  hc_take *t;
  assert_int_equal(hc_take_new(&t, &o), HC_OK);
  long bad = 0, fg = 0, edge = 0;
  for (int f = 0; f < t->nframes; f++) {
    hc_occ g;
    assert_int_equal(hc_occ_build(&g, hc_take_prims(t, f), t->nprims, 0.01),
                     HC_OK);
    for (int c = 0; c < t->ncam; c++) {
      hc_image rgb, gt;
      assert_int_equal(hc_take_render(t, c, f, &rgb, &gt), HC_OK);
      for (int y = 0; y < gt.height; y++)
        for (int x = 0; x < gt.width; x++) {
          double C[3], d[3];
          view_ray(&t->views[c], x, y, C, d);
          int m = *hc_image_px(&gt, x, y) == HC_FG;
          fg += m;
          edge += on_edge(&gt, x, y, 1);
          if (m != occ_ray(&g, C, d)) {
            bad++;
            if (!on_edge(&gt, x, y, 1))
              fail_msg("cam %d frame %d (%d, %d): mask %d, occupancy %d", c, f,
                       x, y, m, !m);
          }
        }
      hc_image_release(&rgb);
      hc_image_release(&gt);
    }
    hc_occ_release(&g);
  }
  /* 1 cm voxels against pixels of 2-3 cm: flips only along the edge. */
  print_message("occupancy: %ld of %ld actor pixels differ, on %ld edge "
                "pixels\n",
                bad, fg, edge);
  assert_true(fg > 1000);
  assert_true(bad * 4 < edge);
  hc_take_free(t);
}

static void render_one(const hc_synth_opts *o, int cam, int f, hc_image *rgb,
                       hc_image *gt) {
  hc_take *t;
  assert_int_equal(hc_take_new(&t, o), HC_OK);
  assert_int_equal(hc_take_render(t, cam, f, rgb, gt), HC_OK);
  hc_take_free(t);
}

static int same_image(const hc_image *a, const hc_image *b) {
  return hc_image_same_shape(a, b) &&
         memcmp(a->data, b->data, a->stride * (size_t)a->height) == 0;
}

/* Same seed: same bytes, whatever the thread count; another seed: other
 * noise and cloth. */
static void test_same_seed_same_bytes(void **state) {
  (void)state;
  for (int take = 0; take < 2; take++) {
    hc_synth_opts o;
    small_opts(&o, take, 96, 64, 3, 3);
    o.blur = 2;
    hc_image a, ag, b, bg, c, cg;
    o.threads = 1;
    render_one(&o, 2, 1, &a, &ag);
    o.threads = 3;
    render_one(&o, 2, 1, &b, &bg);
    o.seed = 2;
    render_one(&o, 2, 1, &c, &cg);
    assert_true(same_image(&a, &b));
    assert_true(same_image(&ag, &bg));
    assert_false(same_image(&a, &c));
    hc_image *all[6] = {&a, &ag, &b, &bg, &c, &cg};
    for (int i = 0; i < 6; i++)
      hc_image_release(all[i]);
  }
}

static int files_equal(const char *p, const char *q) {
  FILE *f = fopen(p, "rb"), *g = fopen(q, "rb");
  int same = f && g;
  while (same) {
    int x = fgetc(f), y = fgetc(g);
    same = x == y;
    if (x == EOF)
      break;
  }
  if (f)
    fclose(f);
  if (g)
    fclose(g);
  return same;
}

static void write_take_level(int take, const char *dir, const char *level) {
  char out[64] = {0}, lv[8] = {0};
  snprintf(out, sizeof out, "%s", dir);
  snprintf(lv, sizeof lv, "%s", level);
  char *argv[] = {"synth",       take ? "outdoor" : "studio",
                  "--out",       out,
                  "--size",      "80x40",
                  "--cameras",   "2",
                  "--frames",    "2",
                  "--seed",      "7",
                  "--png-level", lv,
                  "--quiet"};
  hc_synth_opts o;
  int help;
  assert_int_equal(hc_synth_parse(15, argv, &o, &help), HC_OK);
  hc_take *t;
  assert_int_equal(hc_take_new(&t, &o), HC_OK);
  assert_int_equal(hc_take_write(t, NULL, NULL), HC_OK);
  hc_take_free(t);
}

/* rig.yml and the images of write_take's 2 cameras and 2 frames. */
static int take_image_names(char names[][48]) {
  int n = 0;
  snprintf(names[n++], 48, "rig.yml");
  for (int c = 0; c < 2; c++) {
    snprintf(names[n++], 48, "cam%02d/plate.png", c);
    for (int f = 0; f < 2; f++) {
      snprintf(names[n++], 48, "cam%02d/%06d.png", c, f);
      snprintf(names[n++], 48, "cam%02d/gt%06d.png", c, f);
    }
  }
  return n;
}

static void write_take(int take, const char *dir) {
  write_take_level(take, dir, "1");
}

static void remove_take(const char *dir, char names[][48], int n) {
  char p[200];
  for (int i = 0; i < n; i++) {
    snprintf(p, sizeof p, "%.64s/%.47s", dir, names[i]);
    unlink(p);
  }
  const char *sub[] = {"cam00", "cam01", "truth"};
  for (int i = 0; i < 3; i++) {
    snprintf(p, sizeof p, "%s/%s", dir, sub[i]);
    rmdir(p);
  }
}

/* Two writes of a take give the same files, in the documented layout; the
 * occupancy grid and the masks read back. */
static void test_written_takes_identical(void **state) {
  (void)state;
  for (int take = 0; take < 2; take++) {
    char a[] = "/tmp/hc_synth_a_XXXXXX", b[] = "/tmp/hc_synth_b_XXXXXX";
    assert_non_null(mkdtemp(a));
    assert_non_null(mkdtemp(b));
    write_take(take, a);
    write_take(take, b);
    char names[32][48];
    int n = take_image_names(names);
    for (int f = 0; f < 2; f++) {
      snprintf(names[n++], 48, "truth/%06d.json", f);
      if (take == 0) {
        snprintf(names[n++], 48, "truth/%06d.ply", f);
        snprintf(names[n++], 48, "truth/%06d.occ", f);
      }
    }
    for (int i = 0; i < n; i++) {
      char p[200], q[200];
      snprintf(p, sizeof p, "%s/%.47s", a, names[i]);
      snprintf(q, sizeof q, "%s/%.47s", b, names[i]);
      if (!files_equal(p, q))
        fail_msg("%s differs or is missing", names[i]);
    }
    char p[200];
    hc_image m;
    snprintf(p, sizeof p, "%s/cam01/gt000001.png", a);
    assert_int_equal(hc_imread(p, &m, 1), HC_OK);
    assert_int_equal(m.width, 80);
    for (int y = 0; y < m.height; y++)
      for (int x = 0; x < m.width; x++) {
        int v = *hc_image_px(&m, x, y);
        assert_true(v == HC_BG || v == HC_SHADOW || v == HC_FG);
      }
    hc_image_release(&m);
    if (take == 0) {
      hc_occ g;
      snprintf(p, sizeof p, "%s/truth/000001.occ", a);
      assert_int_equal(hc_occ_read(&g, p), HC_OK);
      assert_near(g.voxel, 0.01, 1e-12);
      hc_occ_release(&g);
    }
    remove_take(a, names, n);
    remove_take(b, names, n);
    assert_int_equal(rmdir(a), 0);
    assert_int_equal(rmdir(b), 0);
  }
}

static long file_size(const char *path) {
  struct stat st;
  return stat(path, &st) == 0 ? (long)st.st_size : -1;
}

/* --png-level 0 stores the images uncompressed: the same pixels as level
 * 1 or Huffman only, in larger files; the masks stay compressed. */
static void png_level_same_pixels(const char *level) {
  char a[] = "/tmp/hc_synth_a_XXXXXX", b[] = "/tmp/hc_synth_b_XXXXXX";
  assert_non_null(mkdtemp(a));
  assert_non_null(mkdtemp(b));
  write_take_level(0, a, level);
  write_take_level(0, b, "0");
  char names[32][48];
  int n = take_image_names(names);
  for (int i = 1; i < n; i++) {
    char p[200], q[200];
    snprintf(p, sizeof p, "%s/%.47s", a, names[i]);
    snprintf(q, sizeof q, "%s/%.47s", b, names[i]);
    int mask = strstr(names[i], "/gt") != NULL;
    hc_image x, y;
    assert_int_equal(hc_imread(p, &x, mask ? 1 : 3), HC_OK);
    assert_int_equal(hc_imread(q, &y, mask ? 1 : 3), HC_OK);
    assert_int_equal(x.width, y.width);
    for (int r = 0; r < x.height; r++)
      assert_memory_equal(hc_image_row(&x, r), hc_image_row(&y, r),
                          (size_t)x.width * (size_t)x.channels);
    if (mask) /* the same level for masks: the same bytes */
      assert_true(files_equal(p, q));
    else /* stored: at least the raw RGB bytes */
      assert_true(file_size(q) >= 80L * 40 * 3 && file_size(q) > file_size(p));
    hc_image_release(&x);
    hc_image_release(&y);
  }
  char truth[6][48];
  int nt = 0;
  for (int f = 0; f < 2; f++) {
    snprintf(truth[nt++], 48, "truth/%06d.json", f);
    snprintf(truth[nt++], 48, "truth/%06d.ply", f);
    snprintf(truth[nt++], 48, "truth/%06d.occ", f);
  }
  remove_take(a, names, n);
  remove_take(b, names, n);
  remove_take(a, truth, nt);
  remove_take(b, truth, nt);
  assert_int_equal(rmdir(a), 0);
  assert_int_equal(rmdir(b), 0);
}

static void test_png_level_same_pixels(void **state) {
  (void)state;
  png_level_same_pixels("1");
  png_level_same_pixels("huff");
}

/* Noise-free: the frame equals the plate except near the actor and its
 * (soft) shadow; with noise: zero-mean, a few levels of spread. */
static void test_plate_and_noise(void **state) {
  (void)state;
  hc_synth_opts o;
  small_opts(&o, HC_TAKE_STUDIO, 160, 120, 2, 2);
  o.noise = 0;
  hc_take *t;
  assert_int_equal(hc_take_new(&t, &o), HC_OK);
  hc_image plate, rgb, gt, noisy, unused;
  assert_int_equal(hc_take_render(t, 1, -1, &plate, NULL), HC_OK);
  assert_int_equal(hc_take_render(t, 1, 1, &rgb, &gt), HC_OK);
  long differ = 0, far = 0;
  for (int y = 0; y < 120; y++)
    for (int x = 0; x < 160; x++) {
      if (!memcmp(hc_image_px(&plate, x, y), hc_image_px(&rgb, x, y), 3))
        continue;
      differ++;
      int near = 0; /* penumbrae reach ~0.19 m (8 px) past the labels */
      for (int dy = -12; dy <= 12 && !near; dy++)
        for (int dx = -12; dx <= 12 && !near; dx++)
          near = *hc_image_px_clamped(&gt, x + dx, y + dy) != HC_BG;
      far += !near;
    }
  assert_true(differ > 100);
  assert_int_equal(far, 0);
  t->sensor.noise = 1;
  assert_int_equal(hc_take_render(t, 1, -1, &noisy, NULL), HC_OK);
  double s = 0, s2 = 0, n = 0;
  for (int y = 0; y < 120; y++)
    for (int x = 0; x < 160; x++)
      for (int k = 1; k < 2; k++) { /* green: never clipped */
        double d =
            (double)hc_image_px(&noisy, x, y)[k] - hc_image_px(&plate, x, y)[k];
        s += d;
        s2 += d * d;
        n++;
      }
  double mean = s / n, sd = sqrt(s2 / n - mean * mean);
  print_message("sensor noise on green: mean %.3f, sd %.3f levels\n", mean, sd);
  assert_true(fabs(mean) < 0.3);
  assert_true(sd > 0.5 && sd < 4);
  (void)unused;
  hc_image *all[4] = {&plate, &rgb, &gt, &noisy};
  for (int i = 0; i < 4; i++)
    hc_image_release(all[i]);
  hc_take_free(t);
}

/* Mean colour of the rows below the horizon (the lit ground). */
static void mean_rgb(const hc_image *m, double out[3]) {
  out[0] = out[1] = out[2] = 0;
  for (int y = m->height / 2; y < m->height; y++)
    for (int x = 0; x < m->width; x++)
      for (int k = 0; k < 3; k++)
        out[k] += hc_image_px(m, x, y)[k];
  for (int k = 0; k < 3; k++)
    out[k] /= (double)m->width * (m->height - m->height / 2);
}

/* Frame 1 lies under the cloud: the ground is darker and its light bluer
 * (the warm direct sun is gone) than in frames 0 and 2;
 * the sun drifts by a small angle from frame to frame. */
static void test_outdoor_cloud(void **state) {
  (void)state;
  hc_synth_opts o;
  small_opts(&o, HC_TAKE_OUTDOOR, 256, 128, 1, 3);
  hc_take *t;
  assert_int_equal(hc_take_new(&t, &o), HC_OK);
  double m[3][3];
  for (int f = 0; f < 3; f++) {
    hc_image rgb, gt;
    assert_int_equal(hc_take_render(t, 0, f, &rgb, &gt), HC_OK);
    mean_rgb(&rgb, m[f]);
    hc_image_release(&rgb);
    hc_image_release(&gt);
  }
  double y0 = m[0][0] + m[0][1] + m[0][2], y1 = m[1][0] + m[1][1] + m[1][2];
  print_message("outdoor mean: clear %.1f, cloud %.1f\n", y0 / 3, y1 / 3);
  assert_true(y1 < 0.85 * y0);
  assert_true(m[1][2] / m[1][0] > 1.05 * m[0][2] / m[0][0]);
  assert_true(m[2][0] + m[2][1] + m[2][2] > 1.1 * y1); /* the cloud passed */
  const float *s0 = t->light[0].l[0].pos, *s1 = t->light[1].l[0].pos;
  double c = s0[0] * s1[0] + s0[1] * s1[1] + s0[2] * s1[2];
  assert_true(c < 1 && c > cos(0.1 * M_PI / 180));
  assert_true(t->light[1].l[0].rgb[0] < 0.3 * t->light[0].l[0].rgb[0]);
  hc_take_free(t);
}

/* Motion blur changes the image but not the labels (the frame's instant). */
static void test_motion_blur(void **state) {
  (void)state;
  hc_synth_opts o;
  small_opts(&o, HC_TAKE_STUDIO, 160, 120, 2, 2);
  o.noise = 0;
  hc_image a, ag, b, bg;
  render_one(&o, 0, 1, &a, &ag);
  o.blur = 4;
  o.shutter = 1;
  render_one(&o, 0, 1, &b, &bg);
  assert_true(same_image(&ag, &bg));
  assert_false(same_image(&a, &b));
  hc_image *all[4] = {&a, &ag, &b, &bg};
  for (int i = 0; i < 4; i++)
    hc_image_release(all[i]);
}

static hc_status parse(const char *line, hc_synth_opts *o, int *help) {
  static char buf[512];
  char *argv[32];
  int argc = 0;
  snprintf(buf, sizeof buf, "synth %s", line);
  for (char *p = strtok(buf, " "); p && argc < 32; p = strtok(NULL, " "))
    argv[argc++] = p;
  return hc_synth_parse(argc, argv, o, help);
}

static void expect_error(const char *line, const char *words) {
  hc_synth_opts o;
  int help;
  assert_int_equal(parse(line, &o, &help), HC_E_INVAL);
  if (!strstr(hc_last_error(), words))
    fail_msg("'%s': message '%s' lacks '%s'", line, hc_last_error(), words);
}

static void test_options(void **state) {
  (void)state;
  hc_synth_opts o;
  int help;
  assert_int_equal(parse("studio --out d", &o, &help), HC_OK);
  assert_int_equal(o.cameras, 13);
  assert_int_equal(o.width, 1280);
  assert_int_equal(o.frames, 10);
  assert_int_equal(o.cloud_start, 3);
  assert_int_equal(parse("outdoor --out=d --frames=6 --size 640x320 "
                         "--cloud 2,4 --people 3 --seed 99",
                         &o, &help),
                   HC_OK);
  assert_int_equal(o.take, HC_TAKE_OUTDOOR);
  assert_int_equal(o.cameras, 1);
  assert_int_equal(o.height, 320);
  assert_int_equal(o.cloud_end, 4);
  assert_int_equal((int)o.seed, 99);
  assert_int_equal(parse("studio --distortion -0.2,0.05 --outfit dark "
                         "--motion arms --blur 3 --out d",
                         &o, &help),
                   HC_OK);
  assert_near(o.dist[1], 0.05, 0);
  assert_int_equal(o.outfit, HC_OUTFIT_DARK);
  assert_int_equal(parse("studio --help", &o, &help), HC_OK);
  assert_int_equal(help, 1);
  assert_non_null(strstr(hc_synth_usage(), "--cameras"));
  expect_error("studio --cameras 0 --out d", "--cameras");
  expect_error("studio --size -160x120 --out d", "--size");
  expect_error("studio --size 160x0 --out d", "--size");
  expect_error("studio --size 160 --out d", "WxH");
  expect_error("forest --out d", "unknown take 'forest'");
  expect_error("", "missing take");
  expect_error("studio", "--out");
  expect_error("studio --out d --frames", "needs a value");
  expect_error("studio --out d --frames 2x", "--frames");
  expect_error("studio --out d --colour red", "unknown option '--colour'");
  expect_error("studio --out d --outfit plaid", "plaid");
  expect_error("studio --out d --distortion 0.1,0.2,0.3", "--distortion");
  expect_error("studio --out d --lights 9", "--lights");
  expect_error("studio --out d --png-level 13", "--png-level");
  expect_error("studio --out d --png-level -1", "--png-level");
  assert_int_equal(parse("studio --out d", &o, &help), HC_OK);
  assert_int_equal(o.png_level, HC_PNG_HUFFMAN);
  assert_int_equal(parse("studio --out d --png-level 1", &o, &help), HC_OK);
  assert_int_equal(o.png_level, 1);
  expect_error("studio --out d --png-level huffman", "huff, 0 or 1..12");
  assert_int_equal(parse("studio --out d --noise 0", &o, &help), HC_OK);
  assert_int_equal(o.png_level, 1); /* no noise: flat rows want matching */
  assert_int_equal(
      parse("studio --out d --noise 0 --png-level huff", &o, &help), HC_OK);
  assert_int_equal(o.png_level, HC_PNG_HUFFMAN);
  assert_int_equal(parse("studio --out d --png-level 0", &o, &help), HC_OK);
  assert_int_equal(o.png_level, 0);
  expect_error("outdoor --out d --people 0", "--people");
  expect_error("studio --out d --seed -3", "--seed");
  assert_int_equal(parse("studio --out d --overwrite", &o, &help), HC_OK);
  assert_int_equal(o.overwrite, 1);
}

/* --cloud takes whole frame numbers, a non-empty range, and a cloud that
 * changes the light within the take. */
static void test_cloud_option(void **state) {
  (void)state;
  hc_synth_opts o;
  int help;
  const char *bad[] = {"nan", "0x10",  "2.9",   "1e1", "-1",
                       "+2",  " 3",    "3,3",   "5,2", "2,",
                       ",4",  "2,4,6", "2,inf", "",    "2,nan"};
  for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
    char *argv[] = {"synth", "outdoor", "--out",
                    "d",     "--cloud", (char *)bad[i]};
    if (hc_synth_parse(6, argv, &o, &help) != HC_E_INVAL ||
        !strstr(hc_last_error(), "--cloud"))
      fail_msg("--cloud '%s' accepted (%s)", bad[i], hc_last_error());
  }
  expect_error("outdoor --out d --frames 10 --cloud 10", "10 frames");
  expect_error("outdoor --out d --cloud 12,15 --frames 10", "10 frames");
  expect_error("outdoor --out d --frames 10 --cloud 0", "all 10 frames");
  expect_error("outdoor --out d --frames 10 --cloud 0,10", "all 10 frames");
  assert_int_equal(parse("outdoor --out d --frames 10 --cloud 9", &o, &help),
                   HC_OK);
  assert_int_equal(o.cloud_start, 9);
  assert_int_equal(o.cloud_end, 10);
  assert_int_equal(
      parse("outdoor --out d --frames 10 --cloud 0,12", &o, &help) == HC_OK,
      0); /* all of them again */
  assert_int_equal(parse("outdoor --out d --frames 10 --cloud 3,12", &o, &help),
                   HC_OK);
  assert_int_equal(o.cloud_end, 12);
  assert_int_equal(parse("outdoor --out d --frames 1 --cloud 0", &o, &help),
                   HC_OK); /* one frame: no change is possible */
  assert_int_equal(parse("outdoor --out d --cloud none", &o, &help), HC_OK);
  assert_int_equal(o.cloud_start, -1);
}

/* An option of the other take is an error, not silently ignored. */
static void test_other_take_options(void **state) {
  (void)state;
  const char *studio[] = {"--distortion 0.1", "--fov 20",      "--vignetting 1",
                          "--lights 4",       "--outfit dark", "--motion arms",
                          "--voxel 0.3"};
  const char *outdoor[] = {"--people 3", "--cam-height 9", "--cloud 0",
                           "--cloud none"};
  char line[128];
  for (size_t i = 0; i < sizeof studio / sizeof *studio; i++) {
    snprintf(line, sizeof line, "outdoor --out d %s", studio[i]);
    expect_error(line, "is a studio option");
  }
  for (size_t i = 0; i < sizeof outdoor / sizeof *outdoor; i++) {
    snprintf(line, sizeof line, "studio --out d %s", outdoor[i]);
    expect_error(line, "is an outdoor option");
  }
  expect_error("outdoor --out d --lights=4", "--lights is a studio option");
}

/* Floor grid by hand: a vertical capsule (axis z 0.5..1.0, r 0.1) under a
 * disk light at (0, 0, 3), radius 0.15. */
static void test_floor_grid_by_hand(void **state) {
  (void)state;
  hc_prim c;
  float a[3] = {0, 0, 0.5f}, b[3] = {0, 0, 1.0f};
  hc_prim_capsule(&c, a, b, 0.1f);
  hc_beam_light L = {0, {0, 0, 3}, 0.15};
  hc_floor_grid g = {0};
  uint64_t who;
  assert_int_equal(hc_floor_grid_build(&g, &L, &c, 1, 1e-3), HC_OK);
  assert_true(g.nx > 0);
  /* Under the axis every ray to the disk is within 0.15 / 3 = 0.05 of the
   * axis at z = 1 (and less below): inside r = 0.1, all blocked. */
  assert_int_equal(hc_floor_grid_class(&g, 0, 0, &who), HC_VIS_BLOCKED);
  /* From (2, 0) the centre ray is at x = 2 (1 - 0.5 / 3) = 1.67 at the
   * capsule's bottom: far beyond r + 0.15 / 2. */
  assert_int_equal(hc_floor_grid_class(&g, 2, 0, &who), HC_VIS_CLEAR);
  /* From (0.15, 0) the centre ray meets z = 1 at x = 0.15 (1 - 1 / 3) =
   * 0.1: it grazes the top; rays towards one side of the disk pass
   * inside, towards the other outside. */
  assert_int_equal(hc_floor_grid_class(&g, 0.15f, 0, &who), HC_VIS_MIXED);
  assert_int_equal(who, 1);
  /* a light below the top of a solid: no grid */
  hc_beam_light low = {0, {0, 0, 1.05}, 0.15};
  assert_int_equal(hc_floor_grid_build(&g, &low, &c, 1, 1e-3), HC_OK);
  assert_int_equal(g.nx, 0);
  assert_int_equal(hc_floor_grid_class(&g, 0, 0, &who), -1);
  hc_floor_grid_free(&g);
}

/* Any ray from (x, y, z0) towards light point q (disk) or direction q
 * (sun) hits one of the solids? Bits of the solids hit in *hit. */
static void light_ray(const hc_prim *p, int n, const hc_beam_light *L,
                      const float o[3], const float q[3], uint64_t *hit) {
  float d[3], t, nn[3];
  for (int i = 0; i < 3; i++)
    d[i] = L->directional ? q[i] : q[i] - o[i];
  *hit = 0;
  for (int i = 0; i < n; i++)
    if (hc_prim_intersect(&p[i], o, d, 0, L->directional ? INFINITY : 1 - 1e-4f,
                          &t, nn))
      *hit |= 1ull << i;
}

/* The grid's promises against rays cast here: CLEAR points see every
 * light point, BLOCKED ones none, and in MIXED ones only the solids named
 * in who block anything. The actor in several poses plus a tilted
 * ellipsoid, disk lights and a low sun. */
static void check_grid(const hc_prim *p, int n, const hc_beam_light *L,
                       int count[3]) {
  hc_floor_grid g = {0};
  assert_int_equal(hc_floor_grid_build(&g, L, p, n, 1e-3), HC_OK);
  assert_true(g.nx > 0);
  hc_rng rng;
  hc_rng_init(&rng, 77, (uint64_t)n);
  float e1[3] = {1, 0, 0}, e2[3] = {0, 1, 0};
  if (L->directional) { /* a basis across the sun's direction */
    float c[3] = {(float)L->c[0], (float)L->c[1], (float)L->c[2]};
    float h = sqrtf(c[0] * c[0] + c[1] * c[1]);
    e1[0] = -c[1] / h;
    e1[1] = c[0] / h;
    e2[0] = c[1] * e1[2] - c[2] * e1[1];
    e2[1] = c[2] * e1[0] - c[0] * e1[2];
    e2[2] = c[0] * e1[1] - c[1] * e1[0];
  }
  for (int it = 0; it < 3000; it++) {
    float o[3] = {(float)g.x0 + hc_rng_uniform(&rng, 0, 1) * g.nx * (float)g.cs,
                  (float)g.y0 + hc_rng_uniform(&rng, 0, 1) * g.ny * (float)g.cs,
                  1e-3f};
    uint64_t who, hit;
    int cls = hc_floor_grid_class(&g, o[0], o[1], &who);
    count[cls]++;
    for (int k = 0; k < 24; k++) {
      /* uniform in the disk (k = 0: the centre, the label's ray) */
      float rr = k ? sqrtf(hc_rng_uniform(&rng, 0, 1)) : 0;
      float ph = hc_rng_uniform(&rng, 0, 6.2831853f), q[3];
      float u = rr * cosf(ph) * (float)L->k, v = rr * sinf(ph) * (float)L->k;
      for (int i = 0; i < 3; i++)
        q[i] = (float)L->c[i] + u * e1[i] + v * e2[i];
      light_ray(p, n, L, o, q, &hit);
      if (cls == HC_VIS_CLEAR)
        assert_true(hit == 0);
      else if (cls == HC_VIS_BLOCKED)
        assert_true(hit != 0);
      else
        assert_true((hit & ~who) == 0);
    }
  }
  hc_floor_grid_free(&g);
}

static void test_floor_grid_rays(void **state) {
  (void)state;
  hc_prim p[HC_PART_COUNT + 1];
  int count[3] = {0, 0, 0};
  for (int pose = 0; pose < 3; pose++) {
    hc_figure_pose ps = {{0.3f * pose, -0.2f, 0},
                         0.7f * pose,
                         1.75f,
                         1.1f * pose,
                         1,
                         0.6f * pose};
    hc_figure_build(&ps, HC_OUTFIT_DEFAULT, 0, p);
    float s = sqrtf(0.5f), ax[3][3] = {{s, 0, s}, {0, 1, 0}, {-s, 0, s}};
    float c[3] = {-0.8f, 0.5f, 0.6f}, rad[3] = {0.3f, 0.1f, 0.15f};
    hc_prim_ellipsoid(&p[HC_PART_COUNT], c, ax, rad);
    hc_beam_light disk = {
        0, {1.8 * cos(0.4 + pose), 1.8 * sin(0.4 + pose), 3.1}, 0.15};
    check_grid(p, HC_PART_COUNT + 1, &disk, count);
    double el = 0.35 + 0.3 * pose, az = 1.0 + pose; /* 20 to 54 degrees */
    hc_beam_light sun = {
        1, {cos(el) * cos(az), cos(el) * sin(az), sin(el)}, tan(0.01)};
    check_grid(p, HC_PART_COUNT + 1, &sun, count);
  }
  print_message("floor grid: %d clear, %d mixed, %d blocked points\n", count[0],
                count[1], count[2]);
  assert_true(count[HC_VIS_CLEAR] > 0 && count[HC_VIS_MIXED] > 0 &&
              count[HC_VIS_BLOCKED] > 0);
}

/* The studio room's 16-ray path (exits in lanes, noise grouped by face)
 * against its scalar reference ray by ray, bit for bit: runs of every
 * length 1..16, from a camera and from off-centre points, directions
 * with zero components included (the exit's parallel-axis branch). */
static void test_room_lanes_match_scalar(void **state) {
  (void)state;
  hc_synth_opts o;
  small_opts(&o, HC_TAKE_STUDIO, 64, 48, 2, 1);
  hc_take *t;
  assert_int_equal(hc_take_new(&t, &o), HC_OK);
  const hc_world *w = &t->world;
  assert_non_null(w->hit16);
  const float origins[3][3] = {
      {3.1f, -1.2f, 1.0f}, {0, 0, 1.7f}, {-4.0f, 3.9f, 0.05f}};
  long rays = 0;
  uint64_t h = 12345;
  for (int oi = 0; oi < 3; oi++)
    for (int n = 1; n <= 16; n++)
      for (int rep = 0; rep < 40; rep++) {
        float d[16 * 3];
        for (int k = 0; k < 3 * n; k++) {
          h = h * 6364136223846793005ULL + 1442695040888963407ULL;
          d[k] = (float)((double)(h >> 11) / 9007199254740992.0) * 2 - 1;
          if ((h >> 7) % 7 == 0)
            d[k] = 0; /* parallel to a face */
        }
        hc_bg_hit v[16], s;
        int ok[16];
        memset(v, 0, sizeof v);
        w->hit16(w->ctx, origins[oi], d, n, v, ok);
        for (int k = 0; k < n; k++) {
          memset(&s, 0, sizeof s);
          int sok = w->hit(w->ctx, origins[oi], d + 3 * k, &s);
          assert_int_equal(ok[k], sok);
          assert_memory_equal(&v[k], &s, sizeof s);
          rays++;
        }
      }
  print_message("%ld rays, 16-ray path identical\n", rays);
  hc_take_free(t);
}

/* 1 and the first byte where two images of one shape differ in msg, as
 * "(x, y) a/b"; 0 when none does. */
static int first_diff(const hc_image *a, const hc_image *b, char *msg,
                      size_t n) {
  for (int y = 0; y < a->height; y++)
    for (int x = 0; x < a->width * a->channels; x++) {
      uint8_t u = hc_image_row(a, y)[x], v = hc_image_row(b, y)[x];
      if (u != v) {
        snprintf(msg, n, "(%d, %d) %d/%d", x / a->channels, y, u, v);
        return 1;
      }
    }
  return 0;
}

#define LANE_MAX_FRAMES 4

/* Every image of every camera (plate, frames and labels) rendered by the
 * lanes and then by the scalar code: the same bytes. Counts the labelled
 * pixels in fg and shadow so the caller can see both were exercised. */
static void lanes_vs_scalar(const hc_synth_opts *o, long *fg, long *shadow) {
  hc_take *t;
  assert_int_equal(hc_take_new(&t, o), HC_OK);
  assert_true(t->nframes <= LANE_MAX_FRAMES);
  for (int c = 0; c < t->ncam; c++) {
    hc_image rgb[2][LANE_MAX_FRAMES + 1], gt[2][LANE_MAX_FRAMES + 1];
    for (int way = 0; way < 2; way++) {
      if (way == 1) /* camera c's renderer, built by the first pass */
        assert_int_equal(hc_renderer_force_scalar(t->cur, 1), HC_OK);
      for (int f = -1; f < t->nframes; f++)
        assert_int_equal(
            hc_take_render(t, c, f, &rgb[way][f + 1], &gt[way][f + 1]), HC_OK);
    }
    for (int f = -1; f < t->nframes; f++) {
      char at[64];
      int im = f + 1;
      assert_true(hc_image_same_shape(&rgb[0][im], &rgb[1][im]));
      if (first_diff(&rgb[0][im], &rgb[1][im], at, sizeof at))
        fail_msg("cam %d frame %d: colour differs at %s", c, f, at);
      if (f >= 0 && first_diff(&gt[0][im], &gt[1][im], at, sizeof at))
        fail_msg("cam %d frame %d: label differs at %s", c, f, at);
      for (int y = 0; y < gt[0][im].height && f >= 0; y++)
        for (int x = 0; x < gt[0][im].width; x++) {
          *fg += *hc_image_px(&gt[0][im], x, y) == HC_FG;
          *shadow += *hc_image_px(&gt[0][im], x, y) == HC_SHADOW;
        }
      hc_image_release(&rgb[0][im]);
      hc_image_release(&rgb[1][im]);
      if (f >= 0) {
        hc_image_release(&gt[0][im]);
        hc_image_release(&gt[1][im]);
      }
    }
  }
  hc_take_free(t);
}

/* The renderer's lanes (pinhole rays, cached shading, the actors' box,
 * sensor counts and noise) against the scalar code, byte for byte, at
 * widths no multiple of 16 or 4 so that every row ends in short runs:
 * the studio plain, with blur and 4 lamps, and outdoors. */
static void test_render_lanes_match_scalar(void **state) {
  (void)state;
  hc_synth_opts o;
  long fg = 0, shadow = 0;
  small_opts(&o, HC_TAKE_STUDIO, 203, 117, 3, 2);
  o.seed = 3;
  lanes_vs_scalar(&o, &fg, &shadow);
  small_opts(&o, HC_TAKE_STUDIO, 161, 90, 3, 2);
  o.blur = 3;
  o.lights = 4;
  lanes_vs_scalar(&o, &fg, &shadow);
  small_opts(&o, HC_TAKE_OUTDOOR, 203, 101, 1, 2);
  lanes_vs_scalar(&o, &fg, &shadow);
  print_message("lanes = scalar: %ld actor, %ld shadow pixels\n", fg, shadow);
  assert_true(fg > 1000 && shadow > 1000);
}

/* 160x120, 4 cameras, 3 frames: well under a second outside sanitizers. */
static void test_small_take_speed(void **state) {
  (void)state;
  char dir[] = "/tmp/hc_synth_speed_XXXXXX";
  assert_non_null(mkdtemp(dir));
  for (int take = 0; take < 2; take++) {
    hc_synth_opts o;
    small_opts(&o, take, 160, 120, 4, 3);
    o.out = dir;
    o.render_only = 1;
    o.overwrite = take == 1; /* the studio take's rig and truth are there */
    uint64_t t0 = hc_now_ns();
    hc_take *t;
    assert_int_equal(hc_take_new(&t, &o), HC_OK);
    assert_int_equal(hc_take_write(t, NULL, NULL), HC_OK);
    hc_take_free(t);
    double s = (double)(hc_now_ns() - t0) * 1e-9;
    print_message("%s 160x120 x 4 cameras x 3 frames: %.3f s\n",
                  take ? "outdoor" : "studio", s);
    char cam[128];
    snprintf(cam, sizeof cam, "%s/cam00", dir);
    assert_int_equal(access(cam, F_OK), -1); /* rig.yml and truth/ only */
  }
  char p[128];
  const char *rm[] = {"rig.yml",           "truth/000000.json",
                      "truth/000001.json", "truth/000002.json",
                      "truth/000000.ply",  "truth/000001.ply",
                      "truth/000002.ply",  "truth/000000.occ",
                      "truth/000001.occ",  "truth/000002.occ"};
  for (int i = 0; i < 10; i++) {
    snprintf(p, sizeof p, "%s/%s", dir, rm[i]);
    unlink(p);
  }
  for (int c = 0; c < 4; c++) {
    snprintf(p, sizeof p, "%s/cam%02d", dir, c);
    rmdir(p);
  }
  snprintf(p, sizeof p, "%s/truth", dir);
  rmdir(p);
  assert_int_equal(rmdir(dir), 0);
}

/* The sun of the longest take --frames allows stays well above the
 * horizon: the drift turns back at HC_SUN_MIN_ELEVATION; before the
 * first turn it is the plain drift of 0.01 degree a frame. */
static void test_sun_stays_up(void **state) {
  (void)state;
  const double e0s[] = {28, 31.7, 45};
  for (int k = 0; k < 3; k++) {
    double e0 = e0s[k], lo = 90, hi = -90;
    for (int f = 0; f < 1000000; f++) {
      double e = hc_outdoor_sun_elevation(e0, f);
      lo = fmin(lo, e);
      hi = fmax(hi, e);
    }
    print_message("e0 %.1f: elevation %.4f .. %.4f over 10^6 frames\n", e0, lo,
                  hi);
    assert_true(lo >= HC_SUN_MIN_ELEVATION - 1e-9 && lo > 0);
    assert_true(hi <= e0);
    assert_true(hc_outdoor_sun_elevation(e0, 500) == e0 - 0.01 * 500);
    int turn = (int)((e0 - HC_SUN_MIN_ELEVATION) / 0.01); /* the lowest */
    assert_near(hc_outdoor_sun_elevation(e0, turn + 300),
                HC_SUN_MIN_ELEVATION + 3, 0.011); /* on its way up */
  }
}

/* Walkers turn at HC_WALK_TURN and come back: over a day at 1.4 m/s
 * they stay within it, pass it by no more than rounding, move on
 * continuously (no step above the distance of one time step), reverse
 * direction only at the turns, and walk the plain line x0 + v t inside. */
static void test_walkers_turn_back(void **state) {
  (void)state;
  const double v[] = {1.4, -1.0, 1.23};
  const double x0[] = {2.5, -2.5, 0.3};
  for (int k = 0; k < 3; k++) {
    int dir, prev_dir = 0, turns = 0;
    double prev = 0, dt = 0.04;
    for (int i = 0; i < 2000000; i++) {
      double tt = -43200 + i * dt;
      double x = hc_outdoor_walk_x(x0[k], v[k], tt, &dir);
      assert_true(fabs(x) <= HC_WALK_TURN + 1e-9);
      if (i) {
        assert_true(fabs(x - prev) <= fabs(v[k]) * dt + 1e-9);
        if (dir != prev_dir) {
          turns++;
          assert_true(fabs(x) > HC_WALK_TURN - fabs(v[k]) * dt - 1e-9);
        }
      }
      prev = x;
      prev_dir = dir;
    }
    /* 80000 s at |v| over a 40 m leg: about |v| * 2000 turns */
    double want = fabs(v[k]) * 80000 / (2 * HC_WALK_TURN);
    assert_true(turns >= want - 2 && turns <= want + 2);
    assert_true(hc_outdoor_walk_x(x0[k], v[k], 5.0, &dir) ==
                x0[k] + v[k] * 5.0);
    assert_int_equal(dir, v[k] < 0 ? -1 : 1);
  }
  int dir;
  /* 20 m out, then 5 m back: x = 2.5 + 1.4 t reaches 20 at t = 12.5 */
  assert_near(hc_outdoor_walk_x(2.5, 1.4, 12.5 + 5 / 1.4, &dir), 15.0, 1e-9);
  assert_int_equal(dir, -1);
  /* -20 m at 17.5 s, back to +20 m at 57.5 s, then 5 m the first way */
  assert_near(hc_outdoor_walk_x(-2.5, -1.0, 17.5 + 45, &dir), 15.0, 1e-9);
  assert_int_equal(dir, -1);
  assert_near(hc_outdoor_walk_x(-2.5, -1.0, 17.5 + 10, &dir), -10.0, 1e-9);
  assert_int_equal(dir, 1);
}

/* An error after parsing that comes before any progress line (the folder
 * cannot be made: exit status 1) is the first byte of stderr, with and
 * without --quiet: no blank line ahead of it. */
static void test_error_line(void **state) {
  (void)state;
  char exe[1024], dir[] = "/tmp/hc_synth_err_XXXXXX";
  if (tu_tool_path(exe, sizeof exe, "hullcast-synth") != 0)
    skip();
  assert_non_null(mkdtemp(dir));
  assert_int_equal(tu_shell("echo x > %s/file", dir), 0);
  for (int quiet = 0; quiet < 2; quiet++) {
    int st = tu_shell("'%s' outdoor %s--size 16x8 --frames 1 --out %s/file/t "
                      "2> %s/err",
                      exe, quiet ? "--quiet " : "", dir, dir);
    assert_int_equal(st, 1);
    char path[128];
    snprintf(path, sizeof path, "%s/err", dir);
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char first[32] = {0};
    assert_true(fread(first, 1, sizeof first - 1, f) > 0);
    fclose(f);
    assert_int_equal(strncmp(first, "hullcast-synth: error", 21), 0);
  }
  assert_int_equal(tu_shell("rm -r %s", dir), 0);
}

/* Which background surface the renderer's cache sees at a pixel: the
 * world's own hit function on the pixel's ray in floats. */
static int pixel_surface(const hc_take *t, int c, int x, int y) {
  double C[3], d[3];
  float o[3], df[3];
  view_ray(&t->views[c], x, y, C, d);
  for (int k = 0; k < 3; k++) {
    o[k] = (float)C[k];
    df[k] = (float)d[k];
  }
  hc_bg_hit h;
  memset(&h, 0, sizeof h);
  return t->world.hit(t->world.ctx, o, df, &h) ? h.surf : HC_SURF_SKY;
}

/* The actor raising its arms under 4 lamps shadows the bottom of a wall:
 * those pixels are 0, and 50 appears on the floor only. */
static void test_no_shadow_label_off_floor(void **state) {
  (void)state;
  hc_synth_opts o;
  small_opts(&o, HC_TAKE_STUDIO, 240, 180, 5, 4);
  o.lights = 4;
  o.fps = 1.3;
  o.blur = 3;
  o.seed = 77;
  o.motion = HC_MOTION_ARMS;
  hc_take *t;
  assert_int_equal(hc_take_new(&t, &o), HC_OK);
  long wall = 0, floor = 0;
  for (int c = 1; c <= 2; c++) {
    hc_image rgb, gt;
    assert_int_equal(hc_take_render(t, c, 2, &rgb, &gt), HC_OK);
    for (int y = 0; y < gt.height; y++)
      for (int x = 0; x < gt.width; x++) {
        int v = *hc_image_px(&gt, x, y), surf = pixel_surface(t, c, x, y);
        if (v == HC_SHADOW && surf != HC_SURF_FLOOR)
          fail_msg("cam %d (%d, %d): 50 on surface %d", c, x, y, surf);
        floor += v == HC_SHADOW;
        double C[3], d[3];
        view_ray(&t->views[c], x, y, C, d);
        ray_truth r = ray_truth_of(t, 2, C, d);
        if (r.bg && !r.floor && r.shadow && !on_edge(&gt, x, y, 0)) {
          wall++;
          assert_int_equal(v, HC_BG);
        }
      }
    hc_image_release(&rgb);
    hc_image_release(&gt);
  }
  print_message("%ld wall pixels in the actor's shadow (0), %ld floor (50)\n",
                wall, floor);
  assert_true(wall > 0 && floor > 0);
  hc_take_free(t);
}

/* Truth writers report a failed write and leave no partial file: on
 * /dev/full every write fails (the device is not removed); under a file
 * size limit the first bytes go out, then the write fails (EFBIG). */
static void test_truth_write_failures(void **state) {
  (void)state;
  hc_prim e;
  float c[3] = {0, 0, 1}, r[3] = {0.1f, 0.1f, 0.1f};
  hc_prim_ellipsoid(&e, c, I3, r);
  hc_occ g;
  assert_int_equal(hc_occ_build(&g, &e, 1, 0.01), HC_OK);
  assert_int_equal(hc_occ_write(&g, "/dev/full"), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "/dev/full"));
  assert_int_equal(hc_mesh_write_ply("/dev/full", &e, 1, 24), HC_E_IO);
  struct stat st;
  assert_int_equal(stat("/dev/full", &st), 0);
  assert_true(S_ISCHR(st.st_mode));
  hc_synth_opts so, oo;
  small_opts(&so, HC_TAKE_STUDIO, 32, 24, 1, 1);
  small_opts(&oo, HC_TAKE_OUTDOOR, 32, 16, 1, 2);
  hc_take *ts, *to;
  assert_int_equal(hc_take_new(&ts, &so), HC_OK);
  assert_int_equal(hc_take_new(&to, &oo), HC_OK);
  hc_rig_camera rc;
  hc_rig_from_pinhole(&rc, 0, &ts->views[0].pin);
  char dir[] = "/tmp/hc_synth_full_XXXXXX", p[5][64];
  assert_non_null(mkdtemp(dir));
  const char *names[5] = {"a.occ", "a.ply", "000000.json", "rig.yml", ""};
  for (int i = 0; i < 4; i++)
    snprintf(p[i], sizeof p[i], "%s/%s", dir, names[i]);
  struct rlimit old, lim;
  assert_int_equal(getrlimit(RLIMIT_FSIZE, &old), 0);
  lim = old;
  lim.rlim_cur = 200; /* under every file's size: each is cut short */
  void (*prev)(int) = signal(SIGXFSZ, SIG_IGN);
  assert_int_equal(setrlimit(RLIMIT_FSIZE, &lim), 0);
  hc_status s[5] = {hc_occ_write(&g, p[0]), hc_mesh_write_ply(p[1], &e, 1, 24),
                    hc_studio_truth(ts, 0, dir), hc_rig_write(p[3], &rc, 1),
                    hc_outdoor_truth(to, 1, dir)};
  assert_int_equal(setrlimit(RLIMIT_FSIZE, &old), 0);
  signal(SIGXFSZ, prev);
  for (int i = 0; i < 5; i++)
    assert_int_equal(s[i], HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "000001.json"));
  hc_occ_release(&g);
  hc_take_free(ts);
  hc_take_free(to);
  assert_int_equal(rmdir(dir), 0); /* no file left behind */
}

/* ---- the output folder ------------------------------------------------ */

/* rm -r of a test's own folder (the takes here are two levels deep). */
static void rm_tree(const char *dir) {
  DIR *d = opendir(dir);
  assert_non_null(d);
  for (struct dirent *e; (e = readdir(d));) {
    char p[512];
    struct stat st;
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
      continue;
    snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
    assert_int_equal(lstat(p, &st), 0);
    if (S_ISDIR(st.st_mode))
      rm_tree(p);
    else
      assert_int_equal(unlink(p), 0);
  }
  closedir(d);
  assert_int_equal(rmdir(dir), 0);
}

static int present(const char *dir, const char *name) {
  char p[256];
  snprintf(p, sizeof p, "%s/%s", dir, name);
  return access(p, F_OK) == 0;
}

static void put_file(const char *dir, const char *name) {
  char p[256];
  snprintf(p, sizeof p, "%s/%s", dir, name);
  tu_write_text(p, "the user's\n");
}

/* The take a command line (which must parse) describes, made and
 * written: the first failure's status. */
static hc_status run_line(const char *line) {
  hc_synth_opts o;
  int help;
  assert_int_equal(parse(line, &o, &help), HC_OK);
  hc_take *t;
  hc_status s = hc_take_new(&t, &o);
  if (s == HC_OK) {
    s = hc_take_write(t, NULL, NULL);
    hc_take_free(t);
  }
  return s;
}

/* A 32x24 take of `cams` cameras and `frames` frames into dir. */
static hc_status write_small(const char *dir, const char *take, int cams,
                             int frames, int overwrite) {
  char line[512];
  snprintf(line, sizeof line,
           "%s --out %s --size 32x24 --cameras %d --frames %d --quiet%s", take,
           dir, cams, frames, overwrite ? " --overwrite" : "");
  return run_line(line);
}

/* A second take into a folder that holds one: refused, the first take
 * untouched; with --overwrite the first take's files go (camera folders
 * and frames beyond the new take's included, so a synth: replay cannot
 * mix them in) and the user's own files stay, with their folders. */
static void test_overwrite_earlier_take(void **state) {
  (void)state;
  char dir[] = "/tmp/hc_synth_over_XXXXXX";
  assert_non_null(mkdtemp(dir));
  assert_int_equal(write_small(dir, "studio", 4, 4, 0), HC_OK); /* empty */
  put_file(dir, "notes.txt");
  put_file(dir, "cam03/mine.txt");
  put_file(dir, "truth/extra.dat");
  assert_int_equal(write_small(dir, "studio", 2, 2, 0), HC_E_INVAL);
  assert_non_null(strstr(hc_last_error(), "--overwrite"));
  assert_true(present(dir, "cam03/000003.png"));
  assert_true(present(dir, "truth/000003.occ"));
  assert_int_equal(write_small(dir, "studio", 2, 2, 1), HC_OK);
  assert_true(present(dir, "cam01/000001.png"));
  assert_true(present(dir, "truth/000001.occ"));
  const char *gone[] = {
      "cam00/000002.png", "cam00/gt000003.png", "cam02",
      "cam03/plate.png",  "cam03/000000.png",   "truth/000002.json",
      "truth/000003.ply"};
  for (size_t i = 0; i < sizeof gone / sizeof *gone; i++)
    if (present(dir, gone[i]))
      fail_msg("%s is left from the earlier take", gone[i]);
  assert_true(present(dir, "notes.txt"));
  assert_true(present(dir, "cam03/mine.txt"));
  assert_true(present(dir, "truth/extra.dat"));
  /* an outdoor take over a studio one: no studio .ply or .occ stays */
  assert_int_equal(write_small(dir, "outdoor", 1, 2, 1), HC_OK);
  assert_false(present(dir, "truth/000000.ply"));
  assert_false(present(dir, "truth/000001.occ"));
  assert_false(present(dir, "cam01"));
  assert_true(present(dir, "truth/000001.json"));
  assert_true(present(dir, "cam00/gt000001.png"));
  rm_tree(dir);
}

/* --overwrite never reaches outside the folder: a cam%02d or truth entry
 * that is a link to another folder is refused before anything is removed
 * (the files it points at stay, even layout-named ones), and a folder
 * with camera folders but no rig.yml (a mask dump) is not a take. */
static void test_overwrite_refuses_links_and_non_takes(void **state) {
  (void)state;
  char dir[] = "/tmp/hc_synth_link_XXXXXX", path[300], target[300];
  assert_non_null(mkdtemp(dir));
  const char *sub[] = {"elsewhere", "take", "dump", "dump/cam00"};
  for (int i = 0; i < 4; i++) {
    snprintf(path, sizeof path, "%s/%s", dir, sub[i]);
    assert_int_equal(mkdir(path, 0700), 0);
  }
  put_file(dir, "elsewhere/000500.json");
  put_file(dir, "elsewhere/000777.png");
  put_file(dir, "take/rig.yml");
  snprintf(path, sizeof path, "%s/take/cam05", dir);
  snprintf(target, sizeof target, "%s/elsewhere", dir);
  assert_int_equal(symlink(target, path), 0);
  snprintf(path, sizeof path, "%s/take", dir);
  assert_int_equal(write_small(path, "studio", 1, 1, 1), HC_E_INVAL);
  assert_non_null(strstr(hc_last_error(), "cam05 is not a folder"));
  assert_true(present(dir, "elsewhere/000500.json"));
  assert_true(present(dir, "elsewhere/000777.png"));
  assert_true(present(dir, "take/rig.yml"));
  put_file(dir, "dump/cam00/000001.png");
  snprintf(path, sizeof path, "%s/dump", dir);
  assert_int_equal(write_small(path, "studio", 1, 1, 1), HC_E_INVAL);
  assert_non_null(strstr(hc_last_error(), "no rig.yml"));
  assert_true(present(dir, "dump/cam00/000001.png"));
  rm_tree(dir);
}

/* An occupancy grid too large for --voxel (1 mm over a walking figure:
 * more voxels than the grid allows) fails before anything is written. */
static void test_voxel_too_fine_writes_nothing(void **state) {
  (void)state;
  char dir[] = "/tmp/hc_synth_vox_XXXXXX", line[200];
  assert_non_null(mkdtemp(dir));
  snprintf(line, sizeof line,
           "studio --out %s --size 32x24 --cameras 1 --frames 10 --quiet "
           "--voxel 0.001 --motion arms",
           dir);
  assert_int_equal(run_line(line), HC_E_INVAL);
  assert_non_null(strstr(hc_last_error(), "--voxel"));
  assert_int_equal(rmdir(dir), 0); /* nothing at all */
}

/* A lens distortion that cannot be inverted fails before anything is
 * written or removed. */
static void test_bad_take_writes_nothing(void **state) {
  (void)state;
  char dir[] = "/tmp/hc_synth_bad_XXXXXX", line[200];
  assert_non_null(mkdtemp(dir));
  snprintf(line, sizeof line,
           "studio --out %s --size 64x48 --cameras 2 --frames 2 --quiet "
           "--distortion 0.5,-1,0.1,0.1 --fov 90",
           dir);
  hc_synth_opts o;
  int help;
  assert_int_equal(parse(line, &o, &help), HC_OK);
  hc_take *t;
  assert_int_equal(hc_take_new(&t, &o), HC_OK);
  assert_int_equal(hc_take_write(t, NULL, NULL), HC_E_INVAL);
  assert_non_null(strstr(hc_last_error(), "cannot be inverted"));
  hc_take_free(t);
  assert_false(present(dir, "rig.yml"));
  assert_false(present(dir, "truth"));
  assert_int_equal(rmdir(dir), 0); /* nothing at all */
  /* the same over an earlier take, with --overwrite: it stays whole */
  assert_int_equal(write_small(dir, "studio", 2, 2, 0), HC_OK);
  o.overwrite = 1;
  assert_int_equal(hc_take_new(&t, &o), HC_OK);
  assert_int_equal(hc_take_write(t, NULL, NULL), HC_E_INVAL);
  hc_take_free(t);
  assert_true(present(dir, "rig.yml"));
  assert_true(present(dir, "cam01/gt000001.png"));
  rm_tree(dir);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_prims_by_hand),
      cmocka_unit_test(test_prim_occludes),
      cmocka_unit_test(test_figure),
      cmocka_unit_test(test_floor_grid_by_hand),
      cmocka_unit_test(test_floor_grid_rays),
      cmocka_unit_test(test_occupancy),
      cmocka_unit_test(test_occupancy_read_checks),
      cmocka_unit_test(test_studio_labels),
      cmocka_unit_test(test_outdoor_labels),
      cmocka_unit_test(test_mask_is_occupancy_projection),
      cmocka_unit_test(test_same_seed_same_bytes),
      cmocka_unit_test(test_written_takes_identical),
      cmocka_unit_test(test_plate_and_noise),
      cmocka_unit_test(test_outdoor_cloud),
      cmocka_unit_test(test_motion_blur),
      cmocka_unit_test(test_options),
      cmocka_unit_test(test_cloud_option),
      cmocka_unit_test(test_other_take_options),
      cmocka_unit_test(test_png_level_same_pixels),
      cmocka_unit_test(test_room_lanes_match_scalar),
      cmocka_unit_test(test_render_lanes_match_scalar),
      cmocka_unit_test(test_small_take_speed),
      cmocka_unit_test(test_sun_stays_up),
      cmocka_unit_test(test_walkers_turn_back),
      cmocka_unit_test(test_error_line),
      cmocka_unit_test(test_no_shadow_label_off_floor),
      cmocka_unit_test(test_truth_write_failures),
      cmocka_unit_test(test_overwrite_earlier_take),
      cmocka_unit_test(test_voxel_too_fine_writes_nothing),
      cmocka_unit_test(test_overwrite_refuses_links_and_non_takes),
      cmocka_unit_test(test_bad_take_writes_nothing),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
