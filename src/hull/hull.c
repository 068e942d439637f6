#include "hull.h"

#include <embree3/rtcore.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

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
  free(h);
}

static double ms_since(uint64_t t0) { return (double)(hc_now_ns() - t0) / 1e6; }

/* ---- common view: a small convex polytope, vertex enumeration ---- */

typedef struct {
  double a[3], b; /* a . X + b >= 0 */
} half_space;

/* Pixel rectangle grown by 1 px -> bounding rectangle in undistorted
 * normalised coordinates, from points along its sides. */
static hc_status silhouette_rect(const hc_view *v, const int px[4],
                                 double r[4]) {
  double u0 = px[0] - 1.5, u1 = px[1] + 1.5, w0 = px[2] - 1.5, w1 = px[3] + 1.5;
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

static int solve3(const half_space *p, const half_space *q, const half_space *r,
                  double X[3]) {
  const double *a = p->a, *b = q->a, *c = r->a;
  double det = a[0] * (b[1] * c[2] - b[2] * c[1]) -
               a[1] * (b[0] * c[2] - b[2] * c[0]) +
               a[2] * (b[0] * c[1] - b[1] * c[0]);
  double na = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  double nb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
  double nc = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
  if (!(fabs(det) > 1e-12 * na * nb * nc))
    return 0;
  double d[3] = {-p->b, -q->b, -r->b};
  for (int k = 0; k < 3; k++) { /* Cramer's rule */
    double m[3][3];
    for (int i = 0; i < 3; i++) {
      const double *row = i == 0 ? a : (i == 1 ? b : c);
      for (int j = 0; j < 3; j++)
        m[i][j] = j == k ? d[i] : row[j];
    }
    X[k] = (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
            m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
            m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])) /
           det;
  }
  return 1;
}

static int feasible(const half_space *h, int n, const double X[3],
                    double scale) {
  for (int i = 0; i < n; i++) {
    double na = sqrt(h[i].a[0] * h[i].a[0] + h[i].a[1] * h[i].a[1] +
                     h[i].a[2] * h[i].a[2]);
    double s = h[i].a[0] * X[0] + h[i].a[1] * X[1] + h[i].a[2] * X[2] + h[i].b;
    if (s < -1e-9 * na * scale)
      return 0;
  }
  return 1;
}

static hc_status common_view_rects(const hc_view *v, int n, const int *px,
                                   double lo[3], double hi[3]);

hc_status hc_hull_common_view(const hc_view *v, int n, double lo[3],
                              double hi[3]) {
  if (n < 1 || n > HULL_MAX_CAMS)
    return hc_fail(HC_E_INVAL, "common view: %d cameras", n);
  int *px = calloc((size_t)n * 4, sizeof *px);
  if (!px)
    return hc_fail(HC_E_NOMEM, "common view");
  hc_status s = HC_OK;
  for (int c = 0; c < n && s == HC_OK; c++)
    if (v[c].mask && !hc_image_value_rect(v[c].mask, HC_FG, &px[4 * c]))
      s = hc_fail(HC_E_EMPTY, "camera %d: empty silhouette", v[c].id);
  if (s == HC_OK)
    s = common_view_rects(v, n, px, lo, hi);
  free(px);
  return s;
}

/* The common view from each camera's pixel rectangle (px, 4 per camera). */
static hc_status common_view_rects(const hc_view *v, int n, const int *px,
                                   double lo[3], double hi[3]) {
  if (n < 1 || n > HULL_MAX_CAMS)
    return hc_fail(HC_E_INVAL, "common view: %d cameras", n);
  int np = 0;
  half_space *h = malloc(((size_t)4 * n + 6) * sizeof *h);
  if (!h)
    return hc_fail(HC_E_NOMEM, "common view");
  double scale = 1;
  for (int c = 0; c < n; c++) {
    if (!v[c].mask)
      continue;
    double r[4] = {0, 0, 0, 0};
    hc_status s = silhouette_rect(&v[c], &px[4 * c], r);
    if (s != HC_OK) {
      free(h);
      return s;
    }
    h[np++] = frustum_plane(&v[c], 0, r[0], 1);
    h[np++] = frustum_plane(&v[c], 0, r[1], -1);
    h[np++] = frustum_plane(&v[c], 1, r[2], 1);
    h[np++] = frustum_plane(&v[c], 1, r[3], -1);
    for (int k = 0; k < 3; k++)
      scale = fmax(scale, fabs(v[c].C[k]));
  }
  double big = 1e4 * scale; /* a box that only an unbounded region reaches */
  for (int k = 0; k < 6; k++) {
    half_space b = {{0, 0, 0}, big};
    b.a[k / 2] = k & 1 ? -1 : 1;
    h[np++] = b;
  }
  for (int k = 0; k < 3; k++)
    lo[k] = INFINITY, hi[k] = -INFINITY;
  int found = 0;
  for (int i = 0; i < np; i++)
    for (int j = i + 1; j < np; j++)
      for (int k = j + 1; k < np; k++) {
        double X[3];
        if (!solve3(&h[i], &h[j], &h[k], X) || !feasible(h, np, X, scale))
          continue;
        found = 1;
        for (int d = 0; d < 3; d++)
          lo[d] = fmin(lo[d], X[d]), hi[d] = fmax(hi[d], X[d]);
      }
  free(h);
  if (!found)
    return hc_fail(HC_E_EMPTY, "the cameras' silhouette frusta do not meet");
  for (int d = 0; d < 3; d++)
    if (hi[d] - lo[d] > 0.5 * big)
      return hc_fail(HC_E_INVAL, "the cameras' common view is unbounded: "
                                 "give a bounding box");
  return HC_OK;
}

/* The box for this frame (hull.h: the box cache). */
static hc_status frame_box(hc_hull *h, const hc_view *v, int n,
                           const int *rects, int fresh, double lo[3],
                           double hi[3]) {
  box_cache *b = &h->box;
  if (b->n != n) {
    free(b->rect);
    free(b->ids);
    b->rect = calloc((size_t)n * 4, sizeof *b->rect);
    b->ids = calloc((size_t)n, sizeof *b->ids);
    b->valid = 0;
    b->n = b->rect && b->ids ? n : 0;
    if (!b->n)
      return hc_fail(HC_E_NOMEM, "hull: box cache");
  }
  const int *p = rects;
  int inside = b->valid && !fresh;
  hc_status s = HC_OK;
  for (int c = 0; c < n && s == HC_OK; c++) {
    const int *r = &p[4 * c], *q = &b->rect[4 * c];
    if (!v[c].mask)
      inside &= q[1] < 0 && b->ids[c] == v[c].id;
    else if (r[1] < r[0])
      s = hc_fail(HC_E_EMPTY, "camera %d: empty silhouette", v[c].id);
    else
      inside &= b->ids[c] == v[c].id && r[0] >= q[0] && r[1] <= q[1] &&
                r[2] >= q[2] && r[3] <= q[3];
  }
  if (s == HC_OK && !inside) {
    b->valid = 0;
    s = common_view_rects(v, n, p, b->lo, b->hi);
    if (s == HC_OK) {
      memcpy(b->rect, p, (size_t)n * 4 * sizeof *p);
      for (int c = 0; c < n; c++)
        b->ids[c] = v[c].id;
      b->valid = 1;
    }
  }
  if (s == HC_OK) {
    memcpy(lo, b->lo, 3 * sizeof *lo);
    memcpy(hi, b->hi, 3 * sizeof *hi);
  }
  return s;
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
  memset(state, -1, (size_t)n);
  for (int i = 0; i < l->n; i++)
    if (state[l->h[i].cam] < 0) /* first hit leaving: started inside */
      state[l->h[i].cam] = (signed char)!l->h[i].enter;
  for (int c = 0; c < n; c++) {
    if (state[c] < 0)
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
    rh.ray.org_x[i] = (float)X[0];
    rh.ray.org_y[i] = (float)X[1];
    rh.ray.org_z[i] = (float)X[2];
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
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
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
