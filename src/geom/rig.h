/* Rig files: OpenCV FileStorage YAML (DESIGN.md "Formats"). Only the writer
 * lives here; the reader goes through OpenCV.
 *
 *   %YAML:1.0
 *   ---
 *   camera_count: 2
 *   cameras:
 *      -
 *         id: 0
 *         model: pinhole            # or equirectangular
 *         image_width: 1920
 *         image_height: 1080
 *         K: !!opencv-matrix        # 3x3, d; identity for equirectangular
 *         distortion: !!opencv-matrix   # 1x5 k1 k2 p1 p2 k3 (k3 = 0)
 *         R: !!opencv-matrix        # 3x3 world to camera
 *         t: !!opencv-matrix        # 3x1, X_cam = R X + t, metres
 *         height: 1.6               # equirectangular only: metres above ground
 *
 * World frame: metres, z up, ground z = 0 (src/geom/camera.h). */
#ifndef HC_GEOM_RIG_H
#define HC_GEOM_RIG_H

#include "../core/status.h"
#include "camera.h"

typedef enum { HC_CAM_PINHOLE, HC_CAM_EQUIRECT } hc_cam_model;

typedef struct hc_rig_camera {
  int id;
  hc_cam_model model;
  int width, height;
  double K[9];
  double dist[5];
  double R[9], t[3];
  double height_m; /* equirectangular only */
} hc_rig_camera;

void hc_rig_from_pinhole(hc_rig_camera *rc, int id, const hc_pinhole *c);
void hc_rig_from_equirect(hc_rig_camera *rc, int id, const hc_equirect *c);

/* Writes n cameras to path; HC_E_IO names the file on failure. */
hc_status hc_rig_write(const char *path, const hc_rig_camera *cams, int n);

#endif
