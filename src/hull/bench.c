#include "bench.h"

#include <stdlib.h>
#include <string.h>

#include "../geom/calib.h"
#include "../shim/opencv_shim.h"
#include "frame.h"

#define BENCH_W 1024
#define BENCH_H 768

typedef struct {
  double box, cones, cast, mesh, total;
  int frames, triangles;
} bench_sum;

static hc_status load_lkB(const char *dir, hc_rig_camera **cams, int *n,
                          hc_image **masks) {
  char path[4096];
  snprintf(path, sizeof path, "%s/tsinghua-lkB/CalibParamsB.txt", dir);
  HC_TRY(hc_calib_read(HC_CALIB_TSINGHUA, path, cams, n, NULL));
  *masks = calloc((size_t)*n, sizeof **masks);
  if (!*masks)
    return hc_fail(HC_E_NOMEM, "bench: masks");
  for (int i = 0; i < *n; i++) {
    hc_calib_set_size(HC_CALIB_TSINGHUA, &(*cams)[i], BENCH_W, BENCH_H);
    /* Mask file K belongs to camera K of the calibration (issue 5). */
    snprintf(path, sizeof path,
             "%s/tsinghua-lkB/lkB_segmented/lkB_000%d_segmented.png", dir,
             (*cams)[i].id);
    HC_TRY(hc_imread(path, &(*masks)[i], 1));
  }
  return HC_OK;
}

/* frames reconstructions of the same masks; the first one (a warm-up that
 * also fills the per-rig caches) is not counted. */
static hc_status run_core(hc_hull *h, const hc_rig_camera *cams,
                          const hc_image *masks, int n, int cells,
                          hc_hull_core core, int frames, bench_sum *sum) {
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  o.cells = cells;
  o.core = core;
  memset(sum, 0, sizeof *sum);
  for (int f = 0; f <= frames; f++) {
    hc_frame_result r;
    HC_TRY(hc_hull_frame(h, cams, masks, n, &o, &r));
    if (f > 0) {
      sum->box += r.stats.box_ms;
      sum->cones += r.stats.cones_ms;
      sum->cast += r.stats.build_ms + r.stats.cast_ms;
      sum->mesh += r.mesh_ms;
      sum->total += r.total_ms;
      sum->frames++;
      sum->triangles = r.mesh.nf;
    }
    hc_frame_result_release(&r);
  }
  return HC_OK;
}

static void row(FILE *out, int cells, const char *core, const bench_sum *e,
                const bench_sum *c) {
  double k = 1.0 / e->frames, kc = 1.0 / c->frames;
  fprintf(out,
          "| %d | %s | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.2f | "
          "%.1f | %.1fx | %d |\n",
          cells, core, 1000 / (e->total * k), e->total * k,
          (e->box + e->cones) * k, e->cast * k, e->mesh * k, c->total * kc,
          1000 / (c->total * kc), c->mesh * kc, c->total * kc / (e->total * k),
          e->triangles);
  fflush(out);
}

int hc_bench_hull(const char *data_dir, FILE *out) {
  static const int grids[3] = {128, 256, 384};
  hc_rig_camera *cams = NULL;
  hc_image *masks = NULL;
  hc_hull *h = NULL;
  int n = 0;
  hc_status s = load_lkB(data_dir, &cams, &n, &masks);
  if (s == HC_OK)
    s = hc_hull_new(&h);
  if (s == HC_OK)
    fprintf(out,
            "hull: tsinghua-lkB, %d cameras %dx%d\n\n"
            "| grid | core | fps | ms | box+cones | cast | mesh | "
            "carve ms | carve fps | carve mesh | speed-up | triangles |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|\n",
            n, BENCH_W, BENCH_H);
  for (int g = 0; g < 3 && s == HC_OK; g++) {
    bench_sum im, e, c;
    s = run_core(h, cams, masks, n, grids[g], HC_CORE_IMAGE, 40, &im);
    if (s == HC_OK)
      s = run_core(h, cams, masks, n, grids[g], HC_CORE_EMBREE, 10, &e);
    if (s == HC_OK)
      s = run_core(h, cams, masks, n, grids[g], HC_CORE_CARVE, 4, &c);
    if (s == HC_OK)
      row(out, grids[g], "image", &im, &c);
    if (s == HC_OK)
      row(out, grids[g], "embree", &e, &c);
  }
  hc_hull_free(h);
  for (int i = 0; masks && i < n; i++)
    hc_image_release(&masks[i]);
  free(masks);
  free(cams);
  return s != HC_OK;
}
