#include "scene.h"

#include <math.h>
#include <string.h>

hc_status hc_rt_init(hc_rt *rt) {
  /* Scenes hold a few dozen solids: Embree's own build threads would only
   * add start-up cost; rendering threads are ours. */
  rt->dev = rtcNewDevice("threads=1");
  if (!rt->dev)
    return hc_fail(HC_E_UNSUPPORTED, "embree: cannot create a device (%d)",
                   (int)rtcGetDeviceError(NULL));
  return HC_OK;
}

void hc_rt_release(hc_rt *rt) {
  if (rt->dev)
    rtcReleaseDevice(rt->dev);
  rt->dev = NULL;
}

static void bounds_cb(const struct RTCBoundsFunctionArguments *args) {
  const hc_prim *p = (const hc_prim *)args->geometryUserPtr + args->primID;
  float lo[3], hi[3];
  hc_prim_bounds(p, lo, hi);
  struct RTCBounds *b = args->bounds_o;
  b->lower_x = lo[0];
  b->lower_y = lo[1];
  b->lower_z = lo[2];
  b->upper_x = hi[0];
  b->upper_y = hi[1];
  b->upper_z = hi[2];
}

/* Packets of runtime size N in Embree's SOA layout (rtcore_ray.h): ray
 * fields org xyz, tnear, dir xyz, time, tfar, mask, id, flags; then the hit:
 * Ng xyz, u, v, primID, geomID, instID. The C API has no accessors. */
static void ray_lane(const float *ray, unsigned N, unsigned i, float o[3],
                     float d[3]) {
  for (int k = 0; k < 3; k++) {
    o[k] = ray[k * N + i];
    d[k] = ray[(4 + k) * N + i];
  }
}

/* Lane i of the packet hits p at t with normal n. */
static void hit_lane(const struct RTCIntersectFunctionNArguments *args,
                     unsigned i, float t, const float n[3]) {
  unsigned N = args->N;
  float *ray = (float *)args->rayhit, *hit = ray + 12 * N;
  /* Embree's RTCRayHitN is an SoA block of 32-bit lanes; the id fields
   * (primID, geomID, instID) are unsigned lanes of the same block. */
  // cppcheck-suppress invalidPointerCast
  unsigned *hitu = (unsigned *)hit;
  ray[8 * N + i] = t;
  for (int k = 0; k < 3; k++)
    hit[k * N + i] = n[k];
  hit[3 * N + i] = hit[4 * N + i] = 0;
  hitu[5 * N + i] = args->primID;
  hitu[6 * N + i] = args->geomID;
  hitu[7 * N + i] = args->context->instID[0];
}

/* The first valid lane in *i0, and 1 when every valid lane starts at its
 * origin, bit for bit (a camera's primary rays). */
static int one_origin(const struct RTCIntersectFunctionNArguments *args,
                      unsigned *i0) {
  const float *ray = (const float *)args->rayhit;
  unsigned N = args->N, first = N;
  for (unsigned i = 0; i < N; i++) {
    if (!args->valid[i])
      continue;
    if (first == N)
      first = i;
    for (unsigned k = 0; k < 3; k++)
      if (memcmp(&ray[k * N + i], &ray[k * N + first], sizeof(float)))
        return 0;
  }
  *i0 = first;
  return first < N;
}

/* Lanes k..k+3 from q's origin, 4 at a time (hc_occ_hit4 gives
 * hc_prim_intersect's distances); an invalid lane takes lane i0's ray and
 * its answer is dropped. */
static void intersect4(const struct RTCIntersectFunctionNArguments *args,
                       const hc_occ_origin *q, unsigned k, unsigned i0) {
  const float *ray = (const float *)args->rayhit;
  unsigned N = args->N;
  float d[3][4], tmin[4], tmax[4], t[4];
  int live = 0;
  for (unsigned j = 0; j < 4; j++) {
    unsigned i = args->valid[k + j] ? k + j : i0;
    live |= (args->valid[k + j] != 0) << j;
    for (int c = 0; c < 3; c++)
      d[c][j] = ray[(4 + c) * N + i];
    tmin[j] = ray[3 * N + i];
    tmax[j] = ray[8 * N + i];
  }
  if (!live)
    return;
  for (int bits = hc_occ_hit4(q, (const float(*)[4])d, tmin, tmax, t) & live;
       bits; bits &= bits - 1) {
    unsigned j = (unsigned)__builtin_ctz((unsigned)bits);
    float dj[3] = {d[0][j], d[1][j], d[2][j]}, n[3];
    hc_prim_normal(q->p, q->o, dj, t[j], n);
    hit_lane(args, k + j, t[j], n);
  }
}

static void intersect_cb(const struct RTCIntersectFunctionNArguments *args) {
  const hc_prim *p = (const hc_prim *)args->geometryUserPtr + args->primID;
  unsigned N = args->N, i0;
  float *ray = (float *)args->rayhit;
  if (N % 4 == 0 && p->type != HC_PRIM_BOX && one_origin(args, &i0)) {
    float o[3], d[3];
    hc_occ_origin q;
    ray_lane(ray, N, i0, o, d);
    hc_occ_origin_init(&q, p, o);
    for (unsigned k = 0; k < N; k += 4)
      intersect4(args, &q, k, i0);
    return;
  }
  for (unsigned i = 0; i < N; i++) {
    if (!args->valid[i])
      continue;
    float o[3], d[3], t, n[3];
    ray_lane(ray, N, i, o, d);
    if (hc_prim_intersect(p, o, d, ray[3 * N + i], ray[8 * N + i], &t, n))
      hit_lane(args, i, t, n);
  }
}

static void occluded_cb(const struct RTCOccludedFunctionNArguments *args) {
  const hc_prim *p = (const hc_prim *)args->geometryUserPtr + args->primID;
  unsigned N = args->N;
  float *ray = (float *)args->ray;
  for (unsigned i = 0; i < N; i++) {
    float o[3], d[3];
    if (!args->valid[i])
      continue;
    ray_lane(ray, N, i, o, d);
    if (hc_prim_occludes(p, o, d, ray[3 * N + i], ray[8 * N + i]))
      ray[8 * N + i] = -INFINITY;
  }
}

hc_status hc_rt_scene_build(hc_rt *rt, hc_rt_scene *s, const hc_prim *prims,
                            int n) {
  memset(s, 0, sizeof *s);
  s->prims = prims;
  s->n = n;
  if (n <= 0)
    return HC_OK;
  RTCScene sc = rtcNewScene(rt->dev);
  RTCGeometry g = rtcNewGeometry(rt->dev, RTC_GEOMETRY_TYPE_USER);
  if (!sc || !g) {
    if (sc)
      rtcReleaseScene(sc);
    return hc_fail(HC_E_NOMEM, "embree: cannot create a scene");
  }
  rtcSetGeometryUserPrimitiveCount(g, (unsigned)n);
  rtcSetGeometryUserData(g, (void *)prims);
  rtcSetGeometryBoundsFunction(g, bounds_cb, NULL);
  rtcSetGeometryIntersectFunction(g, intersect_cb);
  rtcSetGeometryOccludedFunction(g, occluded_cb);
  rtcCommitGeometry(g);
  rtcAttachGeometry(sc, g);
  rtcReleaseGeometry(g);
  rtcSetSceneBuildQuality(sc, RTC_BUILD_QUALITY_LOW);
  rtcCommitScene(sc);
  enum RTCError e = rtcGetDeviceError(rt->dev);
  if (e != RTC_ERROR_NONE) {
    rtcReleaseScene(sc);
    return hc_fail(HC_E_UNSUPPORTED, "embree: scene build failed (%d)", (int)e);
  }
  s->scene = sc;
  return HC_OK;
}

void hc_rt_scene_release(hc_rt_scene *s) {
  if (s->scene)
    rtcReleaseScene(s->scene);
  memset(s, 0, sizeof *s);
}

void hc_ray16_set(struct RTCRayHit16 *rh, int i, const float o[3],
                  const float d[3], float tnear, float tfar) {
  rh->ray.org_x[i] = o[0];
  rh->ray.org_y[i] = o[1];
  rh->ray.org_z[i] = o[2];
  rh->ray.dir_x[i] = d[0];
  rh->ray.dir_y[i] = d[1];
  rh->ray.dir_z[i] = d[2];
  rh->ray.tnear[i] = tnear;
  rh->ray.tfar[i] = tfar;
  rh->ray.time[i] = 0;
  rh->ray.mask[i] = 0xffffffffu;
  rh->ray.id[i] = (unsigned)i;
  rh->ray.flags[i] = 0;
  rh->hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
  rh->hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
}

void hc_rt_intersect16(const hc_rt_scene *s, const int valid[16],
                       struct RTCRayHit16 *rh, int coherent) {
  if (!s->scene)
    return;
  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT
                       : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  rtcIntersect16(valid, s->scene, &ctx, rh);
}

void hc_rt_occluded16(const hc_rt_scene *s, const int valid[16],
                      struct RTCRay16 *r) {
  if (!s->scene)
    return;
  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcOccluded16(valid, s->scene, &ctx, r);
}

int hc_rt_occluded1(const hc_rt_scene *s, const float o[3], const float d[3],
                    float tnear, float tfar) {
  if (!s->scene)
    return 0;
  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  struct RTCRay r = {o[0], o[1], o[2], tnear,       d[0], d[1],
                     d[2], 0,    tfar, 0xffffffffu, 0,    0};
  rtcOccluded1(s->scene, &ctx, &r);
  return r.tfar < 0;
}
