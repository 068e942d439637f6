/* Ground truth of the actor's volume: an occupancy grid and a mesh.
 *
 * Occupancy file (.occ): an ASCII header of three lines, then the voxels.
 *   HCOCC 1
 *   <nx> <ny> <nz>
 *   <ox> <oy> <oz> <voxel>
 *   nx*ny*nz bytes, x fastest, then y, then z: 1 inside, 0 outside.
 * Voxel (i, j, k) is the cube [o + (i, j, k) v, o + (i+1, j+1, k+1) v] in
 * world metres (z up); it is inside when its centre lies in a solid. The
 * header ends at the third newline; the bytes follow directly.
 *
 * Mesh (.ply): binary little-endian PLY, float x y z vertices, triangle
 * faces (uchar count, int indices), the solids tessellated one by one
 * (closed, overlapping where the body parts overlap), vertices on the true
 * surfaces; at 24 segments the flat facets lie within 0.9 % of a radius
 * inside the exact solids. */
#ifndef HC_SYNTH_TRUTH_H
#define HC_SYNTH_TRUTH_H

#include <stdint.h>
#include <stdio.h>

#include "../core/status.h"
#include "prim.h"

typedef struct hc_occ {
  int nx, ny, nz;
  double origin[3], voxel;
  uint8_t *v;
} hc_occ;

/* Grid over the solids' bounds (plus one voxel each side), its origin on
 * a multiple of voxel. */
hc_status hc_occ_build(hc_occ *g, const hc_prim *p, int n, double voxel);
/* The size and origin hc_occ_build would give, and its refusal of too
 * many voxels, without building (checked before a take is written). */
hc_status hc_occ_dims(const hc_prim *p, int n, double voxel, int dim[3],
                      double origin[3]);
hc_status hc_occ_write(const hc_occ *g, const char *path);
/* Reads and checks a file written by hc_occ_write: each of nx ny nz 1 or
 * more (at most 512 Mi voxels), origin finite, voxel 1e-6..1e3 m, the
 * grid within 1e6 m, exactly nx*ny*nz bytes of 0 or 1 after the header
 * (the file size is checked before allocating). HC_E_FORMAT otherwise. */
hc_status hc_occ_read(hc_occ *g, const char *path);
void hc_occ_release(hc_occ *g);
/* Occupancy at a world point (0 outside the grid). */
int hc_occ_at_point(const hc_occ *g, const double x[3]);

/* Binary PLY of the tessellated solids (segments around, >= 6). */
hc_status hc_mesh_write_ply(const char *path, const hc_prim *p, int n,
                            int segments);

/* Closes a truth file written with stdio: HC_E_IO when a write or the
 * close failed (the stream's error flag included), and then a regular
 * file at path is removed rather than left truncated. */
hc_status hc_truth_close(FILE *f, const char *path);

#endif
