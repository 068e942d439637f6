/* Camera models: pinhole with OpenCV's radial (k1, k2) and tangential
 * (p1, p2) distortion, and the equirectangular (spherical 360°) camera.
 *
 * World frame: metres, right-handed, z up, the ground is z = 0.
 * Both models keep R, t world-to-camera: X_cam = R X_world + t, so the
 * centre is C = -R^T t (DESIGN.md "Formats", rig files).
 *
 * Pinhole camera frame: OpenCV's (x right, y down, z forward). Pixel
 * coordinates follow OpenCV too: pixel (i, j) has its centre at u = i,
 * v = j, so the values agree with cv::projectPoints for the same K and
 * distortion.
 *
 * Equirectangular camera frame: x, y horizontal, z up (the camera's own
 * "up"; R = I for a levelled camera). Continuous pixel coordinates x in
 * [0, W), y in [0, H); pixel (i, j) covers [i, i+1) x [j, j+1), its centre
 * is (i + 0.5, j + 0.5). DESIGN.md "Spherical camera geometry":
 *   polar angle from the nadir  alpha = pi (H - y) / H   (y = 0: zenith)
 *   azimuth                     theta = 2 pi (W - x) / W
 *   direction d = (sin alpha cos theta, sin alpha sin theta, -cos alpha)
 * theta is measured from +x towards +y; it falls as x grows, so the image
 * is seen from inside, not mirrored. */
#ifndef HC_GEOM_CAMERA_H
#define HC_GEOM_CAMERA_H

#include "../core/status.h"

typedef struct hc_pinhole {
  int width, height;
  double fx, fy, cx, cy;
  double k1, k2, p1, p2; /* OpenCV order; k3 = 0 */
  double R[9];           /* world to camera, row major */
  double t[3];
} hc_pinhole;

typedef struct hc_equirect {
  int width, height;
  double R[9]; /* world to camera, row major */
  double t[3];
  double height_m; /* camera height above the ground (rig "height") */
} hc_equirect;

/* Fills R, t so that the camera sits at eye and looks at target with the
 * image "up" towards world_up. Fails when eye == target or the view is
 * parallel to world_up. */
hc_status hc_pose_look_at(double R[9], double t[3], const double eye[3],
                          const double target[3], const double world_up[3]);
/* X_cam = R X + t, and back. */
void hc_pose_to_cam(const double R[9], const double t[3], const double X[3],
                    double Xc[3]);
void hc_pose_to_world(const double R[9], const double t[3], const double Xc[3],
                      double X[3]);
/* C = -R^T t. */
void hc_pose_center(const double R[9], const double t[3], double C[3]);

/* Normalised image coordinates -> distorted ones (OpenCV's model). */
void hc_pinhole_distort(const hc_pinhole *c, double x, double y, double *xd,
                        double *yd);
/* Inverse of hc_pinhole_distort by Newton's method; HC_E_INVAL when it does
 * not converge (distortion that folds over within the image). */
hc_status hc_pinhole_undistort(const hc_pinhole *c, double xd, double yd,
                               double *x, double *y);
/* World point -> pixel (u, v). Returns 0 for points behind the camera
 * (z_cam <= 0), 1 otherwise; u, v may lie outside the image. */
int hc_pinhole_project(const hc_pinhole *c, const double X[3], double *u,
                       double *v);
/* Pixel -> unit ray direction in world coordinates (from the centre). */
hc_status hc_pinhole_unproject(const hc_pinhole *c, double u, double v,
                               double dir[3]);

/* Continuous pixel (x, y) -> unit world direction. */
void hc_equirect_ray(const hc_equirect *c, double x, double y, double dir[3]);
/* World direction (any length > 0) -> continuous pixel, x in [0, W),
 * y in [0, H]. */
void hc_equirect_pixel(const hc_equirect *c, const double dir[3], double *x,
                       double *y);
/* World point -> pixel, as seen from the camera centre. Returns 0 when the
 * point coincides with the centre. */
int hc_equirect_project(const hc_equirect *c, const double X[3], double *x,
                        double *y);

#endif
