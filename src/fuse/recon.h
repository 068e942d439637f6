/* Network-mode reconstruction: the synchroniser's per-frame hand-off runs
 * the visual hull on the cameras that arrived and writes one mesh per
 * frame plus a JSON line (cameras, times, triangles, latency). */
#ifndef HC_FUSE_RECON_H
#define HC_FUSE_RECON_H

#include <stdio.h>

#include "../geom/rig.h"
#include "../hull/frame.h"
#include "../codec/packet.h"
#include "../net/fuse.h"
#include "../net/sync.h"

/* A capture time more than this after its packet's arrival (a node clock
 * ahead), or this much before it (a clock far behind), is left out of
 * the latency figures. */
#define HC_RECON_CLOCK_AHEAD_NS 50000000ull
#define HC_RECON_CLOCK_BEHIND_NS 60000000000ull

typedef struct hc_fuse_recon {
  hc_rig_camera *cams;
  int ncams;
  hc_hull *hull;
  hc_hull_opts opts;
  const char *out;
  int obj;
  hc_sync_naming names; /* frame_%06llu_rK after a restarted numbering */
  FILE *log;            /* JSON lines, one per frame */
  uint64_t log_lost;    /* lines that could not be written to log */
  hc_image *masks;      /* [ncams], borrowed per call */
  int *sizes;           /* [2 * ncameras]: rig image size by packet camera */
  const char *preview;  /* render the last mesh here at close (or NULL) */
  char last[4096];      /* path of the last mesh written */
  hc_fuse_handoff_counts counts; /* meshes, failed, latency_skipped_clock */
  uint64_t latency_n;            /* meshes with a latency */
  double latency_ms_sum, total_ms_sum;
  hc_camera_flags clock_warned;
  int replay; /* arrival times are the recording's: no latency */
} hc_fuse_recon;

/* Loads the rig and checks that every packet camera id 0..ncameras-1 has
 * a rig camera (its image size in sizes, for the receiver to check).
 * out: directory for frame_%06llu.ply (created). */
/* o->core picks the hull core (image by default). */
hc_status hc_fuse_recon_open(hc_fuse_recon *r, const char *rig, int ncameras,
                             const char *out, const hc_hull_opts *o, int obj);
void hc_fuse_recon_handoff(void *user, const hc_sync_frame *f);
/* The newest capture time of f's cameras whose clocks look right against
 * their packets' arrival (HC_RECON_CLOCK_*); 0 when none. The others are
 * counted in counts.latency_skipped_clock, with a warning once a camera. */
uint64_t hc_fuse_recon_capture_ns(hc_fuse_recon *r, const hc_sync_frame *f);
/* At the end: --preview, the summary line and recon.json in the output
 * folder. HC_E_IO when a mesh, a JSON line, the preview or recon.json was
 * not written
 * (a frame whose hull could not be made, e.g. one camera's view alone, is
 * counted as failed but loses nothing). */
hc_status hc_fuse_recon_finish(hc_fuse_recon *r);
void hc_fuse_recon_close(hc_fuse_recon *r);

#endif
