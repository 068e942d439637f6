/* hullcast-hullcheck: accuracy of a hull.
 *   --rig RIG.yml --masks 'DIR/m_%d.png' --mesh MESH.ply [--radius PX]
 *       project the mesh into every camera: IoU with the mask, share of
 *       vertices on the silhouette within PX (2) pixels; a table, or
 *       --json.
 *   --rig RIG.yml --masks PATTERN --occ TRUTH.occ [--grid N] [--carve]
 *       hull occupancy at the ground-truth voxel centres against the
 *       synth take's occupancy grid (docs/synth.md). */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../src/geom/rig_read.h"
#include "../src/core/log.h"
#include "../src/hull/accuracy.h"
#include "../src/hull/carve.h"
#include "../src/hull/frame.h"
#include "../src/shim/opencv_shim.h"
#include "../src/synth/truth.h"

static int fail(const char *what) {
  fprintf(stderr, "hullcast-hullcheck: error: %s: %s\n", what, hc_last_error());
  return 1;
}

static int reproject(const hc_mesh *m, const hc_view *v, int n, double r,
                     int json) {
  hc_view_accuracy *a = calloc((size_t)n, sizeof *a);
  if (!a || hc_accuracy_views(m, v, n, r, a) != HC_OK) {
    free(a);
    return fail("accuracy");
  }
  double sum = 0, mn = 1, vmin = 1;
  if (!json)
    printf("| camera | IoU | vertices within %.0f px |\n|---|---|---|\n", r);
  for (int c = 0; c < n; c++) {
    double vin = a[c].vertices ? (double)a[c].vertices_in / a[c].vertices : 1;
    sum += a[c].iou;
    mn = a[c].iou < mn ? a[c].iou : mn;
    vmin = vin < vmin ? vin : vmin;
    if (json)
      printf("{\"camera\":%d,\"iou\":%.5f,\"vertices_in\":%.5f}\n", a[c].id,
             a[c].iou, vin);
    else
      printf("| %d | %.4f | %.2f %% |\n", a[c].id, a[c].iou, 100 * vin);
  }
  if (json)
    printf("{\"mean_iou\":%.5f,\"min_iou\":%.5f,\"min_vertices_in\":%.5f}\n",
           sum / n, mn, vmin);
  else
    printf("| mean | %.4f (min %.4f) | min %.2f %% |\n", sum / n, mn,
           100 * vmin);
  free(a);
  return 0;
}

static int occupancy(const hc_view *v, int n, const char *occ, int cells,
                     int carve) {
  hc_occ gt;
  if (hc_occ_read(&gt, occ) != HC_OK)
    return fail("occupancy");
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  o.cells = cells;
  hc_hull_grid g;
  hc_hull *h = NULL;
  hc_hull_stats st;
  hc_status s = HC_OK;
  if (carve) {
    double lo[3], hi[3];
    s = hc_hull_common_view(v, n, lo, hi);
    if (s == HC_OK)
      s = hc_grid_setup(&g, lo, hi, cells, 0);
    if (s == HC_OK)
      s = hc_carve(v, n, &g, 2);
  } else if ((s = hc_hull_new(&h)) == HC_OK)
    s = hc_hull_compute(h, v, n, &o, &g, &st);
  hc_hull_free(h);
  if (s != HC_OK) {
    hc_occ_release(&gt);
    return fail("hull");
  }
  long tp = 0, fp = 0, fn = 0;
  for (int k = 0; k < gt.nz; k++)
    for (int j = 0; j < gt.ny; j++)
      for (int i = 0; i < gt.nx; i++) {
        double X[3] = {gt.origin[0] + (i + 0.5) * gt.voxel,
                       gt.origin[1] + (j + 0.5) * gt.voxel,
                       gt.origin[2] + (k + 0.5) * gt.voxel};
        int t = gt.v[((size_t)k * gt.ny + j) * gt.nx + i] != 0;
        int p = hc_grid_inside_point(&g, X);
        tp += t && p, fp += !t && p, fn += t && !p;
      }
  printf("{\"occupancy_iou\":%.5f,\"precision\":%.5f,\"recall\":%.5f,"
         "\"truth_voxels\":%ld,\"hull_voxels\":%ld}\n",
         tp + fp + fn ? (double)tp / (tp + fp + fn) : 1,
         tp + fp ? (double)tp / (tp + fp) : 1,
         tp + fn ? (double)tp / (tp + fn) : 1, tp + fn, tp + fp);
  hc_grid_release(&g);
  hc_occ_release(&gt);
  return 0;
}

int main(int argc, char **argv) {
  hc_log_set_program("hullcast-hullcheck");
  const char *rig = NULL, *masks = NULL, *mesh = NULL, *occ = NULL;
  double radius = 2;
  int json = 0, cells = 128, carve = 0, c;
  static const struct option opts[] = {
      {"rig", 1, 0, 'r'},  {"masks", 1, 0, 'm'},  {"mesh", 1, 0, 'e'},
      {"occ", 1, 0, 'o'},  {"radius", 1, 0, 'R'}, {"json", 0, 0, 'j'},
      {"grid", 1, 0, 'g'}, {"carve", 0, 0, 'c'},  {0, 0, 0, 0}};
  while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
    if (c == 'r')
      rig = optarg;
    else if (c == 'm')
      masks = optarg;
    else if (c == 'e')
      mesh = optarg;
    else if (c == 'o')
      occ = optarg;
    else if (c == 'R')
      radius = atof(optarg);
    else if (c == 'j')
      json = 1;
    else if (c == 'g')
      cells = atoi(optarg);
    else if (c == 'c')
      carve = 1;
    else
      return 2;
  }
  if (!rig || !masks || (!mesh == !occ) || radius < 0 || cells < 2 ||
      cells > 4096) {
    fprintf(stderr, "usage: hullcast-hullcheck --rig RIG --masks PATTERN "
                    "(--mesh MESH.ply [--radius PX] [--json] | --occ F.occ "
                    "[--grid N] [--carve])\n");
    return 2;
  }
  hc_rig_camera *cams;
  int n;
  if (hc_rig_load(rig, &cams, &n) != HC_OK)
    return fail("rig");
  hc_image *im = calloc((size_t)n, sizeof *im);
  hc_view *v = calloc((size_t)n, sizeof *v);
  int rc = !im || !v;
  for (int i = 0; !rc && i < n; i++) {
    char path[4096];
    if (hc_pattern_format(masks, cams[i].id, path, sizeof path) != HC_OK ||
        hc_imread_mask(path, &im[i]) != HC_OK ||
        hc_view_from_rig(&v[i], &cams[i], &im[i]) != HC_OK)
      rc = fail("masks");
  }
  hc_mesh m = {0};
  if (!rc && mesh) {
    rc = hc_mesh_load_ply(&m, mesh) != HC_OK ? fail("mesh") : 0;
    if (!rc)
      rc = reproject(&m, v, n, radius, json);
  } else if (!rc)
    rc = occupancy(v, n, occ, cells, carve);
  hc_mesh_release(&m);
  for (int i = 0; im && i < n; i++)
    hc_image_release(&im[i]);
  free(im);
  free(v);
  free(cams);
  return rc;
}
