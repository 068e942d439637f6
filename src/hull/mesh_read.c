/* PLY reading for the accuracy tools: binary little-endian, float x y z
 * (other vertex properties of 1 or 4 bytes skipped), faces as uchar
 * count + int (or uint) indices, polygons fanned into triangles. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mesh.h"

typedef struct {
  long nv, nf;
  int vsize, xyz_off[3], ok;
} ply_head;

static int prop_size(const char *t) {
  if (!strcmp(t, "float") || !strcmp(t, "int") || !strcmp(t, "uint") ||
      !strcmp(t, "float32") || !strcmp(t, "int32") || !strcmp(t, "uint32"))
    return 4;
  if (!strcmp(t, "uchar") || !strcmp(t, "char") || !strcmp(t, "uint8"))
    return 1;
  if (!strcmp(t, "double") || !strcmp(t, "float64"))
    return 8;
  if (!strcmp(t, "short") || !strcmp(t, "ushort"))
    return 2;
  return 0;
}

static hc_status read_header(FILE *f, const char *path, ply_head *h) {
  char line[512], a[64], b[64], c[64];
  int in_vertex = 0, binary = 0;
  memset(h, 0, sizeof *h);
  h->xyz_off[0] = h->xyz_off[1] = h->xyz_off[2] = -1;
  if (!fgets(line, sizeof line, f) || strncmp(line, "ply", 3))
    return hc_fail(HC_E_FORMAT, "%s: not a PLY file", path);
  while (fgets(line, sizeof line, f)) {
    if (!strncmp(line, "end_header", 10)) {
      if (!binary || h->xyz_off[0] < 0 || h->xyz_off[1] < 0 ||
          h->xyz_off[2] < 0)
        return hc_fail(HC_E_FORMAT,
                       "%s: need binary_little_endian PLY with "
                       "float x y z",
                       path);
      return HC_OK;
    }
    if (sscanf(line, "format %63s", a) == 1)
      binary = !strcmp(a, "binary_little_endian");
    else if (sscanf(line, "element %63s %63s", a, b) == 2) {
      in_vertex = !strcmp(a, "vertex");
      (in_vertex ? (h->nv = atol(b)) : (h->nf = atol(b)));
    } else if (in_vertex && sscanf(line, "property %63s %63s", a, c) == 2) {
      int s = prop_size(a);
      if (!s)
        return hc_fail(HC_E_FORMAT, "%s: vertex property type %s", path, a);
      for (int k = 0; k < 3; k++)
        if (!strcmp(c, (const char *[]){"x", "y", "z"}[k]) && s == 4)
          h->xyz_off[k] = h->vsize;
      h->vsize += s;
    }
  }
  return hc_fail(HC_E_FORMAT, "%s: header without end_header", path);
}

hc_status hc_mesh_load_ply(hc_mesh *m, const char *path) {
  memset(m, 0, sizeof *m);
  FILE *f = fopen(path, "rb");
  if (!f)
    return hc_fail(HC_E_IO, "%s: cannot open: %s", path, strerror(errno));
  ply_head h;
  hc_status s = read_header(f, path, &h);
  if (s == HC_OK && (h.nv < 0 || h.nf < 0 || h.nv > (1 << 28) ||
                     h.nf > (1 << 28) || h.vsize > 256))
    s = hc_fail(HC_E_FORMAT, "%s: absurd counts", path);
  unsigned char buf[256];
  for (long i = 0; s == HC_OK && i < h.nv; i++) {
    float xyz[3];
    int id;
    if (fread(buf, (size_t)h.vsize, 1, f) != 1) {
      s = hc_fail(HC_E_FORMAT, "%s: truncated vertices", path);
      break;
    }
    for (int k = 0; k < 3; k++)
      memcpy(&xyz[k], buf + h.xyz_off[k], 4);
    s = hc_mesh_add_vertex(m, xyz[0], xyz[1], xyz[2], &id);
  }
  for (long i = 0; s == HC_OK && i < h.nf; i++) {
    unsigned char cnt;
    int idx[64];
    if (fread(&cnt, 1, 1, f) != 1 || cnt < 3 || cnt > 64 ||
        fread(idx, 4, cnt, f) != cnt) {
      s = hc_fail(HC_E_FORMAT, "%s: bad face %ld", path, i);
      break;
    }
    for (int k = 0; k < cnt; k++)
      if (idx[k] < 0 || idx[k] >= m->nv)
        s = hc_fail(HC_E_FORMAT, "%s: face %ld: index %d", path, i, idx[k]);
    for (int k = 1; s == HC_OK && k + 1 < cnt; k++)
      s = hc_mesh_add_face(m, idx[0], idx[k], idx[k + 1]);
  }
  fclose(f);
  if (s != HC_OK)
    hc_mesh_release(m);
  return s;
}
