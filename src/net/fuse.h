/* hullcast-fuse's receiving side: PULL socket (or a recorded take),
 * validation and counters (rx.h), the frame synchroniser, --dump-masks,
 * --record, and the report at the end. Reconstruction plugs in through
 * the hand-off hook. */
#ifndef HC_NET_FUSE_H
#define HC_NET_FUSE_H

#include <signal.h>

#include "control.h"
#include "sync.h"

/* What the hand-off hook (reconstruction) counts, for the report. */
typedef struct hc_fuse_handoff_counts {
  uint64_t meshes, failed;        /* reconstructions written, failed */
  uint64_t write_failed;          /* meshes made but not written (lost) */
  uint64_t latency_skipped_clock; /* capture times left out of latency */
} hc_fuse_handoff_counts;

typedef struct hc_fuse_config {
  const char *bind;         /* tcp://HOST:PORT (live) */
  const char *replay;       /* take file instead of the socket */
  int as_fast_as_possible;  /* replay without the recorded pacing */
  int cameras, min_cameras; /* min 0: all cameras */
  double sync_timeout_ms;   /* 0: 1.5 estimated frame periods */
  const char *dump_masks;   /* DIR/cam%02d/%06llu.png (sequence) */
  const char *record;       /* append valid packets to this take */
  const char *report;       /* JSON report file ("-": stdout) */
  const char *server_keys;  /* CURVE: host key pair file */
  const char *allowed_keys; /* CURVE: allowed node public keys */
  double duration_s;        /* live: stop after this long; 0: until signal */
  hc_sync_handoff handoff;  /* reconstruction hook (may be NULL) */
  /* [2 * cameras]: the rig's image size per camera, which the packets
   * must have (NULL: no rig; see hc_rx_options). */
  const int *sizes;
  void *handoff_user;
  const hc_fuse_handoff_counts *handoff_counts; /* kept by the hook, or NULL */
  /* Control channel to the nodes (opened by the caller with
   * hc_control_pub_new, so that the reconstruction can ask for colour
   * frames itself with hc_control_request_jpeg); may be NULL. */
  hc_control_pub *control;
  /* Ask every camera for the colour frame of the Nth, 2Nth, ... handed-off
   * frame (needs control; 0: never). */
  int request_jpeg_every;
} hc_fuse_config;

/* HC_E_IO also when masks could not be dumped or packets recorded (the
 * report, written first, counts them). */
hc_status hc_fuse_run(const hc_fuse_config *c, volatile sig_atomic_t *stop);

#endif
