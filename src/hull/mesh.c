#include "mesh.h"

#include <errno.h>
#include <fcntl.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static int grow(void **p, int *cap, int need, size_t elem) {
  if (need <= *cap)
    return 1;
  int c = *cap ? *cap : 1024;
  while (c < need) {
    if (c > (1 << 29))
      return 0;
    c *= 2;
  }
  void *q = realloc(*p, (size_t)c * elem);
  if (!q)
    return 0;
  *p = q;
  *cap = c;
  return 1;
}

hc_status hc_mesh_grow_vertices(hc_mesh *m) {
  if (!grow((void **)&m->v, &m->cap_v, m->nv + 1, 3 * sizeof(float)))
    return hc_fail(HC_E_NOMEM, "mesh: %d vertices", m->nv + 1);
  return HC_OK;
}

hc_status hc_mesh_grow_faces(hc_mesh *m) {
  if (!grow((void **)&m->f, &m->cap_f, m->nf + 1, 3 * sizeof(int)))
    return hc_fail(HC_E_NOMEM, "mesh: %d triangles", m->nf + 1);
  return HC_OK;
}

void hc_mesh_release(hc_mesh *m) {
  free(m->v);
  free(m->f);
  free(m->rgb);
  memset(m, 0, sizeof *m);
}

/* A mesh over a regular file (or a new one) goes to a fresh PATH.PID.N.tmp
 * beside it, with the old file's mode, and is renamed over PATH only when
 * complete: a full disk or ulimit -f never leaves a truncated mesh under
 * the real name, and a reader never sees one half written (a crash may
 * still leave the temporary file). A PATH that exists but is not a
 * regular file (a device, a FIFO, a link) is written through, as asked. */
typedef struct {
  FILE *f;
  char tmp[4200]; /* "" when writing PATH itself */
} mesh_out;

static hc_status open_direct(const char *path, const char *mode, mesh_out *o) {
  o->tmp[0] = '\0';
  if (!(o->f = fopen(path, mode)))
    return hc_fail(HC_E_IO, "%s: cannot open: %s", path, strerror(errno));
  return HC_OK;
}

/* A fresh PATH.PID.N.tmp, created exclusively (never an existing file or
 * link); the kernel applies the umask, as fopen would. */
static int create_temp(const char *path, char *tmp, size_t len) {
  static atomic_uint serial;
  for (int tries = 0; tries < 100; tries++) {
    unsigned n = atomic_fetch_add(&serial, 1u);
    if (snprintf(tmp, len, "%s.%ld.%u.tmp", path, (long)getpid(), n) >=
        (int)len) {
      errno = ENAMETOOLONG;
      return -1;
    }
    int fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0 || errno != EEXIST)
      return fd;
  }
  return -1;
}

static hc_status open_mesh(const char *path, const char *mode, mesh_out *o) {
  struct stat st;
  int exists = lstat(path, &st) == 0;
  if (exists && !S_ISREG(st.st_mode))
    return open_direct(path, mode, o);
  if (exists && access(path, W_OK) != 0) /* as fopen would refuse it */
    return hc_fail(HC_E_IO, "%s: cannot open: %s", path, strerror(errno));
  int fd = create_temp(path, o->tmp, sizeof o->tmp);
  if (fd < 0)
    return hc_fail(HC_E_IO, "%s: cannot create: %s", path, strerror(errno));
  /* The old file's permissions stay with the name. */
  if ((exists && fchmod(fd, st.st_mode & 07777) != 0) ||
      !(o->f = fdopen(fd, mode))) {
    int e = errno;
    close(fd);
    unlink(o->tmp);
    return hc_fail(HC_E_IO, "%s: cannot create: %s", path, strerror(e));
  }
  return HC_OK;
}

static hc_status close_mesh(mesh_out *o, const char *path) {
  int bad = ferror(o->f);
  int e = bad ? errno : 0;
  if (fclose(o->f) != 0 && !bad)
    bad = 1, e = errno;
  if (!bad && o->tmp[0] && rename(o->tmp, path) != 0)
    bad = 1, e = errno;
  if (!bad)
    return HC_OK;
  if (o->tmp[0])
    unlink(o->tmp);
  return hc_fail(HC_E_IO, "%s: write failed: %s", path,
                 e ? strerror(e) : "stream error");
}

hc_status hc_mesh_save_ply(const hc_mesh *m, const char *path) {
  mesh_out o;
  HC_TRY(open_mesh(path, "wb", &o));
  FILE *f = o.f;
  fprintf(f, "ply\nformat binary_little_endian 1.0\ncomment hullcast\n");
  fprintf(f,
          "element vertex %d\nproperty float x\nproperty float y\n"
          "property float z\n",
          m->nv);
  if (m->rgb)
    fprintf(f, "property uchar red\nproperty uchar green\n"
               "property uchar blue\n");
  fprintf(f,
          "element face %d\nproperty list uchar int vertex_indices\n"
          "end_header\n",
          m->nf);
  /* x86 and ARM hosts are little-endian: the arrays go out as they are. */
  for (int i = 0; i < m->nv; i++) {
    fwrite(m->v + 3 * (size_t)i, sizeof(float), 3, f);
    if (m->rgb)
      fwrite(m->rgb + 3 * (size_t)i, 1, 3, f);
  }
  for (int i = 0; i < m->nf; i++) {
    unsigned char three = 3;
    fwrite(&three, 1, 1, f);
    fwrite(m->f + 3 * (size_t)i, sizeof(int), 3, f);
  }
  return close_mesh(&o, path);
}

hc_status hc_mesh_save_obj(const hc_mesh *m, const char *path) {
  mesh_out o;
  HC_TRY(open_mesh(path, "w", &o));
  FILE *f = o.f;
  fprintf(f, "# hullcast\n");
  for (int i = 0; i < m->nv; i++) {
    const float *p = m->v + 3 * (size_t)i;
    if (m->rgb) {
      const uint8_t *c = m->rgb + 3 * (size_t)i;
      fprintf(f, "v %.9g %.9g %.9g %.4f %.4f %.4f\n", p[0], p[1], p[2],
              c[0] / 255.0, c[1] / 255.0, c[2] / 255.0);
    } else
      fprintf(f, "v %.9g %.9g %.9g\n", p[0], p[1], p[2]);
  }
  for (int i = 0; i < m->nf; i++) {
    const int *t = m->f + 3 * (size_t)i;
    fprintf(f, "f %d %d %d\n", t[0] + 1, t[1] + 1, t[2] + 1);
  }
  return close_mesh(&o, path);
}

double hc_mesh_volume(const hc_mesh *m) {
  double vol = 0;
  for (int i = 0; i < m->nf; i++) {
    const float *a = m->v + 3 * (size_t)m->f[3 * i];
    const float *b = m->v + 3 * (size_t)m->f[3 * i + 1];
    const float *c = m->v + 3 * (size_t)m->f[3 * i + 2];
    vol += (double)a[0] * ((double)b[1] * c[2] - (double)b[2] * c[1]) -
           (double)a[1] * ((double)b[0] * c[2] - (double)b[2] * c[0]) +
           (double)a[2] * ((double)b[0] * c[1] - (double)b[1] * c[0]);
  }
  return vol / 6;
}

static int cmp_u64(const void *a, const void *b) {
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return x < y ? -1 : x > y;
}

/* Directed edges as (from << 32 | to), sorted: each must appear once and
 * its reverse once. */
long hc_mesh_check_closed(const hc_mesh *m) {
  size_t ne = 3 * (size_t)m->nf;
  uint64_t *e = malloc((ne ? ne : 1) * sizeof *e);
  if (!e)
    return -1;
  for (int i = 0; i < m->nf; i++)
    for (int k = 0; k < 3; k++) {
      uint32_t a = (uint32_t)m->f[3 * i + k];
      uint32_t b = (uint32_t)m->f[3 * i + (k + 1) % 3];
      e[3 * (size_t)i + k] = (uint64_t)a << 32 | b;
    }
  qsort(e, ne, sizeof *e, cmp_u64);
  long bad = 0;
  for (size_t i = 0; i < ne; i++) {
    if (i + 1 < ne && e[i + 1] == e[i]) {
      bad++; /* the same directed edge twice: orientation flips */
      continue;
    }
    uint64_t rev = (e[i] << 32) | (e[i] >> 32);
    if (!bsearch(&rev, e, ne, sizeof *e, cmp_u64))
      bad++; /* no partner: a hole */
  }
  free(e);
  return bad;
}
