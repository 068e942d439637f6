#include "rx.h"

#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../codec/silhouette.h"
#include "../core/json.h"
#include "../core/log.h"

#define DEFAULT_MAX_PIXELS (4096L * 4096L)

struct hc_rx {
  hc_rx_options opt;
  hc_sync *sync;
  hc_sil_coder *coder;
  hc_rx_camera *cams;
  int *sizes; /* [2 * ncameras] or NULL */
  uint64_t unattributed[HC_RX_REJ_COUNT];
  hc_camera_flags id_warned; /* ids not below --cameras */
  hc_rx_colour colour;
  void *colour_user;
};

static const char *const extra_names[] = {
    "not header + payload", "camera not below --cameras",
    "size differs from the camera's", "size above the bound",
    "size differs from the rig's"};

const char *hc_rx_reject_name(int reason) {
  if (reason >= 0 && reason < HC_REJ_COUNT)
    return hc_codec_reject_name((hc_codec_reject)reason);
  if (reason >= HC_REJ_COUNT && reason < HC_RX_REJ_COUNT)
    return extra_names[reason - HC_REJ_COUNT];
  return "unknown reason";
}

hc_status hc_rx_new(hc_rx **out, const hc_rx_options *opt,
                    hc_sync_handoff handoff, void *user) {
  *out = NULL;
  if (opt->max_pixels < 0)
    return hc_fail(HC_E_INVAL, "negative size bound");
  hc_rx *rx = calloc(1, sizeof *rx);
  if (!rx)
    return hc_fail(HC_E_NOMEM, "receiver");
  rx->opt = *opt;
  if (!rx->opt.max_pixels)
    rx->opt.max_pixels = DEFAULT_MAX_PIXELS;
  hc_status s = hc_sync_new(&rx->sync, &opt->sync, handoff, user);
  if (s == HC_OK)
    s = hc_sil_coder_new(&rx->coder, 0);
  if (s == HC_OK) {
    size_t n = (size_t)opt->sync.ncameras;
    rx->cams = calloc(n, sizeof *rx->cams);
    rx->sizes = opt->sizes ? malloc(2 * n * sizeof *rx->sizes) : NULL;
    if (!rx->cams || (opt->sizes && !rx->sizes))
      s = hc_fail(HC_E_NOMEM, "receiver");
    else if (rx->sizes)
      memcpy(rx->sizes, opt->sizes, 2 * n * sizeof *rx->sizes);
  }
  if (s != HC_OK) {
    hc_rx_free(rx);
    return s;
  }
  *out = rx;
  return HC_OK;
}

void hc_rx_free(hc_rx *rx) {
  if (!rx)
    return;
  hc_sync_free(rx->sync);
  hc_sil_coder_free(rx->coder);
  free(rx->cams);
  free(rx->sizes);
  free(rx);
}

void hc_rx_set_colour_hook(hc_rx *rx, hc_rx_colour cb, void *user) {
  rx->colour = cb;
  rx->colour_user = user;
}

/* A rejected header's camera field is trusted only once the header CRC
 * passed (the parser checks it before the later fields). */
static hc_rx_camera *blame(hc_rx *rx, const hc_message *m,
                           hc_codec_reject why) {
  if (why <= HC_REJ_HEADER_CRC || why == HC_REJ_CAMERA)
    return NULL;
  const uint8_t *h = m->data[0];
  unsigned cam = (unsigned)h[8] | (unsigned)h[9] << 8;
  return cam < (unsigned)rx->opt.sync.ncameras ? &rx->cams[cam] : NULL;
}

static void reject(hc_rx *rx, hc_rx_camera *c, int reason) {
  if (c)
    c->rejected[reason]++;
  else
    rx->unattributed[reason]++;
  hc_debug("packet rejected: %s%s%s", hc_rx_reject_name(reason),
           reason < HC_REJ_COUNT ? ": " : "",
           reason < HC_REJ_COUNT ? hc_last_error() : "");
}

static void parse_status(hc_rx_camera *c, const char *text, size_t len) {
  hc_rx_node_status *n = &c->node;
  if (len >= sizeof n->text)
    len = sizeof n->text - 1;
  memcpy(n->text, text, len);
  n->text[len] = '\0';
  for (char *p = n->text; *p; p++)
    if (*p == '"' || *p == '\\' || (unsigned char)*p < 32)
      *p = ' '; /* the text goes into the JSON report verbatim */
  n->have = 1;
  const char *f;
  if ((f = strstr(n->text, "fps=")))
    n->fps = strtod(f + 4, NULL);
  if ((f = strstr(n->text, "sent=")))
    n->sent = strtoull(f + 5, NULL, 10);
  if ((f = strstr(n->text, "dropped=")))
    n->dropped = strtoull(f + 8, NULL, 10);
  if ((f = strstr(n->text, "skipped=")))
    n->skipped = strtoull(f + 8, NULL, 10);
  if ((f = strstr(n->text, "queue="))) {
    long q = strtol(f + 6, NULL, 10); /* saturates: atoi would overflow */
    n->queue = q > INT_MAX ? INT_MAX : q < INT_MIN ? INT_MIN : (int)q;
  }
  if ((f = strstr(n->text, "seq=")))
    n->seq = strtoull(f + 4, NULL, 10);
}

/* With a rig, the rig's size or nothing: a misconfigured node must not
 * fill frames that every reconstruction then refuses. */
static int rig_size(hc_rx *rx, hc_rx_camera *c, int cam, int w, int h) {
  const int *r = &rx->sizes[2 * cam];
  if (w == r[0] && h == r[1])
    return HC_REJ_NONE;
  if (!c->rig_warned) { /* once: a flag, not a count */
    c->rig_warned = 1;
    hc_warn("camera %d sends %dx%d silhouettes, the rig says %dx%d: "
            "rejected",
            cam, w, h, r[0], r[1]);
  }
  return HC_RX_REJ_RIG_SIZE;
}

/* Without a rig, a size the camera did not send before takes over after
 * HC_RX_SIZE_SWITCH packets in a row (a restarted node, not one stray). */
static int own_size(hc_rx_camera *c, int cam, int w, int h) {
  if (!c->width || (w == c->width && h == c->height)) {
    c->next_run = 0;
    return HC_REJ_NONE;
  }
  if (w != c->next_w || h != c->next_h || !c->next_run) {
    c->next_w = w;
    c->next_h = h;
    c->next_run = 0;
  }
  if (++c->next_run < HC_RX_SIZE_SWITCH)
    return HC_RX_REJ_SIZE;
  hc_warn("camera %d: silhouettes now %dx%d, were %dx%d", cam, w, h, c->width,
          c->height);
  c->size_changes++;
  c->next_run = 0;
  c->width = w;
  c->height = h;
  return HC_REJ_NONE;
}

static void silhouette(hc_rx *rx, hc_rx_camera *c, const hc_packet_header *h,
                       const void *payload, uint64_t now) {
  c->silhouettes++;
  if ((long)h->width * (long)h->height > rx->opt.max_pixels)
    return reject(rx, c, HC_RX_REJ_TOO_LARGE);
  int w = (int)h->width, ht = (int)h->height, cam = h->camera;
  int bad = rx->sizes && rx->sizes[2 * cam] ? rig_size(rx, c, cam, w, ht)
                                            : own_size(c, cam, w, ht);
  if (bad)
    return reject(rx, c, bad);
  hc_sync_verdict v = hc_sync_classify(rx->sync, h->camera, h->sequence);
  if (v != HC_SYNC_ACCEPT) {
    hc_sync_commit(rx->sync, h->camera, h->sequence, h->timestamp_ns, now);
    /* A node never sends a frame twice: a second sender with this id
     * would mix its views into this camera's frames. Once: a flag. */
    if (v == HC_SYNC_DUPLICATE && !c->dup_warned) {
      c->dup_warned = 1;
      hc_warn("camera %d: frame %llu arrived twice (counted as duplicate): "
              "does another node send as camera %d?",
              cam, (unsigned long long)h->sequence, cam);
    }
    return; /* counted late / duplicate / stale there, not decoded */
  }
  hc_image *img = hc_sync_scratch(rx->sync, h->camera);
  if (img->data &&
      (img->width != (int)h->width || img->height != (int)h->height))
    hc_image_release(img);
  hc_codec_reject why = HC_REJ_NONE;
  if (hc_silhouette_decode_packet(rx->coder, h, payload, img, &why) != HC_OK)
    return reject(rx, c, why ? (int)why : HC_REJ_ZSTD);
  c->width = (int)h->width;
  c->height = (int)h->height;
  hc_sync_commit(rx->sync, h->camera, h->sequence, h->timestamp_ns, now);
}

void hc_rx_handle(hc_rx *rx, const hc_message *m, uint64_t now_ns, int *valid) {
  if (valid)
    *valid = 0;
  hc_rx_poll(rx, now_ns);
  if (m->parts != 2)
    return reject(rx, NULL, HC_RX_REJ_PARTS);
  hc_packet_header h;
  hc_codec_reject why = HC_REJ_NONE;
  if (hc_packet_parse(m->data[0], m->len[0], m->data[1], m->len[1], &h, &why) !=
      HC_OK) {
    hc_rx_camera *c = blame(rx, m, why);
    if (c)
      c->packets++;
    return reject(rx, c, why);
  }
  if (h.camera >= rx->opt.sync.ncameras) {
    if (hc_camera_flag_first(rx->id_warned, h.camera)) /* once per id */
      hc_warn("camera %u sends, but --cameras %d takes ids 0..%d: rejected",
              h.camera, rx->opt.sync.ncameras, rx->opt.sync.ncameras - 1);
    return reject(rx, NULL, HC_RX_REJ_CAMERA);
  }
  if (valid)
    *valid = 1;
  hc_rx_camera *c = &rx->cams[h.camera];
  c->packets++;
  switch (h.type) {
  case HC_MSG_SILHOUETTE:
  case HC_MSG_SILHOUETTE_SHADOW:
    return silhouette(rx, c, &h, m->data[1], now_ns);
  case HC_MSG_JPEG:
    c->jpeg++;
    if (rx->colour)
      rx->colour(rx->colour_user, &h, m->data[1]);
    return;
  case HC_MSG_STATUS:
    c->status++;
    return parse_status(c, m->data[1], m->len[1]);
  default:
    return; /* the parser accepts no other type */
  }
}

void hc_rx_poll(hc_rx *rx, uint64_t now_ns) { hc_sync_poll(rx->sync, now_ns); }
void hc_rx_finish(hc_rx *rx, uint64_t now_ns) {
  hc_sync_flush(rx->sync, now_ns);
}
void hc_rx_new_session(hc_rx *rx, uint64_t now_ns) {
  hc_sync_reset(rx->sync, now_ns);
  for (int c = 0; c < rx->opt.sync.ncameras; c++) {
    /* A new run may bring new sizes: the first one is taken, as live. */
    rx->cams[c].width = rx->cams[c].height = 0;
    rx->cams[c].next_run = 0;
  }
}
hc_sync *hc_rx_sync(hc_rx *rx) { return rx->sync; }

const hc_rx_camera *hc_rx_camera_stats(const hc_rx *rx, int camera) {
  return camera >= 0 && camera < rx->opt.sync.ncameras ? &rx->cams[camera]
                                                       : NULL;
}
const uint64_t *hc_rx_unattributed(const hc_rx *rx) { return rx->unattributed; }

/* {"reason": n, ...} of the non-zero counters, and their total. */
static uint64_t reasons_json(FILE *to, const uint64_t *n) {
  uint64_t total = 0;
  int first = 1;
  fputc('{', to);
  for (int r = 1; r < HC_RX_REJ_COUNT; r++)
    if (n[r]) {
      fprintf(to, "%s\"%s\": %llu", first ? "" : ", ", hc_rx_reject_name(r),
              (unsigned long long)n[r]);
      first = 0;
      total += n[r];
    }
  fputc('}', to);
  return total;
}

static void camera_json(const hc_rx *rx, FILE *to, int i) {
  const hc_rx_camera *c = &rx->cams[i];
  const hc_sync_camera_stats *s = hc_sync_camera(rx->sync, i);
  uint64_t rej = 0;
  for (int r = 0; r < HC_RX_REJ_COUNT; r++)
    rej += c->rejected[r];
  fprintf(to,
          "    {\"camera\": %d, \"packets\": %llu, \"received\": %llu, "
          "\"accepted\": %llu, \"late\": %llu, \"duplicate\": %llu, "
          "\"stale\": %llu, \"far_ahead\": %llu, \"restarts\": %llu, "
          "\"offset\": %lld, \"dropped\": %llu, \"missing\": %llu, "
          "\"jpeg\": %llu, \"status\": %llu, \"width\": %d, \"height\": %d, "
          "\"size_changes\": %llu,\n"
          "     \"rejected\": %llu, \"rejected_by_reason\": ",
          i, (unsigned long long)c->packets, (unsigned long long)c->silhouettes,
          (unsigned long long)s->accepted, (unsigned long long)s->late,
          (unsigned long long)s->duplicate, (unsigned long long)s->stale,
          (unsigned long long)s->far_ahead, (unsigned long long)s->restarts,
          (long long)s->offset, (unsigned long long)s->dropped,
          (unsigned long long)s->missing, (unsigned long long)c->jpeg,
          (unsigned long long)c->status, c->width, c->height,
          (unsigned long long)c->size_changes, (unsigned long long)rej);
  reasons_json(to, c->rejected);
  const hc_rx_node_status *n = &c->node;
  /* The node's text as it came: "fps=nan" or bytes that are not UTF-8
   * must not make the report something other than JSON. */
  char fps[32] = "null";
  if (isfinite(n->fps))
    snprintf(fps, sizeof fps, "%.2f", n->fps);
  fprintf(to,
          ",\n     \"node\": {\"reported\": %d, \"fps\": %s, \"sent\": %llu, "
          "\"dropped\": %llu, \"skipped\": %llu, \"queue\": %d, \"seq\": "
          "%llu, \"text\": ",
          n->have, fps, (unsigned long long)n->sent,
          (unsigned long long)n->dropped, (unsigned long long)n->skipped,
          n->queue, (unsigned long long)n->seq);
  hc_json_str(to, n->text);
  fputs("}}", to);
}

/* What was lost on the way out: exit status 1 goes with any of them. */
static void outputs_json(FILE *to, const hc_rx_report_extra *x) {
  fprintf(to,
          "  \"outputs\": {\"meshes\": %llu, \"reconstructions_failed\": "
          "%llu, \"meshes_not_written\": %llu, \"latency_skipped_clock\": "
          "%llu, \"mask_dump_errors\": %llu, \"record_errors\": %llu},\n",
          (unsigned long long)x->meshes, (unsigned long long)x->recon_failed,
          (unsigned long long)x->write_failed,
          (unsigned long long)x->latency_skipped_clock,
          (unsigned long long)x->dump_errors,
          (unsigned long long)x->record_errors);
}

void hc_rx_report_json(const hc_rx *rx, FILE *to,
                       const hc_rx_report_extra *extra) {
  hc_rx_report_extra none = {0};
  const hc_rx_report_extra *x = extra ? extra : &none;
  hc_sync_stats st;
  hc_sync_get_stats(rx->sync, &st);
  uint64_t dropped = 0;
  for (int r = 0; r < HC_SYNC_DROP_COUNT; r++)
    dropped += st.dropped[r];
  fprintf(to,
          "{\n  \"cameras\": %d, \"min_cameras\": %d, \"timeout_ms\": %.3f, "
          "\"period_ms\": %.3f,\n  \"frames\": {\"seen\": %llu, \"complete\": "
          "%llu, \"partial\": %llu, \"dropped\": %llu, \"pending\": %d, "
          "\"dropped_by_reason\": {",
          rx->opt.sync.ncameras, rx->opt.sync.min_cameras,
          (double)hc_sync_timeout_ns(rx->sync) / 1e6, st.period_ms,
          (unsigned long long)st.frames_seen, (unsigned long long)st.complete,
          (unsigned long long)st.partial, (unsigned long long)dropped,
          hc_sync_pending(rx->sync));
  for (int r = 0; r < HC_SYNC_DROP_COUNT; r++)
    fprintf(to, "%s\"%s\": %llu", r ? ", " : "", hc_sync_drop_name(r),
            (unsigned long long)st.dropped[r]);
  fprintf(to,
          "}, \"rebases\": %llu, \"restarts\": %llu},\n  \"packets\": "
          "{\"late\": %llu, \"duplicate\": %llu, \"stale\": %llu, "
          "\"far_ahead\": %llu, \"curve_refused\": %llu, "
          "\"rejected_unattributed\": ",
          (unsigned long long)st.rebases, (unsigned long long)st.restarts,
          (unsigned long long)st.late, (unsigned long long)st.duplicate,
          (unsigned long long)st.stale, (unsigned long long)st.far_ahead,
          (unsigned long long)x->curve_refused);
  reasons_json(to, rx->unattributed);
  fprintf(to,
          "},\n  \"control\": {\"jpeg_requests\": %llu, \"sent\": %llu, "
          "\"curve_refused\": %llu},\n",
          (unsigned long long)x->jpeg_requests,
          (unsigned long long)x->control_sent,
          (unsigned long long)x->control_refused);
  if (x->replay)
    fprintf(to,
            "  \"replay\": {\"records\": %llu, \"damaged\": %llu, "
            "\"sessions\": %llu},\n",
            (unsigned long long)x->replayed, (unsigned long long)x->damaged,
            (unsigned long long)x->sessions);
  outputs_json(to, x);
  fprintf(to, "  \"per_camera\": [\n");
  for (int i = 0; i < rx->opt.sync.ncameras; i++) {
    camera_json(rx, to, i);
    fprintf(to, i + 1 < rx->opt.sync.ncameras ? ",\n" : "\n");
  }
  fprintf(to, "  ]\n}\n");
}
