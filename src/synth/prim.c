#include "prim.h"

#include "lanes.h"

#include <math.h>
#include <string.h>

static float dot3f(const float a[3], const float b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

void hc_prim_capsule(hc_prim *p, const float a[3], const float b[3], float r) {
  memset(p, 0, sizeof *p);
  p->type = HC_PRIM_CAPSULE;
  memcpy(p->a, a, sizeof p->a);
  memcpy(p->b, b, sizeof p->b);
  p->r = r;
}

static void set_frame(hc_prim *p, int type, const float c[3],
                      const float ax[3][3], const float half[3]) {
  memset(p, 0, sizeof *p);
  p->type = type;
  memcpy(p->a, c, sizeof p->a);
  memcpy(p->ax, ax, sizeof p->ax);
  memcpy(p->half, half, sizeof p->half);
}

void hc_prim_ellipsoid(hc_prim *p, const float c[3], const float ax[3][3],
                       const float radii[3]) {
  set_frame(p, HC_PRIM_ELLIPSOID, c, ax, radii);
}

void hc_prim_box(hc_prim *p, const float c[3], const float ax[3][3],
                 const float half[3]) {
  set_frame(p, HC_PRIM_BOX, c, ax, half);
}

/* Entry of the sphere |x - c| = r. */
static float sphere_entry(const float o[3], const float d[3], const float c[3],
                          float r) {
  float oc[3] = {o[0] - c[0], o[1] - c[1], o[2] - c[2]};
  float a = dot3f(d, d), b = dot3f(oc, d), cc = dot3f(oc, oc) - r * r;
  float h = b * b - a * cc;
  if (h < 0)
    return INFINITY;
  return (-b - sqrtf(h)) / a;
}

/* Unit outward normal of the capsule at distance t on the ray o + t d. */
static void capsule_normal(const hc_prim *p, const float o[3], const float d[3],
                           float t, float n[3]) {
  float ba[3] = {p->b[0] - p->a[0], p->b[1] - p->a[1], p->b[2] - p->a[2]};
  float baba = dot3f(ba, ba);
  float x[3] = {o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]};
  float xa[3] = {x[0] - p->a[0], x[1] - p->a[1], x[2] - p->a[2]};
  float s = baba > 0 ? dot3f(xa, ba) / baba : 0;
  s = s < 0 ? 0 : (s > 1 ? 1 : s);
  float len = 0;
  for (int i = 0; i < 3; i++) {
    n[i] = xa[i] - s * ba[i];
    len += n[i] * n[i];
  }
  len = sqrtf(len);
  for (int i = 0; i < 3; i++)
    n[i] = len > 0 ? n[i] / len : (i == 2);
}

/* A capsule is convex, so for a ray from outside its entry is the nearest
 * of the entries of its pieces: the lateral cylinder (within the segment's
 * slab) and the two end spheres. */
static int capsule_hit(const hc_prim *p, const float o[3], const float d[3],
                       float tmin, float tmax, float *t, float n[3]) {
  float ba[3] = {p->b[0] - p->a[0], p->b[1] - p->a[1], p->b[2] - p->a[2]};
  float oa[3] = {o[0] - p->a[0], o[1] - p->a[1], o[2] - p->a[2]};
  float baba = dot3f(ba, ba), bard = dot3f(ba, d), baoa = dot3f(ba, oa);
  float best = INFINITY;
  float qa = baba * dot3f(d, d) - bard * bard;
  if (qa > 1e-12f * baba) {
    float qb = baba * dot3f(oa, d) - baoa * bard;
    float qc = baba * dot3f(oa, oa) - baoa * baoa - p->r * p->r * baba;
    float h = qb * qb - qa * qc;
    if (h >= 0) {
      float tc = (-qb - sqrtf(h)) / qa, y = baoa + tc * bard;
      if (y > 0 && y < baba)
        best = tc;
    }
  }
  float ta = sphere_entry(o, d, p->a, p->r),
        tb = sphere_entry(o, d, p->b, p->r);
  best = ta < best ? ta : best;
  best = tb < best ? tb : best;
  if (!(best > tmin && best < tmax))
    return 0;
  *t = best;
  if (n) /* else occlusion only */
    capsule_normal(p, o, d, best, n);
  return 1;
}

/* Ray in the solid's local frame, scaled by 1/half for the ellipsoid. */
static void to_local(const hc_prim *p, const float o[3], const float d[3],
                     int scale, float lo[3], float ld[3]) {
  float oc[3] = {o[0] - p->a[0], o[1] - p->a[1], o[2] - p->a[2]};
  for (int i = 0; i < 3; i++) {
    float s = scale ? 1.0f / p->half[i] : 1.0f;
    lo[i] = dot3f(p->ax[i], oc) * s;
    ld[i] = dot3f(p->ax[i], d) * s;
  }
}

static void local_normal(const hc_prim *p, const float ln[3], float n[3]) {
  float len = 0;
  for (int j = 0; j < 3; j++) {
    n[j] = ln[0] * p->ax[0][j] + ln[1] * p->ax[1][j] + ln[2] * p->ax[2][j];
    len += n[j] * n[j];
  }
  len = sqrtf(len);
  for (int j = 0; j < 3; j++)
    n[j] /= len;
}

/* Unit outward normal at distance t on the local ray lo + t ld. */
static void ellipsoid_normal(const hc_prim *p, const float lo[3],
                             const float ld[3], float t, float n[3]) {
  float ln[3];
  for (int i = 0; i < 3; i++) /* gradient of sum (x_i / r_i)^2 */
    ln[i] = (lo[i] + t * ld[i]) / p->half[i];
  local_normal(p, ln, n);
}

static int ellipsoid_hit(const hc_prim *p, const float o[3], const float d[3],
                         float tmin, float tmax, float *t, float n[3]) {
  float lo[3], ld[3];
  to_local(p, o, d, 1, lo, ld);
  float a = dot3f(ld, ld), b = dot3f(lo, ld), c = dot3f(lo, lo) - 1;
  float h = b * b - a * c;
  if (h < 0)
    return 0;
  float te = (-b - sqrtf(h)) / a;
  if (!(te > tmin && te < tmax))
    return 0;
  *t = te;
  if (n)
    ellipsoid_normal(p, lo, ld, te, n);
  return 1;
}

static int box_hit(const hc_prim *p, const float o[3], const float d[3],
                   float tmin, float tmax, float *t, float n[3]) {
  float lo[3], ld[3], tn = -INFINITY, tf = INFINITY;
  int axis = 0;
  to_local(p, o, d, 0, lo, ld);
  for (int i = 0; i < 3; i++) {
    float t0 = (-p->half[i] - lo[i]) / ld[i], t1 = (p->half[i] - lo[i]) / ld[i];
    if (t0 > t1) {
      float s = t0;
      t0 = t1;
      t1 = s;
    }
    if (t0 > tn) {
      tn = t0;
      axis = i;
    }
    tf = t1 < tf ? t1 : tf;
  }
  if (!(tn <= tf && tn > tmin && tn < tmax))
    return 0;
  *t = tn;
  if (!n)
    return 1;
  float ln[3] = {0, 0, 0};
  ln[axis] = ld[axis] > 0 ? -1.0f : 1.0f;
  local_normal(p, ln, n);
  return 1;
}

int hc_prim_intersect(const hc_prim *p, const float o[3], const float d[3],
                      float tmin, float tmax, float *t, float n[3]) {
  switch (p->type) {
  case HC_PRIM_CAPSULE:
    return capsule_hit(p, o, d, tmin, tmax, t, n);
  case HC_PRIM_ELLIPSOID:
    return ellipsoid_hit(p, o, d, tmin, tmax, t, n);
  default:
    return box_hit(p, o, d, tmin, tmax, t, n);
  }
}

int hc_prim_occludes(const hc_prim *p, const float o[3], const float d[3],
                     float tmin, float tmax) {
  float t;
  switch (p->type) { /* n NULL: the same tests, without the normal */
  case HC_PRIM_CAPSULE:
    return capsule_hit(p, o, d, tmin, tmax, &t, NULL);
  case HC_PRIM_ELLIPSOID:
    return ellipsoid_hit(p, o, d, tmin, tmax, &t, NULL);
  default:
    return box_hit(p, o, d, tmin, tmax, &t, NULL);
  }
}

void hc_prim_normal(const hc_prim *p, const float o[3], const float d[3],
                    float t, float n[3]) {
  float lo[3], ld[3], tt;
  switch (p->type) {
  case HC_PRIM_CAPSULE:
    capsule_normal(p, o, d, t, n);
    return;
  case HC_PRIM_ELLIPSOID:
    to_local(p, o, d, 1, lo, ld);
    ellipsoid_normal(p, lo, ld, t, n);
    return;
  default: /* the entry face depends on the ray alone */
    box_hit(p, o, d, -INFINITY, INFINITY, &tt, n);
  }
}

void hc_occ_origin_init(hc_occ_origin *q, const hc_prim *p, const float o[3]) {
  q->p = p; /* sets what p's kind of test reads */
  for (int i = 0; i < 3; i++) {
    q->o[i] = o[i];
    q->oa[i] = o[i] - p->a[i];
    q->ob[i] = o[i] - p->b[i];
    q->ba[i] = p->b[i] - p->a[i];
  }
  if (p->type == HC_PRIM_CAPSULE) {
    /* the same expressions as capsule_hit and sphere_entry */
    q->baba = dot3f(q->ba, q->ba);
    q->baoa = dot3f(q->ba, q->oa);
    q->qc = q->baba * dot3f(q->oa, q->oa) - q->baoa * q->baoa -
            p->r * p->r * q->baba;
    q->ca = dot3f(q->oa, q->oa) - p->r * p->r;
    q->cb = dot3f(q->ob, q->ob) - p->r * p->r;
  } else if (p->type == HC_PRIM_ELLIPSOID) {
    for (int i = 0; i < 3; i++) { /* to_local's, scaled */
      q->inv[i] = 1.0f / p->half[i];
      q->lo[i] = dot3f(p->ax[i], q->oa) * q->inv[i];
    }
    q->c = dot3f(q->lo, q->lo) - 1;
  }
}

/* 4 lanes with GCC's vector extensions (lanes.h): each lane does the
 * scalar test's operations in the same order (IEEE single precision, no
 * contraction), so hc_prim_occludes's answers (test_synth checks). */
static v4f sqrt4(v4f x) {
  v4_sqrtf(&x);
  return x;
}

static v4f dot4(const float a[3], v4f x, v4f y, v4f z) {
  return a[0] * x + a[1] * y + a[2] * z;
}

static v4f sphere_entry4(const float oc[3], float cc, v4f x, v4f y, v4f z,
                         v4f a) {
  v4f b = dot4(oc, x, y, z), h = b * b - a * cc;
  v4f inf = {INFINITY, INFINITY, INFINITY, INFINITY};
  return V4_SEL(h < 0, inf, (-b - sqrt4(h)) / a);
}

/* capsule_hit's best per lane (INFINITY or NaN where it misses). Forced
 * inline in both lane tests: as a call each waits on its own roots. */
static inline __attribute__((always_inline)) v4f
capsule_best4(const hc_occ_origin *q, v4f x, v4f y, v4f z) {
  v4f dd = x * x + y * y + z * z, bard = dot4(q->ba, x, y, z);
  v4f best = {INFINITY, INFINITY, INFINITY, INFINITY};
  v4f qa = q->baba * dd - bard * bard;
  v4f qb = q->baba * dot4(q->oa, x, y, z) - q->baoa * bard;
  v4f h = qb * qb - qa * q->qc;
  v4f tc = (-qb - sqrt4(h)) / qa, yy = q->baoa + tc * bard;
  v4i m = (qa > 1e-12f * q->baba) & (h >= 0) & (yy > 0) & (yy < q->baba);
  best = V4_SEL(m, tc, best);
  v4f ta = sphere_entry4(q->oa, q->ca, x, y, z, dd),
      tb = sphere_entry4(q->ob, q->cb, x, y, z, dd);
  best = V4_SEL(ta < best, ta, best);
  return V4_SEL(tb < best, tb, best);
}

/* ellipsoid_hit's te per lane (NaN where h < 0: no comparison holds). */
static inline __attribute__((always_inline)) v4f
ellipsoid_te4(const hc_occ_origin *q, v4f x, v4f y, v4f z) {
  const hc_prim *p = q->p;
  v4f l0 = dot4(p->ax[0], x, y, z) * q->inv[0];
  v4f l1 = dot4(p->ax[1], x, y, z) * q->inv[1];
  v4f l2 = dot4(p->ax[2], x, y, z) * q->inv[2];
  v4f a = l0 * l0 + l1 * l1 + l2 * l2;
  v4f b = q->lo[0] * l0 + q->lo[1] * l1 + q->lo[2] * l2;
  v4f h = b * b - a * q->c;
  return (-b - sqrt4(h)) / a;
}

int hc_occ_test4(const hc_occ_origin *q, const float d[3][4], float tmin,
                 float tmax) {
  v4f x, y, z;
  memcpy(&x, d[0], sizeof x);
  memcpy(&y, d[1], sizeof y);
  memcpy(&z, d[2], sizeof z);
  v4f t;
  if (q->p->type == HC_PRIM_CAPSULE) {
    t = capsule_best4(q, x, y, z);
  } else if (q->p->type == HC_PRIM_ELLIPSOID) {
    t = ellipsoid_te4(q, x, y, z);
  } else {
    int bits = 0;
    for (int i = 0; i < 4; i++) {
      float di[3] = {d[0][i], d[1][i], d[2][i]};
      bits |= hc_prim_occludes(q->p, q->o, di, tmin, tmax) << i;
    }
    return bits;
  }
  v4i m = (t > tmin) & (t < tmax);
  return (m[0] & 1) | (m[1] & 2) | (m[2] & 4) | (m[3] & 8);
}

int hc_occ_hit4(const hc_occ_origin *q, const float d[3][4],
                const float tmin[4], const float tmax[4], float t[4]) {
  v4f x, y, z, lo, hi, tv;
  memcpy(&x, d[0], sizeof x);
  memcpy(&y, d[1], sizeof y);
  memcpy(&z, d[2], sizeof z);
  if (q->p->type == HC_PRIM_BOX) {
    int bits = 0;
    for (int i = 0; i < 4; i++) {
      float di[3] = {d[0][i], d[1][i], d[2][i]};
      bits |= box_hit(q->p, q->o, di, tmin[i], tmax[i], &t[i], NULL) << i;
    }
    return bits;
  }
  memcpy(&lo, tmin, sizeof lo);
  memcpy(&hi, tmax, sizeof hi);
  tv = q->p->type == HC_PRIM_CAPSULE ? capsule_best4(q, x, y, z)
                                     : ellipsoid_te4(q, x, y, z);
  memcpy(t, &tv, sizeof tv);
  v4i m = (tv > lo) & (tv < hi);
  return (m[0] & 1) | (m[1] & 2) | (m[2] & 4) | (m[3] & 8);
}

int hc_prim_inside(const hc_prim *p, const double x[3]) {
  double v[3] = {x[0] - p->a[0], x[1] - p->a[1], x[2] - p->a[2]};
  if (p->type == HC_PRIM_CAPSULE) {
    double ba[3] = {p->b[0] - p->a[0], p->b[1] - p->a[1], p->b[2] - p->a[2]};
    double bb = ba[0] * ba[0] + ba[1] * ba[1] + ba[2] * ba[2];
    double s = bb > 0 ? (v[0] * ba[0] + v[1] * ba[1] + v[2] * ba[2]) / bb : 0;
    s = s < 0 ? 0 : (s > 1 ? 1 : s);
    double q = 0;
    for (int i = 0; i < 3; i++)
      q += (v[i] - s * ba[i]) * (v[i] - s * ba[i]);
    return q <= (double)p->r * p->r;
  }
  double q = 0;
  for (int i = 0; i < 3; i++) {
    double l = (p->ax[i][0] * v[0] + p->ax[i][1] * v[1] + p->ax[i][2] * v[2]) /
               p->half[i];
    if (p->type == HC_PRIM_BOX && fabs(l) > 1)
      return 0;
    q += l * l;
  }
  return p->type == HC_PRIM_BOX || q <= 1;
}

void hc_prim_bounds(const hc_prim *p, float lo[3], float hi[3]) {
  for (int j = 0; j < 3; j++) {
    if (p->type == HC_PRIM_CAPSULE) {
      float a = p->a[j], b = p->b[j];
      lo[j] = (a < b ? a : b) - p->r;
      hi[j] = (a > b ? a : b) + p->r;
      continue;
    }
    float e = 0; /* ellipsoid: sqrt(sum (ax_ij r_i)^2); box: sum |ax_ij| h_i */
    for (int i = 0; i < 3; i++)
      e += p->type == HC_PRIM_BOX
               ? fabsf(p->ax[i][j]) * p->half[i]
               : p->ax[i][j] * p->ax[i][j] * p->half[i] * p->half[i];
    e = p->type == HC_PRIM_BOX ? e : sqrtf(e);
    lo[j] = p->a[j] - e;
    hi[j] = p->a[j] + e;
  }
}

void hc_prim_translate(hc_prim *p, const float v[3]) {
  for (int i = 0; i < 3; i++) {
    p->a[i] += v[i];
    p->b[i] += v[i];
  }
}

void hc_aabb_empty(hc_aabb *b) {
  for (int i = 0; i < 3; i++) {
    b->lo[i] = INFINITY;
    b->hi[i] = -INFINITY;
  }
}

void hc_aabb_grow(hc_aabb *b, const float lo[3], const float hi[3]) {
  for (int i = 0; i < 3; i++) {
    b->lo[i] = lo[i] < b->lo[i] ? lo[i] : b->lo[i];
    b->hi[i] = hi[i] > b->hi[i] ? hi[i] : b->hi[i];
  }
}

void hc_aabb_of_prims(hc_aabb *b, const hc_prim *p, int n) {
  hc_aabb_empty(b);
  for (int i = 0; i < n; i++) {
    float lo[3], hi[3];
    hc_prim_bounds(&p[i], lo, hi);
    hc_aabb_grow(b, lo, hi);
  }
}

int hc_aabb_hit(const hc_aabb *b, const float o[3], const float d[3],
                float tmin, float tmax) {
  for (int i = 0; i < 3; i++) {
    float inv = 1.0f / d[i];
    float t0 = (b->lo[i] - o[i]) * inv, t1 = (b->hi[i] - o[i]) * inv;
    if (t0 > t1) {
      float s = t0;
      t0 = t1;
      t1 = s;
    }
    /* NaN from 0 * inf (origin on a slab plane, parallel ray) keeps the
     * bounds: comparisons with NaN are false. */
    tmin = t0 > tmin ? t0 : tmin;
    tmax = t1 < tmax ? t1 : tmax;
    if (tmin > tmax)
      return 0;
  }
  return 1;
}
