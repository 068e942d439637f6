/* Triangle meshes: float vertices, int triangles (counter-clockwise seen
 * from outside), optional per-vertex RGB; PLY (binary) and OBJ writers. */
#ifndef HC_HULL_MESH_H
#define HC_HULL_MESH_H

#include <stddef.h>
#include <stdint.h>

#include "../core/status.h"

typedef struct hc_mesh {
  float *v;     /* 3 per vertex */
  int *f;       /* 3 per triangle */
  uint8_t *rgb; /* 3 per vertex, or NULL */
  int nv, nf, cap_v, cap_f;
} hc_mesh;

/* Room for one more vertex / triangle (the slow path of the adders). */
hc_status hc_mesh_grow_vertices(hc_mesh *m);
hc_status hc_mesh_grow_faces(hc_mesh *m);

/* Inline: marching cubes adds about 150k triangles per frame at grid
 * 256, and a call per triangle was a tenth of the meshing. */
static inline hc_status hc_mesh_add_vertex(hc_mesh *m, double x, double y,
                                           double z, int *index) {
  if (m->nv >= m->cap_v && hc_mesh_grow_vertices(m) != HC_OK)
    return HC_E_NOMEM;
  float *p = m->v + 3 * (size_t)m->nv;
  p[0] = (float)x, p[1] = (float)y, p[2] = (float)z;
  *index = m->nv++;
  return HC_OK;
}

static inline hc_status hc_mesh_add_face(hc_mesh *m, int a, int b, int c) {
  if (m->nf >= m->cap_f && hc_mesh_grow_faces(m) != HC_OK)
    return HC_E_NOMEM;
  int *p = m->f + 3 * (size_t)m->nf++;
  p[0] = a, p[1] = b, p[2] = c;
  return HC_OK;
}
void hc_mesh_release(hc_mesh *m);

/* Binary little-endian PLY: float x y z [uchar red green blue], faces as
 * uchar count + int indices (the layout of src/synth/truth.h). Both
 * writers write a fresh PATH.PID.N.tmp beside PATH and rename it over
 * PATH when complete; on failure (HC_E_IO "write failed") the temporary
 * is removed and whatever was at PATH stays as it was. A PATH that
 * exists but is not a regular file (a link, a FIFO, a device) is written
 * through. */
hc_status hc_mesh_save_ply(const hc_mesh *m, const char *path);
hc_status hc_mesh_save_obj(const hc_mesh *m, const char *path);
/* Reads PLY 1.0, ascii or binary_little_endian: a vertex element with
 * float or double x y z (finite as floats; other properties skipped by
 * their types, lists too), an optional face element whose vertex_indices
 * (or vertex_index) lists int or uint indices after an 8- or 32-bit
 * count (list uchar int, uchar uint, int int; polygons fanned into
 * triangles; other face properties skipped), and any other
 * element skipped, in any order. Anything else fails with HC_E_FORMAT
 * naming the file and the element, property or header line. Colours are
 * not read (m->rgb stays NULL). */
hc_status hc_mesh_load_ply(hc_mesh *m, const char *path);

/* Signed volume (positive for outward-facing triangles). */
double hc_mesh_volume(const hc_mesh *m);
/* Every directed edge used once and its reverse once: closed (watertight)
 * and consistently oriented. Returns the number of bad edges (0 = good);
 * -1 on allocation failure. */
long hc_mesh_check_closed(const hc_mesh *m);

#endif
