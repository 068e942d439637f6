/* The frame synchroniser of the fusion host (DESIGN.md "Frame
 * synchronisation"): groups silhouettes by frame sequence, waits up to a
 * timeout for every camera, then hands the frame to reconstruction when at
 * least min_cameras arrived (partial when some are missing) or drops it
 * with its reason. Pure: no sockets, no clock; the caller passes the time,
 * so a recorded take replayed with its recorded times gives the same
 * decisions as the live run.
 *
 * Every frame sequence that opens a pending frame is decided exactly once:
 * frames_seen == complete + partial + sum(dropped[reason]). A packet for a
 * decided frame is late; a second packet of a camera for a pending frame is
 * a duplicate. None of these opens or changes a frame, nor does a packet
 * out of line with the frames being worked on (README "Frame
 * synchronisation"): more than HC_SYNC_FAR_FACTOR x max_pending frames
 * ahead of the newest frame (far ahead) or behind it, or a camera's jump
 * back of more than max_pending below its own newest sequence (stale).
 *
 * Sequences are mapped: the rig's frame = the camera's sequence + the
 * camera's offset (0 until re-based). Out-of-line packets move nothing by
 * themselves; only HC_SYNC_REBASE_RUN consecutive ones of a camera do:
 *  - when the cameras whose latest packets are out of line in that same
 *    range outnumber those that follow the rig (their newest in-line
 *    packet within the far bound of the newest frame: a camera's burst
 *    after a stall cannot outvote the others), the whole rig moves there
 *    (pending frames superseded, offsets kept; the cameras that followed
 *    the old frames then count as started late, and when the movers had
 *    jumped back below their own sequences (restarted counters) as
 *    re-based whether they lie behind or ahead);
 *  - else, when the run jumped back below the camera's own sequences (a
 *    restarted node: counter and gpiod triggers count from 0 again) or is
 *    the camera's first packets and lies behind (a node started late), the
 *    camera alone is re-based: its packet goes to the pending frame whose
 *    capture timestamps are nearest to its own, moved by whole frame
 *    periods; without usable timestamps to the newest frame, moved by the
 *    periods since it opened. The camera's restarts are counted.
 * A camera running alone far ahead (another trigger) stays counted as far
 * ahead and missing from the frames of the others. */
#ifndef HC_NET_SYNC_H
#define HC_NET_SYNC_H

#include <stdint.h>
#include <stdio.h>

#include "../core/image.h"

/* Decided sequences are remembered in a window of this many sequences. */
#define HC_SYNC_HISTORY 65536u
/* A packet more than this many pending windows from the newest frame is
 * out of line (64 frames with the default 16 pending). */
#define HC_SYNC_FAR_FACTOR 4
/* Consecutive out-of-line packets of a camera that count as evidence. */
#define HC_SYNC_REBASE_RUN 3

typedef enum hc_sync_drop {
  HC_SYNC_DROP_TOO_FEW,    /* timeout with fewer than min_cameras */
  HC_SYNC_DROP_OVERFLOW,   /* pending table full, fewer than min_cameras */
  HC_SYNC_DROP_SUPERSEDED, /* history window moved past it */
  HC_SYNC_DROP_SHUTDOWN,   /* flushed at the end with too few cameras */
  HC_SYNC_DROP_COUNT
} hc_sync_drop;

const char *hc_sync_drop_name(hc_sync_drop r);

/* Verdict on one camera's packet for one sequence. */
typedef enum hc_sync_verdict {
  HC_SYNC_ACCEPT,    /* stored in its frame */
  HC_SYNC_LATE,      /* frame already handed off or dropped */
  HC_SYNC_DUPLICATE, /* this camera already delivered this frame */
  HC_SYNC_STALE,     /* far behind the newest frame, or a jump back */
  HC_SYNC_FAR_AHEAD, /* far ahead of the newest frame */
} hc_sync_verdict;

/* One frame handed to reconstruction. masks[c], ts_ns[c] are valid where
 * have[c]; the images stay owned by the synchroniser (valid during the
 * call only). */
typedef struct hc_sync_frame {
  uint64_t seq; /* the rig's frame sequence */
  int ncameras, present;
  int complete;              /* present == ncameras */
  const uint8_t *have;       /* [ncameras] */
  const hc_image *masks;     /* [ncameras] */
  const uint64_t *ts_ns;     /* capture timestamps from the packets */
  const uint64_t *arrive_ns; /* arrival times (caller's clock) */
  const uint64_t *cam_seq;   /* each camera's own sequence (seq - offset) */
  uint64_t decided_ns;       /* caller's time of the hand-off */
  /* Starts at 0 and grows when the record of decided frames is cleared
   * (the whole rig moved, a new session): under a new numbering a
   * sequence handed off before may come again. */
  uint64_t numbering;
} hc_sync_frame;

/* Output names that a restarted numbering does not overwrite: frames of a
 * numbering later than the one the files so far were written under get
 * the suffix "_rK" (K = 1, 2, ...) after their sequence. */
typedef struct hc_sync_naming {
  uint64_t numbering;
  unsigned run;
  int wrote; /* a name was handed out under this run */
} hc_sync_naming;

/* The suffix for f's files ("" or "_rK") into buf; returns 1 when f
 * starts a new run (the caller says so once), else 0. */
int hc_sync_naming_suffix(hc_sync_naming *n, const hc_sync_frame *f, char *buf,
                          size_t len);

/* The reconstruction hook. */
typedef void (*hc_sync_handoff)(void *user, const hc_sync_frame *f);

typedef struct hc_sync_config {
  int ncameras;        /* 1 .. HC_PACKET_MAX_CAMERAS */
  int min_cameras;     /* 1 .. ncameras */
  uint64_t timeout_ns; /* 0: 1.5 estimated frame periods (50 ms until known) */
  int max_pending;     /* frames waiting at once; 0: 16 */
} hc_sync_config;

typedef struct hc_sync_stats {
  uint64_t frames_seen, complete, partial;
  uint64_t dropped[HC_SYNC_DROP_COUNT];
  uint64_t late, duplicate, stale, far_ahead; /* packets */
  uint64_t rebases;  /* the whole rig moved to another sequence range */
  uint64_t restarts; /* cameras re-based alone (sum over cameras) */
  double period_ms;  /* estimated frame period (0: none yet) */
} hc_sync_stats;

/* Per camera: packets accepted, late/duplicate/stale/far-ahead packets,
 * packets lost with a dropped frame, handed-off frames this camera was
 * missing in, times it was re-based alone, and its current offset (rig
 * sequence - camera sequence). */
typedef struct hc_sync_camera_stats {
  uint64_t accepted, late, duplicate, stale, far_ahead, dropped, missing;
  uint64_t restarts;
  int64_t offset;
} hc_sync_camera_stats;

typedef struct hc_sync hc_sync;

hc_status hc_sync_new(hc_sync **out, const hc_sync_config *cfg,
                      hc_sync_handoff cb, void *user);
void hc_sync_free(hc_sync *s);

/* What hc_sync_commit would answer now, so that callers skip decoding a
 * packet that will not be stored. ACCEPT may still end as another verdict
 * (a packet that re-bases is placed by its timestamp); any other answer is
 * final. */
hc_sync_verdict hc_sync_classify(const hc_sync *s, int camera, uint64_t seq);

/* The image the caller decodes camera's next silhouette into (empty or of
 * the size decoded last time); hc_sync_commit takes it over. */
hc_image *hc_sync_scratch(hc_sync *s, int camera);

/* Files camera's silhouette (in its scratch image) under seq. Hands the
 * frame off at once when it is complete. Counts the verdict. */
hc_sync_verdict hc_sync_commit(hc_sync *s, int camera, uint64_t seq,
                               uint64_t ts_ns, uint64_t now_ns);

/* Decides the frames whose deadline passed. */
void hc_sync_poll(hc_sync *s, uint64_t now_ns);
/* Time of the next deadline (UINT64_MAX when nothing is pending). */
uint64_t hc_sync_next_deadline(const hc_sync *s);
/* Decides every pending frame now (end of a replay, shutdown). */
void hc_sync_flush(hc_sync *s, uint64_t now_ns);
/* A new session (a take appended by another run of the host): flushes,
 * then forgets the sequences, offsets and period as a new synchroniser
 * would; the counters go on. */
void hc_sync_reset(hc_sync *s, uint64_t now_ns);

int hc_sync_pending(const hc_sync *s);
uint64_t hc_sync_timeout_ns(const hc_sync *s);
void hc_sync_get_stats(const hc_sync *s, hc_sync_stats *out);
const hc_sync_camera_stats *hc_sync_camera(const hc_sync *s, int camera);

#endif
