/* Embree scenes over hc_prim solids: one user geometry whose callbacks run
 * the exact analytic intersections of prim.c, queried with 16-wide packets
 * (coherent primary rays, shadow rays) or single rays. */
#ifndef HC_SYNTH_SCENE_H
#define HC_SYNTH_SCENE_H

#include <embree3/rtcore.h>

#include "../core/status.h"
#include "prim.h"

typedef struct hc_rt {
  RTCDevice dev;
} hc_rt;

hc_status hc_rt_init(hc_rt *rt);
void hc_rt_release(hc_rt *rt);

/* A committed scene over n solids (the array must outlive the scene). An
 * empty scene (n == 0) answers every query with a miss. */
typedef struct hc_rt_scene {
  RTCScene scene; /* NULL when empty */
  const hc_prim *prims;
  int n;
} hc_rt_scene;

hc_status hc_rt_scene_build(hc_rt *rt, hc_rt_scene *s, const hc_prim *prims,
                            int n);
void hc_rt_scene_release(hc_rt_scene *s);

/* Sets lane i of a packet (unit or scaled direction, [tnear, tfar]). */
void hc_ray16_set(struct RTCRayHit16 *rh, int i, const float o[3],
                  const float d[3], float tnear, float tfar);
/* Nearest hits for the lanes with valid[i] = -1; a hit lane has
 * hit.geomID != RTC_INVALID_GEOMETRY_ID, tfar its distance, primID its
 * solid and Ng its unit normal. */
void hc_rt_intersect16(const hc_rt_scene *s, const int valid[16],
                       struct RTCRayHit16 *rh, int coherent);
/* Occlusion: a blocked lane gets ray.tfar = -inf. */
void hc_rt_occluded16(const hc_rt_scene *s, const int valid[16],
                      struct RTCRay16 *r);
/* Single shadow ray: 1 when something lies on o + t d, t in (tnear, tfar). */
int hc_rt_occluded1(const hc_rt_scene *s, const float o[3], const float d[3],
                    float tnear, float tfar);

#endif
