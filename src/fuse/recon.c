#define _GNU_SOURCE
#include "recon.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "../core/log.h"
#include "../geom/rig_read.h"
#include "../hull/preview.h"
#include "../shim/opencv_shim.h"

static uint64_t realtime_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

static int rig_index(const hc_fuse_recon *r, int id) {
  for (int i = 0; i < r->ncams; i++)
    if (r->cams[i].id == id)
      return i;
  return -1;
}

hc_status hc_fuse_recon_open(hc_fuse_recon *r, const char *rig, int ncameras,
                             const char *out, const hc_hull_opts *o, int obj) {
  memset(r, 0, sizeof *r);
  HC_TRY(hc_rig_load(rig, &r->cams, &r->ncams));
  for (int c = 0; c < ncameras; c++)
    if (rig_index(r, c) < 0) {
      hc_fuse_recon_close(r);
      return hc_fail(HC_E_INVAL, "%s: no camera with id %d (--cameras %d)", rig,
                     c, ncameras);
    }
  if (mkdir(out, 0777) != 0 && errno != EEXIST) {
    hc_fuse_recon_close(r);
    return hc_fail(HC_E_IO, "%s: cannot create: %s", out, strerror(errno));
  }
  r->masks = calloc((size_t)r->ncams, sizeof *r->masks);
  r->sizes = calloc(2 * (size_t)ncameras, sizeof *r->sizes);
  hc_status s = r->masks && r->sizes ? hc_hull_new(&r->hull)
                                     : hc_fail(HC_E_NOMEM, "recon masks");
  for (int c = 0; s == HC_OK && c < ncameras; c++) {
    r->sizes[2 * c] = r->cams[rig_index(r, c)].width;
    r->sizes[2 * c + 1] = r->cams[rig_index(r, c)].height;
  }
  if (s != HC_OK) {
    hc_fuse_recon_close(r);
    return s;
  }
  r->opts = *o;
  r->out = out;
  r->obj = obj;
  r->log = stdout;
  return HC_OK;
}

static void log_frame(hc_fuse_recon *r, const hc_sync_frame *f,
                      const hc_frame_result *res, double latency_ms) {
  const hc_hull_stats *st = &res->stats;
  fprintf(r->log,
          "{\"frame\":%llu,\"cameras\":%d,\"complete\":%s,\"box_ms\":%.2f,"
          "\"cones_ms\":%.2f,\"build_ms\":%.2f,\"cast_ms\":%.2f,"
          "\"mesh_ms\":%.2f,\"total_ms\":%.2f,\"triangles\":%d,"
          "\"latency_ms\":%.2f}\n",
          (unsigned long long)f->seq, res->cameras,
          f->complete ? "true" : "false", st->box_ms, st->cones_ms,
          st->build_ms, st->cast_ms, res->mesh_ms, res->total_ms, res->mesh.nf,
          latency_ms);
  fflush(r->log);
}

void hc_fuse_recon_handoff(void *user, const hc_sync_frame *f) {
  hc_fuse_recon *r = user;
  uint64_t newest = 0;
  memset(r->masks, 0, (size_t)r->ncams * sizeof *r->masks);
  for (int c = 0; c < f->ncameras; c++) {
    int i = rig_index(r, c);
    if (i < 0 || !f->have[c])
      continue; /* a missing camera does not vote */
    r->masks[i] = f->masks[c];
    newest = f->ts_ns[c] > newest ? f->ts_ns[c] : newest;
  }
  hc_frame_result res;
  hc_status s =
      hc_hull_frame(r->hull, r->cams, r->masks, r->ncams, &r->opts, &res);
  char path[4096];
  if (s == HC_OK) {
    snprintf(path, sizeof path, "%s/frame_%06llu.%s", r->out,
             (unsigned long long)f->seq, r->obj ? "obj" : "ply");
    s = r->obj ? hc_mesh_save_obj(&res.mesh, path)
               : hc_mesh_save_ply(&res.mesh, path);
  }
  /* Capture (newest camera) to mesh on disk, both on CLOCK_REALTIME. */
  double latency_ms = (double)(int64_t)(realtime_ns() - newest) / 1e6;
  if (s == HC_OK) {
    snprintf(r->last, sizeof r->last, "%s", path);
    r->written++;
    r->latency_ms_sum += latency_ms;
    r->total_ms_sum += res.total_ms;
    log_frame(r, f, &res, latency_ms);
  } else {
    r->failed++;
    hc_error("frame %llu: reconstruction failed: %s",
             (unsigned long long)f->seq, hc_last_error());
  }
  hc_frame_result_release(&res);
}

/* The last mesh from an orbit view at 30 degrees, as a person wants to see
 * it after a take; PLY only (OBJ meshes are not read back). */
static void write_preview(const hc_fuse_recon *r) {
  hc_mesh m = {0};
  hc_preview_view pv;
  hc_image img = {0};
  hc_status s = r->obj ? hc_fail(HC_E_UNSUPPORTED, "--preview needs PLY output")
                       : hc_mesh_load_ply(&m, r->last);
  if (s == HC_OK)
    s = hc_preview_orbit_rig(&pv, &m, r->cams, r->ncams, 30.0, 640, 480);
  if (s == HC_OK)
    s = hc_mesh_preview(&m, &pv, &img);
  if (s == HC_OK)
    s = hc_imwrite(r->preview, &img);
  if (s == HC_OK)
    hc_info("preview of %s in %s", r->last, r->preview);
  else
    hc_error("--preview %s: %s", r->preview, hc_last_error());
  hc_image_release(&img);
  hc_mesh_release(&m);
}

void hc_fuse_recon_close(hc_fuse_recon *r) {
  if (r->preview && r->written)
    write_preview(r);
  if (r->out && (r->written || r->failed)) {
    double n = r->written ? (double)r->written : 1.0;
    hc_info("%ld meshes written to %s, %ld reconstructions failed; mean "
            "hull %.1f ms, mean capture-to-mesh latency %.1f ms",
            r->written, r->out, r->failed, r->total_ms_sum / n,
            r->latency_ms_sum / n);
    char path[4096];
    snprintf(path, sizeof path, "%s/recon.json", r->out);
    FILE *f = fopen(path, "w");
    if (f) {
      fprintf(f,
              "{\"meshes\":%ld,\"failed\":%ld,\"mean_hull_ms\":%.3f,"
              "\"mean_latency_ms\":%.3f}\n",
              r->written, r->failed, r->total_ms_sum / n,
              r->latency_ms_sum / n);
      fclose(f);
    }
  }
  hc_hull_free(r->hull);
  free(r->cams);
  free(r->masks);
  free(r->sizes);
  memset(r, 0, sizeof *r);
}
