/* hullcast-hullcheck: accuracy of a hull.
 *   --rig RIG.yml --masks 'DIR/m_%d.png' --mesh MESH.ply [--radius PX]
 *       project the mesh into every camera: IoU with the mask, share of
 *       vertices on the silhouette within PX (2) pixels; a table, or
 *       --json.
 *   --rig RIG.yml --masks PATTERN --occ TRUTH.occ [--grid N] [--carve]
 *       hull occupancy at the ground-truth voxel centres against the
 *       synth take's occupancy grid (docs/synth.md). */
#include <errno.h>
#include <getopt.h>
#include <math.h>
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

/* A share, or null / "-" for a camera that sees no vertex (-1). */
static void print_share(double v, int json) {
  if (v < 0)
    printf(json ? "null" : "-");
  else
    printf(json ? "%.5f" : "%.2f %%", json ? v : 100 * v);
}

static int reproject(const hc_mesh *m, const hc_view *v, int n, double r,
                     int json) {
  hc_view_accuracy *a = calloc((size_t)n, sizeof *a);
  if (!a || hc_accuracy_views(m, v, n, r, a) != HC_OK) {
    free(a);
    return fail("accuracy");
  }
  double sum = 0, mn = 1, vmin = -1;
  if (!json)
    printf("| camera | IoU | vertices within %g px |\n|---|---|---|\n", r);
  for (int c = 0; c < n; c++) {
    double vin = a[c].vertices ? (double)a[c].vertices_in / a[c].vertices : -1;
    sum += a[c].iou;
    mn = a[c].iou < mn ? a[c].iou : mn;
    vmin = vin >= 0 && (vmin < 0 || vin < vmin) ? vin : vmin;
    printf(json ? "{\"camera\":%d,\"iou\":%.5f,\"vertices_in\":"
                : "| %d | %.4f | ",
           a[c].id, a[c].iou);
    print_share(vin, json);
    printf(json ? "}\n" : " |\n");
  }
  printf(json ? "{\"mean_iou\":%.5f,\"min_iou\":%.5f,\"min_vertices_in\":"
              : "| mean | %.4f (min %.4f) | min ",
         sum / n, mn);
  print_share(vmin, json);
  printf(json ? "}\n" : " |\n");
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

static void print_usage(FILE *f) {
  fprintf(f, "usage: hullcast-hullcheck --rig RIG --masks PATTERN "
             "(--mesh MESH.ply [--radius PX] [--json] | --occ F.occ "
             "[--grid N] [--carve])\n");
}

/* Bad usage: the synopsis on stderr, exit status 2. */
static int usage(void) {
  print_usage(stderr);
  return 2;
}

static void help(void) {
  print_usage(stdout);
  printf("Checks a hull against the silhouettes it came from, or against a\n"
         "synthetic take's occupancy grid.\n"
         "  --rig RIG        rig YAML (hullcast-calib, hullcast-synth)\n"
         "  --masks PATTERN  one mask per camera, %%d = camera id\n"
         "                   (e.g. 'take/cam%%02d/gt000000.png')\n"
         "  --mesh MESH.ply  project the mesh into every camera: IoU with its\n"
         "                   mask per view, and the share of vertices within\n"
         "                   --radius pixels (default 2, 0..%d) of every\n"
         "                   silhouette\n"
         "  --json           the --mesh figures as JSON on stdout\n"
         "  --occ F.occ      compare the masks' hull with an occupancy grid\n"
         "                   (hullcast-synth truth/), on --grid cells along\n"
         "                   the longest side (default 128, 2..4096); --carve\n"
         "                   carves voxels instead of the exact hull\n"
         "exit status 0, 1 when an input cannot be read or is empty, 2 for\n"
         "bad usage\n",
         HC_ACCURACY_MAX_RADIUS);
}

/* --radius: a number of pixels, 0..HC_ACCURACY_MAX_RADIUS (strtod alone
 * takes "nan", and atof made "abc" 0). */
static int parse_radius(const char *s, double *r) {
  char *end;
  errno = 0;
  *r = strtod(s, &end);
  if (end == s || *end || errno || !isfinite(*r) || *r < 0 ||
      *r > HC_ACCURACY_MAX_RADIUS) {
    fprintf(stderr,
            "hullcast-hullcheck: --radius '%s': expected pixels, 0..%d\n", s,
            HC_ACCURACY_MAX_RADIUS);
    return 0;
  }
  return 1;
}

/* --grid: cells along the longest side, 2..4096, digits only. */
static int parse_grid(const char *s, int *cells) {
  char *end;
  errno = 0;
  long v = strtol(s, &end, 10);
  if (end == s || *end || errno || v < 2 || v > 4096) {
    fprintf(stderr, "hullcast-hullcheck: --grid '%s': expected 2..4096\n", s);
    return 0;
  }
  *cells = (int)v;
  return 1;
}

/* A mesh without vertices or triangles has nothing to project: its
 * shares would read as a perfect 100 %. */
static int load_mesh(hc_mesh *m, const char *path) {
  if (hc_mesh_load_ply(m, path) != HC_OK)
    return fail("mesh");
  if (m->nv && m->nf)
    return 0;
  fprintf(stderr,
          "hullcast-hullcheck: error: mesh: %s: empty (%d vertices, "
          "%d triangles)\n",
          path, m->nv, m->nf);
  return 1;
}

typedef struct args {
  const char *rig, *masks, *mesh, *occ;
  double radius;
  int json, cells, carve;
} args;

/* 0: run; else the exit status (2: bad usage). */
static int parse_args(int argc, char **argv, args *a) {
  static const struct option opts[] = {
      {"rig", 1, 0, 'r'},  {"masks", 1, 0, 'm'},  {"mesh", 1, 0, 'e'},
      {"occ", 1, 0, 'o'},  {"radius", 1, 0, 'R'}, {"json", 0, 0, 'j'},
      {"grid", 1, 0, 'g'}, {"carve", 0, 0, 'c'},  {"help", 0, 0, 'h'},
      {0, 0, 0, 0}};
  *a = (args){.radius = 2, .cells = 128};
  int c;
  while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
    switch (c) {
    case 'r':
      a->rig = optarg;
      break;
    case 'm':
      a->masks = optarg;
      break;
    case 'e':
      a->mesh = optarg;
      break;
    case 'o':
      a->occ = optarg;
      break;
    case 'R':
      if (!parse_radius(optarg, &a->radius))
        return 2;
      break;
    case 'j':
      a->json = 1;
      break;
    case 'g':
      if (!parse_grid(optarg, &a->cells))
        return 2;
      break;
    case 'c':
      a->carve = 1;
      break;
    case 'h':
      help();
      return -1;
    default:
      return usage();
    }
  }
  if (!a->rig || !a->masks || (!a->mesh == !a->occ) || optind < argc)
    return usage();
  return 0;
}

static int tool_main(int argc, char **argv) {
  hc_log_set_program("hullcast-hullcheck");
  args a;
  int rc = parse_args(argc, argv, &a);
  if (rc)
    return rc < 0 ? 0 : rc; /* -1: --help */
  hc_rig_camera *cams;
  int n;
  if (hc_rig_load(a.rig, &cams, &n) != HC_OK)
    return fail("rig");
  hc_image *im = calloc((size_t)n, sizeof *im);
  hc_view *v = calloc((size_t)n, sizeof *v);
  rc = !im || !v;
  for (int i = 0; !rc && i < n; i++) {
    char path[4096];
    if (hc_pattern_format(a.masks, cams[i].id, path, sizeof path) != HC_OK ||
        hc_imread_mask(path, &im[i]) != HC_OK ||
        hc_view_from_rig(&v[i], &cams[i], &im[i]) != HC_OK)
      rc = fail("masks");
  }
  hc_mesh m = {0};
  if (!rc && a.mesh) {
    rc = load_mesh(&m, a.mesh);
    if (!rc)
      rc = reproject(&m, v, n, a.radius, a.json);
  } else if (!rc)
    rc = occupancy(v, n, a.occ, a.cells, a.carve);
  hc_mesh_release(&m);
  for (int i = 0; im && i < n; i++)
    hc_image_release(&im[i]);
  free(im);
  free(v);
  free(cams);
  return rc;
}

/* What the tool printed must have reached stdout (a full disk, a closed
 * pipe): lost output is exit status 1. */
int main(int argc, char **argv) {
  return hc_stdout_status(tool_main(argc, argv));
}
