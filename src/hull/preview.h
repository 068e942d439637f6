/* A picture of a mesh for a person to look at (hullcast-fuse --preview):
 * Embree triangles, 4x4-pixel packets of primary rays (rtcIntersect16) on
 * two threads, Lambert shading with a headlight (the light sits at the
 * eye: brightness is |cos| of the angle between the face normal and the
 * viewing ray), vertex colours where the mesh has them, dark grey
 * background. The camera is an ideal pinhole: a rig camera's K, R, t
 * (distortion ignored: the preview is a picture, not a measurement;
 * hullcast-hullcheck measures) or an orbit around the mesh. */
#ifndef HC_HULL_PREVIEW_H
#define HC_HULL_PREVIEW_H

#include "../core/image.h"
#include "../geom/rig.h"
#include "mesh.h"

enum { HC_PREVIEW_BG = 48 }; /* background grey level */

typedef struct hc_preview_view {
  int width, height; /* output size */
  double K[9];       /* pinhole intrinsics at that size, pixel centres at
                        integers (OpenCV) */
  double R[9], t[3]; /* world to camera: X_cam = R X + t */
} hc_preview_view;

/* Rig camera rc (pinhole) scaled to w x h (w, h <= 0: its own size). */
hc_status hc_preview_from_rig(hc_preview_view *pv, const hc_rig_camera *rc,
                              int w, int h);
/* A camera circling the centre of m's bounding box: azimuth (degrees)
 * around `up` counted from `front` (both world vectors; NULL: +z and +x),
 * elevation (degrees) above the plane normal to up, far enough that the
 * bounding sphere fills most of a 40 degree vertical field of view. */
hc_status hc_preview_orbit(hc_preview_view *pv, const hc_mesh *m,
                           const double up[3], const double front[3],
                           double azimuth_deg, double elevation_deg, int w,
                           int h);
/* Orbit for a rig: up is the cameras' mean image-up direction (-y of each
 * camera, in world), azimuth 0 looks from the first camera's side. */
hc_status hc_preview_orbit_rig(hc_preview_view *pv, const hc_mesh *m,
                               const hc_rig_camera *cams, int n,
                               double azimuth_deg, int w, int h);

/* Renders m into out (allocated here: RGB, pv->width x pv->height). */
hc_status hc_mesh_preview(const hc_mesh *m, const hc_preview_view *pv,
                          hc_image *out);

#endif
