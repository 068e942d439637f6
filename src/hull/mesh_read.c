/* PLY reading for the accuracy tools (the format as mesh.h states it).
 * The header is parsed into elements and their properties first, so that
 * every element, known or not, is read by the sizes it declares. */
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../core/le.h"
#include "mesh.h"

enum { PLY_MAX_ELEMS = 16, PLY_MAX_PROPS = 32, PLY_NAME = 64 };
enum { PLY_LINE = 1024 }; /* a header line's bytes, its end of line too */
/* fgets' buffer: the line, \r\n and the NUL. */
enum { PLY_BUF = PLY_LINE + 2 };
#define PLY_MAX_COUNT (1L << 28) /* items of one element */
#define PLY_MAX_LIST (1L << 20)  /* entries of one list */

typedef enum { K_INT, K_UINT, K_FLOAT } ply_kind;

typedef struct ply_type {
  const char *name;
  int size;
  ply_kind kind;
} ply_type;

static const ply_type ply_types[] = {
    {"char", 1, K_INT},     {"int8", 1, K_INT},      {"uchar", 1, K_UINT},
    {"uint8", 1, K_UINT},   {"short", 2, K_INT},     {"int16", 2, K_INT},
    {"ushort", 2, K_UINT},  {"uint16", 2, K_UINT},   {"int", 4, K_INT},
    {"int32", 4, K_INT},    {"uint", 4, K_UINT},     {"uint32", 4, K_UINT},
    {"float", 4, K_FLOAT},  {"float32", 4, K_FLOAT}, {"double", 8, K_FLOAT},
    {"float64", 8, K_FLOAT}};

typedef struct ply_prop {
  char name[PLY_NAME];
  const ply_type *type;  /* of the value (of each list entry) */
  const ply_type *count; /* of a list's length; NULL: a scalar */
} ply_prop;

typedef enum { R_OTHER, R_VERTEX, R_FACE } ply_role;

typedef struct ply_elem {
  char name[PLY_NAME];
  long count;
  ply_role role;
  int np, xyz[3], idx; /* property indices: x y z (vertex), list (face) */
  ply_prop p[PLY_MAX_PROPS];
} ply_elem;

typedef struct ply_head {
  int format; /* 0 none yet, 1 ascii, 2 binary little-endian */
  int ne, line;
  long nv; /* vertices the header declares (indices are checked on it) */
  ply_elem e[PLY_MAX_ELEMS];
} ply_head;

static const ply_type *type_named(const char *name) {
  for (size_t i = 0; i < sizeof ply_types / sizeof ply_types[0]; i++)
    if (!strcmp(name, ply_types[i].name))
      return &ply_types[i];
  return NULL;
}

static int is_int_type(const ply_type *t, int size) {
  return t && t->kind != K_FLOAT && (!size || t->size == size);
}

/* ---- header ---- */

/* One header line without its end of line; 0 at end of file. Lines that
 * do not fit are refused (fgets would hand back the rest as a line). */
static int header_line(FILE *f, const char *path, ply_head *h, char *buf,
                       hc_status *s) {
  if (!fgets(buf, PLY_BUF, f))
    return 0;
  h->line++;
  size_t n = strlen(buf);
  /* The end of line is not counted: CRLF and LF lines have one limit. */
  size_t eol =
      n && buf[n - 1] == '\n' ? (n > 1 && buf[n - 2] == '\r' ? 2 : 1) : 0;
  if (n - eol > PLY_LINE - 2 || (!eol && !feof(f))) {
    *s = hc_fail(HC_E_FORMAT,
                 "%s: header line %d longer than %d bytes or not text", path,
                 h->line, PLY_LINE - 2);
    return 0;
  }
  while (n && (buf[n - 1] == '\n' || buf[n - 1] == '\r'))
    buf[--n] = 0;
  return 1;
}

/* Splits at blanks into at most max tokens; returns how many. */
static int tokens(char *line, char **tok, int max) {
  int n = 0;
  char *save = NULL;
  for (char *t = strtok_r(line, " \t", &save); t;
       t = strtok_r(NULL, " \t", &save))
    if (n < max)
      tok[n++] = t;
    else
      return max + 1;
  return n;
}

static hc_status add_element(ply_head *h, const char *path, char **tok,
                             int nt) {
  char *end;
  errno = 0;
  long c = nt == 3 ? strtol(tok[2], &end, 10) : -1;
  if (nt != 3 || *end || errno || c < 0 || c > PLY_MAX_COUNT)
    return hc_fail(HC_E_FORMAT,
                   "%s: header line %d: expected 'element NAME COUNT' with "
                   "COUNT 0..%ld",
                   path, h->line, PLY_MAX_COUNT);
  if (h->ne == PLY_MAX_ELEMS || strlen(tok[1]) >= PLY_NAME)
    return hc_fail(HC_E_FORMAT,
                   "%s: element %.64s: too many elements or too "
                   "long a name",
                   path, tok[1]);
  ply_elem *e = &h->e[h->ne];
  memset(e, 0, sizeof *e);
  strcpy(e->name, tok[1]);
  e->count = c;
  e->role = !strcmp(e->name, "vertex") ? R_VERTEX
            : !strcmp(e->name, "face") ? R_FACE
                                       : R_OTHER;
  e->xyz[0] = e->xyz[1] = e->xyz[2] = e->idx = -1;
  for (int i = 0; i < h->ne; i++)
    if (e->role != R_OTHER && h->e[i].role == e->role)
      return hc_fail(HC_E_FORMAT, "%s: element %s twice", path, e->name);
  if (e->role == R_VERTEX)
    h->nv = c;
  h->ne++;
  return HC_OK;
}

/* "property TYPE NAME" or "property list COUNT_TYPE TYPE NAME". */
static hc_status add_property(ply_head *h, const char *path, char **tok,
                              int nt) {
  int list = nt >= 2 && !strcmp(tok[1], "list");
  if (nt != (list ? 5 : 3))
    return hc_fail(HC_E_FORMAT,
                   "%s: header line %d: expected 'property TYPE NAME' or "
                   "'property list COUNT_TYPE TYPE NAME'",
                   path, h->line);
  if (!h->ne)
    return hc_fail(HC_E_FORMAT, "%s: property %s before any element", path,
                   tok[nt - 1]);
  ply_elem *e = &h->e[h->ne - 1];
  const char *name = tok[nt - 1];
  if (e->np == PLY_MAX_PROPS || strlen(name) >= PLY_NAME)
    return hc_fail(HC_E_FORMAT,
                   "%s: element %s property %.64s: too many "
                   "properties or too long a name",
                   path, e->name, name);
  ply_prop *p = &e->p[e->np];
  p->type = type_named(tok[nt - 2]);
  p->count = list ? type_named(tok[2]) : NULL;
  if (!p->type || (list && !is_int_type(p->count, 0)))
    return hc_fail(HC_E_FORMAT, "%s: element %s property %s: unknown type %s",
                   path, e->name, name, !p->type ? tok[nt - 2] : tok[2]);
  strcpy(p->name, name);
  e->np++;
  return HC_OK;
}

static hc_status header_keyword(ply_head *h, const char *path, char *line) {
  char *tok[6];
  int nt = tokens(line, tok, 5);
  if (nt == 0 || !strcmp(tok[0], "comment") || !strcmp(tok[0], "obj_info"))
    return HC_OK;
  if (!strcmp(tok[0], "element"))
    return add_element(h, path, tok, nt);
  if (!strcmp(tok[0], "property"))
    return add_property(h, path, tok, nt);
  if (!strcmp(tok[0], "format")) {
    h->format = nt != 3 || strcmp(tok[2], "1.0")          ? 0
                : !strcmp(tok[1], "ascii")                ? 1
                : !strcmp(tok[1], "binary_little_endian") ? 2
                                                          : 0;
    if (!h->format)
      return hc_fail(HC_E_FORMAT,
                     "%s: format %s not supported (ascii 1.0 or "
                     "binary_little_endian 1.0)",
                     path, nt > 1 ? tok[1] : "(none)");
    return HC_OK;
  }
  return hc_fail(HC_E_FORMAT, "%s: header line %d: unknown keyword '%s'", path,
                 h->line, tok[0]);
}

/* x y z of the vertex element: scalars of float or double. */
static hc_status find_xyz(ply_elem *e, const char *path) {
  static const char *const axis[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; k++) {
    for (int i = 0; i < e->np; i++) {
      if (strcmp(e->p[i].name, axis[k]))
        continue;
      if (e->xyz[k] >= 0)
        return hc_fail(HC_E_FORMAT, "%s: vertex property %s twice", path,
                       axis[k]);
      if (e->p[i].count || e->p[i].type->kind != K_FLOAT)
        return hc_fail(HC_E_FORMAT,
                       "%s: vertex property %s: %s%s not supported (float "
                       "or double)",
                       path, axis[k], e->p[i].count ? "list of " : "",
                       e->p[i].type->name);
      e->xyz[k] = i;
    }
    if (e->xyz[k] < 0)
      return hc_fail(HC_E_FORMAT, "%s: vertex property %s missing", path,
                     axis[k]);
  }
  return HC_OK;
}

/* The face element's index list: vertex_indices (or vertex_index), int
 * or uint entries after an 8- or 32-bit count. */
static hc_status find_indices(ply_elem *e, const char *path) {
  for (int i = 0; i < e->np; i++) {
    const ply_prop *p = &e->p[i];
    if (strcmp(p->name, "vertex_indices") && strcmp(p->name, "vertex_index"))
      continue;
    if (e->idx >= 0)
      return hc_fail(HC_E_FORMAT, "%s: face has two index lists", path);
    if (!p->count)
      return hc_fail(HC_E_FORMAT, "%s: face property %s: %s, not a list", path,
                     p->name, p->type->name);
    if (!(is_int_type(p->count, 1) || is_int_type(p->count, 4)) ||
        !is_int_type(p->type, 4))
      return hc_fail(HC_E_FORMAT,
                     "%s: face property %s: list %s %s not supported (int or "
                     "uint indices, 8- or 32-bit count: list uchar int, "
                     "list uchar uint, list int int)",
                     path, p->name, p->count->name, p->type->name);
    e->idx = i;
  }
  if (e->idx < 0 && e->count > 0)
    return hc_fail(HC_E_FORMAT, "%s: face element without vertex_indices",
                   path);
  return HC_OK;
}

static hc_status read_header(FILE *f, const char *path, ply_head *h) {
  char line[PLY_BUF];
  hc_status s = HC_OK;
  memset(h, 0, sizeof *h);
  if (!header_line(f, path, h, line, &s) || strcmp(line, "ply"))
    return s != HC_OK ? s : hc_fail(HC_E_FORMAT, "%s: not a PLY file", path);
  while (header_line(f, path, h, line, &s)) {
    if (!strcmp(line, "end_header")) {
      ply_elem *v = NULL;
      for (int i = 0; i < h->ne; i++) {
        if (h->e[i].role == R_VERTEX)
          HC_TRY(find_xyz(v = &h->e[i], path));
        if (h->e[i].role == R_FACE)
          HC_TRY(find_indices(&h->e[i], path));
      }
      if (!h->format)
        return hc_fail(HC_E_FORMAT, "%s: no format line", path);
      return v ? HC_OK : hc_fail(HC_E_FORMAT, "%s: no vertex element", path);
    }
    HC_TRY(header_keyword(h, path, line));
  }
  return s != HC_OK
             ? s
             : hc_fail(HC_E_FORMAT, "%s: header without end_header", path);
}

/* ---- body ---- */

typedef struct ply_in {
  FILE *f;
  const char *path;
  int ascii;
  const ply_elem *e; /* where we are, for messages */
  long item;
} ply_in;

static hc_status value_fail(const ply_in *in, const char *what) {
  return hc_fail(HC_E_FORMAT, "%s: %s %ld: %s", in->path, in->e->name, in->item,
                 what);
}

/* One number written out; integer types take integers only. */
static hc_status ascii_value(ply_in *in, const ply_type *t, double *v) {
  char tok[128], *end;
  if (fscanf(in->f, "%127s", tok) != 1)
    return value_fail(in, "truncated");
  if (strlen(tok) == sizeof tok - 1) /* fscanf would split it in two */
    return value_fail(in, "value longer than 126 characters");
  *v = strtod(tok, &end);
  if (*end || (t->kind != K_FLOAT && !(*v == floor(*v))))
    return value_fail(in, "not a number of its type");
  return HC_OK;
}

/* One value as a double (exact for every integer type). */
static hc_status get_value(ply_in *in, const ply_type *t, double *v) {
  if (in->ascii)
    return ascii_value(in, t, v);
  uint8_t b[8];
  if (fread(b, (size_t)t->size, 1, in->f) != 1)
    return value_fail(in, "truncated");
  uint64_t u = t->size == 1   ? b[0]
               : t->size == 2 ? hc_get16(b)
               : t->size == 4 ? hc_get32(b)
                              : hc_get64(b);
  if (t->kind == K_FLOAT && t->size == 4) {
    float x;
    uint32_t w = (uint32_t)u;
    memcpy(&x, &w, 4);
    *v = x;
  } else if (t->kind == K_FLOAT) {
    memcpy(v, &u, 8);
  } else if (t->kind == K_INT) {
    *v = t->size == 1 ? (int8_t)u : t->size == 2 ? (int16_t)u : (int32_t)u;
  } else {
    *v = (double)u;
  }
  return HC_OK;
}

/* A list; the face's index list is fanned into triangles (indices checked
 * against the vertex count the header declares: any element order). */
static hc_status read_list(ply_in *in, const ply_prop *p, int fan, long nv,
                           hc_mesh *m) {
  double c, v;
  HC_TRY(get_value(in, p->count, &c));
  if (c < (fan ? 3 : 0) || c > PLY_MAX_LIST)
    return value_fail(in, fan ? "a face needs 3 or more vertices"
                              : "list length out of range");
  int first = 0, prev = 0;
  for (long k = 0; k < (long)c; k++) {
    HC_TRY(get_value(in, p->type, &v));
    if (!fan)
      continue;
    if (!(v >= 0 && v < nv))
      return hc_fail(HC_E_FORMAT, "%s: face %ld: index %.0f of %ld vertices",
                     in->path, in->item, v, nv);
    if (k >= 2)
      HC_TRY(hc_mesh_add_face(m, first, prev, (int)v));
    first = k == 0 ? (int)v : first;
    prev = (int)v;
  }
  return HC_OK;
}

/* A vertex coordinate must be a finite float (NaN and infinities would
 * pass for pixels later). */
static hc_status add_vertex(ply_in *in, const double *xyz, hc_mesh *m) {
  for (int k = 0; k < 3; k++)
    if (!(fabs(xyz[k]) <= FLT_MAX))
      return hc_fail(HC_E_FORMAT,
                     "%s: vertex %ld: %c = %g is not a finite "
                     "float",
                     in->path, in->item, "xyz"[k], xyz[k]);
  int id;
  return hc_mesh_add_vertex(m, xyz[0], xyz[1], xyz[2], &id);
}

static hc_status read_element(ply_in *in, const ply_elem *e, long nv,
                              hc_mesh *m) {
  in->e = e;
  for (in->item = 0; e->np && in->item < e->count; in->item++) {
    double xyz[3] = {0, 0, 0}, v;
    for (int i = 0; i < e->np; i++) {
      const ply_prop *p = &e->p[i];
      if (p->count) {
        HC_TRY(read_list(in, p, e->role == R_FACE && i == e->idx, nv, m));
        continue;
      }
      HC_TRY(get_value(in, p->type, &v));
      for (int k = 0; k < 3; k++)
        xyz[k] = e->role == R_VERTEX && i == e->xyz[k] ? v : xyz[k];
    }
    if (e->role == R_VERTEX)
      HC_TRY(add_vertex(in, xyz, m));
  }
  return HC_OK;
}

hc_status hc_mesh_load_ply(hc_mesh *m, const char *path) {
  memset(m, 0, sizeof *m);
  FILE *f = fopen(path, "rb");
  if (!f)
    return hc_fail(HC_E_IO, "%s: cannot open: %s", path, strerror(errno));
  ply_head *h = malloc(sizeof *h);
  hc_status s =
      h ? read_header(f, path, h) : hc_fail(HC_E_NOMEM, "%s: no memory", path);
  ply_in in = {f, path, h && h->format == 1, NULL, 0};
  for (int i = 0; s == HC_OK && i < h->ne; i++)
    s = read_element(&in, &h->e[i], h->nv, m);
  free(h);
  fclose(f);
  if (s != HC_OK)
    hc_mesh_release(m);
  return s;
}
