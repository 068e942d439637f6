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
  struct stat st;
  if (mkdir(out, 0777) != 0 && errno != EEXIST) {
    hc_fuse_recon_close(r);
    return hc_fail(HC_E_IO, "%s: cannot create: %s", out, strerror(errno));
  }
  if (stat(out, &st) != 0 || !S_ISDIR(st.st_mode)) {
    hc_fuse_recon_close(r);
    return hc_fail(HC_E_INVAL, "--out %s: not a folder", out);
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

/* latency: "%.2f" of the latency, or "null" without a trusted clock. A
 * line that cannot be written (stdout on a full disk) is lost output:
 * counted, named once, and the session ends in exit status 1. */
static void log_frame(hc_fuse_recon *r, const hc_sync_frame *f,
                      const hc_frame_result *res, const char *latency) {
  const hc_hull_stats *st = &res->stats;
  char box[32] = "null"; /* 0 exactly: an empty frame, box not timed */
  if (st->box_ms > 0)
    snprintf(box, sizeof box, "%.2f", st->box_ms);
  int bad = fprintf(r->log,
                    "{\"frame\":%llu,\"run\":%u,\"cameras\":%d,\"complete\":%s,"
                    "\"box_ms\":%s,"
                    "\"cones_ms\":%.2f,\"build_ms\":%.2f,\"cast_ms\":%.2f,"
                    "\"mesh_ms\":%.2f,\"total_ms\":%.2f,\"triangles\":%d,"
                    "\"latency_ms\":%s}\n",
                    (unsigned long long)f->seq, r->names.run, res->cameras,
                    f->complete ? "true" : "false", box, st->cones_ms,
                    st->build_ms, st->cast_ms, res->mesh_ms, res->total_ms,
                    res->mesh.nf, latency) < 0;
  bad |= fflush(r->log) != 0;
  if (!bad)
    return;
  if (!r->log_lost++)
    hc_error("frame %llu: JSON line not written: %s",
             (unsigned long long)f->seq, strerror(errno));
  clearerr(r->log); /* count each later line on its own */
}

/* Arrival and capture share CLOCK_REALTIME only if the node's clock is
 * right; one far off would turn the latency figures into nonsense. */
uint64_t hc_fuse_recon_capture_ns(hc_fuse_recon *r, const hc_sync_frame *f) {
  uint64_t newest = 0;
  for (int c = 0; c < f->ncameras; c++) {
    if (!f->have[c])
      continue;
    uint64_t ts = f->ts_ns[c], at = f->arrive_ns[c];
    if (ts <= at + HC_RECON_CLOCK_AHEAD_NS &&
        ts + HC_RECON_CLOCK_BEHIND_NS >= at) {
      newest = ts > newest ? ts : newest;
      continue;
    }
    r->counts.latency_skipped_clock++;
    if (hc_camera_flag_first(r->clock_warned, (unsigned)c))
      hc_warn("camera %d: capture time %.3f s off its arrival: its clock is "
              "wrong; left out of the latency figures",
              c, ((double)ts - (double)at) / 1e9);
  }
  return newest;
}

void hc_fuse_recon_handoff(void *user, const hc_sync_frame *f) {
  hc_fuse_recon *r = user;
  memset(r->masks, 0, (size_t)r->ncams * sizeof *r->masks);
  for (int c = 0; c < f->ncameras; c++) {
    int i = rig_index(r, c);
    if (i < 0 || !f->have[c])
      continue; /* a missing camera does not vote */
    r->masks[i] = f->masks[c];
  }
  hc_frame_result res;
  hc_status s =
      hc_hull_frame(r->hull, r->cams, r->masks, r->ncams, &r->opts, &res);
  int made = s == HC_OK;
  char path[4096], run[16];
  if (made) {
    if (hc_sync_naming_suffix(&r->names, f, run, sizeof run))
      hc_warn("frame %llu: the rig's numbering started again: meshes are "
              "named frame_%%06llu%s from here, the earlier ones are kept",
              (unsigned long long)f->seq, run);
    snprintf(path, sizeof path, "%s/frame_%06llu%s.%s", r->out,
             (unsigned long long)f->seq, run, r->obj ? "obj" : "ply");
    s = r->obj ? hc_mesh_save_obj(&res.mesh, path)
               : hc_mesh_save_ply(&res.mesh, path);
  }
  /* Capture (newest camera) to mesh on disk, both on CLOCK_REALTIME; a
   * replay's capture times are the recording's, hours ago maybe. */
  uint64_t newest = r->replay ? 0 : hc_fuse_recon_capture_ns(r, f);
  double latency_ms = (double)(int64_t)(realtime_ns() - newest) / 1e6;
  char latency[32] = "null";
  if (s == HC_OK) {
    snprintf(r->last, sizeof r->last, "%s", path);
    r->counts.meshes++;
    if (newest) {
      r->latency_n++;
      r->latency_ms_sum += latency_ms;
      snprintf(latency, sizeof latency, "%.2f", latency_ms);
    }
    r->total_ms_sum += res.total_ms;
    log_frame(r, f, &res, latency);
  } else if (!made) {
    r->counts.failed++;
    hc_warn("frame %llu: no hull: %s", (unsigned long long)f->seq,
            hc_last_error());
  } else {
    r->counts.write_failed++;
    hc_error("frame %llu: mesh not written: %s", (unsigned long long)f->seq,
             hc_last_error());
  }
  hc_frame_result_release(&res);
}

/* The last mesh from an orbit view at 30 degrees, as a person wants to see
 * it after a take; PLY only (OBJ meshes are not read back). */
static hc_status write_preview(const hc_fuse_recon *r) {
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
  return s;
}

static hc_status write_summary(const hc_fuse_recon *r) {
  const hc_fuse_handoff_counts *k = &r->counts;
  double n = k->meshes ? (double)k->meshes : 1.0;
  char lat[32] = "null"; /* none measured: a replay, or no clock trusted */
  if (r->latency_n)
    snprintf(lat, sizeof lat, "%.3f", r->latency_ms_sum / (double)r->latency_n);
  hc_info("%llu meshes written to %s, %llu frames without a hull, %llu "
          "meshes not written; mean hull %.1f ms, mean capture-to-mesh "
          "latency %s ms (%llu camera times left out: clock)",
          (unsigned long long)k->meshes, r->out, (unsigned long long)k->failed,
          (unsigned long long)k->write_failed, r->total_ms_sum / n, lat,
          (unsigned long long)k->latency_skipped_clock);
  char path[4200];
  snprintf(path, sizeof path, "%s/recon.json", r->out);
  FILE *f = fopen(path, "w");
  if (!f)
    return hc_fail(HC_E_IO, "%s: %s", path, strerror(errno));
  fprintf(f,
          "{\"meshes\":%llu,\"failed\":%llu,\"write_failed\":%llu,"
          "\"mean_hull_ms\":%.3f,\"mean_latency_ms\":%s,"
          "\"latency_skipped_clock\":%llu}\n",
          (unsigned long long)k->meshes, (unsigned long long)k->failed,
          (unsigned long long)k->write_failed, r->total_ms_sum / n, lat,
          (unsigned long long)k->latency_skipped_clock);
  if (fclose(f) != 0)
    return hc_fail(HC_E_IO, "%s: write failed", path);
  return HC_OK;
}

hc_status hc_fuse_recon_finish(hc_fuse_recon *r) {
  hc_status p = HC_OK, w = HC_OK;
  if (r->preview && r->counts.meshes)
    p = write_preview(r);
  if (r->out &&
      (r->counts.meshes || r->counts.failed || r->counts.write_failed))
    w = write_summary(r);
  if (w != HC_OK)
    return w;
  if (r->counts.write_failed)
    return hc_fail(HC_E_IO, "%llu meshes made but not written",
                   (unsigned long long)r->counts.write_failed);
  if (p != HC_OK)
    return hc_fail(HC_E_IO, "--preview %s not written", r->preview);
  if (r->log_lost)
    return hc_fail(HC_E_IO, "%llu per-frame JSON lines not written",
                   (unsigned long long)r->log_lost);
  return HC_OK;
}

void hc_fuse_recon_close(hc_fuse_recon *r) {
  hc_hull_free(r->hull);
  free(r->cams);
  free(r->masks);
  free(r->sizes);
  memset(r, 0, sizeof *r);
}
