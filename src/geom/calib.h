/* Calibration converters: what the data sets ship -> rig cameras.
 *   tsinghua   CalibParams*.txt: per camera its index, K (3x3), k1 k2,
 *              [R|t] (3x4, world to camera); its pixel centres sit at
 *              i + 0.5, so cx and cy move by -0.5 to OpenCV's i
 *   middlebury *_par.txt: a count alone on line 1, then exactly that many
 *              "name k11..k33 r11..r33 t1 t2 t3" lines (blank lines
 *              skipped; anything else is refused at its line)
 *   nerf       transforms_*.json: camera_angle_x and per frame a 4x4
 *              camera-to-world matrix in OpenGL axes (x right, y up,
 *              z backwards), turned into OpenCV's (y down, z forward)
 *   pmatrix    plain 3x4 projection matrices (12 numbers each, any
 *              layout), decomposed P = K [R | t] by RQ
 * Image sizes are not in these files: the caller passes them (or reads
 * them from the images). */
#ifndef HC_GEOM_CALIB_H
#define HC_GEOM_CALIB_H

#include "rig.h"

typedef enum {
  HC_CALIB_TSINGHUA,
  HC_CALIB_MIDDLEBURY,
  HC_CALIB_NERF,
  HC_CALIB_PMATRIX
} hc_calib_format;

/* "tsinghua" ... -> format; -1 when unknown. */
int hc_calib_parse_format(const char *name);

/* Parses path into *cams (malloc'd), *n cameras, each width x height
 * (which may be 0 when unknown; the caller fills them in). names, when
 * not NULL, receives a malloc'd array of n 256-byte image names (empty
 * where the format has none). */
hc_status hc_calib_read(hc_calib_format f, const char *path,
                        hc_rig_camera **cams, int *n, char **names);

/* P (3x4, row major) = K [R | t]: K upper triangular with positive
 * diagonal and K[2][2] = 1, R a rotation. */
hc_status hc_calib_decompose_p(const double P[12], double K[9], double R[9],
                               double t[3]);

/* Sets a parsed camera's image size; for nerf also the intrinsics, which
 * need the width: fx = fy = W / (2 tan(angle_x / 2)), principal point at
 * the centre as in NeRF's own ray code. */
void hc_calib_set_size(hc_calib_format f, hc_rig_camera *c, int width,
                       int height);

#endif
