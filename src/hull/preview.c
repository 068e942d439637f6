#include "preview.h"
#include "mesh_embree.h"
#include "../core/parallel.h"

#include <embree3/rtcore.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PREVIEW_THREADS 2

static void normalize(double v[3]) {
  double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (n > 0)
    v[0] /= n, v[1] /= n, v[2] /= n;
}

static void cross(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

static double dot(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static hc_status check_size(int w, int h) {
  if (w < 1 || h < 1 || w > HC_IMAGE_MAX_SIDE || h > HC_IMAGE_MAX_SIDE)
    return hc_fail(HC_E_INVAL, "preview: size %dx%d (1..%d)", w, h,
                   HC_IMAGE_MAX_SIDE);
  return HC_OK;
}

hc_status hc_preview_from_rig(hc_preview_view *pv, const hc_rig_camera *rc,
                              int w, int h) {
  if (rc->model != HC_CAM_PINHOLE)
    return hc_fail(HC_E_UNSUPPORTED, "preview: camera %d is not a pinhole",
                   rc->id);
  w = w > 0 ? w : rc->width;
  h = h > 0 ? h : rc->height;
  HC_TRY(check_size(w, h));
  memset(pv, 0, sizeof *pv);
  pv->width = w, pv->height = h;
  /* Pixel centres at integers: u' + 0.5 = (u + 0.5) * scale. */
  double sx = (double)w / rc->width, sy = (double)h / rc->height;
  pv->K[0] = rc->K[0] * sx, pv->K[1] = rc->K[1] * sx;
  pv->K[2] = (rc->K[2] + 0.5) * sx - 0.5;
  pv->K[4] = rc->K[4] * sy, pv->K[5] = (rc->K[5] + 0.5) * sy - 0.5;
  pv->K[8] = 1;
  memcpy(pv->R, rc->R, sizeof pv->R);
  memcpy(pv->t, rc->t, sizeof pv->t);
  return HC_OK;
}

/* Centre and radius of the mesh's bounding box (unit sphere when empty). */
static void mesh_sphere(const hc_mesh *m, double c[3], double *r) {
  double lo[3] = {INFINITY, INFINITY, INFINITY},
         hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (int i = 0; i < m->nv; i++)
    for (int k = 0; k < 3; k++) {
      lo[k] = fmin(lo[k], m->v[3 * (size_t)i + k]);
      hi[k] = fmax(hi[k], m->v[3 * (size_t)i + k]);
    }
  if (m->nv == 0) {
    c[0] = c[1] = c[2] = 0, *r = 1;
    return;
  }
  double d2 = 0;
  for (int k = 0; k < 3; k++) {
    c[k] = 0.5 * (lo[k] + hi[k]);
    d2 += (hi[k] - lo[k]) * (hi[k] - lo[k]);
  }
  *r = d2 > 0 ? 0.5 * sqrt(d2) : 1;
}

hc_status hc_preview_orbit(hc_preview_view *pv, const hc_mesh *m,
                           const double up[3], const double front[3],
                           double azimuth_deg, double elevation_deg, int w,
                           int h) {
  HC_TRY(check_size(w, h));
  if (!(fabs(elevation_deg) < 89.9))
    return hc_fail(HC_E_INVAL, "preview: elevation %g (|e| < 89.9 degrees)",
                   elevation_deg);
  double u[3] = {0, 0, 1}, f[3] = {1, 0, 0}, s[3], c[3], r;
  if (up)
    memcpy(u, up, sizeof u);
  if (front)
    memcpy(f, front, sizeof f);
  normalize(u);
  if (dot(u, u) == 0)
    return hc_fail(HC_E_INVAL, "preview: zero up vector");
  /* front projected onto the plane normal to up; any direction in that
   * plane when front is (nearly) parallel to up */
  double fu = dot(f, u);
  for (int k = 0; k < 3; k++)
    f[k] -= fu * u[k];
  if (dot(f, f) < 1e-12) {
    double a[3] = {fabs(u[0]) < 0.9, fabs(u[0]) >= 0.9, 0};
    cross(u, a, f);
  }
  normalize(f);
  cross(u, f, s);
  mesh_sphere(m, c, &r);
  double az = azimuth_deg * M_PI / 180, el = elevation_deg * M_PI / 180;
  double half_fov = 20 * M_PI / 180, dist = 1.1 * r / sin(half_fov);
  double eye[3];
  for (int k = 0; k < 3; k++)
    eye[k] = c[k] + dist * (cos(el) * (cos(az) * f[k] + sin(az) * s[k]) +
                            sin(el) * u[k]);
  memset(pv, 0, sizeof *pv);
  HC_TRY(hc_pose_look_at(pv->R, pv->t, eye, c, u));
  pv->width = w, pv->height = h;
  pv->K[0] = pv->K[4] = 0.5 * h / tan(half_fov);
  pv->K[2] = 0.5 * (w - 1), pv->K[5] = 0.5 * (h - 1), pv->K[8] = 1;
  return HC_OK;
}

hc_status hc_preview_orbit_rig(hc_preview_view *pv, const hc_mesh *m,
                               const hc_rig_camera *cams, int n,
                               double azimuth_deg, int w, int h) {
  double up[3] = {0, 0, 0}, c[3], r, front[3];
  for (int i = 0; i < n; i++)
    for (int k = 0; k < 3; k++)
      up[k] -= cams[i].R[3 + k]; /* camera -y axis in world: R^T (0,-1,0) */
  if (n < 1 || dot(up, up) < 1e-12)
    up[0] = up[1] = 0, up[2] = 1;
  mesh_sphere(m, c, &r);
  if (n >= 1) {
    double C[3];
    hc_pose_center(cams[0].R, cams[0].t, C);
    for (int k = 0; k < 3; k++)
      front[k] = C[k] - c[k];
  }
  return hc_preview_orbit(pv, m, up, n >= 1 ? front : NULL, azimuth_deg, 20, w,
                          h);
}

/* ---- rendering ---- */

typedef struct {
  const hc_mesh *m;
  const hc_preview_view *pv;
  RTCScene scene;
  const float *fn; /* unit face normals, 3 per triangle */
  hc_image *out;
  int part;
} render_job;

/* Viewing ray through pixel (x, y): K^-1 (x, y, 1) in camera, then world. */
static void pixel_dir(const hc_preview_view *pv, double x, double y,
                      double d[3]) {
  const double *K = pv->K, *R = pv->R;
  double yc = (y - K[5]) / K[4], xc = (x - K[2] - K[1] * yc) / K[0];
  for (int k = 0; k < 3; k++)
    d[k] = R[k] * xc + R[3 + k] * yc + R[6 + k];
  normalize(d);
}

/* Headlight Lambert: ambient 0.15 plus 0.85 |cos| of normal and ray. */
static void shade(const render_job *j, const struct RTCRayHit16 *rh, int i,
                  uint8_t *px) {
  unsigned prim = rh->hit.primID[i];
  const float *n = j->fn + 3 * (size_t)prim;
  double cosv = fabs(n[0] * rh->ray.dir_x[i] + n[1] * rh->ray.dir_y[i] +
                     n[2] * rh->ray.dir_z[i]);
  double lum = 0.15 + 0.85 * cosv, base[3] = {200, 200, 200};
  if (j->m->rgb) { /* barycentric: (1 - u - v) v0 + u v1 + v v2 */
    const int *f = j->m->f + 3 * (size_t)prim;
    double bu = rh->hit.u[i], bv = rh->hit.v[i], w[3] = {1 - bu - bv, bu, bv};
    for (int k = 0; k < 3; k++) {
      base[k] = 0;
      for (int c = 0; c < 3; c++)
        base[k] += w[c] * j->m->rgb[3 * (size_t)f[c] + k];
    }
  }
  for (int k = 0; k < 3; k++) {
    double v = base[k] * lum + 0.5;
    px[k] = (uint8_t)(v > 255 ? 255 : v);
  }
}

static void render_tile(const render_job *j, int x0, int y0,
                        const double C[3]) {
  const hc_preview_view *pv = j->pv;
  _Alignas(64) struct RTCRayHit16 rh;
  _Alignas(64) int valid[16];
  for (int i = 0; i < 16; i++) {
    int x = x0 + (i & 3), y = y0 + (i >> 2);
    double d[3];
    valid[i] = x < pv->width && y < pv->height ? -1 : 0;
    pixel_dir(pv, x, y, d);
    rh.ray.org_x[i] = (float)C[0];
    rh.ray.org_y[i] = (float)C[1];
    rh.ray.org_z[i] = (float)C[2];
    rh.ray.dir_x[i] = (float)d[0];
    rh.ray.dir_y[i] = (float)d[1];
    rh.ray.dir_z[i] = (float)d[2];
    rh.ray.tnear[i] = 0;
    rh.ray.tfar[i] = INFINITY;
    rh.ray.time[i] = 0;
    rh.ray.mask[i] = 0xffffffffu;
    rh.ray.id[i] = (unsigned)i;
    rh.ray.flags[i] = 0;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
  }
  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect16(valid, j->scene, &ctx, &rh);
  for (int i = 0; i < 16; i++) {
    if (!valid[i])
      continue;
    uint8_t *px = hc_image_px(j->out, x0 + (i & 3), y0 + (i >> 2));
    if (rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID)
      px[0] = px[1] = px[2] = HC_PREVIEW_BG;
    else
      shade(j, &rh, i, px);
  }
}

/* Threads take every PREVIEW_THREADS-th row of 4x4 tiles. */
static void *render_part(void *arg) {
  const render_job *j = arg;
  double C[3];
  hc_pose_center(j->pv->R, j->pv->t, C);
  int rows = (j->pv->height + 3) / 4;
  for (int ty = j->part; ty < rows; ty += PREVIEW_THREADS)
    for (int x = 0; x < j->pv->width; x += 4)
      render_tile(j, x, 4 * ty, C);
  return NULL;
}

static hc_status face_normals(const hc_mesh *m, float **out) {
  size_t nf = m->nf > 0 ? (size_t)m->nf : 1;
  float *fn = malloc(3 * nf * sizeof *fn);
  if (!fn)
    return hc_fail(HC_E_NOMEM, "preview: %d normals", m->nf);
  for (int i = 0; i < m->nf; i++) {
    const float *a = m->v + 3 * (size_t)m->f[3 * i];
    const float *b = m->v + 3 * (size_t)m->f[3 * i + 1];
    const float *c = m->v + 3 * (size_t)m->f[3 * i + 2];
    double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]}, n[3];
    cross(e1, e2, n);
    normalize(n);
    for (int k = 0; k < 3; k++)
      fn[3 * (size_t)i + k] = (float)n[k];
  }
  *out = fn;
  return HC_OK;
}

static hc_status check_view(const hc_preview_view *pv) {
  HC_TRY(check_size(pv->width, pv->height));
  if (!(fabs(pv->K[0]) > 0 && fabs(pv->K[4]) > 0))
    return hc_fail(HC_E_INVAL, "preview: singular K");
  return HC_OK;
}

hc_status hc_mesh_preview(const hc_mesh *m, const hc_preview_view *pv,
                          hc_image *out) {
  memset(out, 0, sizeof *out);
  HC_TRY(check_view(pv));
  for (int i = 0; i < 3 * m->nf; i++)
    if (m->f[i] < 0 || m->f[i] >= m->nv)
      return hc_fail(HC_E_INVAL, "preview: triangle %d: vertex %d of %d", i / 3,
                     m->f[i], m->nv);
  float *fn = NULL;
  HC_TRY(face_normals(m, &fn));
  RTCDevice dev = rtcNewDevice("threads=2");
  if (!dev) {
    free(fn);
    return hc_fail(HC_E_UNSUPPORTED, "Embree: cannot create a device");
  }
  RTCScene scene = NULL;
  hc_status s = hc_mesh_scene(dev, m, &scene);
  if (s == HC_OK) {
    s = hc_image_new(out, pv->width, pv->height, 3);
    if (s == HC_OK) {
      render_job jobs[PREVIEW_THREADS] = {0};
      for (int t = 0; t < PREVIEW_THREADS; t++)
        jobs[t] = (render_job){m, pv, scene, fn, out, t};
      hc_parallel(render_part, jobs, sizeof *jobs, PREVIEW_THREADS);
    }
    rtcReleaseScene(scene);
  }
  rtcReleaseDevice(dev);
  free(fn);
  return s;
}
