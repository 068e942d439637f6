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

static void intersect_cb(const struct RTCIntersectFunctionNArguments *args) {
  const hc_prim *p = (const hc_prim *)args->geometryUserPtr + args->primID;
  unsigned N = args->N;
  float *ray = (float *)args->rayhit, *hit = ray + 12 * N;
  /* Embree's RTCRayHitN is an SoA block of 32-bit lanes; the id fields
   * (primID, geomID, instID) are unsigned lanes of the same block. */
  // cppcheck-suppress invalidPointerCast
  unsigned *hitu = (unsigned *)hit;
  for (unsigned i = 0; i < N; i++) {
    if (!args->valid[i])
      continue;
    float o[3], d[3], t, n[3];
    ray_lane(ray, N, i, o, d);
    if (!hc_prim_intersect(p, o, d, ray[3 * N + i], ray[8 * N + i], &t, n))
      continue;
    ray[8 * N + i] = t;
    for (int k = 0; k < 3; k++)
      hit[k * N + i] = n[k];
    hit[3 * N + i] = hit[4 * N + i] = 0;
    hitu[5 * N + i] = args->primID;
    hitu[6 * N + i] = args->geomID;
    hitu[7 * N + i] = args->context->instID[0];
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
