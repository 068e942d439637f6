#include "image.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../core/parallel.h"

#define IM_MAX_THREADS 16

/* One silhouette edge as its wedge's two world rays from the camera
 * centre, split into the column plane (u, w) and the ray axis (a). */
typedef struct {
  float au, aw, aa, bu, bw, ba; /* float: half the cache, Embree's precision */
} im_edge;

typedef struct {
  double cu, cw, ca;    /* camera centre */
  double ru, rw;        /* reference direction for the angles (unit) */
  double lo, scale;     /* bin = (angle - lo) * scale */
  int nbin, outward_up; /* outward_up: the image's infinity lies at t > 0 */
  int far_carved;       /* 1: the border loop is left out (im_setup) */
  int axis_front_up;    /* z_cam grows along the axis */
  int axis_carved;      /* the axis direction's image point is carved */
  int maxbin;           /* edges in the fullest bin */
  double gx[2], gy[2];  /* u, w parts of R^T x_img and R^T y_img (im_tie) */
  int *start;           /* nbin + 1 offsets into e */
  im_edge *e;
} im_cam;

/* Monotone stand-in for the angle of q against the reference, in (-2, 2]
 * (the "diamond angle"): no atan2 per ray. */
static double im_angle(const im_cam *c, double qu, double qw) {
  double x = qu * c->ru + qw * c->rw, y = qw * c->ru - qu * c->rw;
  double s = fabs(x) + fabs(y);
  if (!(s > 0))
    return 0;
  double f = y / s;
  return x >= 0 ? f : (y >= 0 ? 2 - f : -2 - f);
}

static int im_bin(const im_cam *c, double a) {
  double b = floor((a - c->lo) * c->scale);
  return b < 0 ? 0 : (b >= c->nbin ? c->nbin - 1 : (int)b);
}

/* World direction of camera ray (x, y, 1): R^T (x, y, 1). */
static void im_ray(const hc_view *v, double x, double y, double r[3]) {
  for (int k = 0; k < 3; k++)
    r[k] = v->R[k] * x + v->R[3 + k] * y + v->R[6 + k];
}

/* Angular range of the columns seen from the centre: the grid's column
 * rectangle subtends less than half a turn when the centre lies outside
 * it (a margin of one voxel); else the whole turn. */
static void im_range(im_cam *c, const hc_hull_grid *g) {
  double u0 = g->origin[g->u], w0 = g->origin[g->w];
  double u1 = u0 + (g->n[g->u] - 1) * g->voxel;
  double w1 = w0 + (g->n[g->w] - 1) * g->voxel, m = g->voxel;
  c->ru = 1, c->rw = 0, c->lo = -2;
  double hi = 2;
  if (c->cu > u0 - m && c->cu < u1 + m && c->cw > w0 - m && c->cw < w1 + m) {
    c->scale = c->nbin / (hi - c->lo);
    return;
  }
  double du = 0.5 * (u0 + u1) - c->cu, dw = 0.5 * (w0 + w1) - c->cw;
  double L = hypot(du, dw);
  c->ru = du / L, c->rw = dw / L;
  c->lo = INFINITY, hi = -INFINITY;
  for (int k = 0; k < 4; k++) {
    double a =
        im_angle(c, (k & 1 ? u1 : u0) - c->cu, (k & 2 ? w1 : w0) - c->cw);
    c->lo = fmin(c->lo, a), hi = fmax(hi, a);
  }
  c->scale = c->nbin / fmax(hi - c->lo, 1e-12);
}

/* The wedge's angular span as up to two ranges r[0..2*k) in angle units;
 * returns k (2 when it wraps through the back, -1: every bin). */
static int im_span(const im_cam *c, const im_edge *e, double r[4]) {
  double la = sqrt((double)e->au * e->au + (double)e->aw * e->aw);
  double lb = sqrt((double)e->bu * e->bu + (double)e->bw * e->bw);
  double na = sqrt(la * la + e->aa * e->aa), nb = sqrt(lb * lb + e->ba * e->ba);
  if (la < 1e-9 * na || lb < 1e-9 * nb)
    return -1; /* a ray along the axis: the wedge may span a wide angle */
  double pa = im_angle(c, e->au, e->aw), pb = im_angle(c, e->bu, e->bw);
  double crs = e->au * e->bw - e->aw * e->bu;
  if (fabs(crs) <= 1e-12 * la * lb && e->au * e->bu + e->aw * e->bw < 0)
    return -1; /* opposite rays: degenerate, let the exact test decide */
  if (crs < 0) {
    double t = pa;
    pa = pb, pb = t;
  }
  if (pb >= pa || pa - pb < 1e-9) {
    r[0] = fmin(pa, pb), r[1] = fmax(pa, pb);
    return 1;
  }
  r[0] = pa, r[1] = 2, r[2] = -2, r[3] = pb;
  return 2;
}

/* Counts (fill = 0) or places (fill = 1) edge e into its bins, with one
 * bin of margin each side against rounding. */
static void im_place(im_cam *c, const im_edge *e, int fill, int *cnt) {
  double r[4];
  int k = im_span(c, e, r);
  for (int i = 0; i < (k < 0 ? 1 : k); i++) {
    int b0 = 0, b1 = c->nbin - 1;
    if (k > 0) {
      b0 = (int)fmax(floor((r[2 * i] - c->lo) * c->scale) - 1, 0);
      b1 = (int)fmin(floor((r[2 * i + 1] - c->lo) * c->scale) + 1, c->nbin - 1);
    }
    for (int b = b0; b <= b1; b++) {
      if (fill)
        c->e[cnt[b]] = *e;
      cnt[b]++;
    }
  }
}

/* Where the axis direction projects (the one image point of a column
 * through the centre): carved by the even-odd rule on the whole outline? */
static int im_axis_carved(const hc_view *v, const hc_cone *cone, int axis) {
  double dz = v->R[6 + axis];
  if (dz == 0)
    return 0; /* parallel to the image plane: never in front */
  return hc_cone_outline_carves(cone, v->R[axis] / dz, v->R[3 + axis] / dz);
}

static hc_status im_setup(im_cam *c, const hc_view *v, const hc_cone *cone,
                          const hc_hull_grid *g) {
  memset(c, 0, sizeof *c);
  if (!cone->sees || cone->nseg == 0)
    return HC_OK; /* keeps everything: skipped */
  c->cu = v->C[g->u], c->cw = v->C[g->w], c->ca = v->C[g->axis];
  c->gx[0] = v->R[g->u], c->gx[1] = v->R[g->w];
  c->gy[0] = v->R[3 + g->u], c->gy[1] = v->R[3 + g->w];
  /* z_cam along +axis: the line leaves the view sideways at t -> -inf
   * (or where z_cam -> 0+) when z grows with t, else at t > 0. */
  c->outward_up = v->R[6 + g->axis] < 0;
  c->axis_front_up = v->R[6 + g->axis] > 0;
  c->axis_carved = im_axis_carved(v, cone, g->axis);
  /* With the whole box inside the image the border loop decides nothing
   * there, yet it is two of a ray's five crossings on average (lkB): it
   * is left out, and the far end of each line (its projection off to
   * infinity) then counts as carved, not kept. */
  double glo[3], ghi[3];
  hc_grid_extent(g, glo, ghi);
  c->far_carved = hc_cone_box_in_view(cone, v, glo, ghi);
  int skip0 = c->far_carved ? cone->border0 : 0;
  int skip1 = c->far_carved ? cone->border1 : 0;
  int ne = cone->nseg, nu = ne - (skip1 - skip0);
  c->nbin = nu * 2 < 16 ? 16 : (nu * 2 > 16384 ? 16384 : nu * 2);
  im_range(c, g);
  im_edge *raw = malloc((size_t)ne * sizeof *raw);
  c->start = calloc((size_t)c->nbin + 1, sizeof *c->start);
  int *fill = calloc((size_t)c->nbin + 1, sizeof *fill);
  if (!raw || !c->start || !fill) {
    free(raw), free(fill);
    return hc_fail(HC_E_NOMEM, "image core: camera %d", v->id);
  }
  for (int i = 0; i < ne; i++) {
    const double *s = cone->seg + 4 * (size_t)i;
    double a[3], b[3];
    im_ray(v, s[0], s[1], a);
    im_ray(v, s[2], s[3], b);
    raw[i] = (im_edge){(float)a[g->u], (float)a[g->w], (float)a[g->axis],
                       (float)b[g->u], (float)b[g->w], (float)b[g->axis]};
    if (i < skip0 || i >= skip1)
      im_place(c, &raw[i], 0, c->start + 1);
  }
  for (int b = 0; b < c->nbin; b++) {
    int nb = c->start[b + 1];
    c->maxbin = nb > c->maxbin ? nb : c->maxbin;
    c->start[b + 1] += c->start[b];
  }
  c->e = malloc(((size_t)c->start[c->nbin] + 1) * sizeof *c->e);
  if (!c->e) {
    free(raw), free(fill);
    return hc_fail(HC_E_NOMEM, "image core: camera %d bins", v->id);
  }
  memcpy(fill, c->start, (size_t)c->nbin * sizeof *fill);
  for (int i = 0; i < ne; i++)
    if (i < skip0 || i >= skip1)
      im_place(c, &raw[i], 1, fill);
  free(raw), free(fill);
  return HC_OK;
}

/* A ray still alive: its column and its intervals in the job's list. */
typedef struct {
  int iu, iw, off, cnt;
} im_live;

typedef struct {
  const im_cam *cams;
  const hc_hull_grid *g;
  int n, part, parts;
  double *k;            /* crossings and one camera's kept intervals */
  im_live *live, *next; /* rays alive before / after a camera */
  double *run, *tmp;    /* their intervals, 2 per interval */
  long nlive, cap_live, nrun, cap_run, cap_tmp;
  hc_grid_builder b;
  long rays;
  hc_status s;
  hc_error_note note; /* s with its message, for the joining thread */
} im_job;

static void im_sort(double *x, int n) {
  for (int i = 1; i < n; i++) {
    double v = x[i];
    int j = i - 1;
    while (j >= 0 && x[j] > v) {
      x[j + 1] = x[j];
      j--;
    }
    x[j + 1] = v;
  }
}

/* The side of the ray's plane given to an outline point exactly on it
 * (simulation of simplicity): the ray's image is moved by (+e, +e^2),
 * as hc_view_vote and hc_cone_keeps move a point on a pixel crack to +x,
 * then +y. Per ray and camera, and the same for both ends of every edge,
 * so a closed loop is still crossed an even number of times. */
static int im_tie(const im_cam *c, double qu, double qw) {
  double dx = qu * c->gx[1] - qw * c->gx[0]; /* d(q x a) / dx_img */
  double dy = qu * c->gy[1] - qw * c->gy[0];
  return dx < 0 || (dx == 0 && dy < 0);
}

/* Crossings of camera c's edges with the ray at (ou, ow) (node units
 * along the axis, from the grid's origin) into k; returns their count. */
static int im_cross(const im_cam *c, const hc_hull_grid *g, double ou,
                    double ow, double *k) {
  double qu = ou - c->cu, qw = ow - c->cw, q2 = qu * qu + qw * qw;
  int b = im_bin(c, im_angle(c, qu, qw)), m = 0;
  double iv = 1 / g->voxel, c0 = c->ca - g->origin[g->axis];
  int tie = im_tie(c, qu, qw);
  /* Branch-free: whether a wedge meets the ray is a coin toss per edge,
   * so every edge's crossing is written and counted only when real. */
  for (int i = c->start[b]; i < c->start[b + 1]; i++) {
    const im_edge *e = &c->e[i];
    double ca = qu * e->aw - qw * e->au, cb = qu * e->bw - qw * e->bu;
    /* The wedge's rays lie on both sides of the ray's plane (half-open);
     * the meeting point p = (-cb a + ca b) / (ca - cb) lies on the ray's
     * side of the axis when p.q > 0; then X = C + (q.q / p.q) p: one
     * division for both (the (ca - cb) factors cancel). */
    double den =
        ca * (e->bu * qu + e->bw * qw) - cb * (e->au * qu + e->aw * qw);
    int sa = (ca > 0) | ((ca == 0) & tie), sb = (cb > 0) | ((cb == 0) & tie);
    int hit = (sa != sb) & (den * (ca - cb) > 0);
    k[m] = (c0 + q2 * (ca * e->ba - cb * e->aa) / den) * iv;
    m += hit;
  }
  return m;
}

/* Camera c's kept intervals on [0, T] into out (2 per interval). */
static int im_kept(const im_cam *c, double *k, int m, double T, double *out) {
  int odd = 0, n = 0, j = 0;
  for (int i = 0; i < m; i++)
    odd ^= c->outward_up ? k[i] > 0 : k[i] < 0;
  im_sort(k, m);
  while (j < m && k[j] <= 0)
    j++;
  double open = odd ^ c->far_carved ? -1 : 0;
  for (; j < m && k[j] < T; j++) {
    if (open >= 0) {
      out[2 * n] = open, out[2 * n + 1] = k[j], n++;
      open = -1;
    } else
      open = k[j];
  }
  if (open >= 0)
    out[2 * n] = open, out[2 * n + 1] = T, n++;
  return n;
}

/* The kept intervals of a column through the camera centre (no ray plane
 * there): its line projects to one point, so the camera keeps it all, or
 * only the part behind the centre. */
static int im_axis_kept(const im_cam *c, const hc_hull_grid *g, double T,
                        double *out) {
  double tc = (c->ca - g->origin[g->axis]) / g->voxel;
  double s = 0, e = T;
  if (c->axis_carved && c->axis_front_up)
    e = tc < T ? tc : T;
  else if (c->axis_carved)
    s = tc > 0 ? tc : 0;
  if (!(s < e))
    return 0;
  out[0] = s, out[1] = e;
  return 1;
}

/* a (na) intersect b (nb) -> out; returns the count. */
static int im_meet(const double *a, int na, const double *b, int nb,
                   double *out) {
  int i = 0, j = 0, n = 0;
  while (i < na && j < nb) {
    /* ternaries, not fmax/fmin: those are calls here (NaN rules) */
    double s = a[2 * i] > b[2 * j] ? a[2 * i] : b[2 * j];
    double e = a[2 * i + 1] < b[2 * j + 1] ? a[2 * i + 1] : b[2 * j + 1];
    if (s < e)
      out[2 * n] = s, out[2 * n + 1] = e, n++;
    if (a[2 * i + 1] < b[2 * j + 1])
      i++;
    else
      j++;
  }
  return n;
}

static int im_grow(double **p, long *cap, long need) {
  if (need <= *cap)
    return 1;
  long c = *cap * 2 > need ? *cap * 2 : need + 4096;
  double *q = realloc(*p, (size_t)c * 2 * sizeof *q);
  if (!q)
    return 0;
  *p = q, *cap = c;
  return 1;
}

/* Every ray of this part starts alive with the whole column. */
static hc_status im_start(im_job *j) {
  const hc_hull_grid *g = j->g;
  int nu = g->n[g->u], nw = g->n[g->w];
  long n = (long)(nu - 2 > 0 ? nu - 2 : 0) * ((nw - 2) / j->parts + 1);
  j->live = malloc((size_t)(n + 1) * sizeof *j->live);
  j->next = malloc((size_t)(n + 1) * sizeof *j->next);
  if (!j->live || !j->next || !im_grow(&j->run, &j->cap_run, n + 1))
    return hc_fail(HC_E_NOMEM, "image core: %ld rays", n);
  double T = g->n[g->axis] - 1;
  for (int iw = 1 + j->part; iw < nw - 1; iw += j->parts)
    for (int iu = 1; iu < nu - 1; iu++, j->nlive++) {
      j->live[j->nlive] = (im_live){iu, iw, (int)j->nlive, 1};
      j->run[2 * j->nlive] = 0, j->run[2 * j->nlive + 1] = T;
    }
  j->nrun = j->nlive, j->rays = j->nlive;
  return HC_OK;
}

/* One camera over all live rays (camera-major: its bins stay in cache). */
static hc_status im_camera(im_job *j, const im_cam *cam) {
  const hc_hull_grid *g = j->g;
  double T = g->n[g->axis] - 1;
  long nn = 0, nt = 0;
  for (long r = 0; r < j->nlive; r++) {
    const im_live *L = &j->live[r];
    double ou = g->origin[g->u] + L->iu * g->voxel;
    double ow = g->origin[g->w] + L->iw * g->voxel;
    double du = ou - cam->cu, dw = ow - cam->cw, *kept;
    int nk;
    if (fabs(du) + fabs(dw) <= 1e-9 * g->voxel) {
      kept = j->k;
      nk = im_axis_kept(cam, g, T, kept);
    } else {
      int m = im_cross(cam, g, ou, ow, j->k);
      kept = j->k + m; /* room after the crossings */
      nk = im_kept(cam, j->k, m, T, kept);
    }
    if (!im_grow(&j->tmp, &j->cap_tmp, nt + L->cnt + nk))
      return hc_fail(HC_E_NOMEM, "image core: intervals");
    int c = im_meet(j->run + 2 * L->off, L->cnt, kept, nk, j->tmp + 2 * nt);
    if (c > 0)
      j->next[nn++] = (im_live){L->iu, L->iw, (int)nt, c}, nt += c;
  }
  im_live *t = j->live;
  j->live = j->next, j->next = t, j->nlive = nn;
  double *d = j->run;
  long dc = j->cap_run;
  j->run = j->tmp, j->cap_run = j->cap_tmp, j->tmp = d, j->cap_tmp = dc;
  j->nrun = nt;
  return HC_OK;
}

static void *im_part(void *arg) {
  im_job *j = arg;
  const hc_hull_grid *g = j->g;
  j->s = im_start(j);
  for (int c = 0; c < j->n && j->s == HC_OK && j->nlive > 0; c++)
    if (j->cams[c].e)
      j->s = im_camera(j, &j->cams[c]);
  double top = g->n[g->axis] - 1.5;
  for (long r = 0; r < j->nlive && j->s == HC_OK; r++) {
    const im_live *L = &j->live[r];
    for (int i = 0; i < L->cnt && j->s == HC_OK; i++) {
      const double *iv = j->run + 2 * (L->off + i);
      double s = fmax(iv[0], 0.5), e = fmin(iv[1], top);
      if (ceil(s) <= floor(e)) /* else no node inside: invisible here */
        j->s = hc_grid_builder_add(&j->b, L->iw * g->n[g->u] + L->iu, (float)s,
                                   (float)e);
    }
  }
  hc_note_keep(&j->note, j->s);
  return NULL;
}

static hc_status im_run(im_cam *cams, int n, int maxbin, int threads,
                        hc_hull_grid *g, hc_hull_stats *st) {
  im_job jobs[IM_MAX_THREADS];
  hc_status s = HC_OK;
  for (int t = 0; t < threads; t++) {
    im_job *j = &jobs[t];
    memset(j, 0, sizeof *j);
    j->cams = cams, j->g = g, j->n = n;
    j->part = t, j->parts = threads;
    j->k = malloc((size_t)(3 * maxbin + 8) * sizeof *j->k);
    if (!j->k)
      s = hc_fail(HC_E_NOMEM, "image core: ray lists");
  }
  if (s == HC_OK)
    hc_parallel(im_part, jobs, sizeof *jobs, threads);
  hc_grid_builder b[IM_MAX_THREADS];
  for (int t = 0; t < threads; t++) {
    if (s == HC_OK)
      s = hc_note_raise(&jobs[t].note);
    st->rays += jobs[t].rays;
    b[t] = jobs[t].b;
    free(jobs[t].k), free(jobs[t].run), free(jobs[t].tmp);
    free(jobs[t].live), free(jobs[t].next);
  }
  if (s == HC_OK)
    return hc_grid_finish(g, b, threads);
  for (int t = 0; t < threads; t++)
    hc_grid_builder_free(&b[t]);
  return s;
}

/* Cameras' bins are independent: threads take every parts-th camera. */
typedef struct {
  im_cam *cams;
  const hc_view *v;
  const hc_cone *cones;
  const hc_hull_grid *g;
  int n, part, parts;
  hc_status s;
  hc_error_note note; /* s with its message, for the joining thread */
} im_setup_job;

static void *im_setup_part(void *arg) {
  im_setup_job *j = arg;
  for (int c = j->part; c < j->n && j->s == HC_OK; c += j->parts)
    j->s = im_setup(&j->cams[c], &j->v[c], &j->cones[c], j->g);
  hc_note_keep(&j->note, j->s);
  return NULL;
}

static hc_status im_setup_all(im_cam *cams, const hc_view *v,
                              const hc_cone *cones, int n, int threads,
                              const hc_hull_grid *g) {
  im_setup_job jobs[IM_MAX_THREADS];
  for (int t = 0; t < threads; t++)
    jobs[t] = (im_setup_job){.cams = cams,
                             .v = v,
                             .cones = cones,
                             .g = g,
                             .n = n,
                             .part = t,
                             .parts = threads};
  hc_parallel(im_setup_part, jobs, sizeof *jobs, threads);
  for (int t = 0; t < threads; t++)
    HC_TRY(hc_note_raise(&jobs[t].note));
  return HC_OK;
}

hc_status hc_image_cast(const hc_view *v, const hc_cone *cones, int n,
                        int threads, hc_hull_grid *g, hc_hull_stats *st) {
  threads = hc_threads_clamp(threads, IM_MAX_THREADS);
  im_cam *cams = calloc((size_t)(n > 0 ? n : 1), sizeof *cams);
  if (!cams)
    return hc_fail(HC_E_NOMEM, "image core: %d cameras", n);
  int maxbin = 0;
  hc_status s = im_setup_all(cams, v, cones, n, threads, g);
  for (int c = 0; c < n; c++)
    maxbin = cams[c].maxbin > maxbin ? cams[c].maxbin : maxbin;
  if (s == HC_OK)
    s = im_run(cams, n, maxbin, threads, g, st);
  for (int c = 0; c < n; c++)
    free(cams[c].start), free(cams[c].e);
  free(cams);
  st->intervals = g->col ? g->col[g->ncols] : 0;
  return s;
}
