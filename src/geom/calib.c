#include "calib.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../shim/opencv_shim.h"
#include "rig_read.h"

int hc_calib_parse_format(const char *name) {
  static const char *names[] = {"tsinghua", "middlebury", "nerf", "pmatrix"};
  for (int i = 0; i < 4; i++)
    if (strcmp(name, names[i]) == 0)
      return i;
  return -1;
}

/* Whole file as text. */
static hc_status slurp(const char *path, char **out) {
  FILE *f = fopen(path, "rb");
  if (!f)
    return hc_fail(HC_E_IO, "%s: cannot open: %s", path, strerror(errno));
  size_t cap = 1 << 16, n = 0;
  char *b = malloc(cap);
  while (b) {
    if (n + 4096 + 1 > cap) {
      char *q = cap < (64u << 20) ? realloc(b, cap *= 2) : NULL;
      if (!q) {
        free(b);
        b = NULL;
        break;
      }
      b = q;
    }
    /* b is not NULL inside the loop (cppcheck cannot see the break). */
    // cppcheck-suppress nullPointerArithmeticRedundantCheck
    size_t r = fread(b + n, 1, 4096, f);
    n += r;
    if (r < 4096)
      break;
  }
  fclose(f);
  if (!b)
    return hc_fail(HC_E_NOMEM, "%s: too large", path);
  b[n] = 0;
  *out = b;
  return HC_OK;
}

/* Every number of a text; a token that is not a number fails (with its
 * position) unless words are allowed (they are then skipped and counted
 * as NAN placeholders in names order). */
typedef struct {
  double *v;
  int n, cap;
} numbers;

static hc_status push(numbers *a, double x) {
  if (a->n == a->cap) {
    int cap = a->cap ? 2 * a->cap : 256;
    double *p = realloc(a->v, (size_t)cap * sizeof *p);
    if (!p)
      return hc_fail(HC_E_NOMEM, "calibration numbers");
    a->v = p;
    a->cap = cap;
  }
  a->v[a->n++] = x;
  return HC_OK;
}

static hc_status all_numbers(const char *path, const char *text, numbers *a) {
  const char *p = text;
  int line = 1;
  for (;;) {
    while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n' || *p == ',' ||
           *p == '[' || *p == ']' || *p == ';')
      line += *p++ == '\n';
    if (!*p)
      return HC_OK;
    char *end;
    errno = 0;
    double x = strtod(p, &end);
    if (end == p || errno == ERANGE || !isfinite(x))
      return hc_fail(HC_E_FORMAT, "%s:%d: not a number near '%.12s'", path,
                     line, p);
    HC_TRY(push(a, x));
    p = end;
  }
}

static void set_cam(hc_rig_camera *c, int id, const double K[9],
                    const double R[9], const double t[3]) {
  memset(c, 0, sizeof *c);
  c->id = id;
  c->model = HC_CAM_PINHOLE;
  memcpy(c->K, K, 9 * sizeof *K);
  memcpy(c->R, R, 9 * sizeof *R);
  memcpy(c->t, t, 3 * sizeof *t);
}

static hc_status read_tsinghua(const char *path, const char *text,
                               hc_rig_camera **cams, int *n) {
  numbers a = {0};
  hc_status s = all_numbers(path, text, &a);
  if (s == HC_OK && (a.n == 0 || a.n % 24 != 0))
    s = hc_fail(HC_E_FORMAT,
                "%s: %d numbers; each camera needs 24 (index, "
                "K 3x3, k1 k2, [R|t] 3x4)",
                path, a.n);
  int count = s == HC_OK ? a.n / 24 : 0;
  *cams = s == HC_OK ? calloc((size_t)count, sizeof **cams) : NULL;
  if (s == HC_OK && !*cams)
    s = hc_fail(HC_E_NOMEM, "%s", path);
  for (int i = 0; s == HC_OK && i < count; i++) {
    const double *b = a.v + 24 * i;
    if (b[0] != floor(b[0]) || b[0] < 0 || b[0] > 1e6) {
      s = hc_fail(HC_E_FORMAT,
                  "%s: camera #%d: index %g is not a camera "
                  "number",
                  path, i, b[0]);
      break;
    }
    double R[9], t[3];
    for (int r = 0; r < 3; r++) {
      for (int c = 0; c < 3; c++)
        R[3 * r + c] = b[12 + 4 * r + c];
      t[r] = b[12 + 4 * r + 3];
    }
    set_cam(&(*cams)[i], (int)b[0], b + 1, R, t);
    /* The file's pixel centres sit at i + 0.5 (origin at the corner), ours
     * at i (OpenCV): measured on lkB, shifting the principal point by
     * -0.5 px raises the worst view's hull IoU from 0.967 to 0.973, and
     * -0.3 or -0.7 both do worse. */
    (*cams)[i].K[2] -= 0.5;
    (*cams)[i].K[5] -= 0.5;
    (*cams)[i].dist[0] = b[10];
    (*cams)[i].dist[1] = b[11];
  }
  free(a.v);
  if (s != HC_OK) {
    free(*cams);
    *cams = NULL;
    return s;
  }
  *n = count;
  return HC_OK;
}

/* The next line that is not blank (NUL-terminated in place); *no is its
 * 1-based number. NULL at the end of the text. */
static char *next_line(char **p, int *no) {
  while (**p) {
    char *line = *p, *nl = strchr(line, '\n');
    *p = nl ? nl + 1 : line + strlen(line);
    if (nl)
      *nl = '\0';
    ++*no;
    if (line[strspn(line, " \t\r")])
      return line;
  }
  return NULL;
}

static int only_space(const char *p) { return !p[strspn(p, " \t\r")]; }

/* "name k11..k33 r11..r33 t1 t2 t3" and nothing after. */
static hc_status middlebury_camera(const char *path, int no, const char *line,
                                   hc_rig_camera *cam, int id, char *name) {
  int used = 0;
  if (sscanf(line, "%255s%n", name, &used) != 1)
    return hc_fail(HC_E_FORMAT, "%s:%d: camera line missing", path, no);
  const char *p = line + used;
  double v[21];
  for (int k = 0; k < 21; k++) {
    char *end;
    errno = 0;
    v[k] = strtod(p, &end);
    if (end == p || errno == ERANGE || !isfinite(v[k]))
      return hc_fail(HC_E_FORMAT, "%s:%d: %s: %d numbers, need 21 (K, R, t)",
                     path, no, name, k);
    p = end;
  }
  if (!only_space(p))
    return hc_fail(HC_E_FORMAT, "%s:%d: %s: more than 21 values (near '%.12s')",
                   path, no, name, p + strspn(p, " \t"));
  set_cam(cam, id, v, v + 9, v + 18);
  return HC_OK;
}

/* A count alone on the first line, then exactly that many cameras. */
static hc_status read_middlebury(const char *path, char *text,
                                 hc_rig_camera **cams, int *n, char **names) {
  char *at = text, *end;
  int no = 0;
  char *line = next_line(&at, &no);
  errno = 0;
  long count = line ? strtol(line, &end, 10) : -1;
  if (!line || end == line || errno || !only_space(end) || count < 1 ||
      count > 100000)
    return hc_fail(HC_E_FORMAT, "%s:%d: expected the number of cameras alone",
                   path, no ? no : 1);
  *cams = calloc((size_t)count, sizeof **cams);
  char *nm = calloc((size_t)count, 256);
  hc_status s = *cams && nm ? HC_OK : hc_fail(HC_E_NOMEM, "%s", path);
  for (int i = 0; s == HC_OK && i < count; i++) {
    if (!(line = next_line(&at, &no)))
      s = hc_fail(HC_E_FORMAT, "%s: %d cameras, header says %ld", path, i,
                  count);
    else
      s = middlebury_camera(path, no, line, &(*cams)[i], i, nm + 256 * i);
  }
  if (s == HC_OK && (line = next_line(&at, &no)))
    s = hc_fail(HC_E_FORMAT, "%s:%d: more cameras than the header's %ld", path,
                no, count);
  if (s != HC_OK) {
    free(*cams);
    free(nm);
    *cams = NULL;
    return s;
  }
  *n = (int)count;
  if (names)
    *names = nm;
  else
    free(nm);
  return HC_OK;
}

/* OpenGL camera-to-world -> OpenCV world-to-camera: flip the camera's y
 * and z axes (columns 1, 2 of the rotation), then invert. */
static void nerf_pose(const double M[16], double R[9], double t[3]) {
  double Rc[9], C[3] = {M[3], M[7], M[11]};
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++)
      Rc[3 * r + c] = M[4 * r + c] * (c == 0 ? 1 : -1);
  for (int r = 0; r < 3; r++) /* R = Rc^T, t = -R C */
    for (int c = 0; c < 3; c++)
      R[3 * r + c] = Rc[3 * c + r];
  for (int r = 0; r < 3; r++)
    t[r] = -(R[3 * r] * C[0] + R[3 * r + 1] * C[1] + R[3 * r + 2] * C[2]);
}

static hc_status read_nerf(const char *path, hc_rig_camera **cams, int *n,
                           char **names) {
  double ax, *mats;
  char *paths;
  int count;
  HC_TRY(hc_nerf_read_raw(path, &ax, &count, &paths, &mats));
  if (!(ax > 0 && ax < M_PI)) {
    free(paths);
    free(mats);
    return hc_fail(HC_E_FORMAT, "%s: camera_angle_x %g out of (0, pi)", path,
                   ax);
  }
  *cams = calloc((size_t)count, sizeof **cams);
  if (!*cams) {
    free(paths);
    free(mats);
    return hc_fail(HC_E_NOMEM, "%s", path);
  }
  for (int i = 0; i < count; i++) {
    double R[9], t[3], K[9] = {0, 0, 0, 0, 0, 0, 0, 0, 1};
    nerf_pose(mats + 16 * i, R, t);
    /* Focal from the field of view once the width is known: store the
     * angle's half tangent in K[0] for hc_calib_nerf_size. */
    K[0] = K[4] = 1 / tan(0.5 * ax);
    set_cam(&(*cams)[i], i, K, R, t);
  }
  free(mats);
  *n = count;
  if (names)
    *names = paths;
  else
    free(paths);
  return HC_OK;
}

/* RQ of the left 3x3 M = K R by Gram-Schmidt from the last row up. */
hc_status hc_calib_decompose_p(const double P[12], double K[9], double R[9],
                               double t[3]) {
  double M[9];
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++)
      M[3 * r + c] = P[4 * r + c];
  /* P is up to scale: test det(M / ||M||_F), which is scale-free (a
   * rotation gives 3^-1.5), so that a DLT P of unit norm passes. */
  double fro = 0;
  for (int i = 0; i < 9; i++)
    fro += M[i] * M[i];
  fro = sqrt(fro);
  double u[9];
  for (int i = 0; i < 9; i++)
    u[i] = M[i] / fro;
  double det = u[0] * (u[4] * u[8] - u[5] * u[7]) -
               u[1] * (u[3] * u[8] - u[5] * u[6]) +
               u[2] * (u[3] * u[7] - u[4] * u[6]);
  if (!(fro > 0) || !isfinite(fro) || !(fabs(det) > 1e-12) || !isfinite(det))
    return hc_fail(HC_E_FORMAT, "projection matrix: left 3x3 is singular");
  double sg = det < 0 ? -1 : 1; /* P is up to scale: make det(KR) > 0 */
  double m[3][3];
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++)
      m[r][c] = sg * M[3 * r + c];
  double q[3][3], k[3][3] = {{0}};
  for (int r = 2; r >= 0; r--) {
    double v[3] = {m[r][0], m[r][1], m[r][2]};
    for (int j = 2; j > r; j--) {
      double d = v[0] * q[j][0] + v[1] * q[j][1] + v[2] * q[j][2];
      k[r][j] = d;
      for (int c = 0; c < 3; c++)
        v[c] -= d * q[j][c];
    }
    double nv = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    k[r][r] = nv;
    for (int c = 0; c < 3; c++)
      q[r][c] = v[c] / nv;
  }
  double s = k[2][2];
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) {
      K[3 * r + c] = k[r][c] / s;
      R[3 * r + c] = q[r][c];
    }
  /* t = K^-1 p4 (scaled like M): back substitution. */
  double p4[3] = {sg * P[3] / s, sg * P[7] / s, sg * P[11] / s};
  t[2] = p4[2] / K[8];
  t[1] = (p4[1] - K[5] * t[2]) / K[4];
  t[0] = (p4[0] - K[1] * t[1] - K[2] * t[2]) / K[0];
  return HC_OK;
}

static hc_status read_pmatrix(const char *path, const char *text,
                              hc_rig_camera **cams, int *n) {
  numbers a = {0};
  hc_status s = all_numbers(path, text, &a);
  if (s == HC_OK && (a.n == 0 || a.n % 12 != 0))
    s = hc_fail(HC_E_FORMAT, "%s: %d numbers; each matrix needs 12", path, a.n);
  int count = s == HC_OK ? a.n / 12 : 0;
  *cams = s == HC_OK ? calloc((size_t)count, sizeof **cams) : NULL;
  if (s == HC_OK && !*cams)
    s = hc_fail(HC_E_NOMEM, "%s", path);
  for (int i = 0; s == HC_OK && i < count; i++) {
    double K[9], R[9], t[3];
    s = hc_calib_decompose_p(a.v + 12 * i, K, R, t);
    if (s != HC_OK)
      s = hc_fail(s, "%s: matrix %d: singular left 3x3", path, i);
    else
      set_cam(&(*cams)[i], i, K, R, t);
  }
  free(a.v);
  if (s != HC_OK) {
    free(*cams);
    *cams = NULL;
    return s;
  }
  *n = count;
  return HC_OK;
}

hc_status hc_calib_read(hc_calib_format f, const char *path,
                        hc_rig_camera **cams, int *n, char **names) {
  *cams = NULL;
  *n = 0;
  if (names)
    *names = NULL;
  if (f == HC_CALIB_NERF)
    return read_nerf(path, cams, n, names);
  char *text = NULL;
  HC_TRY(slurp(path, &text));
  hc_status s;
  if (f == HC_CALIB_TSINGHUA)
    s = read_tsinghua(path, text, cams, n);
  else if (f == HC_CALIB_MIDDLEBURY)
    s = read_middlebury(path, text, cams, n, names);
  else if (f == HC_CALIB_PMATRIX)
    s = read_pmatrix(path, text, cams, n);
  else
    s = hc_fail(HC_E_INVAL, "unknown calibration format %d", (int)f);
  free(text);
  if (s == HC_OK && names && !*names) {
    *names = calloc((size_t)*n, 256);
    if (!*names) {
      free(*cams);
      *cams = NULL;
      return hc_fail(HC_E_NOMEM, "names");
    }
  }
  return s;
}

void hc_calib_set_size(hc_calib_format f, hc_rig_camera *c, int width,
                       int height) {
  if (f == HC_CALIB_NERF) {
    double cot = c->K[0]; /* 1 / tan(angle_x / 2), from read_nerf */
    c->K[0] = c->K[4] = 0.5 * width * cot;
    c->K[2] = 0.5 * width;
    c->K[5] = 0.5 * height;
  }
  c->width = width;
  c->height = height;
}
