#define _GNU_SOURCE
#include "node.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../capture/source.h"
#include "../capture/trigger.h"
#include "../cl/runtime.h"
#include "../codec/packet.h"
#include "../codec/silhouette.h"
#include "../core/log.h"
#include "../core/timing.h"
#include "../seg/options.h"
#include "../seg/pipeline.h"
#include "../seg/plate.h"
#include "../shim/opencv_shim.h"
#include "conf.h"
#include "transport.h"

void hc_node_config_defaults(hc_node_config *c) {
  memset(c, 0, sizeof *c);
  c->camera = -1;
  c->jpeg_quality = 85;
  c->jpeg_history = 8;
  c->status_ms = 1000;
  c->queue = 8;
  c->drain_ms = 2000;
  c->inflight = 1;
  hc_seg_config_defaults(&c->seg);
}

/* ---- options ---------------------------------------------------------- */

typedef enum { T_INT, T_DOUBLE, T_LONG, T_STR, T_FLAG, T_SPECIAL } opt_type;
typedef struct {
  const char *name;
  opt_type t;
  size_t off;
} node_opt;

#define O(n, t, f)                                                             \
  { n, t, offsetof(hc_node_config, f) }
static const node_opt opts[] = {
    O("camera", T_INT, camera),
    O("source", T_STR, source),
    O("connect", T_STR, connect),
    O("trigger", T_STR, trigger),
    O("fps", T_DOUBLE, fps),
    O("loop", T_FLAG, loop),
    O("plate", T_STR, plate),
    O("plate-frames", T_INT, plate_frames),
    O("passthrough", T_FLAG, passthrough),
    O("jpeg", T_SPECIAL, jpeg_every),
    O("jpeg-quality", T_INT, jpeg_quality),
    O("jpeg-history", T_INT, jpeg_history),
    O("control", T_STR, control),
    O("status-ms", T_INT, status_ms),
    O("queue", T_INT, queue),
    O("sndhwm", T_INT, sndhwm),
    O("drain-ms", T_INT, drain_ms),
    O("max-frames", T_LONG, max_frames),
    O("curve-server-key", T_STR, server_key),
    O("curve-keys", T_STR, client_keys),
    O("platform", T_STR, platform),
    O("device", T_STR, device),
    O("cpu", T_FLAG, cpu),
    O("cpu-fallback", T_FLAG, cpu_fallback),
    O("inflight", T_INT, inflight),
    {"profile", T_SPECIAL, 0},
    {"log-level", T_SPECIAL, 0},
};
#define NOPTS ((int)(sizeof opts / sizeof opts[0]))

const char *const *hc_node_option_names(void) {
  static const char *names[NOPTS + 1];
  for (int i = 0; i < NOPTS; i++)
    names[i] = opts[i].name;
  return names;
}

static const node_opt *find_opt(const char *name) {
  for (int i = 0; i < NOPTS; i++)
    if (!strcmp(opts[i].name, name))
      return &opts[i];
  return NULL;
}

int hc_node_option_has_arg(const char *name) {
  const node_opt *o = find_opt(name);
  if (o)
    return o->t != T_FLAG;
  int i = hc_seg_option_find(name);
  if (i < 0)
    return -1;
  const hc_seg_option *t;
  hc_seg_options(&t);
  return t[i].has_arg;
}

static hc_status special(hc_node_config *c, const char *name, const char *v) {
  if (!strcmp(name, "profile")) {
    if (!strcmp(v, "studio"))
      return HC_OK;
    if (!strcmp(v, "outdoor"))
      return hc_fail(HC_E_UNSUPPORTED, "--profile outdoor is not available "
                                       "yet (the outdoor pipeline does not "
                                       "exist); use studio");
    return hc_fail(HC_E_INVAL, "unknown profile '%s' (studio, outdoor)", v);
  }
  if (!strcmp(name, "log-level")) {
    int l = hc_log_parse_level(v);
    if (l < 0)
      return hc_fail(HC_E_INVAL, "unknown log level '%s'", v);
    hc_log_set_level((hc_log_level)l);
    return HC_OK;
  }
  /* --jpeg every|N|request|off */
  c->jpeg_request = !strcmp(v, "request");
  if (c->jpeg_request) {
    c->jpeg_every = 0;
    return HC_OK;
  }
  char *end;
  long n = !strcmp(v, "every") ? 1
           : !strcmp(v, "off") ? 0
                               : strtol(v, &end, 10);
  if (strcmp(v, "every") && strcmp(v, "off") &&
      (end == v || *end || n < 1 || n > 1000000))
    return hc_fail(HC_E_INVAL, "--jpeg every|N|request|off, got '%s'", v);
  c->jpeg_every = (int)n;
  return HC_OK;
}

static hc_status set_typed(hc_node_config *c, const node_opt *o,
                           const char *v) {
  void *dst = (char *)c + o->off;
  char *end;
  errno = 0;
  if (o->t == T_FLAG) {
    int b = hc_conf_bool(v);
    if (b < 0)
      return hc_fail(HC_E_INVAL, "--%s: '%s' is not yes or no", o->name, v);
    *(int *)dst = b;
    return HC_OK;
  }
  if (!v)
    return hc_fail(HC_E_INVAL, "--%s needs a value", o->name);
  if (o->t == T_STR) {
    *(const char **)dst = v;
    return HC_OK;
  }
  if (o->t == T_SPECIAL)
    return special(c, o->name, v);
  double d = strtod(v, &end);
  /* strtod takes "nan" and "inf", which pass every range check after. */
  if (errno || end == v || *end || !isfinite(d))
    return hc_fail(HC_E_INVAL, "--%s: bad number '%s'", o->name, v);
  double lo = o->t == T_INT ? INT_MIN : (double)LONG_MIN,
         hi = o->t == T_INT ? INT_MAX + 1.0 : -(double)LONG_MIN;
  if (o->t == T_DOUBLE)
    *(double *)dst = d;
  else if (!(d >= lo && d < hi) || d != floor(d)) /* cast only in range */
    return hc_fail(HC_E_INVAL, "--%s: '%s' is not an integer in range", o->name,
                   v);
  else if (o->t == T_LONG)
    *(long *)dst = (long)d;
  else
    *(int *)dst = (int)d;
  return HC_OK;
}

hc_status hc_node_option(hc_node_config *c, const char *name,
                         const char *value) {
  const node_opt *o = find_opt(name);
  if (o)
    return set_typed(c, o, value);
  int i = hc_seg_option_find(name);
  if (i < 0)
    return hc_fail(HC_E_UNSUPPORTED, "unknown option '%s'", name);
  const hc_seg_option *t;
  hc_seg_options(&t);
  if (!t[i].has_arg && hc_conf_bool(value) == 0)
    return HC_OK; /* "no-morph = no" in a config file */
  return hc_seg_option_apply(&c->seg, i, t[i].has_arg ? value : NULL);
}

static hc_status conf_cb(void *user, const char *key, const char *value) {
  char *copy = value ? strdup(value) : NULL; /* kept for the process */
  if (value && !copy)
    return hc_fail(HC_E_NOMEM, "config");
  hc_status s = hc_node_option(user, key, copy);
  const node_opt *o = find_opt(key);
  if (!(o && o->t == T_STR && s == HC_OK))
    free(copy);
  return s;
}

hc_status hc_node_read_config(hc_node_config *c, const char *path) {
  return hc_conf_read(path, conf_cb, c);
}

hc_status hc_node_check(const hc_node_config *c) {
  if (c->camera < 0 || c->camera >= HC_PACKET_MAX_CAMERAS)
    return hc_fail(HC_E_INVAL, "--camera N (0..%d) is required",
                   HC_PACKET_MAX_CAMERAS - 1);
  if (!c->source)
    return hc_fail(HC_E_INVAL, "--source SRC is required");
  if (!c->connect)
    return hc_fail(HC_E_INVAL, "--connect tcp://HOST:PORT is required");
  /* A paced replay gets a clock trigger: its range. */
  if (!(c->fps == 0 || hc_frame_rate_ok(c->fps)))
    return hc_fail(HC_E_INVAL,
                   "--fps %g: 0 (as fast as possible) or %g up to %g", c->fps,
                   HC_FRAME_RATE_MIN, HC_FRAME_RATE_MAX);
  if (c->plate && c->plate_frames)
    return hc_fail(HC_E_INVAL, "give --plate or --plate-frames, not both");
  if (c->plate_frames < 0 || c->plate_frames > 1000)
    return hc_fail(HC_E_INVAL, "--plate-frames %d out of 1..1000",
                   c->plate_frames);
  if (c->jpeg_quality < 1 || c->jpeg_quality > 100)
    return hc_fail(HC_E_INVAL, "--jpeg-quality %d out of 1..100",
                   c->jpeg_quality);
  if (c->status_ms < 10 || c->queue < 1 || c->queue > 100000 || c->sndhwm < 0 ||
      c->drain_ms < 0 || c->max_frames < 0)
    return hc_fail(HC_E_INVAL, "--status-ms >= 10, --queue 1..100000, "
                               "--sndhwm, --drain-ms, --max-frames >= 0");
  if (c->inflight < 1 || c->inflight > HC_PIPELINE_MAX_LANES)
    return hc_fail(HC_E_INVAL, "--inflight %d out of 1..%d", c->inflight,
                   HC_PIPELINE_MAX_LANES);
  if (c->inflight > 1 && c->passthrough)
    return hc_fail(HC_E_INVAL, "--inflight is for segmenting nodes: "
                               "--passthrough frames are sent as they come");
  if (c->jpeg_history < 1 || c->jpeg_history > HC_NODE_MAX_HISTORY)
    return hc_fail(HC_E_INVAL, "--jpeg-history %d out of 1..%d",
                   c->jpeg_history, HC_NODE_MAX_HISTORY);
  if (c->jpeg_request != !!c->control)
    return hc_fail(HC_E_INVAL, "--jpeg request and --control tcp://HOST:PORT "
                               "go together (colour frames on request come "
                               "through the control channel)");
  if (!!c->server_key != !!c->client_keys)
    return hc_fail(HC_E_INVAL,
                   "CURVE needs both --curve-server-key and --curve-keys");
  /* The specs' form, so that a typo is a usage error before the source
   * opens (nothing is opened here). */
  HC_TRY(hc_source_check_spec(c->source));
  if (c->trigger)
    HC_TRY(hc_trigger_check_spec(c->trigger));
  HC_TRY(hc_zmq_check_connect(c->connect, "--connect"));
  if (c->control)
    HC_TRY(hc_zmq_check_connect(c->control, "--control"));
  return c->passthrough ? HC_OK : hc_seg_config_validate(&c->seg);
}

void hc_node_usage(FILE *to) {
  fprintf(
      to,
      "usage: hullcast-node --camera N --source SRC --connect tcp://HOST:PORT\n"
      "         [--config FILE] [--fps F] [--loop] [--trigger T]\n"
      "         [--plate FILE | --plate-frames K] [--profile studio]\n"
      "         [--passthrough] [--jpeg every|N|request|off]\n"
      "         [--control tcp://HOST:PORT] [segmentation options]\n\n"
      "SRC: v4l2:/dev/videoX | libcamera:ID | files:DIR | video:FILE | "
      "synth:DIR\n"
      "  --config FILE          key = value lines, the long option names;\n"
      "                         the command line overrides it\n"
      "  --fps F                replay pacing (and with the counter trigger "
      "the\n"
      "                         rate asked of a V4L2 camera); 0.01 <= F <=\n"
      "                         10000 (0: a replay as fast as possible)\n"
      "  --loop                 replay: start again at the end\n"
      "  --trigger T            counter | clock:FPS | gpiod:CHIP:LINE "
      "(default:\n"
      "                         clock:F for replays with --fps F, else "
      "counter)\n"
      "  --plate FILE           empty-studio plate (synth: takes have their "
      "own)\n"
      "  --plate-frames K       plate = median of the first K frames\n"
      "  --passthrough          inputs are masks: send them unsegmented\n"
      "  --jpeg every|N|request|off  colour JPEG packets (default off);\n"
      "                         request: when the host asks (needs --control)\n"
      "  --jpeg-quality Q       85\n"
      "  --jpeg-history K       frames kept to answer requests (8)\n"
      "  --control tcp://HOST:PORT  the host's control channel (hullcast-fuse\n"
      "                         --control); CURVE keys as for --connect\n"
      "  --status-ms MS         status message period (1000)\n"
      "  --queue N              send queue in messages, oldest dropped (8)\n"
      "  --sndhwm N             ZeroMQ high-water mark (4)\n"
      "  --drain-ms MS          at the end, time to flush the queue (2000)\n"
      "  --max-frames N         stop after N frames\n"
      "  --curve-server-key F --curve-keys F   CURVE: host public key file,\n"
      "                         this node's key pair file\n"
      "  --gen-key FILE         write a new CURVE key pair and exit\n"
      "  --platform P --device D  OpenCL choice (index or name, device also\n"
      "                         cpu|gpu); one that matches none is refused\n"
      "  --cpu                  run the C reference path, no OpenCL\n"
      "  --cpu-fallback         the C reference path if no OpenCL platform\n"
      "                         or device exists (else the node stops)\n"
      "  --inflight N           frames segmented at once, 1..4 (1): more\n"
      "                         frames per second, N - 1 frames later\n"
      "  --log-level L          error | warn | info | debug\n\n"
      "Segmentation options:\n");
  hc_seg_options_usage(to);
}
