/* A mesh as an Embree scene of one triangle geometry, shared by the
 * preview renderer and vertex colouring (visibility rays). */
#ifndef HC_HULL_MESH_EMBREE_H
#define HC_HULL_MESH_EMBREE_H

#include <embree3/rtcore.h>

#include "mesh.h"

/* A committed scene (empty for a mesh without triangles); release it with
 * rtcReleaseScene. */
hc_status hc_mesh_scene(RTCDevice dev, const hc_mesh *m, RTCScene *out);

#endif
