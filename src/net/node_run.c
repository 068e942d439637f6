/* hc_node_run: the capture -> segment -> encode -> send loop. */
#define _GNU_SOURCE
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../capture/source.h"
#include "../capture/trigger.h"
#include "../cl/runtime.h"
#include "../codec/packet.h"
#include "../codec/silhouette.h"
#include "../core/log.h"
#include "../core/timing.h"
#include "../seg/pipeline.h"
#include "../seg/plate.h"
#include "../shim/opencv_shim.h"
#include "control.h"
#include "node.h"
#include "transport.h"

#define MAX_PENDING 64 /* colour requests not answered yet */
/* History slots: the frames kept for requests and the frames in flight. */
#define HIST_SLOTS (HC_NODE_MAX_HISTORY + HC_PIPELINE_MAX_LANES - 1)

typedef struct {
  const hc_node_config *c;
  hc_source *src;
  hc_trigger *trig;
  hc_sender *tx;
  hc_cl *cl;
  hc_pipeline *pl;
  hc_sil_coder *coder;
  hc_control_sub *ctl;
  /* The last `nhist` frames (one unless --jpeg request): the source fills
   * slot `cur` in place, so keeping frames costs no copy. */
  hc_image hist[HIST_SLOTS], *frame;
  uint64_t hist_seq[HIST_SLOTS], hist_ts[HIST_SLOTS];
  int hist_ok[HIST_SLOTS], hist_sent[HIST_SLOTS];
  int nhist, cur;
  uint64_t pending[MAX_PENDING]; /* requested sequences, oldest first */
  int npending;
  unsigned long long requests, requests_dropped;
  /* Frames in flight (--inflight): captured frames wait in their history
   * slots until there are c->inflight of them, then are segmented at once
   * (hc_pipeline_run_many), each into its own mask. */
  int held, held_slot[HC_PIPELINE_MAX_LANES];
  hc_image masks[HC_PIPELINE_MAX_LANES], plate;
  uint8_t *buf;
  size_t cap;
  long frames, jpegs;
  /* Frames taken on a trigger edge whose silhouette did not go out (not
   * readable, a new frame size, segmentation or encoding failed). */
  unsigned long long skipped;
  /* The reason last warned in a skip warning, and the frames skipped and
   * the failures that skipped none (a colour or status send) since with
   * the same reason; `skipped` when warn_skip last ran (warn_skip). */
  char skip_why[HC_NOTE_LEN];
  int have_skip_why;
  unsigned long long skip_repeats, fail_repeats, skipped_warned;
  /* The sender's drop count last warned of. */
  uint64_t drops_warned;
  uint64_t last_seq; /* the last frame whose silhouette went out */
  uint64_t t_start, t_status, t_end; /* t_end: capture ended */
  double seg_ms, enc_ms, bytes;
  volatile sig_atomic_t *stop;
  int edge_plate; /* gpiod trigger: plate frames wait for their edges */
} node;

static int is_replay(const char *spec) {
  return !strncmp(spec, "files:", 6) || !strncmp(spec, "video:", 6) ||
         !strncmp(spec, "synth:", 6);
}

/* A paced replay ticks on the clock trigger, so the source must not pace
 * again; with the counter trigger the source paces. */
static hc_status open_capture(node *n, volatile sig_atomic_t *stop) {
  const hc_node_config *c = n->c;
  char spec[64];
  const char *trig = c->trigger;
  if (!trig) {
    if (c->fps > 0 && is_replay(c->source))
      snprintf(spec, sizeof spec, "clock:%.6g", c->fps);
    else
      snprintf(spec, sizeof spec, "counter");
    trig = spec;
  }
  hc_source_options so = {c->camera, 0, c->loop, 0, 0, c->passthrough, stop};
  if (!strcmp(trig, "counter"))
    so.fps = c->fps;
  HC_TRY(hc_source_open(&n->src, c->source, &so));
  HC_TRY(hc_trigger_open(&n->trig, trig));
  n->edge_plate = !strncmp(trig, "gpiod:", 6);
  hc_info("camera %d: source %s, trigger %s", c->camera, c->source, trig);
  return HC_OK;
}

/* Waits for the next trigger edge; 1 when *stop ended the wait. */
static int plate_edge(node *n, hc_status *s) {
  for (int waited = 0;; waited++) {
    uint64_t seq, ts;
    int to;
    if ((*s = hc_trigger_wait(n->trig, 200, &seq, &ts, &to)) != HC_OK || !to)
      return 0;
    if (*n->stop)
      return 1;
    if (waited == 10)
      hc_info("camera %d: waiting for trigger edges to learn the plate",
              n->c->camera);
  }
}

/* The next plate frame. On a GPIO trigger the camera sends a frame per
 * edge only, so each plate frame waits for its edge: read straight, the
 * source timed out when the trigger started after the nodes (the
 * documented order). */
static hc_status plate_frame(node *n, hc_image *img, int *eof) {
  hc_status s = HC_OK;
  if (n->edge_plate && plate_edge(n, &s)) {
    *eof = 1; /* stopping: no more frames wanted */
    return HC_OK;
  }
  uint64_t ts;
  return s != HC_OK ? s : hc_source_next(n->src, img, &ts, eof);
}

static hc_status median_plate(node *n) {
  int k = n->c->plate_frames, got = 0;
  hc_image *imgs = calloc((size_t)k, sizeof *imgs);
  if (!imgs)
    return hc_fail(HC_E_NOMEM, "plate frames");
  hc_status s = HC_OK;
  for (int eof = 0; s == HC_OK && got < k;) {
    s = plate_frame(n, &imgs[got], &eof);
    if (s != HC_OK || eof)
      break;
    got++;
  }
  if (s != HC_OK) {
    char msg[1024];
    snprintf(msg, sizeof msg, "%s", hc_last_error());
    s = hc_fail(s, "learning the plate (frame %d of %d): %s%s", got + 1, k, msg,
                n->edge_plate ? "; is the trigger running, and the camera "
                                "in its trigger mode?"
                              : "");
  } else if (*n->stop)
    got = 0; /* stopping: no plate needed */
  else if (got < k)
    hc_warn("only %d frames for --plate-frames %d", got, k);
  if (s == HC_OK && (got || !*n->stop))
    s = got ? hc_plate_median(imgs, got, &n->plate)
            : hc_fail(HC_E_EMPTY, "no frames for the plate");
  for (int i = 0; i < k; i++)
    hc_image_release(&imgs[i]);
  free(imgs);
  return s;
}

static hc_status setup_plate(node *n) {
  const hc_node_config *c = n->c;
  if (c->passthrough)
    return HC_OK;
  int have = 0;
  if (c->plate)
    HC_TRY(hc_imread(c->plate, &n->plate, 4));
  else if (c->plate_frames)
    HC_TRY(median_plate(n));
  else
    HC_TRY(hc_source_plate(n->src, &n->plate, &have));
  if (!n->plate.data && !*n->stop) /* stopped while learning it: fine */
    return hc_fail(HC_E_INVAL, "no plate: give --plate FILE or "
                               "--plate-frames K (synth: takes have one)");
  return HC_OK;
}

/* The OpenCL runtime, before anything starts: HC_E_NOMATCH (a selector
 * that matches nothing) is a bad value; no platform or device stops the
 * node too, unless --cpu-fallback asks for the C path. */
static hc_status setup_cl(node *n) {
  const hc_node_config *c = n->c;
  if (c->passthrough || c->cpu)
    return HC_OK;
  hc_cl_options o = {c->platform, c->device};
  hc_status s = hc_cl_new(&n->cl, &o);
  if (s == HC_E_NODEV && c->cpu_fallback) {
    hc_warn("%s; --cpu-fallback: using the C reference path", hc_last_error());
    return HC_OK;
  }
  if (s == HC_E_NODEV) {
    char why[HC_NOTE_LEN / 2]; /* hc_fail must not read its own buffer */
    snprintf(why, sizeof why, "%s", hc_last_error());
    return hc_fail(s, "%s; --cpu-fallback runs the C reference path instead",
                   why);
  }
  return s;
}

static hc_status ensure_buffers(node *n) {
  const hc_image *f = n->frame, *m = &n->masks[0];
  if (m->data && m->width == f->width && m->height == f->height)
    return HC_OK;
  if (n->pl)
    return hc_fail(HC_E_SIZE,
                   "frame size changed to %dx%d; the node segments %dx%d "
                   "frames (restart it for the new size)",
                   f->width, f->height, m->width, m->height);
  for (int i = 0; i < n->c->inflight; i++) {
    hc_image_release(&n->masks[i]);
    HC_TRY(hc_image_new(&n->masks[i], f->width, f->height, 1));
  }
  n->cap = hc_silhouette_bound(f->width, f->height, HC_SIL_SHADOW);
  if (!n->cap)
    return hc_fail(HC_E_SIZE, "frame %dx%d out of range", f->width, f->height);
  free(n->buf);
  if (!(n->buf = malloc(n->cap)))
    return hc_fail(HC_E_NOMEM, "encode buffer");
  if (n->c->passthrough)
    return HC_OK;
  HC_TRY(hc_pipeline_new(&n->pl, n->cl, f->width, f->height, &n->c->seg));
  hc_pipeline_set_profile(n->pl, 1);
  HC_TRY(hc_pipeline_set_lanes(n->pl, n->c->inflight));
  return hc_pipeline_set_plate(n->pl, &n->plate);
}

static hc_status send_packet(node *n, hc_msg_type type, uint64_t seq,
                             uint64_t ts, int w, int h, const void *payload,
                             size_t len) {
  hc_packet_header hd;
  uint8_t hb[HC_PACKET_HEADER_SIZE];
  hc_packet_header_init(&hd, type, (uint16_t)n->c->camera, seq, ts, (uint32_t)w,
                        (uint32_t)h);
  HC_TRY(hc_packet_encode(&hd, payload, len, hb, NULL));
  return hc_sender_push(n->tx, hb, sizeof hb, payload, len);
}

static int has_shadow(const hc_image *m) {
  for (int y = 0; y < m->height; y++)
    if (memchr(hc_image_row(m, y), HC_SHADOW, (size_t)m->width))
      return 1;
  return 0;
}

static hc_status colour(node *n, const hc_image *img, uint64_t seq,
                        uint64_t ts);

/* Encodes and sends mask m as the silhouette of frame seq. */
static hc_status send_silhouette(node *n, const hc_image *m, uint64_t seq,
                                 uint64_t ts) {
  uint64_t t1 = hc_now_ns();
  int shadow = n->c->passthrough ? has_shadow(m) : n->c->seg.shadow_label;
  size_t len;
  HC_TRY(hc_silhouette_encode(n->coder, m,
                              shadow ? HC_SIL_SHADOW : HC_SIL_BINARY, n->buf,
                              n->cap, &len));
  n->enc_ms += (double)(hc_now_ns() - t1) / 1e6;
  n->bytes += (double)len;
  return send_packet(n, shadow ? HC_MSG_SILHOUETTE_SHADOW : HC_MSG_SILHOUETTE,
                     seq, ts, m->width, m->height, n->buf, len);
}

/* Segments the frames in history slots k[0..m) (all at once when m > 1),
 * then sends each one's silhouette in order; a frame that fails is
 * skipped and its error returned after the others went out. */
static hc_status segment_frames(node *n, const int *k, int m, hc_status *st) {
  hc_image fr[HC_PIPELINE_MAX_LANES];
  for (int i = 0; i < m; i++) {
    fr[i] = n->hist[k[i]];
    st[i] = HC_OK;
  }
  if (n->c->passthrough)
    return HC_OK;
  uint64_t t0 = hc_now_ns();
  hc_status s = m == 1 ? (st[0] = hc_pipeline_run(n->pl, &fr[0], &n->masks[0]))
                       : hc_pipeline_run_many(n->pl, fr, n->masks, m, st);
  n->seg_ms += (double)(hc_now_ns() - t0) / 1e6;
  return s;
}

static hc_status deliver(node *n, const int *k, int m) {
  hc_status st[HC_PIPELINE_MAX_LANES];
  hc_error_note seg = {0}, first = {0};
  /* run_many's message is the earliest failed frame's: the first below */
  hc_note_keep(&seg, segment_frames(n, k, m, st));
  for (int i = 0; i < m; i++) {
    if (st[i] != HC_OK) {
      n->skipped++;
      if (first.code == HC_OK)
        first = seg;
      continue;
    }
    const hc_image *mask = n->c->passthrough ? &n->hist[k[i]] : &n->masks[i];
    hc_status e = send_silhouette(n, mask, n->hist_seq[k[i]], n->hist_ts[k[i]]);
    if (e == HC_OK) {
      n->hist_ok[k[i]] = 1;
      n->last_seq = n->hist_seq[k[i]]; /* status: the last frame sent */
      if (n->c->jpeg_every && n->frames % n->c->jpeg_every == 0)
        e = colour(n, &n->hist[k[i]], n->hist_seq[k[i]], n->hist_ts[k[i]]);
      n->frames++;
    } else
      n->skipped++;
    hc_note_keep(&first, e);
  }
  return hc_note_raise(&first);
}

/* The frames still held (fewer than --inflight), segmented and sent. */
static hc_status deliver_held(node *n) {
  int m = n->held;
  n->held = 0;
  return m ? deliver(n, n->held_slot, m) : HC_OK;
}

static hc_status colour(node *n, const hc_image *img, uint64_t seq,
                        uint64_t ts) {
  unsigned char *jpg = NULL;
  size_t len = 0;
  HC_TRY(hc_imencode(".jpg", img, n->c->jpeg_quality, &jpg, &len));
  hc_status s =
      send_packet(n, HC_MSG_JPEG, seq, ts, img->width, img->height, jpg, len);
  free(jpg);
  n->jpegs += s == HC_OK;
  return s;
}

/* ---- colour frames on request (control.h) ----------------------------- */

/* The kept frame answering a request for seq: the oldest with a sequence
 * >= seq ("that frame or the next one"); -1 when none is captured yet. */
static int answer_slot(const node *n, uint64_t seq) {
  int best = -1;
  for (int i = 0; i < n->nhist; i++)
    if (n->hist_ok[i] && n->hist_seq[i] >= seq &&
        (best < 0 || n->hist_seq[i] < n->hist_seq[best]))
      best = i;
  return best;
}

/* Sends what the pending requests ask for that is captured; a frame that
 * answers several requests goes once. */
static hc_status serve(node *n) {
  int keep = 0;
  hc_status s = HC_OK;
  for (int i = 0; i < n->npending; i++) {
    int k = answer_slot(n, n->pending[i]);
    if (k < 0) {
      n->pending[keep++] = n->pending[i];
      continue;
    }
    if (!n->hist_sent[k] && s == HC_OK) {
      s = colour(n, &n->hist[k], n->hist_seq[k], n->hist_ts[k]);
      n->hist_sent[k] = 1;
    }
  }
  n->npending = keep;
  return s;
}

static void add_request(node *n, uint64_t seq) {
  for (int i = 0; i < n->npending; i++)
    if (n->pending[i] == seq)
      return;
  if (n->npending == MAX_PENDING) { /* full: the oldest request goes */
    memmove(n->pending, n->pending + 1, (MAX_PENDING - 1) * sizeof(uint64_t));
    n->npending--;
    n->requests_dropped++;
  }
  n->pending[n->npending++] = seq;
}

/* Takes every control message waiting (up to timeout_ms for the first);
 * refused ones are counted by the subscriber and change nothing. */
static hc_status read_control(node *n, int timeout_ms) {
  if (!n->ctl)
    return HC_OK;
  for (;;) {
    hc_control_msg m;
    hc_control_reject why;
    int got;
    HC_TRY(hc_control_sub_recv(n->ctl, timeout_ms, &m, &got, &why));
    timeout_ms = 0;
    if (!got && why == HC_CTL_REJ_NONE)
      break; /* nothing more waiting */
    if (!got) {
      hc_debug("camera %d: control message refused: %s", n->c->camera,
               hc_control_reject_name(why));
      continue;
    }
    if (m.camera != HC_CONTROL_ALL_CAMERAS && m.camera != n->c->camera)
      continue;
    n->requests++;
    add_request(n, m.sequence);
  }
  return serve(n);
}

/* At the end of a replay (or --max-frames) the host asks for the last
 * frames after they were captured: keep answering from the history for
 * drain_ms. */
static hc_status linger(node *n, volatile sig_atomic_t *stop) {
  uint64_t end = hc_now_ns() + (uint64_t)n->c->drain_ms * 1000000ull;
  while (n->ctl && !*stop && hc_now_ns() < end) {
    HC_TRY(read_control(n, 20));
    HC_TRY(hc_sender_pump(n->tx, 0));
  }
  return HC_OK;
}

/* Logs what failed since the last skip warning with its reason. */
static void skip_summary(node *n) {
  if (n->skip_repeats)
    hc_warn("camera %d: %llu more frames skipped: %s", n->c->camera,
            n->skip_repeats, n->skip_why);
  if (n->fail_repeats)
    hc_warn("camera %d: the same failure %llu more times%s: %s", n->c->camera,
            n->fail_repeats, n->skip_repeats ? " without a frame skipped" : "",
            n->skip_why);
  n->skip_repeats = n->fail_repeats = 0;
}

/* A failure the loop goes on after, with hc_last_error() its reason: the
 * frames it skipped (several with frames in flight; none for a colour or
 * status send) are warned, unless the reason is the one warned last (a
 * camera whose frame size changed fails every frame alike); those are
 * counted, and the count is logged with the next status message, when
 * the reason changes and at the end. */
static void warn_skip(node *n) {
  const char *why = hc_last_error();
  unsigned long long k = n->skipped - n->skipped_warned;
  n->skipped_warned = n->skipped;
  if (n->have_skip_why && !strncmp(why, n->skip_why, sizeof n->skip_why - 1)) {
    n->skip_repeats += k;
    n->fail_repeats += !k;
    return;
  }
  skip_summary(n);
  snprintf(n->skip_why, sizeof n->skip_why, "%s", why);
  n->have_skip_why = 1;
  if (k > 1)
    hc_warn("camera %d: %llu frames skipped: %s", n->c->camera, k, why);
  else
    hc_warn("camera %d: %s: %s", n->c->camera, k ? "frame skipped" : "failed",
            why);
}

static hc_status status(node *n, uint64_t now) {
  hc_sender_stats st;
  hc_sender_get_stats(n->tx, &st);
  uint64_t upto = n->t_end ? n->t_end : now; /* not the lingering */
  double secs = (double)(upto - n->t_start) / 1e9, f = (double)n->frames;
  char text[1024];
  int len = snprintf(
      text, sizeof text,
      "camera=%d seq=%llu frames=%ld fps=%.2f sent=%llu dropped=%llu "
      "skipped=%llu queue=%d seg_ms=%.3f encode_ms=%.3f bytes=%.0f "
      "jpeg=%ld requests=%llu control_bad=%llu",
      n->c->camera, (unsigned long long)n->last_seq, n->frames,
      secs > 0 ? f / secs : 0.0, (unsigned long long)st.sent,
      (unsigned long long)st.dropped, n->skipped, st.depth,
      f ? n->seg_ms / f : 0.0, f ? n->enc_ms / f : 0.0, f ? n->bytes / f : 0.0,
      n->jpegs, n->requests,
      n->ctl ? (unsigned long long)hc_control_sub_refused_total(n->ctl) : 0);
  const hc_stage_time *t;
  int ns = n->pl ? hc_pipeline_times(n->pl, &t) : 0;
  for (int i = 0; i < ns && len < (int)sizeof text - 64; i++)
    if (t[i].calls)
      len += snprintf(text + len, sizeof text - (size_t)len, " stage.%s=%.3f",
                      t[i].stage, t[i].ms / t[i].calls);
  if (st.dropped > n->drops_warned) /* a count that stays is said once */
    hc_warn("camera %d: %llu messages dropped, %llu since the last warning "
            "(host away or slow)",
            n->c->camera, (unsigned long long)st.dropped,
            (unsigned long long)(st.dropped - n->drops_warned));
  n->drops_warned = st.dropped;
  skip_summary(n);
  n->t_status = now;
  return send_packet(n, HC_MSG_STATUS, n->last_seq,
                     (uint64_t)time(NULL) * 1000000000ull, 0, 0, text,
                     (size_t)len);
}

/* The status message when it is due, also after a frame that failed (s):
 * a node that skips every frame (a camera whose size changed) still
 * reports, skipped= growing. s stays the failure returned. */
static hc_status status_due(node *n, hc_status s) {
  hc_error_note why = {0};
  hc_note_keep(&why, s);
  uint64_t now = hc_now_ns();
  if (now - n->t_status >= (uint64_t)n->c->status_ms * 1000000ull) {
    hc_status e = status(n, now);
    if (s == HC_OK)
      return e;
  }
  return hc_note_raise(&why);
}

static hc_status one_frame(node *n, volatile sig_atomic_t *stop, int *eof) {
  uint64_t seq, ts;
  int timed_out = 0;
  *eof = 0;
  HC_TRY(read_control(n, 0));
  HC_TRY(hc_trigger_wait(n->trig, 200, &seq, &ts, &timed_out));
  if (timed_out || *stop)
    return hc_sender_pump(n->tx, 0);
  uint64_t sts;
  /* The oldest kept frame's slot takes the new one. */
  int prev = n->cur;
  n->cur = (n->cur + 1) % n->nhist;
  n->frame = &n->hist[n->cur];
  n->hist_ok[n->cur] = n->hist_sent[n->cur] = 0;
  hc_status s = hc_source_next(n->src, n->frame, &sts, eof);
  if (s == HC_OK && !*eof)
    s = ensure_buffers(n);
  if (s != HC_OK || *eof) { /* no frame here: the next capture takes the */
    n->cur = prev;          /* slot again, never a held frame's */
    n->frame = &n->hist[n->cur];
    if (s == HC_OK)
      return s;
    n->skipped++; /* its edge came: a frame lost */
    return status_due(n, s);
  }
  n->hist_seq[n->cur] = seq;
  n->hist_ts[n->cur] = ts;
  n->held_slot[n->held++] = n->cur;
  if (n->held == n->c->inflight) {
    hc_status d = deliver_held(n);
    if (d != HC_OK)
      return status_due(n, d);
  }
  if (n->ctl)
    HC_TRY(serve(n));
  return status_due(n, HC_OK);
}

static hc_status loop(node *n, volatile sig_atomic_t *stop, int *eof) {
  n->t_start = n->t_status = hc_now_ns();
  while (!*stop && !*eof &&
         (!n->c->max_frames || n->frames + n->held < n->c->max_frames)) {
    hc_status s = one_frame(n, stop, eof);
    if (s == HC_E_NOMEM || s == HC_E_IO || s == HC_E_CL || s == HC_E_NODEV) {
      hc_error_note why = {0};
      hc_note_keep(&why, s);
      if (deliver_held(n) != HC_OK) /* what was captured still goes out */
        warn_skip(n);
      return hc_note_raise(&why);
    }
    if (s != HC_OK) /* one bad frame (unreadable file, ...) is skipped */
      warn_skip(n);
  }
  /* Frames captured but not yet segmented go out too, also on a stop. */
  hc_status s = deliver_held(n);
  if (s != HC_OK)
    warn_skip(n);
  n->t_end = hc_now_ns();
  if (!*stop) /* end of a replay or --max-frames */
    HC_TRY(linger(n, stop));
  return status(n, hc_now_ns());
}

static void teardown(node *n) {
  hc_pipeline_release(n->pl);
  hc_cl_release(n->cl);
  hc_sil_coder_free(n->coder);
  hc_sender_free(n->tx);
  hc_control_sub_free(n->ctl);
  hc_trigger_close(n->trig);
  hc_source_close(n->src);
  for (int i = 0; i < n->nhist; i++)
    hc_image_release(&n->hist[i]);
  for (int i = 0; i < HC_PIPELINE_MAX_LANES; i++)
    hc_image_release(&n->masks[i]);
  hc_image_release(&n->plate);
  free(n->buf);
}

hc_status hc_node_run(const hc_node_config *c, volatile sig_atomic_t *stop,
                      hc_node_result *res) {
  memset(res, 0, sizeof *res);
  HC_TRY(hc_node_check(c));
  node *n = calloc(1, sizeof *n);
  if (!n)
    return hc_fail(HC_E_NOMEM, "node");
  n->c = c;
  n->stop = stop;
  /* Held frames keep their slots on top of the frames kept for requests. */
  n->nhist = (c->jpeg_request ? c->jpeg_history : 1) + c->inflight - 1;
  n->cur = n->nhist - 1;
  n->frame = &n->hist[0];
  hc_sender_options so = {c->connect, c->queue, c->sndhwm,     0,
                          0,          0,        c->server_key, c->client_keys};
  hc_control_sub_options co = {c->control, c->server_key, c->client_keys};
  hc_status s = setup_cl(n);
  if (s == HC_OK)
    s = open_capture(n, stop);
  if (s == HC_OK && c->control) /* before the data: requests reach it */
    s = hc_control_sub_new(&n->ctl, &co);
  if (s == HC_OK)
    s = hc_sender_new(&n->tx, &so);
  if (s == HC_OK)
    s = hc_sil_coder_new(&n->coder, 0);
  if (s == HC_OK)
    s = setup_plate(n);
  if (s == HC_OK)
    s = loop(n, stop, &res->eof);
  skip_summary(n); /* also when the loop failed */
  if (n->tx) {
    int left = hc_sender_drain(n->tx, *stop ? 200 : c->drain_ms);
    hc_sender_stats st;
    hc_sender_get_stats(n->tx, &st);
    res->sent = st.sent;
    res->dropped = st.dropped + (unsigned long long)left;
  }
  res->frames = n->frames;
  res->skipped = n->skipped;
  res->jpegs = n->jpegs;
  res->requests = n->requests;
  res->control_bad = n->ctl ? hc_control_sub_refused_total(n->ctl) : 0;
  teardown(n);
  free(n);
  return s;
}
