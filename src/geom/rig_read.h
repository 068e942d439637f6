/* Rig files, reading side: cv::FileStorage parsing (through the shim) plus
 * the geometric checks a reconstruction relies on. */
#ifndef HC_GEOM_RIG_READ_H
#define HC_GEOM_RIG_READ_H

#include "../core/status.h"
#include "rig.h"

/* Largest distortion coefficient (in size) a rig may hold. */
#define HC_RIG_MAX_DISTORTION 1e6

/* Checks one camera: positive image size, K finite with K[2][*] = (0,0,1)
 * and non-singular (fx, fy well above zero), distortion finite and at most
 * HC_RIG_MAX_DISTORTION in size, R orthonormal with det +1 (to 1e-4: data
 * sets print R to 6 decimals), t finite. HC_E_FORMAT names the camera id
 * and the field. */
hc_status hc_rig_validate(const hc_rig_camera *c);
/* Reads path and validates every camera; duplicate ids are rejected.
 * *cams is malloc'd (free() it). */
hc_status hc_rig_load(const char *path, hc_rig_camera **cams, int *n);

#endif
