#include "mesh_embree.h"

#include <string.h>

/* The mesh as one Embree triangle geometry (buffers padded by Embree). */
hc_status hc_mesh_scene(RTCDevice dev, const hc_mesh *m, RTCScene *out) {
  RTCScene scene = rtcNewScene(dev);
  if (m->nf > 0) {
    RTCGeometry geo = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *vb = rtcSetNewGeometryBuffer(geo, RTC_BUFFER_TYPE_VERTEX, 0,
                                        RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                        (size_t)m->nv);
    unsigned *ib =
        rtcSetNewGeometryBuffer(geo, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(unsigned), (size_t)m->nf);
    if (!vb || !ib) {
      rtcReleaseGeometry(geo);
      rtcReleaseScene(scene);
      return hc_fail(HC_E_NOMEM, "Embree buffers for %d triangles", m->nf);
    }
    memcpy(vb, m->v, (size_t)m->nv * 3 * sizeof(float));
    memcpy(ib, m->f, (size_t)m->nf * 3 * sizeof(unsigned));
    rtcCommitGeometry(geo);
    rtcAttachGeometry(scene, geo);
    rtcReleaseGeometry(geo);
  }
  rtcCommitScene(scene);
  *out = scene;
  return HC_OK;
}
