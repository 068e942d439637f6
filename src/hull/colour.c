#include "colour.h"
#include "mesh_embree.h"
#include "../core/parallel.h"

#include <embree3/rtcore.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define COLOUR_MAX_CAMS 1024
#define COLOUR_MAX_THREADS 16

typedef struct {
  hc_mesh *m;
  const hc_view *v;
  const hc_image *img;
  int n, part, parts;
  const float *vn; /* unit vertex normals */
  RTCScene scene;
  float tnear; /* skips the vertex's own triangles (t = 0) */
  hc_colour_stats st;
} colour_job;

/* Area-weighted vertex normals (the cross products are twice the areas)
 * and the mean edge length, which scales the self-hit offset. */
static hc_status vertex_normals(const hc_mesh *m, float **out, double *edge) {
  size_t nv = m->nv > 0 ? (size_t)m->nv : 1;
  double *acc = calloc(3 * nv, sizeof *acc);
  float *vn = malloc(3 * nv * sizeof *vn);
  if (!acc || !vn) {
    free(acc);
    free(vn);
    return hc_fail(HC_E_NOMEM, "colour: %d normals", m->nv);
  }
  double len = 0;
  for (int i = 0; i < m->nf; i++) {
    const int *f = m->f + 3 * (size_t)i;
    const float *a = m->v + 3 * (size_t)f[0], *b = m->v + 3 * (size_t)f[1],
                *c = m->v + 3 * (size_t)f[2];
    double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                   e1[0] * e2[1] - e1[1] * e2[0]};
    for (int k = 0; k < 3; k++)
      for (int j = 0; j < 3; j++)
        acc[3 * (size_t)f[k] + j] += n[j];
    len += sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
  }
  for (int i = 0; i < m->nv; i++) {
    const double *p = acc + 3 * (size_t)i;
    double l = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    for (int k = 0; k < 3; k++)
      vn[3 * (size_t)i + k] = l > 0 ? (float)(p[k] / l) : 0.0f;
  }
  free(acc);
  *edge = m->nf ? len / m->nf : 0;
  *out = vn;
  return HC_OK;
}

/* Bilinear sample at pixel (u, v), centres at integers, clamped. */
static void sample(const hc_image *im, double u, double v, uint8_t rgb[3]) {
  double fu = floor(u), fv = floor(v), a = u - fu, b = v - fv;
  int x = (int)fu, y = (int)fv;
  const uint8_t *p00 = hc_image_px_clamped(im, x, y);
  const uint8_t *p10 = hc_image_px_clamped(im, x + 1, y);
  const uint8_t *p01 = hc_image_px_clamped(im, x, y + 1);
  const uint8_t *p11 = hc_image_px_clamped(im, x + 1, y + 1);
  for (int k = 0; k < 3; k++) {
    double top = p00[k] + a * (p10[k] - p00[k]);
    double bot = p01[k] + a * (p11[k] - p01[k]);
    rgb[k] = (uint8_t)(top + b * (bot - top) + 0.5);
  }
}

/* Nothing of the mesh between X and the camera centre C? */
static int visible(colour_job *j, const float X[3], const double C[3]) {
  double d[3] = {C[0] - X[0], C[1] - X[1], C[2] - X[2]};
  double len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  struct RTCRay r = {.org_x = X[0],
                     .org_y = X[1],
                     .org_z = X[2],
                     .tnear = j->tnear,
                     .dir_x = (float)(d[0] / len),
                     .dir_y = (float)(d[1] / len),
                     .dir_z = (float)(d[2] / len),
                     .tfar = (float)len,
                     .mask = 0xffffffffu};
  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcOccluded1(j->scene, &ctx, &r);
  j->st.rays++;
  return r.tfar >= 0; /* Embree sets tfar to -inf when occluded */
}

/* The best camera that sees vertex i, or -1; (u, v) its pixel. */
static int best_camera(colour_job *j, int i, double *u, double *pv) {
  const float *X = j->m->v + 3 * (size_t)i, *n = j->vn + 3 * (size_t)i;
  double dots[COLOUR_MAX_CAMS];
  double Xd[3] = {X[0], X[1], X[2]};
  for (int c = 0; c < j->n; c++) {
    const double *C = j->v[c].C;
    double d[3] = {C[0] - Xd[0], C[1] - Xd[1], C[2] - Xd[2]};
    double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    dots[c] = j->img[c].data && l > 0
                  ? (n[0] * d[0] + n[1] * d[1] + n[2] * d[2]) / l
                  : 0;
  }
  for (;;) { /* most head-on first, until one sees the vertex */
    int best = -1;
    for (int c = 0; c < j->n; c++)
      if (dots[c] > 0 && (best < 0 || dots[c] > dots[best]))
        best = c;
    if (best < 0)
      return -1;
    dots[best] = 0;
    const hc_view *v = &j->v[best];
    if (hc_view_project(v, Xd, u, pv) && *u >= -0.5 && *u < v->width - 0.5 &&
        *pv >= -0.5 && *pv < v->height - 0.5 && visible(j, X, v->C))
      return best;
  }
}

static void *colour_part(void *arg) {
  colour_job *j = arg;
  for (int i = j->part; i < j->m->nv; i += j->parts) {
    double u, pv;
    int c = best_camera(j, i, &u, &pv);
    uint8_t *rgb = j->m->rgb + 3 * (size_t)i;
    if (c < 0) {
      rgb[0] = rgb[1] = rgb[2] = HC_COLOUR_NONE;
      j->st.unseen++;
    } else {
      sample(&j->img[c], u, pv, rgb);
      j->st.coloured++;
    }
  }
  return NULL;
}

static hc_status check_inputs(const hc_mesh *m, const hc_view *v,
                              const hc_image *img, int n) {
  if (n < 1 || n > COLOUR_MAX_CAMS)
    return hc_fail(HC_E_INVAL, "colour: %d cameras (1..%d)", n,
                   COLOUR_MAX_CAMS);
  for (int c = 0; c < n; c++)
    if (img[c].data && (img[c].width != v[c].width ||
                        img[c].height != v[c].height || img[c].channels < 3))
      return hc_fail(HC_E_SIZE,
                     "camera %d: colour image %dx%dx%d, rig says "
                     "%dx%d (RGB)",
                     v[c].id, img[c].width, img[c].height, img[c].channels,
                     v[c].width, v[c].height);
  for (int i = 0; i < 3 * m->nf; i++)
    if (m->f[i] < 0 || m->f[i] >= m->nv)
      return hc_fail(HC_E_INVAL, "colour: triangle %d: vertex %d of %d", i / 3,
                     m->f[i], m->nv);
  return HC_OK;
}

hc_status hc_mesh_colour(hc_mesh *m, const hc_view *v, const hc_image *images,
                         int n, int threads, hc_colour_stats *st) {
  memset(st, 0, sizeof *st);
  HC_TRY(check_inputs(m, v, images, n));
  threads = hc_threads_clamp(threads, COLOUR_MAX_THREADS);
  uint8_t *rgb = realloc(m->rgb, 3 * (m->nv > 0 ? (size_t)m->nv : 1));
  if (!rgb)
    return hc_fail(HC_E_NOMEM, "colour: %d vertices", m->nv);
  m->rgb = rgb;
  if (m->nf == 0) { /* nothing to occlude or to see */
    memset(rgb, HC_COLOUR_NONE, 3 * (size_t)m->nv);
    st->unseen = m->nv;
    return HC_OK;
  }
  float *vn = NULL;
  double edge = 0;
  HC_TRY(vertex_normals(m, &vn, &edge));
  RTCDevice dev = rtcNewDevice(NULL);
  if (!dev) {
    free(vn);
    return hc_fail(HC_E_UNSUPPORTED, "Embree: cannot create a device");
  }
  RTCScene scene = NULL;
  hc_status s = hc_mesh_scene(dev, m, &scene);
  if (s == HC_OK) {
    colour_job jobs[COLOUR_MAX_THREADS] = {0};
    for (int t = 0; t < threads; t++)
      jobs[t] = (colour_job){
          m,        v, images, n, t, threads, vn, scene, (float)(0.01 * edge),
          {0, 0, 0}};
    hc_parallel(colour_part, jobs, sizeof *jobs, threads);
    for (int t = 0; t < threads; t++) {
      st->coloured += jobs[t].st.coloured;
      st->unseen += jobs[t].st.unseen;
      st->rays += jobs[t].st.rays;
    }
    rtcReleaseScene(scene);
  }
  rtcReleaseDevice(dev);
  free(vn);
  return s;
}
