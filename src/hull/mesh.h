/* Triangle meshes: float vertices, int triangles (counter-clockwise seen
 * from outside), optional per-vertex RGB; PLY (binary) and OBJ writers. */
#ifndef HC_HULL_MESH_H
#define HC_HULL_MESH_H

#include <stdint.h>

#include "../core/status.h"

typedef struct hc_mesh {
  float *v;     /* 3 per vertex */
  int *f;       /* 3 per triangle */
  uint8_t *rgb; /* 3 per vertex, or NULL */
  int nv, nf, cap_v, cap_f;
} hc_mesh;

hc_status hc_mesh_add_vertex(hc_mesh *m, double x, double y, double z,
                             int *index);
hc_status hc_mesh_add_face(hc_mesh *m, int a, int b, int c);
void hc_mesh_release(hc_mesh *m);

/* Binary little-endian PLY: float x y z [uchar red green blue], faces as
 * uchar count + int indices (the layout of src/synth/truth.h). */
hc_status hc_mesh_save_ply(const hc_mesh *m, const char *path);
hc_status hc_mesh_save_obj(const hc_mesh *m, const char *path);
/* Reads binary little-endian or ASCII PLY with float/double x y z and
 * triangle (or polygon: fanned) faces. */
hc_status hc_mesh_load_ply(hc_mesh *m, const char *path);

/* Signed volume (positive for outward-facing triangles). */
double hc_mesh_volume(const hc_mesh *m);
/* Every directed edge used once and its reverse once: closed (watertight)
 * and consistently oriented. Returns the number of bad edges (0 = good);
 * -1 on allocation failure. */
long hc_mesh_check_closed(const hc_mesh *m);

#endif
