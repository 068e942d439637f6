#include "hull.h"

#include <embree3/rtcore.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../core/log.h"
#include "../core/parallel.h"
#include "../core/timing.h"
#include "image.h"

#define HULL_MAX_CAMS 1024
#define HULL_MAX_THREADS 16

void hc_hull_opts_default(hc_hull_opts *o) {
  memset(o, 0, sizeof *o);
  o->cells = 128;
  o->tol_px = 0.5;
  o->threads = 2;
  o->core = HC_CORE_IMAGE;
}

/* The box cache (hull.h): the pixel rectangles it was derived from. */
typedef struct {
  int valid, n, *rect; /* 4 per camera: x0 x1 y0 y1 */
  int *ids;
  signed char *left; /* 1: the camera was left out of the box */
  double lo[3], hi[3];
} box_cache;

struct hc_hull {
  RTCDevice dev;
  box_cache box;
};

hc_status hc_hull_new(hc_hull **h) {
  *h = calloc(1, sizeof **h);
  if (!*h)
    return hc_fail(HC_E_NOMEM, "hull");
  (*h)->dev = rtcNewDevice(NULL);
  if (!(*h)->dev) {
    free(*h);
    *h = NULL;
    return hc_fail(HC_E_UNSUPPORTED, "Embree: cannot create a device");
  }
  return HC_OK;
}

void hc_hull_free(hc_hull *h) {
  if (!h)
    return;
  rtcReleaseDevice(h->dev);
  free(h->box.rect);
  free(h->box.ids);
  free(h->box.left);
  free(h);
}

static double ms_since(uint64_t t0) { return (double)(hc_now_ns() - t0) / 1e6; }

/* ---- common view: a convex polytope ---- */

typedef struct {
  double a[3], b; /* a . X + b >= 0 */
} half_space;

/* Pixel rectangle grown by 1 px -> bounding rectangle in undistorted
 * normalised coordinates, from points along its sides. */
static hc_status silhouette_rect(const hc_view *v, const int px[4],
                                 double r[4]) {
  /* Sides on the image border give no plane (camera_planes): their
   * samples stay on the image. */
  double u0 = fmax(px[0] - 1.5, -0.5), u1 = fmin(px[1] + 1.5, v->width - 0.5);
  double w0 = fmax(px[2] - 1.5, -0.5), w1 = fmin(px[3] + 1.5, v->height - 0.5);
  r[0] = r[2] = INFINITY;
  r[1] = r[3] = -INFINITY;
  for (int i = 0; i <= 64; i++) {
    double f = i / 64.0,
           pu[4] = {u0 + f * (u1 - u0), u0 + f * (u1 - u0), u0, u1},
           pw[4] = {w0, w1, w0 + f * (w1 - w0), w0 + f * (w1 - w0)};
    for (int k = 0; k < 4; k++) {
      double x, y;
      HC_TRY(hc_view_undistort(v, pu[k], pw[k], &x, &y));
      r[0] = fmin(r[0], x), r[1] = fmax(r[1], x);
      r[2] = fmin(r[2], y), r[3] = fmax(r[3], y);
    }
  }
  return HC_OK;
}

/* x_cam - c z_cam >= 0 (sign s) as a half-space in world coordinates. */
static half_space frustum_plane(const hc_view *v, int row, double c, double s) {
  half_space h;
  for (int k = 0; k < 3; k++)
    h.a[k] = s * (v->R[3 * row + k] - c * v->R[6 + k]);
  h.b = s * (v->t[row] - c * v->t[2]);
  return h;
}

/* z_cam >= 0: in front of the camera. */
static half_space front_plane(const hc_view *v) {
  half_space h = {{v->R[6], v->R[7], v->R[8]}, v->t[2]};
  return h;
}

static double side_of(const half_space *h, const double X[3]) {
  return h->a[0] * X[0] + h->a[1] * X[1] + h->a[2] * X[2] + h->b;
}

/* A convex polytope as its faces' vertex loops, clipped by one half-space
 * at a time: O(planes x vertices), where enumerating the vertices of every
 * triple of planes cost O(planes^4) (6 s at 192 cameras). */
typedef struct {
  double *pt; /* 3 per point */
  int *start; /* nf + 1 offsets into the points */
  int nf, np, cap_f, cap_p;
} poly;

static void poly_free(poly *p) {
  free(p->pt);
  free(p->start);
  memset(p, 0, sizeof *p);
}

static int poly_point(poly *p, const double X[3]) {
  if (p->np == p->cap_p) {
    int cap = p->cap_p ? 2 * p->cap_p : 256;
    double *q = realloc(p->pt, (size_t)cap * 3 * sizeof *q);
    if (!q)
      return 0;
    p->pt = q, p->cap_p = cap;
  }
  memcpy(p->pt + 3 * (size_t)p->np++, X, 3 * sizeof *X);
  return 1;
}

/* Starts an empty polytope (keeps the buffers). */
static int poly_reset(poly *p) {
  if (!p->start) {
    p->start = malloc(65 * sizeof *p->start);
    if (!p->start)
      return 0;
    p->cap_f = 64;
  }
  p->nf = p->np = 0;
  p->start[0] = 0;
  return 1;
}

/* Closes the face of the points added since the last one (dropped when
 * fewer than 3). */
static int poly_face(poly *p) {
  if (p->np - p->start[p->nf] < 3) {
    p->np = p->start[p->nf];
    return 1;
  }
  if (p->nf == p->cap_f) {
    int *q = realloc(p->start, ((size_t)2 * p->cap_f + 1) * sizeof *q);
    if (!q)
      return 0;
    p->start = q, p->cap_f *= 2;
  }
  p->start[++p->nf] = p->np;
  return 1;
}

/* The cube [-big, big]^3. */
static int poly_cube(poly *p, double big) {
  static const int cu[4] = {-1, 1, 1, -1}, cw[4] = {-1, -1, 1, 1};
  int ok = poly_reset(p);
  for (int f = 0; f < 6 && ok; f++) {
    int d = f / 2, u = (d + 1) % 3, w = (d + 2) % 3;
    for (int i = 0; i < 4 && ok; i++) {
      double X[3];
      X[d] = f & 1 ? big : -big, X[u] = cu[i] * big, X[w] = cw[i] * big;
      ok = poly_point(p, X);
    }
    ok = ok && poly_face(p);
  }
  return ok;
}

/* Orders the cap's points (one plane, convex position) around their
 * centroid, drops repeats within eps, and adds them to out as a face. */
static int poly_cap(poly *out, poly *cap, const half_space *h, double eps) {
  double m[3] = {0, 0, 0}, e1[3], e2[3],
         *ang = malloc((size_t)cap->np * sizeof *ang);
  if (!ang)
    return 0;
  for (int i = 0; i < cap->np; i++)
    for (int k = 0; k < 3; k++)
      m[k] += cap->pt[3 * i + k] / cap->np;
  int ax = fabs(h->a[0]) < fabs(h->a[1])
               ? (fabs(h->a[0]) < fabs(h->a[2]) ? 0 : 2)
               : (fabs(h->a[1]) < fabs(h->a[2]) ? 1 : 2);
  double t[3] = {0, 0, 0};
  t[ax] = 1;
  for (int k = 0; k < 3; k++) /* e1 = a x t, e2 = a x e1 */
    e1[k] =
        h->a[(k + 1) % 3] * t[(k + 2) % 3] - h->a[(k + 2) % 3] * t[(k + 1) % 3];
  for (int k = 0; k < 3; k++)
    e2[k] = h->a[(k + 1) % 3] * e1[(k + 2) % 3] -
            h->a[(k + 2) % 3] * e1[(k + 1) % 3];
  for (int i = 0; i < cap->np; i++) {
    const double *P = cap->pt + 3 * i;
    double d[3] = {P[0] - m[0], P[1] - m[1], P[2] - m[2]};
    ang[i] = atan2(d[0] * e2[0] + d[1] * e2[1] + d[2] * e2[2],
                   d[0] * e1[0] + d[1] * e1[1] + d[2] * e1[2]);
  }
  for (int i = 1; i < cap->np; i++) /* insertion sort: caps are small */
    for (int j = i; j > 0 && ang[j - 1] > ang[j]; j--) {
      double a = ang[j], P[3];
      ang[j] = ang[j - 1], ang[j - 1] = a;
      memcpy(P, cap->pt + 3 * j, sizeof P);
      memcpy(cap->pt + 3 * j, cap->pt + 3 * (j - 1), sizeof P);
      memcpy(cap->pt + 3 * (j - 1), P, sizeof P);
    }
  free(ang);
  int ok = 1, f0 = out->np;
  for (int i = 0; i < cap->np && ok; i++) {
    const double *P = cap->pt + 3 * i, *L = out->pt + 3 * (out->np - 1);
    if (out->np == f0 ||
        fabs(P[0] - L[0]) + fabs(P[1] - L[1]) + fabs(P[2] - L[2]) > eps)
      ok = poly_point(out, P);
  }
  if (ok && out->np - f0 > 1) { /* the last may repeat the first */
    const double *P = out->pt + 3 * f0, *L = out->pt + 3 * (out->np - 1);
    out->np -= fabs(P[0] - L[0]) + fabs(P[1] - L[1]) + fabs(P[2] - L[2]) <= eps;
  }
  return ok && poly_face(out);
}

/* out = in clipped by h (Sutherland-Hodgman per face, then the cap). A
 * point within eps of the plane counts as on it. */
static int poly_clip(const poly *in, const half_space *h, double eps, poly *out,
                     poly *cap) {
  int ok = poly_reset(out) && poly_reset(cap), cut = 0;
  double na = sqrt(h->a[0] * h->a[0] + h->a[1] * h->a[1] + h->a[2] * h->a[2]);
  double es = eps * na;
  for (int f = 0; f < in->nf && ok; f++) {
    int f0 = in->start[f], f1 = in->start[f + 1];
    for (int i = f0; i < f1 && ok; i++) {
      const double *P = in->pt + 3 * i,
                   *Q = in->pt + 3 * (i + 1 < f1 ? i + 1 : f0);
      double sp = side_of(h, P), sq = side_of(h, Q);
      cut |= sp < -es;
      if (sp >= -es)
        ok = poly_point(out, P) && (sp > es || poly_point(cap, P));
      if (ok && ((sp > es && sq < -es) || (sp < -es && sq > es))) {
        double f = sp / (sp - sq), X[3];
        for (int k = 0; k < 3; k++)
          X[k] = P[k] + f * (Q[k] - P[k]);
        ok = poly_point(out, X) && poly_point(cap, X);
      }
    }
    ok = ok && poly_face(out);
  }
  if (ok && cut && cap->np >= 3)
    ok = poly_cap(out, cap, h, eps);
  return ok;
}

/* start clipped by h[0..n) into *res (start itself, x or y; nf == 0 when
 * empty); start is not changed. */
static hc_status clip_all(const poly *start, const half_space *h, int n,
                          double eps, poly *x, poly *y, poly *cap,
                          const poly **res) {
  const poly *p = start;
  poly *out = x;
  for (int i = 0; i < n && p->nf > 0; i++) {
    if (!poly_clip(p, &h[i], eps, out, cap))
      return hc_fail(HC_E_NOMEM, "common view");
    p = out;
    out = out == x ? y : x;
  }
  *res = p;
  return HC_OK;
}

typedef struct {
  poly cube, x, y, z, w, cap;
  double big, eps;
} region_work;

static void region_free(region_work *r) {
  poly_free(&r->cube), poly_free(&r->x), poly_free(&r->y);
  poly_free(&r->z), poly_free(&r->w), poly_free(&r->cap);
}

/* Camera v's half-spaces into h (*k of them): the frustum through its
 * silhouette's rectangle px, less each side where the silhouette touches
 * the image border (the camera cannot bound the actor there, nor in
 * front: the actor may reach behind it); px NULL: its whole image. */
static hc_status camera_planes(const hc_view *v, const int *px, half_space *h,
                               int *k) {
  int full[4] = {1, v->width - 2, 1, v->height - 2};
  const int *p = px ? px : full;
  double r[4];
  HC_TRY(silhouette_rect(v, p, r));
  int n = 0;
  if (p[0] > 0)
    h[n++] = frustum_plane(v, 0, r[0], 1);
  if (p[1] < v->width - 1)
    h[n++] = frustum_plane(v, 0, r[1], -1);
  if (p[2] > 0)
    h[n++] = frustum_plane(v, 1, r[2], 1);
  if (p[3] < v->height - 1)
    h[n++] = frustum_plane(v, 1, r[3], -1);
  /* A silhouette running off the image may go on behind the camera, where
   * it gets no vote: then "in front of me" would cut the actor. */
  if (n == 4)
    h[n++] = front_plane(v);
  *k = n;
  return HC_OK;
}

/* Does camera v's whole view meet the region p? */
static hc_status view_meets(const hc_view *v, const poly *p, region_work *w,
                            int *meets) {
  half_space h[5];
  int k;
  const poly *r = NULL;
  HC_TRY(camera_planes(v, NULL, h, &k));
  HC_TRY(clip_all(p, h, k, w->eps, &w->z, &w->w, &w->cap, &r));
  *meets = r->nf > 0;
  return HC_OK;
}

/* The planes of the cameras still counted (left[c] == 0), camera skip
 * excluded, into h; returns their count. */
static int gather(const half_space *all, const int *p0, int n,
                  const signed char *left, int skip, half_space *h) {
  int m = 0;
  for (int c = 0; c < n; c++)
    if (c != skip && !left[c])
      for (int i = p0[c]; i < p0[c + 1]; i++)
        h[m++] = all[i];
  return m;
}

/* How many other cameras' planes meet camera c's (pairwise regions). */
static hc_status overlaps(int n, const half_space *all, const int *p0,
                          half_space *h, region_work *w, int *deg) {
  for (int c = 0; c < n; c++)
    for (int d = c + 1; d < n && p0[c + 1] > p0[c]; d++) {
      if (p0[d + 1] == p0[d])
        continue;
      int m = 0;
      for (int i = p0[c]; i < p0[c + 1]; i++)
        h[m++] = all[i];
      for (int i = p0[d]; i < p0[d + 1]; i++)
        h[m++] = all[i];
      const poly *r = NULL;
      HC_TRY(clip_all(&w->cube, h, m, w->eps, &w->x, &w->y, &w->cap, &r));
      deg[c] += r->nf > 0, deg[d] += r->nf > 0;
    }
  return HC_OK;
}

/* Cameras in order of their overlaps, most first (ties by index). */
static void by_overlaps(int n, const int *deg, int *ord) {
  for (int i = 0; i < n; i++) {
    int j = i;
    for (; j > 0 && deg[ord[j - 1]] < deg[i]; j--)
      ord[j] = ord[j - 1];
    ord[j] = i;
  }
}

/* With the frusta not meeting: the cameras that agree, grown greedily
 * from those that overlap most (each one that would empty the region
 * stays out; several strays can hide each other from a one-at-a-time
 * test). A camera left out whose view still meets the region sees it
 * and disagrees: it is counted again, and the region is empty. *res: the
 * region of the cameras counted in the end. */
static hc_status drop_strays(const hc_view *v, int n, const half_space *all,
                             const int *p0, half_space *h, region_work *w,
                             signed char *left, const poly **res) {
  int *deg = calloc((size_t)n, sizeof *deg), *ord = malloc(n * sizeof *ord);
  hc_status s = deg && ord ? overlaps(n, all, p0, h, w, deg)
                           : hc_fail(HC_E_NOMEM, "common view");
  const poly *r = NULL;
  int back = 0;
  if (s == HC_OK)
    by_overlaps(n, deg, ord);
  for (int c = 0; c < n && s == HC_OK; c++)
    left[c] = p0[c + 1] > p0[c];
  for (int i = 0; i < n && s == HC_OK; i++) {
    int c = ord[i], m;
    if (!left[c])
      continue;
    left[c] = 0, m = gather(all, p0, n, left, -1, h);
    s = clip_all(&w->cube, h, m, w->eps, &w->x, &w->y, &w->cap, &r);
    left[c] = s == HC_OK && r->nf == 0;
  }
  if (s == HC_OK)
    s = clip_all(&w->cube, h, gather(all, p0, n, left, -1, h), w->eps, &w->x,
                 &w->y, &w->cap, &r);
  for (int c = 0; c < n && s == HC_OK; c++) {
    int meets = 0;
    if (left[c] && r->nf > 0)
      s = view_meets(&v[c], r, w, &meets);
    back |= left[c] && meets;
    left[c] = (signed char)(left[c] && !meets);
  }
  if (s == HC_OK && back) /* view_meets leaves x and y, so r, alone */
    s = clip_all(&w->cube, h, gather(all, p0, n, left, -1, h), w->eps, &w->x,
                 &w->y, &w->cap, &r);
  *res = r;
  free(deg), free(ord);
  return s;
}

static void poly_bounds(const poly *r, double lo[3], double hi[3]) {
  for (int k = 0; k < 3; k++)
    lo[k] = INFINITY, hi[k] = -INFINITY;
  for (int i = 0; i < r->np; i++)
    for (int k = 0; k < 3; k++)
      lo[k] = fmin(lo[k], r->pt[3 * i + k]),
      hi[k] = fmax(hi[k], r->pt[3 * i + k]);
}

/* The region of the planes all (p0: each camera's first), strays left
 * out; then the cameras with an empty silhouette: one that sees the
 * region carves it all, one that does not is left out. */
static hc_status common_region(const hc_view *v, int n, const int *px,
                               const half_space *all, const int *p0,
                               half_space *h, region_work *w, signed char *left,
                               double lo[3], double hi[3]) {
  const poly *r = NULL;
  if (!poly_cube(&w->cube, w->big))
    return hc_fail(HC_E_NOMEM, "common view");
  HC_TRY(clip_all(&w->cube, all, p0[n], w->eps, &w->x, &w->y, &w->cap, &r));
  if (r->nf == 0)
    HC_TRY(drop_strays(v, n, all, p0, h, w, left, &r));
  if (r->nf == 0)
    return hc_fail(HC_E_EMPTY, "the cameras' silhouette frusta do not meet");
  for (int c = 0; c < n; c++) {
    int meets;
    if (!v[c].mask || px[4 * c + 1] >= px[4 * c])
      continue;
    HC_TRY(view_meets(&v[c], r, w, &meets));
    if (meets)
      return hc_fail(HC_E_EMPTY, "camera %d: empty silhouette", v[c].id);
    left[c] = 1;
  }
  poly_bounds(r, lo, hi);
  for (int d = 0; d < 3; d++)
    if (hi[d] - lo[d] > 0.5 * w->big)
      return hc_fail(HC_E_INVAL, "the cameras' common view is unbounded: "
                                 "give a bounding box");
  return HC_OK;
}

/* The common view from each camera's pixel rectangle (px, 4 per camera,
 * x1 < x0 when empty); left[c] = 1 for each camera left out. */
static hc_status common_view_rects(const hc_view *v, int n, const int *px,
                                   double lo[3], double hi[3],
                                   signed char *left) {
  if (n < 1 || n > HULL_MAX_CAMS)
    return hc_fail(HC_E_INVAL, "common view: %d cameras", n);
  half_space *all = malloc(((size_t)5 * n + 1) * sizeof *all);
  half_space *h = malloc(((size_t)5 * n + 1) * sizeof *h);
  int *p0 = malloc(((size_t)n + 1) * sizeof *p0), np = 0;
  region_work w = {0};
  hc_status s = all && h && p0 ? HC_OK : hc_fail(HC_E_NOMEM, "common view");
  double scale = 1;
  for (int c = 0; c < n && s == HC_OK; c++) {
    int k = 0;
    left[c] = 0, p0[c] = np;
    if (v[c].mask && px[4 * c + 1] >= px[4 * c])
      s = camera_planes(&v[c], &px[4 * c], all + np, &k);
    for (int d = 0; d < 3 && v[c].mask; d++)
      scale = fmax(scale, fabs(v[c].C[d]));
    np += k;
  }
  w.big = 1e4 * scale; /* a box that only an unbounded region reaches */
  w.eps = 1e-9 * scale;
  if (s == HC_OK) {
    p0[n] = np;
    s = common_region(v, n, px, all, p0, h, &w, left, lo, hi);
  }
  region_free(&w);
  free(all), free(h), free(p0);
  return s;
}

static void warn_left_out(const hc_view *v, int c) {
  hc_warn("camera %d does not see the other cameras' common view: left out "
          "of the box",
          v[c].id);
}

hc_status hc_hull_common_view(const hc_view *v, int n, double lo[3],
                              double hi[3]) {
  if (n < 1 || n > HULL_MAX_CAMS)
    return hc_fail(HC_E_INVAL, "common view: %d cameras", n);
  int *px = calloc((size_t)n * 4, sizeof *px);
  signed char *left = calloc((size_t)n, 1);
  if (!px || !left) {
    free(px), free(left);
    return hc_fail(HC_E_NOMEM, "common view");
  }
  for (int c = 0; c < n; c++)
    if (!v[c].mask || !hc_image_value_rect(v[c].mask, HC_FG, &px[4 * c]))
      px[4 * c] = px[4 * c + 2] = 0, px[4 * c + 1] = px[4 * c + 3] = -1;
  hc_status s = common_view_rects(v, n, px, lo, hi, left);
  for (int c = 0; c < n && s == HC_OK; c++)
    if (left[c])
      warn_left_out(v, c);
  free(px), free(left);
  return s;
}

static hc_status cache_size(box_cache *b, int n) {
  if (b->n == n)
    return HC_OK;
  free(b->rect), free(b->ids), free(b->left);
  b->rect = calloc((size_t)n * 4, sizeof *b->rect);
  b->ids = calloc((size_t)n, sizeof *b->ids);
  b->left = calloc((size_t)n, sizeof *b->left);
  b->valid = 0;
  b->n = b->rect && b->ids && b->left ? n : 0;
  return b->n ? HC_OK : hc_fail(HC_E_NOMEM, "hull: box cache");
}

/* Does the cached box still hold this frame's hull? Each camera counted
 * must have its silhouette inside its cached rectangle; a camera left out
 * does not see the cached box, so nor the hull inside it. */
static int cache_holds(const box_cache *b, const hc_view *v, int n,
                       const int *p) {
  int inside = b->valid;
  for (int c = 0; c < n && inside; c++) {
    const int *r = &p[4 * c], *q = &b->rect[4 * c];
    inside = b->ids[c] == v[c].id;
    if (inside && v[c].mask && !b->left[c])
      inside = r[1] >= r[0] && r[0] >= q[0] && r[1] <= q[1] && r[2] >= q[2] &&
               r[3] <= q[3];
    else if (inside && !v[c].mask)
      inside = q[1] < 0 && !b->left[c];
  }
  return inside;
}

/* The box for this frame (hull.h: the box cache). A camera's being left
 * out is logged when it changes. */
static hc_status frame_box(hc_hull *h, const hc_view *v, int n,
                           const int *rects, int fresh, double lo[3],
                           double hi[3]) {
  box_cache *b = &h->box;
  HC_TRY(cache_size(b, n));
  if (fresh || !cache_holds(b, v, n, rects)) {
    signed char *left = calloc((size_t)n, 1);
    if (!left)
      return hc_fail(HC_E_NOMEM, "hull: box cache");
    b->valid = 0;
    hc_status s = common_view_rects(v, n, rects, b->lo, b->hi, left);
    for (int c = 0; c < n && s == HC_OK; c++) {
      int was = b->ids[c] == v[c].id && b->left[c];
      if (left[c] && !was)
        warn_left_out(v, c);
      else if (!left[c] && was)
        hc_info("camera %d sees the common view again", v[c].id);
      b->ids[c] = v[c].id, b->left[c] = left[c];
    }
    free(left);
    HC_TRY(s);
    memcpy(b->rect, rects, (size_t)n * 4 * sizeof *rects);
    b->valid = 1;
  }
  memcpy(lo, b->lo, 3 * sizeof *lo);
  memcpy(hi, b->hi, 3 * sizeof *hi);
  return HC_OK;
}

/* ---- ray casting ---- */

typedef struct {
  float t;
  short cam;
  signed char enter;
} hit_rec;

typedef struct {
  hit_rec *h;
  int n, cap;
} hit_list;

typedef struct {
  struct RTCIntersectContext ctx;
  hit_list lane[16];
  const hc_cone *cones;
  int axis, oom;
} cast_ctx;

/* The casting thread's hit lists. rtcIntersect16 calls the filter on the
 * calling thread, so a thread-local pointer finds them without relying on
 * Embree handing back an extended context. */
static __thread cast_ctx *tls_cast;

static void all_hits(const struct RTCFilterFunctionNArguments *a) {
  cast_ctx *cc = tls_cast;
  for (unsigned i = 0; i < a->N; i++) {
    if (a->valid[i] != -1)
      continue;
    a->valid[i] = 0; /* reject: traversal goes on to the next hit */
    /* RTCRayN / RTCHitN are SoA blocks of 32-bit lanes: tfar at 8N, id at
     * 10N of the ray; primID at 5N, geomID at 6N of the hit. */
    // cppcheck-suppress invalidPointerCast
    const unsigned *ru = (const unsigned *)a->ray,
                   *hu = (const unsigned *)a->hit;
    const float *rf = (const float *)a->ray;
    unsigned N = a->N, lane = ru[10 * N + i];
    unsigned geom = hu[6 * N + i], prim = hu[5 * N + i];
    hit_list *l = &cc->lane[lane & 15];
    if (l->n == l->cap) {
      int cap = l->cap ? 2 * l->cap : 256;
      hit_rec *p = realloc(l->h, (size_t)cap * sizeof *p);
      if (!p) {
        cc->oom = 1;
        continue;
      }
      l->h = p;
      l->cap = cap;
    }
    float nz = cc->cones[geom].normal[3 * (size_t)prim + cc->axis];
    l->h[l->n++] = (hit_rec){rf[8 * N + i], (short)geom, (signed char)(nz < 0)};
  }
}

typedef struct {
  const hc_view *v;
  const hc_cone *cones;
  int n, part, parts;
  const hc_hull_grid *g;
  double org[3]; /* the cones' origin (cones.h): rays start relative to it */
  RTCScene scene;
  hc_grid_builder b;
  cast_ctx cc;
  long rays, hits;
  hc_status s;
  hc_error_note note; /* s with its message, for the joining thread */
} cast_job;

static void sort_hits(hit_rec *h, int n) {
  for (int i = 1; i < n; i++) {
    hit_rec x = h[i];
    int j = i - 1;
    while (j >= 0 && h[j].t > x.t) {
      h[j + 1] = h[j];
      j--;
    }
    h[j + 1] = x;
  }
}

static int cmp_hit(const void *a, const void *b) {
  float x = ((const hit_rec *)a)->t, y = ((const hit_rec *)b)->t;
  return x < y ? -1 : x > y;
}

static void add_interval(cast_job *j, int col, double t0, double t1) {
  const hc_hull_grid *g = j->g;
  double s = t0 / g->voxel, e = t1 / g->voxel, top = g->n[g->axis] - 1.5;
  s = s < 0.5 ? 0.5 : s;
  e = e > top ? top : e;
  if (ceil(s) > floor(e) || j->s != HC_OK)
    return; /* no node inside: invisible on this grid */
  j->s = hc_grid_builder_add(&j->b, col, (float)s, (float)e);
}

/* One ray's hits -> hull intervals (hull.h). */
static void ray_intervals(cast_job *j, int col, const double org[3],
                          hit_list *l, double tmax) {
  signed char state[HULL_MAX_CAMS];
  int n = j->n, out = 0;
  if (l->n < 64)
    sort_hits(l->h, l->n);
  else
    qsort(l->h, (size_t)l->n, sizeof *l->h, cmp_hit);
  /* Each camera's state at the ray's start from its cone's own test, not
   * from its first hit's sense: one hit lost at a shared edge would flip
   * the whole column. */
  for (int c = 0; c < n; c++) {
    state[c] = (signed char)hc_cone_keeps(&j->cones[c], &j->v[c], org);
    out += !state[c];
  }
  double open = out == 0 ? 0 : -1;
  for (int i = 0; i < l->n; i++) {
    const hit_rec *h = &l->h[i];
    if (state[h->cam] == h->enter)
      continue; /* repeated (shared edge): already in that state */
    state[h->cam] = h->enter;
    out += h->enter ? -1 : 1;
    if (out == 0)
      open = h->t;
    else if (out == 1 && h->enter == 0 && open >= 0) {
      add_interval(j, col, open, h->t);
      open = -1;
    }
  }
  if (open >= 0)
    add_interval(j, col, open, tmax);
}

static void cast_packet(cast_job *j, int iw, int iu0, int cnt) {
  const hc_hull_grid *g = j->g;
  _Alignas(64) struct RTCRayHit16 rh;
  _Alignas(64) int valid[16]; /* Embree reads the mask 64-byte aligned */
  double tmax = (g->n[g->axis] - 1) * g->voxel;
  for (int i = 0; i < 16; i++) {
    double X[3];
    hc_grid_node(g, iu0 + (i < cnt ? i : 0), iw, 0, X);
    valid[i] = i < cnt ? -1 : 0;
    rh.ray.org_x[i] = (float)(X[0] - j->org[0]);
    rh.ray.org_y[i] = (float)(X[1] - j->org[1]);
    rh.ray.org_z[i] = (float)(X[2] - j->org[2]);
    rh.ray.dir_x[i] = g->axis == 0;
    rh.ray.dir_y[i] = g->axis == 1;
    rh.ray.dir_z[i] = g->axis == 2;
    rh.ray.tnear[i] = 0;
    rh.ray.tfar[i] = (float)tmax;
    rh.ray.time[i] = 0;
    rh.ray.mask[i] = 0xffffffffu;
    rh.ray.id[i] = (unsigned)i;
    rh.ray.flags[i] = 0;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    j->cc.lane[i].n = 0;
  }
  rtcIntersect16(valid, j->scene, &j->cc.ctx, &rh);
  for (int i = 0; i < cnt; i++) {
    double X[3];
    hc_grid_node(g, iu0 + i, iw, 0, X);
    j->hits += j->cc.lane[i].n;
    ray_intervals(j, iw * g->n[g->u] + iu0 + i, X, &j->cc.lane[i], tmax);
  }
  j->rays += cnt;
}

static void *cast_part(void *arg) {
  cast_job *j = arg;
  const hc_hull_grid *g = j->g;
  int nu = g->n[g->u], nw = g->n[g->w], p = 0;
  rtcInitIntersectContext(&j->cc.ctx);
  j->cc.ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  j->cc.ctx.filter = all_hits;
  j->cc.cones = j->cones;
  j->cc.axis = g->axis;
  tls_cast = &j->cc;
  /* Outermost columns stay empty (grid.h). */
  for (int iw = 1; iw < nw - 1; iw++)
    for (int iu = 1; iu < nu - 1; iu += 16, p++)
      if (p % j->parts == j->part && j->s == HC_OK) {
        cast_packet(j, iw, iu, nu - 1 - iu < 16 ? nu - 1 - iu : 16);
        if (j->cc.oom)
          j->s = hc_fail(HC_E_NOMEM, "hull: hit lists");
      }
  for (int i = 0; i < 16; i++)
    free(j->cc.lane[i].h);
  tls_cast = NULL;
  hc_note_keep(&j->note, j->s);
  return NULL;
}

static hc_status attach_cone(hc_hull *h, RTCScene scene, const hc_cone *c,
                             unsigned id) {
  RTCGeometry geo = rtcNewGeometry(h->dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  float *vb =
      rtcSetNewGeometryBuffer(geo, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                              3 * sizeof(float), (size_t)c->nvtx);
  unsigned *ib =
      rtcSetNewGeometryBuffer(geo, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(unsigned), (size_t)c->ntri);
  if (!vb || !ib) {
    rtcReleaseGeometry(geo);
    return hc_fail(HC_E_NOMEM, "Embree buffers for %d triangles", c->ntri);
  }
  memcpy(vb, c->vtx, (size_t)c->nvtx * 3 * sizeof(float));
  memcpy(ib, c->idx, (size_t)c->ntri * 3 * sizeof(unsigned));
  rtcCommitGeometry(geo);
  rtcAttachGeometryByID(scene, geo, id);
  rtcReleaseGeometry(geo);
  return HC_OK;
}

static hc_status cast_all(hc_hull *h, const hc_view *v, const hc_cone *cones,
                          int n, int threads, hc_hull_grid *g,
                          hc_hull_stats *st) {
  uint64_t t0 = hc_now_ns();
  RTCScene scene = rtcNewScene(h->dev);
  /* Robust traversal: no hit lost where a ray meets a shared edge (those
   * that come twice count once, ray_intervals). */
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION |
                              RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_LOW);
  hc_status s = HC_OK;
  for (int c = 0; c < n && s == HC_OK; c++)
    if (cones[c].ntri > 0)
      s = attach_cone(h, scene, &cones[c], (unsigned)c);
  rtcCommitScene(scene);
  st->build_ms = ms_since(t0);
  t0 = hc_now_ns();
  cast_job jobs[HULL_MAX_THREADS] = {0};
  for (int t = 0; t < threads; t++) {
    memset(&jobs[t], 0, sizeof jobs[t]);
    jobs[t].v = v, jobs[t].cones = cones, jobs[t].n = n;
    jobs[t].part = t, jobs[t].parts = threads, jobs[t].g = g;
    jobs[t].scene = scene;
    memcpy(jobs[t].org, cones[0].org, sizeof jobs[t].org); /* one box */
  }
  hc_grid_builder b[HULL_MAX_THREADS];
  if (s == HC_OK) {
    hc_parallel(cast_part, jobs, sizeof *jobs, threads);
    for (int t = 0; t < threads; t++) {
      if (s == HC_OK)
        s = hc_note_raise(&jobs[t].note);
      st->rays += jobs[t].rays;
      st->hits += jobs[t].hits;
      b[t] = jobs[t].b;
    }
    if (s == HC_OK)
      s = hc_grid_finish(g, b, threads);
    else
      for (int t = 0; t < threads; t++)
        hc_grid_builder_free(&b[t]);
  }
  rtcReleaseScene(scene);
  st->cast_ms = ms_since(t0);
  st->intervals = g->col ? g->col[g->ncols] : 0;
  return s;
}

typedef struct {
  const hc_view *v;
  const int *rects;
  const double *lo, *hi;
  double tol;
  hc_cone *cones;
  int n, what, part, parts;
  hc_status s;
  hc_error_note note; /* s with its message, for the joining thread */
} cone_job;

static void *cone_part(void *arg) {
  cone_job *j = arg;
  for (int c = j->part; c < j->n && j->s == HC_OK; c += j->parts)
    j->s = hc_cone_build_from(&j->cones[c], &j->v[c], &j->rects[4 * c], j->lo,
                              j->hi, j->tol, j->what);
  hc_note_keep(&j->note, j->s);
  return NULL;
}

/* Cameras' cones are independent: threads take every parts-th camera. */
static hc_status build_cones(const hc_view *v, const int *rects, int n,
                             const double lo[3], const double hi[3], double tol,
                             int what, int threads, hc_cone *cones) {
  cone_job jobs[HULL_MAX_THREADS];
  for (int t = 0; t < threads; t++)
    jobs[t] = (cone_job){.v = v,
                         .rects = rects,
                         .lo = lo,
                         .hi = hi,
                         .tol = tol,
                         .cones = cones,
                         .n = n,
                         .what = what,
                         .part = t,
                         .parts = threads};
  hc_parallel(cone_part, jobs, sizeof *jobs, threads);
  for (int t = 0; t < threads; t++)
    HC_TRY(hc_note_raise(&jobs[t].note));
  return HC_OK;
}

/* Each camera's foreground rectangle, once per frame for the box cache
 * and the tracing (a scan of the whole mask each). */
typedef struct {
  const hc_view *v;
  int *rects;
  int n, part, parts;
} rect_job;

static void *rect_part(void *arg) {
  rect_job *j = arg;
  for (int c = j->part; c < j->n; c += j->parts) {
    int *r = &j->rects[4 * c];
    if (!j->v[c].mask || !hc_image_value_rect(j->v[c].mask, HC_FG, r))
      r[0] = r[2] = 0, r[1] = r[3] = -1;
  }
  return NULL;
}

static void find_rects(const hc_view *v, int n, int threads, int *rects) {
  rect_job jobs[HULL_MAX_THREADS];
  for (int t = 0; t < threads; t++)
    jobs[t] = (rect_job){v, rects, n, t, threads};
  hc_parallel(rect_part, jobs, sizeof *jobs, threads);
}

/* Cones over the grid's whole extent (padding included), then the
 * intervals into g. */
static hc_status cones_and_cast(hc_hull *h, const hc_view *v, const int *rects,
                                int n, const hc_hull_opts *o, int threads,
                                hc_hull_grid *g, hc_hull_stats *st) {
  uint64_t t0 = hc_now_ns();
  hc_cone *cones = calloc((size_t)n, sizeof *cones);
  if (!cones)
    return hc_fail(HC_E_NOMEM, "hull: cones");
  double glo[3], ghi[3];
  hc_grid_extent(g, glo, ghi);
  /* The image core reads only the outlines; Embree needs the triangles. */
  int what = o->core == HC_CORE_IMAGE ? HC_CONE_OUTLINE : HC_CONE_TRIANGLES;
  hc_status s =
      build_cones(v, rects, n, glo, ghi, o->tol_px, what, threads, cones);
  for (int c = 0; c < n; c++) {
    st->triangles += cones[c].ntri;
    st->cone_edges += cones[c].nseg;
    st->cameras += v[c].mask != NULL;
  }
  st->cones_ms = ms_since(t0);
  uint64_t t1 = hc_now_ns();
  if (s == HC_OK && o->core == HC_CORE_IMAGE)
    s = hc_image_cast(v, cones, n, threads, g, st);
  else if (s == HC_OK)
    s = cast_all(h, v, cones, n, threads, g, st);
  if (o->core == HC_CORE_IMAGE)
    st->cast_ms = ms_since(t1);
  for (int c = 0; c < n; c++)
    hc_cone_release(&cones[c]);
  free(cones);
  return s;
}

hc_status hc_hull_compute(hc_hull *h, const hc_view *v, int n,
                          const hc_hull_opts *o, hc_hull_grid *g,
                          hc_hull_stats *st) {
  memset(st, 0, sizeof *st);
  memset(g, 0, sizeof *g);
  if (n < 1 || n > HULL_MAX_CAMS)
    return hc_fail(HC_E_INVAL, "hull: %d cameras (1..%d)", n, HULL_MAX_CAMS);
  int threads = o->threads < 1 ? 1 : o->threads;
  threads = threads > HULL_MAX_THREADS ? HULL_MAX_THREADS : threads;
  uint64_t t0 = hc_now_ns();
  int *rects = malloc((size_t)n * 4 * sizeof *rects);
  if (!rects)
    return hc_fail(HC_E_NOMEM, "hull: %d rectangles", n);
  find_rects(v, n, threads, rects);
  double lo[3], hi[3];
  hc_status s = HC_OK;
  if (o->have_box) {
    memcpy(lo, o->lo, sizeof lo);
    memcpy(hi, o->hi, sizeof hi);
  } else
    s = frame_box(h, v, n, rects, o->box_each_frame, lo, hi);
  if (s == HC_E_EMPTY) { /* nothing to see: an empty grid */
    free(rects);
    double z[3] = {0, 0, 0};
    return hc_grid_setup(g, z, z, 2, 1);
  }
  if (s == HC_OK)
    s = hc_grid_setup(g, lo, hi, o->cells, o->voxel);
  st->box_ms = ms_since(t0);
  if (s == HC_OK)
    s = cones_and_cast(h, v, rects, n, o, threads, g, st);
  free(rects);
  if (s != HC_OK)
    hc_grid_release(g);
  return s;
}
