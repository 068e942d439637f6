#include "rig_read.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "../shim/opencv_shim.h"

static int all_finite(const double *v, int n) {
  for (int i = 0; i < n; i++)
    if (!isfinite(v[i]))
      return 0;
  return 1;
}

static hc_status check_K(const hc_rig_camera *c) {
  const double *K = c->K;
  if (!all_finite(K, 9))
    return hc_fail(HC_E_FORMAT, "camera %d: field 'K' not finite", c->id);
  if (K[3] != 0 || K[6] != 0 || K[7] != 0 || K[8] != 1)
    return hc_fail(HC_E_FORMAT,
                   "camera %d: field 'K' last row must be 0 0 1 "
                   "and K[1][0] = 0",
                   c->id);
  /* det K = fx fy for an upper-triangular K: singular when either is ~0. */
  if (!(K[0] > 1e-9) || !(K[4] > 1e-9))
    return hc_fail(HC_E_FORMAT,
                   "camera %d: field 'K' singular or with "
                   "non-positive focal length (fx %g, fy %g)",
                   c->id, K[0], K[4]);
  return HC_OK;
}

static hc_status check_R(const hc_rig_camera *c) {
  const double *R = c->R;
  if (!all_finite(R, 9))
    return hc_fail(HC_E_FORMAT, "camera %d: field 'R' not finite", c->id);
  double worst = 0; /* max |R R^T - I| */
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double d = R[3 * i] * R[3 * j] + R[3 * i + 1] * R[3 * j + 1] +
                 R[3 * i + 2] * R[3 * j + 2] - (i == j);
      worst = fmax(worst, fabs(d));
    }
  double det = R[0] * (R[4] * R[8] - R[5] * R[7]) -
               R[1] * (R[3] * R[8] - R[5] * R[6]) +
               R[2] * (R[3] * R[7] - R[4] * R[6]);
  if (worst > 1e-4 || !(det > 0))
    return hc_fail(HC_E_FORMAT,
                   "camera %d: field 'R' not a rotation "
                   "(|R R^T - I| = %.3g, det %.6g)",
                   c->id, worst, det);
  return HC_OK;
}

hc_status hc_rig_validate(const hc_rig_camera *c) {
  if (c->width < 1 || c->height < 1 || c->width > 65536 || c->height > 65536)
    return hc_fail(HC_E_FORMAT,
                   "camera %d: field 'image_width'/'image_height' "
                   "out of range (%dx%d)",
                   c->id, c->width, c->height);
  if (c->model != HC_CAM_PINHOLE && c->model != HC_CAM_EQUIRECT)
    return hc_fail(HC_E_FORMAT, "camera %d: field 'model' unknown", c->id);
  if (c->model == HC_CAM_PINHOLE)
    HC_TRY(check_K(c));
  if (!all_finite(c->dist, 5))
    return hc_fail(HC_E_FORMAT, "camera %d: field 'distortion' not finite",
                   c->id);
  /* Real lenses stay far below this; beyond it the fold search's
   * polynomial overflows (a fold at 0: a camera that never votes). */
  for (int i = 0; i < 5; i++)
    if (fabs(c->dist[i]) > HC_RIG_MAX_DISTORTION)
      return hc_fail(HC_E_FORMAT,
                     "camera %d: field 'distortion' coefficient %d is %g "
                     "(at most %g in size)",
                     c->id, i, c->dist[i], HC_RIG_MAX_DISTORTION);
  HC_TRY(check_R(c));
  if (!all_finite(c->t, 3))
    return hc_fail(HC_E_FORMAT, "camera %d: field 't' not finite", c->id);
  return HC_OK;
}

hc_status hc_rig_load(const char *path, hc_rig_camera **cams, int *n) {
  HC_TRY(hc_rig_read_raw(path, cams, n));
  for (int i = 0; i < *n; i++) {
    hc_status s = hc_rig_validate(&(*cams)[i]);
    for (int j = 0; s == HC_OK && j < i; j++)
      if ((*cams)[j].id == (*cams)[i].id)
        s = hc_fail(HC_E_FORMAT, "camera %d: field 'id' used twice",
                    (*cams)[i].id);
    if (s != HC_OK) {
      char msg[512];
      snprintf(msg, sizeof msg, "%s", hc_last_error());
      free(*cams);
      *cams = NULL;
      *n = 0;
      return hc_fail(s, "%s: %s", path, msg);
    }
  }
  return HC_OK;
}
