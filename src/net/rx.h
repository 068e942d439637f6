/* The host's receiving path, without sockets: every message is validated
 * (hc_packet_parse) before anything is decoded, silhouettes are decoded
 * into the synchroniser's preallocated per-camera images, and everything is
 * counted: per camera received, rejected by reason, late, duplicate, stale,
 * dropped with their frame, missing from handed-off frames; node status
 * messages are kept. The live loop and the take replay feed the same
 * function with their (recorded) arrival times. */
#ifndef HC_NET_RX_H
#define HC_NET_RX_H

#include <stdint.h>
#include <stdio.h>

#include "../codec/packet.h"
#include "sync.h"
#include "transport.h"

/* Rejections beyond the codec's: indices HC_REJ_COUNT + i. */
enum {
  HC_RX_REJ_PARTS = HC_REJ_COUNT, /* message is not header + payload */
  HC_RX_REJ_CAMERA,               /* camera id not below --cameras */
  HC_RX_REJ_SIZE,      /* silhouette size differs from the camera's */
  HC_RX_REJ_TOO_LARGE, /* silhouette above the size bound */
  HC_RX_REJ_RIG_SIZE,  /* silhouette size differs from the rig's */
  HC_RX_REJ_COUNT
};

/* Without a rig a camera keeps the size of its first silhouette until
 * this many in a row come with one other size (a node restarted with
 * another camera mode); the change is counted. */
#define HC_RX_SIZE_SWITCH 3
const char *hc_rx_reject_name(int reason);

typedef struct hc_rx_options {
  hc_sync_config sync;
  long max_pixels; /* bound on width x height; 0: 4096 x 4096 */
  /* [2 * ncameras]: width and height each camera must send (the rig's;
   * 0 x 0: not known), copied; NULL: no rig. */
  const int *sizes;
} hc_rx_options;

/* Colour frames (HC_MSG_JPEG) go to this hook when set. */
typedef void (*hc_rx_colour)(void *user, const hc_packet_header *h,
                             const void *jpeg);

/* Latest status message of a node (key=value text, see node.h). */
typedef struct hc_rx_node_status {
  int have;
  double fps;
  uint64_t sent, dropped, skipped, seq; /* skipped: frames not sent */
  int queue;
  char text[512];
} hc_rx_node_status;

typedef struct hc_rx_camera {
  uint64_t packets;     /* messages attributed to this camera */
  uint64_t silhouettes; /* valid silhouette packets */
  uint64_t jpeg, status;
  uint64_t rejected[HC_RX_REJ_COUNT];
  int width, height;     /* of the valid silhouettes; 0 before the first */
  uint64_t size_changes; /* times a new size took over (no rig) */
  int next_w, next_h, next_run; /* a new size and how often in a row */
  int rig_warned, dup_warned;
  hc_rx_node_status node;
} hc_rx_camera;

typedef struct hc_rx hc_rx;

hc_status hc_rx_new(hc_rx **out, const hc_rx_options *opt,
                    hc_sync_handoff handoff, void *user);
void hc_rx_free(hc_rx *rx);
void hc_rx_set_colour_hook(hc_rx *rx, hc_rx_colour cb, void *user);

/* Handles one message received at now_ns. *valid (may be NULL) is set when
 * it passed hc_packet_parse, i.e. when it belongs in a take file. Never
 * fails on bad input: bad messages are counted. */
void hc_rx_handle(hc_rx *rx, const hc_message *m, uint64_t now_ns, int *valid);
/* Decides frames whose sync deadline passed. */
void hc_rx_poll(hc_rx *rx, uint64_t now_ns);
/* Decides every pending frame (end of a replay, shutdown). */
void hc_rx_finish(hc_rx *rx, uint64_t now_ns);
/* A new session of a replayed take: a fresh synchroniser (hc_sync_reset)
 * and silhouette sizes (each camera's first is taken again, a size change
 * under way is forgotten; with a rig its sizes still apply), as a new host
 * run had; the counters go on. */
void hc_rx_new_session(hc_rx *rx, uint64_t now_ns);

hc_sync *hc_rx_sync(hc_rx *rx);
const hc_rx_camera *hc_rx_camera_stats(const hc_rx *rx, int camera);
/* Rejections whose camera is unknown (bad header, camera out of range). */
const uint64_t *hc_rx_unattributed(const hc_rx *rx);

/* What the report adds from outside the receiving path. */
typedef struct hc_rx_report_extra {
  uint64_t curve_refused;   /* CURVE handshakes refused on the data socket */
  uint64_t jpeg_requests;   /* colour requests the host made */
  uint64_t control_sent;    /* control messages published */
  uint64_t control_refused; /* CURVE handshakes refused on the control socket */
  int replay;               /* a take was replayed: the next three apply */
  uint64_t replayed;        /* packet records replayed */
  uint64_t damaged;         /* damaged records skipped */
  uint64_t sessions;        /* recording sessions in the take */
  uint64_t meshes, recon_failed, write_failed; /* reconstruction */
  uint64_t latency_skipped_clock;
  uint64_t dump_errors, record_errors; /* masks, packets not written */
} hc_rx_report_extra;

/* The report (frames seen, complete, partial, dropped by reason; per camera
 * received, rejected by reason, late, ...; control channel) as JSON. extra
 * may be NULL (all zero). */
void hc_rx_report_json(const hc_rx *rx, FILE *to,
                       const hc_rx_report_extra *extra);

#endif
