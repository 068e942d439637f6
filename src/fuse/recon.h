/* Network-mode reconstruction: the synchroniser's per-frame hand-off runs
 * the visual hull on the cameras that arrived and writes one mesh per
 * frame plus a JSON line (cameras, times, triangles, latency). */
#ifndef HC_FUSE_RECON_H
#define HC_FUSE_RECON_H

#include <stdio.h>

#include "../geom/rig.h"
#include "../hull/frame.h"
#include "../net/sync.h"

typedef struct hc_fuse_recon {
  hc_rig_camera *cams;
  int ncams;
  hc_hull *hull;
  hc_hull_opts opts;
  const char *out;
  int obj;
  FILE *log;           /* JSON lines, one per frame */
  hc_image *masks;     /* [ncams], borrowed per call */
  int *sizes;          /* [2 * ncameras]: rig image size by packet camera */
  const char *preview; /* render the last mesh here at close (or NULL) */
  char last[4096];     /* path of the last mesh written */
  long written, failed;
  double latency_ms_sum, total_ms_sum;
} hc_fuse_recon;

/* Loads the rig and checks that every packet camera id 0..ncameras-1 has
 * a rig camera (its image size in sizes, for the receiver to check).
 * out: directory for frame_%06llu.ply (created). */
/* o->core picks the hull core (image by default). */
hc_status hc_fuse_recon_open(hc_fuse_recon *r, const char *rig, int ncameras,
                             const char *out, const hc_hull_opts *o, int obj);
void hc_fuse_recon_handoff(void *user, const hc_sync_frame *f);
/* Summary line to stderr and recon.json in the output directory. */
void hc_fuse_recon_close(hc_fuse_recon *r);

#endif
