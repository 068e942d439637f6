/* A camera as the hull sees it: full K (skew allowed: Tsinghua's has it),
 * OpenCV distortion k1 k2 p1 p2 k3, world-to-camera R, t, and its mask.
 *
 * Voting policy for cameras that do not see a region (issue 5): a camera
 * votes only where a point lies in front of it and projects inside its
 * image (pixel centres at integers, OpenCV); there it votes "inside" when
 * the mask pixel is 255 (CDnet foreground; 50 shadow counts as
 * background). Everywhere else it does not vote, i.e. it keeps the point.
 * A point that no camera sees is therefore kept: give a bounding box
 * inside the common view, or let hc_hull_common_view derive one. */
#ifndef HC_HULL_VIEW_H
#define HC_HULL_VIEW_H

#include "../core/image.h"
#include "../geom/rig.h"

typedef struct hc_view {
  int id, width, height;
  double K[9], dist[5];
  double R[9], t[3], C[3];
  double fold_r2;       /* x^2 + y^2 where the radial distortion folds over
                           (hc_view_fold_r2; 0: not set, found per call) */
  const hc_image *mask; /* 1 channel, width x height; NULL: no silhouette */
} hc_view;

/* Pinhole rig cameras only (equirectangular: HC_E_UNSUPPORTED). */
hc_status hc_view_from_rig(hc_view *v, const hc_rig_camera *rc,
                           const hc_image *mask);
/* Normalised undistorted (x, y) -> pixel (u, v). */
void hc_view_to_pixel(const hc_view *v, double x, double y, double *u,
                      double *pv);
/* Squared normalised radius where r (1 + k1 r^2 + k2 r^4 + k3 r^6) stops
 * growing: the first root of its derivative, exactly (INFINITY: never
 * within 89.99 degrees; 0 for a non-finite k); k is OpenCV's k1 k2 p1 p2
 * k3. */
double hc_view_fold_r2(const double *k);
/* World point -> pixel; 0 when the point is not in front (z_cam <= 0),
 * lies beyond the radial fold, or where the full distortion (tangential
 * too) turns over (outside the lens's view: no vote). */
int hc_view_project(const hc_view *v, const double X[3], double *u, double *pv);
/* Pixel -> normalised undistorted coordinates (Newton on the distortion),
 * a point hc_view_project accepts. A pixel beyond the image of the radial
 * fold (hc_view_fold_r2) is first moved in radially to just inside it;
 * one that still does not invert (tangential terms bend the fold's
 * image) moves in towards the principal point to the farthest one that
 * does: what lies out there is outside the lens's view. HC_E_INVAL where
 * not even half way out inverts. */
hc_status hc_view_undistort(const hc_view *v, double u, double pv, double *x,
                            double *y);
/* 1: kept (inside the silhouette, or no vote), 0: carved away. */
int hc_view_vote(const hc_view *v, const double X[3]);

#endif
