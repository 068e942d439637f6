#include "offline.h"

#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "../geom/rig_read.h"
#include "../hull/frame.h"
#include "../shim/opencv_shim.h"

typedef struct {
  const char *rig, *masks, *out;
  int obj;
  hc_hull_core core;
  hc_hull_opts o;
} offline_args;

static int usage(FILE *f, int rc) {
  fprintf(f, "usage: hullcast-fuse --rig RIG.yml --masks 'DIR/name_%%d.png' "
             "--out DIR [--grid N | --voxel SIZE] [--bbox x0,y0,z0,x1,y1,z1] "
             "[--obj] [--carve] [--threads T] [--tol PX]\n");
  return rc;
}

static int parse(offline_args *a, int argc, char **argv) {
  static const struct option opts[] = {
      {"rig", 1, 0, 'r'},   {"masks", 1, 0, 'm'},  {"out", 1, 0, 'o'},
      {"grid", 1, 0, 'g'},  {"voxel", 1, 0, 'v'},  {"bbox", 1, 0, 'b'},
      {"obj", 0, 0, 'j'},   {"carve", 0, 0, 'c'},  {"threads", 1, 0, 't'},
      {"tol", 1, 0, 'T'},   {"help", 0, 0, 'h'},   {0, 0, 0, 0}};
  memset(a, 0, sizeof *a);
  hc_hull_opts_default(&a->o);
  optind = 1;
  int c;
  while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
    char *end = NULL;
    switch (c) {
    case 'r': a->rig = optarg; break;
    case 'm': a->masks = optarg; break;
    case 'o': a->out = optarg; break;
    case 'j': a->obj = 1; break;
    case 'c': a->core = HC_CORE_CARVE; break;
    case 'g': a->o.cells = (int)strtol(optarg, &end, 10); break;
    case 'v': a->o.voxel = strtod(optarg, &end); break;
    case 't': a->o.threads = (int)strtol(optarg, &end, 10); break;
    case 'T': a->o.tol_px = strtod(optarg, &end); break;
    case 'b': {
      double *b[6] = {&a->o.lo[0], &a->o.lo[1], &a->o.lo[2],
                      &a->o.hi[0], &a->o.hi[1], &a->o.hi[2]};
      end = optarg;
      for (int i = 0; i < 6; i++) {
        char *e;
        *b[i] = strtod(end, &e);
        if (e == end || (i < 5 && *e != ','))
          return fprintf(stderr, "hullcast-fuse: error: --bbox needs six "
                                 "comma-separated numbers\n"), 2;
        end = e + (i < 5);
      }
      a->o.have_box = 1;
      break;
    }
    case 'h': return usage(stdout, 0) ? 1 : -1;
    default: return usage(stderr, 2);
    }
    if (end && *end)
      return fprintf(stderr, "hullcast-fuse: error: bad number '%s'\n",
                     optarg), 2;
  }
  if (!a->rig || !a->masks || !a->out || optind != argc)
    return usage(stderr, 2);
  if (a->o.voxel < 0 || (a->o.voxel == 0 && (a->o.cells < 2 || a->o.cells > 4096)) ||
      a->o.threads < 1 || a->o.threads > 16)
    return fprintf(stderr, "hullcast-fuse: error: --grid 2..4096, --voxel > "
                           "0, --threads 1..16\n"), 2;
  return 0;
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
    HC_TRY(hc_imread(path, &masks[i], 1));
  }
  return HC_OK;
}

static int write_outputs(const offline_args *a, const hc_frame_result *r) {
  char path[4096];
  if (mkdir(a->out, 0777) != 0 && errno != EEXIST) {
    fprintf(stderr, "hullcast-fuse: error: %s: %s\n", a->out, strerror(errno));
    return 1;
  }
  snprintf(path, sizeof path, "%s/frame_%06d.%s", a->out, 0,
           a->obj ? "obj" : "ply");
  if ((a->obj ? hc_mesh_save_obj(&r->mesh, path)
              : hc_mesh_save_ply(&r->mesh, path)) != HC_OK)
    return fail("mesh");
  const hc_hull_stats *s = &r->stats;
  printf("{\"frame\":0,\"cameras\":%d,\"core\":\"%s\",\"box_ms\":%.3f,"
         "\"cones_ms\":%.3f,\"build_ms\":%.3f,\"cast_ms\":%.3f,"
         "\"mesh_ms\":%.3f,\"total_ms\":%.3f,\"rays\":%ld,\"hits\":%ld,"
         "\"cone_triangles\":%d,\"vertices\":%d,\"triangles\":%d,"
         "\"mesh\":\"%s\"}\n",
         r->cameras, a->core == HC_CORE_CARVE ? "carve" : "embree", s->box_ms,
         s->cones_ms, s->build_ms, s->cast_ms, r->mesh_ms, r->total_ms,
         s->rays, s->hits, s->triangles, r->mesh.nv, r->mesh.nf, path);
  fflush(stdout);
  return 0;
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
  hc_image *masks = calloc((size_t)n, sizeof *masks);
  hc_hull *h = NULL;
  hc_frame_result r = {0};
  if (!masks)
    rc = fail("memory");
  else if (load_masks(&a, cams, n, masks) != HC_OK)
    rc = fail("masks");
  else if (hc_hull_new(&h) != HC_OK)
    rc = fail("Embree");
  else if (hc_hull_frame(h, cams, masks, n, &a.o, a.core, &r) != HC_OK)
    rc = fail("hull");
  else
    rc = write_outputs(&a, &r);
  hc_frame_result_release(&r);
  hc_hull_free(h);
  for (int i = 0; masks && i < n; i++)
    hc_image_release(&masks[i]);
  free(masks);
  free(cams);
  return rc;
}
