#include "rig.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

void hc_rig_from_pinhole(hc_rig_camera *rc, int id, const hc_pinhole *c) {
  memset(rc, 0, sizeof *rc);
  rc->id = id;
  rc->model = HC_CAM_PINHOLE;
  rc->width = c->width;
  rc->height = c->height;
  double K[9] = {c->fx, 0, c->cx, 0, c->fy, c->cy, 0, 0, 1};
  memcpy(rc->K, K, sizeof K);
  double d[5] = {c->k1, c->k2, c->p1, c->p2, 0};
  memcpy(rc->dist, d, sizeof d);
  memcpy(rc->R, c->R, sizeof rc->R);
  memcpy(rc->t, c->t, sizeof rc->t);
}

void hc_rig_from_equirect(hc_rig_camera *rc, int id, const hc_equirect *c) {
  memset(rc, 0, sizeof *rc);
  rc->id = id;
  rc->model = HC_CAM_EQUIRECT;
  rc->width = c->width;
  rc->height = c->height;
  rc->K[0] = rc->K[4] = rc->K[8] = 1; /* no intrinsics: the mapping is fixed */
  memcpy(rc->R, c->R, sizeof rc->R);
  memcpy(rc->t, c->t, sizeof rc->t);
  rc->height_m = c->height_m;
}

/* One matrix in OpenCV's layout; %.17g keeps doubles exact. */
static void write_mat(FILE *f, const char *name, int rows, int cols,
                      const double *v) {
  fprintf(f, "      %s: !!opencv-matrix\n", name);
  fprintf(f, "         rows: %d\n         cols: %d\n         dt: d\n", rows,
          cols);
  fprintf(f, "         data: [ ");
  for (int i = 0; i < rows * cols; i++)
    fprintf(f, "%.17g%s", v[i], i + 1 < rows * cols ? ", " : " ]\n");
}

static void write_camera(FILE *f, const hc_rig_camera *c) {
  fprintf(f, "   -\n");
  fprintf(f, "      id: %d\n", c->id);
  fprintf(f, "      model: %s\n",
          c->model == HC_CAM_PINHOLE ? "pinhole" : "equirectangular");
  fprintf(f, "      image_width: %d\n      image_height: %d\n", c->width,
          c->height);
  write_mat(f, "K", 3, 3, c->K);
  write_mat(f, "distortion", 1, 5, c->dist);
  write_mat(f, "R", 3, 3, c->R);
  write_mat(f, "t", 3, 1, c->t);
  if (c->model == HC_CAM_EQUIRECT)
    fprintf(f, "      height: %.17g\n", c->height_m);
}

hc_status hc_rig_write(const char *path, const hc_rig_camera *cams, int n) {
  if (n < 1)
    return hc_fail(HC_E_INVAL, "rig %s: no cameras", path);
  FILE *f = fopen(path, "w");
  if (!f)
    return hc_fail(HC_E_IO, "%s: cannot create: %s", path, strerror(errno));
  struct stat st;
  int regular = fstat(fileno(f), &st) == 0 && S_ISREG(st.st_mode);
  errno = 0; /* what a failed write leaves is the reason */
  fprintf(f, "%%YAML:1.0\n---\n");
  fprintf(f, "camera_count: %d\n", n);
  fprintf(f, "cameras:\n");
  for (int i = 0; i < n; i++)
    write_camera(f, &cams[i]);
  int err = ferror(f) ? (errno ? errno : EIO) : 0;
  if (fclose(f) != 0 && !err)
    err = errno ? errno : EIO;
  if (!err)
    return HC_OK;
  if (regular) /* a truncated rig.yml is worse than none */
    remove(path);
  return hc_fail(HC_E_IO, "%s: write failed: %s", path, strerror(err));
}
