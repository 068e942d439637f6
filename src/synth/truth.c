#include "truth.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define OCC_MAX_VOXELS (512u * 1024u * 1024u)
/* What hc_occ_read accepts beyond what the writer needs (--voxel is
 * 0.001..0.5): metres. */
#define OCC_MIN_VOXEL 1e-6
#define OCC_MAX_VOXEL 1e3
#define OCC_MAX_EXTENT 1e6

hc_status hc_occ_dims(const hc_prim *p, int n, double voxel, int dim[3],
                      double origin[3]) {
  if (n < 1 || !(voxel > 0))
    return hc_fail(HC_E_INVAL, "occupancy: %d solids, voxel %g", n, voxel);
  hc_aabb b;
  hc_aabb_of_prims(&b, p, n);
  for (int a = 0; a < 3; a++) {
    origin[a] = (floor(b.lo[a] / voxel) - 1) * voxel;
    dim[a] = (int)ceil((b.hi[a] - origin[a]) / voxel) + 1;
  }
  if ((double)dim[0] * dim[1] * dim[2] > OCC_MAX_VOXELS)
    return hc_fail(HC_E_INVAL,
                   "occupancy: %dx%dx%d voxels is too many "
                   "(use a larger voxel)",
                   dim[0], dim[1], dim[2]);
  return HC_OK;
}

hc_status hc_occ_build(hc_occ *g, const hc_prim *p, int n, double voxel) {
  memset(g, 0, sizeof *g);
  int dim[3];
  HC_TRY(hc_occ_dims(p, n, voxel, dim, g->origin));
  double total = (double)dim[0] * dim[1] * dim[2];
  g->nx = dim[0];
  g->ny = dim[1];
  g->nz = dim[2];
  g->voxel = voxel;
  g->v = calloc((size_t)total, 1);
  if (!g->v)
    return hc_fail(HC_E_NOMEM, "occupancy: no memory");
  for (int q = 0; q < n; q++) { /* each solid fills the voxels of its box */
    float lo[3], hi[3];
    int i0[3], i1[3];
    hc_prim_bounds(&p[q], lo, hi);
    for (int a = 0; a < 3; a++) {
      i0[a] = (int)floor((lo[a] - g->origin[a]) / voxel);
      i1[a] = (int)ceil((hi[a] - g->origin[a]) / voxel);
      i0[a] = i0[a] < 0 ? 0 : i0[a];
      i1[a] = i1[a] > dim[a] ? dim[a] : i1[a];
    }
    for (int k = i0[2]; k < i1[2]; k++)
      for (int j = i0[1]; j < i1[1]; j++)
        for (int i = i0[0]; i < i1[0]; i++) {
          size_t at = ((size_t)k * g->ny + (size_t)j) * g->nx + (size_t)i;
          double c[3] = {g->origin[0] + (i + 0.5) * voxel,
                         g->origin[1] + (j + 0.5) * voxel,
                         g->origin[2] + (k + 0.5) * voxel};
          if (!g->v[at] && hc_prim_inside(&p[q], c))
            g->v[at] = 1;
        }
  }
  return HC_OK;
}

void hc_occ_release(hc_occ *g) {
  free(g->v);
  memset(g, 0, sizeof *g);
}

int hc_occ_at_point(const hc_occ *g, const double x[3]) {
  int id[3], dim[3] = {g->nx, g->ny, g->nz};
  for (int a = 0; a < 3; a++) {
    double f = floor((x[a] - g->origin[a]) / g->voxel);
    if (!(f >= 0 && f < dim[a]))
      return 0;
    id[a] = (int)f;
  }
  return g->v[((size_t)id[2] * g->ny + (size_t)id[1]) * g->nx + (size_t)id[0]];
}

hc_status hc_truth_close(FILE *f, const char *path) {
  struct stat st;
  int regular = fstat(fileno(f), &st) == 0 && S_ISREG(st.st_mode);
  int err = ferror(f) ? (errno ? errno : EIO) : 0;
  if (fclose(f) != 0 && !err)
    err = errno ? errno : EIO;
  if (!err)
    return HC_OK;
  if (regular) /* a truncated file would pass for truth: none is better */
    remove(path);
  return hc_fail(HC_E_IO, "%s: write failed: %s", path, strerror(err));
}

hc_status hc_occ_write(const hc_occ *g, const char *path) {
  FILE *f = fopen(path, "wb");
  if (!f)
    return hc_fail(HC_E_IO, "%s: cannot create: %s", path, strerror(errno));
  size_t n = (size_t)g->nx * g->ny * g->nz;
  errno = 0; /* what a failed write leaves is the reason */
  fprintf(f, "HCOCC 1\n%d %d %d\n%.17g %.17g %.17g %.17g\n", g->nx, g->ny,
          g->nz, g->origin[0], g->origin[1], g->origin[2], g->voxel);
  fwrite(g->v, 1, n, f); /* a short write sets the error flag */
  return hc_truth_close(f, path);
}

/* One header line, newline included; 0 when it does not fit. */
static int occ_line(FILE *f, char *buf, size_t len) {
  if (!fgets(buf, (int)len, f))
    return 0;
  size_t n = strlen(buf);
  return n > 0 && buf[n - 1] == '\n';
}

/* n numbers separated by blanks, then the newline: ints 1..INT_MAX
 * (strtol, not %d, which wraps 4294967358 to 62) or finite reals. */
static int occ_numbers(const char *line, int n, int *iv, double *dv) {
  const char *p = line;
  for (int k = 0; k < n; k++) {
    char *end;
    errno = 0;
    if (iv) {
      long v = strtol(p, &end, 10);
      if (end == p || errno || v < 1 || v > INT_MAX)
        return 0;
      iv[k] = (int)v;
    } else {
      dv[k] = strtod(p, &end);
      if (end == p || errno == ERANGE || !isfinite(dv[k]))
        return 0;
    }
    p = end;
  }
  return !strcmp(p, "\n");
}

/* The three header lines: size, origin and voxel in range. */
static hc_status occ_header(FILE *f, const char *path, hc_occ *g) {
  char l1[16], l2[128], l3[256];
  int dim[3];
  double r[4];
  if (!occ_line(f, l1, sizeof l1) || strcmp(l1, "HCOCC 1\n"))
    return hc_fail(HC_E_FORMAT, "%s: not an HCOCC 1 occupancy grid", path);
  if (!occ_line(f, l2, sizeof l2) || !occ_numbers(l2, 3, dim, NULL) ||
      (double)dim[0] * dim[1] * dim[2] > OCC_MAX_VOXELS)
    return hc_fail(HC_E_FORMAT,
                   "%s: line 2 must be nx ny nz, each 1 or more, at most %u "
                   "voxels",
                   path, OCC_MAX_VOXELS);
  if (!occ_line(f, l3, sizeof l3) || !occ_numbers(l3, 4, NULL, r) ||
      !(r[3] >= OCC_MIN_VOXEL && r[3] <= OCC_MAX_VOXEL))
    return hc_fail(HC_E_FORMAT,
                   "%s: line 3 must be ox oy oz voxel, finite, voxel %g..%g m",
                   path, OCC_MIN_VOXEL, OCC_MAX_VOXEL);
  for (int a = 0; a < 3; a++)
    if (!(fabs(r[a]) + dim[a] * r[3] <= OCC_MAX_EXTENT))
      return hc_fail(HC_E_FORMAT, "%s: grid beyond %g m of the origin", path,
                     OCC_MAX_EXTENT);
  g->nx = dim[0], g->ny = dim[1], g->nz = dim[2];
  memcpy(g->origin, r, sizeof g->origin);
  g->voxel = r[3];
  return HC_OK;
}

/* Exactly n voxel bytes of 0 or 1 follow; the file's size is checked
 * before anything is allocated. */
static hc_status occ_body(FILE *f, const char *path, hc_occ *g, size_t n) {
  struct stat st;
  long at = ftell(f);
  if (fstat(fileno(f), &st) == 0 && S_ISREG(st.st_mode) && at >= 0 &&
      (uint64_t)st.st_size - (uint64_t)at != n)
    return hc_fail(HC_E_FORMAT,
                   "%s: %lld bytes of voxel data, the header says %zu", path,
                   (long long)st.st_size - at, n);
  if (!(g->v = malloc(n)))
    return hc_fail(HC_E_NOMEM, "%s: no memory", path);
  if (fread(g->v, 1, n, f) != n)
    return hc_fail(HC_E_FORMAT, "%s: truncated voxel data", path);
  if (fgetc(f) != EOF)
    return hc_fail(HC_E_FORMAT, "%s: bytes after the voxel data", path);
  for (size_t i = 0; i < n; i++)
    if (g->v[i] > 1)
      return hc_fail(HC_E_FORMAT, "%s: voxel %zu is %d (0 or 1)", path, i,
                     g->v[i]);
  return HC_OK;
}

hc_status hc_occ_read(hc_occ *g, const char *path) {
  memset(g, 0, sizeof *g);
  FILE *f = fopen(path, "rb");
  if (!f)
    return hc_fail(HC_E_IO, "%s: cannot open: %s", path, strerror(errno));
  hc_status s = occ_header(f, path, g);
  if (s == HC_OK)
    s = occ_body(f, path, g, (size_t)g->nx * g->ny * g->nz);
  fclose(f);
  if (s != HC_OK)
    hc_occ_release(g);
  return s;
}

/* ---- mesh ------------------------------------------------------------- */

typedef struct mesh {
  float *v;
  int32_t *f;
  size_t nv, nf, cv, cf;
  int oom;
} mesh;

static int mesh_vert(mesh *m, const float p[3]) {
  if (m->nv == m->cv) {
    size_t c = m->cv ? 2 * m->cv : 1024;
    float *v = realloc(m->v, c * 3 * sizeof(float));
    if (!v)
      return m->oom = 1, 0;
    m->v = v;
    m->cv = c;
  }
  memcpy(m->v + 3 * m->nv, p, 3 * sizeof(float));
  return (int)m->nv++;
}

static void mesh_tri(mesh *m, int a, int b, int c) {
  if (m->nf == m->cf) {
    size_t n = m->cf ? 2 * m->cf : 2048;
    int32_t *f = realloc(m->f, n * 3 * sizeof(int32_t));
    if (!f) {
      m->oom = 1;
      return;
    }
    m->f = f;
    m->cf = n;
  }
  int32_t *t = m->f + 3 * m->nf++;
  t[0] = a;
  t[1] = b;
  t[2] = c;
}

/* Latitude-longitude grid over a solid: point(lat, lon) given by fn;
 * poles are shared vertices. Rings 1..rings-1, lon segments seg. */
typedef void (*surf_fn)(const hc_prim *p, float lat, float lon, float out[3]);

static void mesh_grid(mesh *m, const hc_prim *p, surf_fn fn, int rings,
                      int seg) {
  float q[3];
  fn(p, (float)-M_PI / 2, 0, q);
  int south = mesh_vert(m, q), base = (int)m->nv;
  for (int r = 1; r < rings; r++)
    for (int s = 0; s < seg; s++) {
      fn(p, (float)(-M_PI / 2 + M_PI * r / rings), (float)(2 * M_PI * s / seg),
         q);
      mesh_vert(m, q);
    }
  fn(p, (float)M_PI / 2, 0, q);
  int north = mesh_vert(m, q);
  for (int s = 0; s < seg; s++) {
    int s1 = (s + 1) % seg;
    mesh_tri(m, south, base + s1, base + s);
    for (int r = 0; r + 2 < rings; r++) {
      int a = base + r * seg + s, b = base + r * seg + s1;
      mesh_tri(m, a, b, b + seg);
      mesh_tri(m, a, b + seg, a + seg);
    }
    int top = base + (rings - 2) * seg;
    mesh_tri(m, top + s, top + s1, north);
  }
}

static void ellipsoid_pt(const hc_prim *p, float lat, float lon, float o[3]) {
  float l[3] = {cosf(lat) * cosf(lon), cosf(lat) * sinf(lon), sinf(lat)};
  for (int j = 0; j < 3; j++)
    o[j] = p->a[j] + l[0] * p->half[0] * p->ax[0][j] +
           l[1] * p->half[1] * p->ax[1][j] + l[2] * p->half[2] * p->ax[2][j];
}

/* Capsule: the southern hemisphere around a, the northern one around b
 * (the equator ring is shared by both: the lateral cylinder). */
static void capsule_pt(const hc_prim *p, float lat, float lon, float o[3]) {
  float w[3] = {p->b[0] - p->a[0], p->b[1] - p->a[1], p->b[2] - p->a[2]};
  float len = sqrtf(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  float z[3] = {0, 0, 1}, u[3], v[3];
  if (len > 0)
    for (int j = 0; j < 3; j++)
      z[j] = w[j] / len;
  float t[3] = {fabsf(z[0]) < 0.9f ? 1.0f : 0.0f, fabsf(z[0]) < 0.9f ? 0 : 1.0f,
                0};
  u[0] = z[1] * t[2] - z[2] * t[1];
  u[1] = z[2] * t[0] - z[0] * t[2];
  u[2] = z[0] * t[1] - z[1] * t[0];
  float un = sqrtf(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (int j = 0; j < 3; j++)
    u[j] /= un;
  v[0] = z[1] * u[2] - z[2] * u[1];
  v[1] = z[2] * u[0] - z[0] * u[2];
  v[2] = z[0] * u[1] - z[1] * u[0];
  const float *c = lat < 0 ? p->a : p->b;
  for (int j = 0; j < 3; j++)
    o[j] = c[j] + p->r * (cosf(lat) * (cosf(lon) * u[j] + sinf(lon) * v[j]) +
                          sinf(lat) * z[j]);
}

static void mesh_box(mesh *m, const hc_prim *p) {
  static const int quad[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                 {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  int base = (int)m->nv;
  for (int c = 0; c < 8; c++) {
    float q[3], s[3] = {(c & 1) ? 1.0f : -1.0f, (c & 2) ? 1.0f : -1.0f,
                        (c & 4) ? 1.0f : -1.0f};
    for (int j = 0; j < 3; j++)
      q[j] = p->a[j] + s[0] * p->half[0] * p->ax[0][j] +
             s[1] * p->half[1] * p->ax[1][j] + s[2] * p->half[2] * p->ax[2][j];
    mesh_vert(m, q);
  }
  for (int f = 0; f < 6; f++) {
    mesh_tri(m, base + quad[f][0], base + quad[f][1], base + quad[f][2]);
    mesh_tri(m, base + quad[f][0], base + quad[f][2], base + quad[f][3]);
  }
}

static hc_status ply_write(const char *path, const mesh *m) {
  FILE *f = fopen(path, "wb");
  if (!f)
    return hc_fail(HC_E_IO, "%s: cannot create: %s", path, strerror(errno));
  errno = 0; /* what a failed write leaves is the reason */
  fprintf(f,
          "ply\nformat binary_little_endian 1.0\ncomment hullcast-synth "
          "ground truth, metres, z up\nelement vertex %zu\nproperty float x\n"
          "property float y\nproperty float z\nelement face %zu\n"
          "property list uchar int vertex_indices\nend_header\n",
          m->nv, m->nf);
  /* x86 and ARM hosts are little-endian: the arrays go out as they are. */
  fwrite(m->v, sizeof(float), 3 * m->nv, f);
  for (size_t i = 0; i < m->nf && !ferror(f); i++) {
    unsigned char three = 3;
    fwrite(&three, 1, 1, f);
    fwrite(m->f + 3 * i, sizeof(int32_t), 3, f);
  }
  return hc_truth_close(f, path);
}

hc_status hc_mesh_write_ply(const char *path, const hc_prim *p, int n,
                            int segments) {
  if (segments < 6 || segments > 512 || n < 0)
    return hc_fail(HC_E_INVAL, "mesh: %d segments (6..512)", segments);
  mesh m = {0};
  for (int i = 0; i < n; i++) {
    if (p[i].type == HC_PRIM_BOX)
      mesh_box(&m, &p[i]);
    else /* even ring count: a capsule's equator ring is a cap boundary */
      mesh_grid(&m, &p[i],
                p[i].type == HC_PRIM_CAPSULE ? capsule_pt : ellipsoid_pt,
                (segments / 4) * 2, segments);
  }
  hc_status s =
      m.oom ? hc_fail(HC_E_NOMEM, "mesh: no memory") : ply_write(path, &m);
  free(m.v);
  free(m.f);
  return s;
}
