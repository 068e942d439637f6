#include "offline.h"

#include <errno.h>
#include <getopt.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "../geom/rig_read.h"
#include "../core/json.h"
#include "../core/timing.h"
#include "../hull/colour.h"
#include "../hull/frame.h"
#include "../hull/preview.h"
#include "../net/fuse_opts.h"
#include "../shim/opencv_shim.h"

typedef struct {
  const char *rig, *masks, *out, *colour, *preview;
  int obj;
  hc_hull_opts o;
  int preview_cam, have_preview_cam; /* rig camera id */
  int have_orbit;
  double orbit; /* degrees */
  int pw, ph;   /* preview size; 0: default */
} offline_args;

typedef struct {
  double colour_load_ms, colour_ms, preview_ms;
  hc_colour_stats colour;
  int coloured, previewed; /* made: their JSON fields are printed */
} extras;

static int usage(FILE *f, int rc) {
  fprintf(
      f,
      "usage: hullcast-fuse --rig RIG.yml --masks 'DIR/name_%%d.png' "
      "--out DIR [--grid N | --voxel SIZE] [--bbox x0,y0,z0,x1,y1,z1] "
      "[--obj] [--carve] [--threads T] [--tol PX] [--colour 'DIR/img_%%d.png'] "
      "[--preview FILE.png [--preview-camera ID | --preview-orbit DEG] "
      "[--preview-size WxH]]\n"
      "  --grid 2..4096 cells on the longest side (default 128), --voxel > 0,\n"
      "  --threads 1..16, --tol 0 < PX < 1 (default 0.5). A grid holds at "
      "most\n"
      "  2e9 nodes, (nx+3)(ny+3)(nz+3), and 8192 cells an axis: a cube-like\n"
      "  box fits --grid 1256 at most (checked at start with --bbox).\n"
      "  Exit status 0, 1 when an output was lost (the mesh, the JSON line,\n"
      "  the colours or the preview; the mesh is kept when only those fail),\n"
      "  2 for bad options.\n");
  return rc;
}

static int bad_value(const char *opt, const char *arg, const char *want) {
  fprintf(stderr, "hullcast-fuse: error: --%s: '%s' is not %s\n", opt, arg,
          want);
  return 2;
}

/* A whole-argument number in lo..hi (open: both bounds excluded); NaN
 * and infinities never pass. 0, else 2 with the option named. */
static int num_arg(const char *opt, const char *arg, double lo, double hi,
                   int open, double *v) {
  char *e;
  errno = 0;
  double x = strtod(arg, &e);
  int in = open ? x > lo && x < hi : x >= lo && x <= hi;
  char want[80];
  snprintf(want, sizeof want, "a number in %s%g, %g%s", open ? "(" : "[", lo,
           hi, open ? ")" : "]");
  if (e == arg || *e || errno == ERANGE || !isfinite(x) || !in)
    return bad_value(opt, arg, want);
  *v = x;
  return 0;
}

/* A whole-argument integer in lo..hi (strtol's long, not cut to int). */
static int int_arg(const char *opt, const char *arg, long lo, long hi, int *v) {
  char *e;
  errno = 0;
  long x = strtol(arg, &e, 10);
  char want[80];
  snprintf(want, sizeof want, "an integer in %ld..%ld", lo, hi);
  if (e == arg || *e || errno == ERANGE || x < lo || x > hi)
    return bad_value(opt, arg, want);
  *v = (int)x;
  return 0;
}

static int parse_bbox(offline_args *a, const char *arg) {
  double *b[6] = {&a->o.lo[0], &a->o.lo[1], &a->o.lo[2],
                  &a->o.hi[0], &a->o.hi[1], &a->o.hi[2]};
  const char *p = arg;
  for (int i = 0; i < 6; i++) {
    char *e;
    *b[i] = strtod(p, &e);
    if (e == p || (i < 5 && *e != ',') || (i == 5 && *e) || !isfinite(*b[i]))
      return bad_value("bbox", arg, "six comma-separated finite numbers");
    p = e + (i < 5);
  }
  for (int d = 0; d < 3; d++)
    if (!(a->o.lo[d] < a->o.hi[d]))
      return bad_value("bbox", arg, "x0,y0,z0 below x1,y1,z1 on every axis");
  a->o.have_box = 1;
  return 0;
}

static int parse_size(offline_args *a, const char *arg) {
  char *e;
  long w = strtol(arg, &e, 10), h = *e == 'x' ? strtol(e + 1, &e, 10) : 0;
  if (*e || w < 1 || h < 1 || w > HC_IMAGE_MAX_SIDE || h > HC_IMAGE_MAX_SIDE)
    return fprintf(stderr,
                   "hullcast-fuse: error: --preview-size WxH, "
                   "1..%d\n",
                   HC_IMAGE_MAX_SIDE),
           2;
  a->pw = (int)w, a->ph = (int)h;
  return 0;
}

static int parse(offline_args *a, int argc, char **argv) {
  static const struct option opts[] = {
      {"rig", 1, 0, 'r'},           {"masks", 1, 0, 'm'},
      {"out", 1, 0, 'o'},           {"grid", 1, 0, 'g'},
      {"voxel", 1, 0, 'v'},         {"bbox", 1, 0, 'b'},
      {"obj", 0, 0, 'j'},           {"carve", 0, 0, 'c'},
      {"threads", 1, 0, 't'},       {"tol", 1, 0, 'T'},
      {"help", 0, 0, 'h'},          {"colour", 1, 0, 'C'},
      {"preview", 1, 0, 'p'},       {"preview-camera", 1, 0, 'P'},
      {"preview-orbit", 1, 0, 'O'}, {"preview-size", 1, 0, 'S'},
      {"core", 1, 0, 'K'},          {0, 0, 0, 0}};
  memset(a, 0, sizeof *a);

  hc_hull_opts_default(&a->o);
  optind = 1;
  int c;
  while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
    switch (c) {
    case 'r':
      a->rig = optarg;
      break;
    case 'm':
      a->masks = optarg;
      break;
    case 'o':
      a->out = optarg;
      break;
    case 'j':
      a->obj = 1;
      break;
    case 'c':
      a->o.core = HC_CORE_CARVE;
      break;
    case 'K':
      if (!strcmp(optarg, "image"))
        a->o.core = HC_CORE_IMAGE;
      else if (!strcmp(optarg, "embree"))
        a->o.core = HC_CORE_EMBREE;
      else if (!strcmp(optarg, "carve"))
        a->o.core = HC_CORE_CARVE;
      else
        return fprintf(stderr,
                       "hullcast-fuse: error: --core image|embree|"
                       "carve, got '%s'\n",
                       optarg),
               2;
      break;
    case 'g':
      if (int_arg("grid", optarg, 2, 4096, &a->o.cells))
        return 2;
      break;
    case 'v': /* above 1e9 every box is one voxel */
      if (num_arg("voxel", optarg, 0, 1e9, 1, &a->o.voxel))
        return 2;
      break;
    case 't':
      if (int_arg("threads", optarg, 1, 16, &a->o.threads))
        return 2;
      break;
    case 'T': /* the cones' simplification needs (0, 1): cones.c */
      if (num_arg("tol", optarg, 0, 1, 1, &a->o.tol_px))
        return 2;
      break;
    case 'C':
      a->colour = optarg;
      break;
    case 'p':
      a->preview = optarg;
      break;
    case 'P':
      if (int_arg("preview-camera", optarg, INT_MIN, INT_MAX, &a->preview_cam))
        return 2;
      a->have_preview_cam = 1;
      break;
    case 'O': {
      char *e;
      a->orbit = strtod(optarg, &e);
      if (e == optarg || *e || !isfinite(a->orbit))
        return bad_value("preview-orbit", optarg, "a finite number (degrees)");
      a->have_orbit = 1;
      break;
    }
    case 'b':
      if (parse_bbox(a, optarg))
        return 2;
      break;
    case 'S':
      if (parse_size(a, optarg))
        return 2;
      break;
    case 'h':
      return usage(stdout, 0) ? 1 : -1;
    default:
      return usage(stderr, 2);
    }
  }
  if (!a->rig || !a->masks || !a->out || optind != argc)
    return usage(stderr, 2);
  if (hc_fuse_check_grid(&a->o) != HC_OK)
    return fprintf(stderr, "hullcast-fuse: error: %s\n", hc_last_error()), 2;
  if (a->have_preview_cam && a->have_orbit)
    return fprintf(stderr, "hullcast-fuse: error: --preview-camera or "
                           "--preview-orbit, not both\n"),
           2;
  if (!a->preview && (a->have_preview_cam || a->have_orbit || a->pw))
    return fprintf(stderr, "hullcast-fuse: error: --preview-* options need "
                           "--preview FILE.png\n"),
           2;
  return 0;
}

static int rig_camera(const hc_rig_camera *cams, int n, int id) {
  for (int k = 0; k < n; k++)
    if (cams[k].id == id)
      return k;
  return -1;
}

static int fail(const char *what) {
  fprintf(stderr, "hullcast-fuse: error: %s: %s\n", what, hc_last_error());
  return 1;
}

static hc_status load_masks(const offline_args *a, const hc_rig_camera *cams,
                            int n, hc_image *masks) {
  for (int i = 0; i < n; i++) {
    char path[4096];
    HC_TRY(hc_pattern_format(a->masks, cams[i].id, path, sizeof path));
    HC_TRY(hc_imread_mask(path, &masks[i]));
  }
  return HC_OK;
}

/* --colour: each rig camera's colour image (the pattern takes its id). */
static hc_status colour_mesh(const offline_args *a, const hc_rig_camera *cams,
                             int n, hc_mesh *m, extras *x) {
  uint64_t t0 = hc_now_ns();
  hc_view *v = calloc((size_t)n, sizeof *v);
  hc_image *img = calloc((size_t)n, sizeof *img);
  hc_status s = v && img ? HC_OK : hc_fail(HC_E_NOMEM, "colour images");
  for (int i = 0; i < n && s == HC_OK; i++) {
    char path[4096];
    s = hc_pattern_format(a->colour, cams[i].id, path, sizeof path);
    if (s == HC_OK)
      s = hc_imread(path, &img[i], 3);
    if (s == HC_OK)
      s = hc_view_from_rig(&v[i], &cams[i], NULL);
  }
  x->colour_load_ms = (double)(hc_now_ns() - t0) / 1e6;
  t0 = hc_now_ns();
  if (s == HC_OK)
    s = hc_mesh_colour(m, v, img, n, a->o.threads, &x->colour);
  for (int i = 0; img && i < n; i++)
    hc_image_release(&img[i]);
  free(img);
  free(v);
  x->colour_ms = (double)(hc_now_ns() - t0) / 1e6;
  return s;
}

/* --preview: a rig camera (the first, or --preview-camera ID) at its own
 * size, or an orbit view (800x600), unless --preview-size says. */
static hc_status preview_mesh(const offline_args *a, const hc_rig_camera *cams,
                              int n, const hc_mesh *m, extras *x) {
  uint64_t t0 = hc_now_ns();
  hc_preview_view pv;
  if (a->have_orbit)
    HC_TRY(hc_preview_orbit_rig(&pv, m, cams, n, a->orbit, a->pw ? a->pw : 800,
                                a->ph ? a->ph : 600));
  else {
    int k = a->have_preview_cam ? rig_camera(cams, n, a->preview_cam) : 0;
    if (k < 0 || n < 1)
      return hc_fail(HC_E_INVAL,
                     "--preview-camera %d: no such camera in "
                     "the rig",
                     a->preview_cam);
    HC_TRY(hc_preview_from_rig(&pv, &cams[k], a->pw, a->ph));
  }
  hc_image im;
  HC_TRY(hc_mesh_preview(m, &pv, &im));
  hc_status s = hc_imwrite(a->preview, &im);
  hc_image_release(&im);
  x->preview_ms = (double)(hc_now_ns() - t0) / 1e6;
  return s;
}

static int write_mesh(const offline_args *a, const hc_frame_result *r,
                      char *path, size_t len) {
  if (mkdir(a->out, 0777) != 0 && errno != EEXIST) {
    fprintf(stderr, "hullcast-fuse: error: %s: %s\n", a->out, strerror(errno));
    return 1;
  }
  snprintf(path, len, "%s/frame_%06d.%s", a->out, 0, a->obj ? "obj" : "ply");
  if ((a->obj ? hc_mesh_save_obj(&r->mesh, path)
              : hc_mesh_save_ply(&r->mesh, path)) != HC_OK)
    return fail("mesh");
  return 0;
}

/* The JSON line; colour and preview fields only for what was made. */
static int print_line(const offline_args *a, const hc_frame_result *r,
                      const extras *x, const char *path) {
  const hc_hull_stats *s = &r->stats;
  /* 0 exactly: not measured (a frame with nothing to see returns before
   * the box is timed), which is not a time of 0. */
  char box[32] = "null";
  if (s->box_ms > 0)
    snprintf(box, sizeof box, "%.3f", s->box_ms);
  printf("{\"frame\":0,\"cameras\":%d,\"core\":\"%s\",\"box_ms\":%s,"
         "\"cones_ms\":%.3f,\"build_ms\":%.3f,\"cast_ms\":%.3f,"
         "\"mesh_ms\":%.3f,\"total_ms\":%.3f,\"rays\":%ld,\"hits\":%ld,"
         "\"cone_edges\":%d,\"cone_triangles\":%d,\"vertices\":%d,"
         "\"triangles\":%d,\"mesh\":",
         r->cameras,
         a->o.core == HC_CORE_CARVE    ? "carve"
         : a->o.core == HC_CORE_EMBREE ? "embree"
                                       : "image",
         box, s->cones_ms, s->build_ms, s->cast_ms, r->mesh_ms, r->total_ms,
         s->rays, s->hits, s->cone_edges, s->triangles, r->mesh.nv, r->mesh.nf);
  hc_json_str(stdout, path); /* a path may hold quotes or backslashes */
  if (x->coloured)
    printf(",\"colour_load_ms\":%.3f,\"colour_ms\":%.3f,\"coloured\":%d,"
           "\"unseen\":%d,\"colour_rays\":%ld",
           x->colour_load_ms, x->colour_ms, x->colour.coloured,
           x->colour.unseen, x->colour.rays);
  if (x->previewed) {
    printf(",\"preview_ms\":%.3f,\"preview\":", x->preview_ms);
    hc_json_str(stdout, a->preview);
  }
  printf("}\n");
  /* The JSON line is the run's record: lost (stdout on a full disk), the
   * run lost output. */
  if (fflush(stdout) != 0 || ferror(stdout)) {
    fprintf(stderr, "hullcast-fuse: error: stdout: JSON line not written: %s\n",
            strerror(errno));
    return 1;
  }
  return 0;
}

/* The mesh is written before the preview is tried, and without colours
 * when --colour fails: a finished hull is never thrown away for an extra
 * that failed (that extra is the lost output, exit status 1). */
static int write_outputs(const offline_args *a, const hc_rig_camera *cams,
                         int n, hc_frame_result *r) {
  extras x = {0};
  int rc = 0;
  if (a->colour && colour_mesh(a, cams, n, &r->mesh, &x) != HC_OK) {
    rc = fail("colour");
    free(r->mesh.rgb);
    r->mesh.rgb = NULL;
  } else
    x.coloured = a->colour != NULL;
  char path[4096];
  if (write_mesh(a, r, path, sizeof path))
    return 1;
  if (a->preview && preview_mesh(a, cams, n, &r->mesh, &x) != HC_OK)
    rc = fail("preview");
  else
    x.previewed = a->preview != NULL;
  return print_line(a, r, &x, path) || rc;
}

int hc_fuse_offline_main(int argc, char **argv) {
  offline_args a;
  int rc = parse(&a, argc, argv);
  if (rc)
    return rc < 0 ? 0 : rc;
  hc_rig_camera *cams;
  int n;
  if (hc_rig_load(a.rig, &cams, &n) != HC_OK)
    return fail("rig");
  if (a.have_preview_cam && rig_camera(cams, n, a.preview_cam) < 0) {
    fprintf(stderr,
            "hullcast-fuse: error: --preview-camera %d: no such camera in "
            "%s\n",
            a.preview_cam, a.rig);
    free(cams);
    return 2; /* bad usage, found before the masks are read */
  }
  hc_image *masks = calloc((size_t)n, sizeof *masks);
  hc_hull *h = NULL;
  hc_frame_result r = {0};
  if (!masks)
    rc = fail("memory");
  else if (load_masks(&a, cams, n, masks) != HC_OK)
    rc = fail("masks");
  else if (hc_hull_new(&h) != HC_OK)
    rc = fail("Embree");
  else if (hc_hull_frame(h, cams, masks, n, &a.o, &r) != HC_OK)
    rc = fail("hull");
  else
    rc = write_outputs(&a, cams, n, &r);
  hc_frame_result_release(&r);
  hc_hull_free(h);
  for (int i = 0; masks && i < n; i++)
    hc_image_release(&masks[i]);
  free(masks);
  free(cams);
  return rc;
}
