/* hullcast-node's work: capture (source + trigger), plate, segmentation,
 * encoding and sending, status messages. Options come from the command
 * line and `key = value` config files through one setter, so both accept
 * the same names.
 *
 * Status messages (HC_MSG_STATUS, text) are space-separated key=value:
 *   camera seq frames fps sent dropped skipped queue seg_ms encode_ms bytes
 *   jpeg requests control_bad and one stage.NAME=ms per segmentation stage.
 *   skipped counts the frames taken on a trigger edge that were not sent
 *   (unreadable, failed, or of another size than the first frame: a
 *   segmenting node keeps its first size); the first of a run of skips
 *   with one reason is warned, the others are counted and the count is
 *   logged with each status message.
 *
 * Colour frames: --jpeg every|N sends a JPEG packet of every (Nth) frame;
 * --jpeg request sends one only when the host asks on the control channel
 * (control.h): the node keeps its last --jpeg-history frames, so a request
 * that arrives after its frame (the host asks when it hands a frame off)
 * is answered with that frame. */
#ifndef HC_NET_NODE_H
#define HC_NET_NODE_H

#define HC_NODE_MAX_HISTORY 64

#include <signal.h>
#include <stdio.h>

#include "../seg/config.h"

typedef struct hc_node_config {
  int camera;                   /* required, 0 .. 255 */
  const char *source, *connect; /* required */
  const char *trigger;     /* NULL: clock:FPS for paced replays, else counter */
  double fps;              /* replay pacing; 0: as fast as possible */
  int loop;                /* replay: start again at the end */
  const char *plate;       /* plate image */
  int plate_frames;        /* or the median of the first K frames */
  int passthrough;         /* frames are masks: send them as they are */
  int jpeg_every;          /* colour JPEG every Nth frame; 0: off */
  int jpeg_request;        /* colour JPEG when the host asks */
  int jpeg_history;        /* frames kept for requests; 8 */
  const char *control;     /* host's control PUB endpoint */
  int jpeg_quality;        /* 85 */
  int status_ms;           /* status message period; 1000 */
  int queue, sndhwm;       /* send queue (frames), ZeroMQ HWM */
  int drain_ms;            /* at the end: time to flush the queue */
  long max_frames;         /* stop after this many frames; 0: all */
  const char *server_key;  /* CURVE: host public key file */
  const char *client_keys; /* CURVE: this node's key pair file */
  const char *platform, *device; /* OpenCL choice */
  int cpu;                       /* C reference path */
  int cpu_fallback;              /* C path if no OpenCL platform */
  int inflight; /* frames segmented at once (hc_pipeline_set_lanes); 1 */
  hc_seg_config seg;
} hc_node_config;

void hc_node_config_defaults(hc_node_config *c);

/* Sets a node option or segmentation option by its long name; value NULL
 * for flags. Strings are kept by pointer (the caller keeps them alive).
 * HC_E_UNSUPPORTED for an unknown name, HC_E_INVAL for a bad value. */
hc_status hc_node_option(hc_node_config *c, const char *name,
                         const char *value);
/* 1 when the named option takes a value; -1 for unknown names. */
int hc_node_option_has_arg(const char *name);
/* The node's own option names (NULL-terminated), for getopt tables. */
const char *const *hc_node_option_names(void);
/* Reads a config file through hc_node_option. */
hc_status hc_node_read_config(hc_node_config *c, const char *path);
hc_status hc_node_check(const hc_node_config *c);
void hc_node_usage(FILE *to);

typedef struct hc_node_result {
  long frames;                /* frames captured and sent to the queue */
  unsigned long long skipped; /* captured but not sent: skipped= above */
  unsigned long long sent, dropped;
  long jpegs;                     /* colour packets sent */
  unsigned long long requests;    /* valid colour requests for this camera */
  unsigned long long control_bad; /* control messages refused */
  int eof;                        /* the replay ended */
} hc_node_result;

/* Runs until *stop, the end of a replay or max_frames. */
hc_status hc_node_run(const hc_node_config *c, volatile sig_atomic_t *stop,
                      hc_node_result *res);

#endif
