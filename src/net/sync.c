#include "sync.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../codec/packet.h"

/* Until a frame period is estimated the timeout is this (the issue's
 * fallback); estimates are clamped so that a burst or a pause cannot make
 * the synchroniser wait absurdly short or long. */
#define FALLBACK_TIMEOUT_NS 50000000ull
#define MIN_TIMEOUT_NS 5000000ull
#define MAX_TIMEOUT_NS 5000000000ull
#define DEFAULT_PENDING 16

typedef struct {
  int used, present;
  uint64_t seq, deadline;
  uint8_t *have;
  hc_image *masks;
  uint64_t *ts, *arrive, *cam_seq;
} pending;

/* How a camera's sequences map onto the rig's frames, and its current run
 * of out-of-line packets (the evidence for a re-base). */
typedef struct {
  uint64_t offset;     /* rig sequence = camera sequence + offset (mod 2^64) */
  uint64_t max_seq;    /* newest own sequence in line (valid with have_max) */
  uint64_t last_in_ns; /* arrival of its last packet in line */
  int have_max, have_in;
  int run;           /* consecutive out-of-line packets */
  int run_back;      /* the run began with a jump back below max_seq */
  int left_behind;   /* it followed the frames the rig left when its peers
                        restarted: same trigger, so it is re-based */
  uint64_t run_last; /* camera sequence of the run's last packet */
} track;

struct hc_sync {
  hc_sync_config cfg;
  hc_sync_handoff cb;
  void *user;
  pending *slots;
  hc_image *scratch;
  hc_sync_camera_stats *cams;
  track *tracks;
  hc_sync_stats st;
  /* Decided sequences: bit (seq % HISTORY) for seq in [low, low + HISTORY). */
  uint8_t *decided;
  uint64_t low, head; /* head: the newest frame opened (or re-based to) */
  int started;
  /* Period estimate from the arrival of new, higher sequences. */
  uint64_t max_open_seq, last_open_ns;
  int have_open;
  double period_ns;
  uint64_t numbering; /* hc_sync_frame.numbering: clears of `decided` */
};

static const char *const drop_names[HC_SYNC_DROP_COUNT] = {
    "too few cameras at timeout", "pending frames overflow",
    "superseded by newer sequences", "too few cameras at shutdown"};

const char *hc_sync_drop_name(hc_sync_drop r) {
  return (unsigned)r < HC_SYNC_DROP_COUNT ? drop_names[r] : "unknown";
}

static hc_status alloc_slots(hc_sync *s) {
  int n = s->cfg.ncameras;
  s->slots = calloc((size_t)s->cfg.max_pending, sizeof *s->slots);
  s->scratch = calloc((size_t)n, sizeof *s->scratch);
  s->cams = calloc((size_t)n, sizeof *s->cams);
  s->tracks = calloc((size_t)n, sizeof *s->tracks);
  s->decided = calloc(HC_SYNC_HISTORY / 8, 1);
  if (!s->slots || !s->scratch || !s->cams || !s->tracks || !s->decided)
    return hc_fail(HC_E_NOMEM, "synchroniser");
  for (int i = 0; i < s->cfg.max_pending; i++) {
    pending *p = &s->slots[i];
    p->have = calloc((size_t)n, 1);
    p->masks = calloc((size_t)n, sizeof *p->masks);
    p->ts = calloc((size_t)n, sizeof *p->ts);
    p->arrive = calloc((size_t)n, sizeof *p->arrive);
    p->cam_seq = calloc((size_t)n, sizeof *p->cam_seq);
    if (!p->have || !p->masks || !p->ts || !p->arrive || !p->cam_seq)
      return hc_fail(HC_E_NOMEM, "synchroniser");
  }
  return HC_OK;
}

hc_status hc_sync_new(hc_sync **out, const hc_sync_config *cfg,
                      hc_sync_handoff cb, void *user) {
  *out = NULL;
  if (cfg->ncameras < 1 || cfg->ncameras > HC_PACKET_MAX_CAMERAS)
    return hc_fail(HC_E_INVAL, "cameras must be 1..%d, got %d",
                   HC_PACKET_MAX_CAMERAS, cfg->ncameras);
  if (cfg->min_cameras < 1 || cfg->min_cameras > cfg->ncameras)
    return hc_fail(HC_E_INVAL, "min-cameras must be 1..%d, got %d",
                   cfg->ncameras, cfg->min_cameras);
  if (cfg->max_pending < 0 || cfg->max_pending > 4096)
    return hc_fail(HC_E_INVAL, "max pending frames must be 0..4096, got %d",
                   cfg->max_pending);
  if (cfg->timeout_ns > 60000000000ull)
    return hc_fail(HC_E_INVAL, "sync timeout above 60 s");
  hc_sync *s = calloc(1, sizeof *s);
  if (!s)
    return hc_fail(HC_E_NOMEM, "synchroniser");
  s->cfg = *cfg;
  if (!s->cfg.max_pending)
    s->cfg.max_pending = DEFAULT_PENDING;
  s->cb = cb;
  s->user = user;
  hc_status st = alloc_slots(s);
  if (st != HC_OK) {
    hc_sync_free(s);
    return st;
  }
  *out = s;
  return HC_OK;
}

void hc_sync_free(hc_sync *s) {
  if (!s)
    return;
  for (int i = 0; s->slots && i < s->cfg.max_pending; i++) {
    pending *p = &s->slots[i];
    for (int c = 0; p->masks && c < s->cfg.ncameras; c++)
      hc_image_release(&p->masks[c]);
    free(p->have);
    free(p->masks);
    free(p->ts);
    free(p->arrive);
    free(p->cam_seq);
  }
  for (int c = 0; s->scratch && c < s->cfg.ncameras; c++)
    hc_image_release(&s->scratch[c]);
  free(s->slots);
  free(s->scratch);
  free(s->cams);
  free(s->tracks);
  free(s->decided);
  free(s);
}

static int bit_get(const hc_sync *s, uint64_t seq) {
  uint64_t i = seq % HC_SYNC_HISTORY;
  return (s->decided[i >> 3] >> (i & 7)) & 1;
}
static void bit_put(hc_sync *s, uint64_t seq, int v) {
  uint64_t i = seq % HC_SYNC_HISTORY;
  if (v)
    s->decided[i >> 3] |= (uint8_t)(1u << (i & 7));
  else
    s->decided[i >> 3] &= (uint8_t) ~(1u << (i & 7));
}

static pending *find(const hc_sync *s, uint64_t seq) {
  for (int i = 0; i < s->cfg.max_pending; i++)
    if (s->slots[i].used && s->slots[i].seq == seq)
      return &s->slots[i];
  return NULL;
}

/* r lies past the history window (written so that a window near the top
 * of the sequence range does not overflow). */
static int past_window(const hc_sync *s, uint64_t r) {
  return r >= s->low && r - s->low >= HC_SYNC_HISTORY;
}

/* The verdict on rig sequence r of a packet in line. */
static hc_sync_verdict in_line(const hc_sync *s, int camera, uint64_t r) {
  if (r < s->low)
    return HC_SYNC_STALE;
  if (past_window(s, r))
    return HC_SYNC_ACCEPT;
  if (bit_get(s, r))
    return HC_SYNC_LATE;
  const pending *p = find(s, r);
  return p && p->have[camera] ? HC_SYNC_DUPLICATE : HC_SYNC_ACCEPT;
}

hc_image *hc_sync_scratch(hc_sync *s, int camera) {
  return &s->scratch[camera];
}

/* Hands off (enough cameras) or drops (with reason) and frees the slot. */
static void decide(hc_sync *s, pending *p, uint64_t now, hc_sync_drop why) {
  int n = s->cfg.ncameras;
  bit_put(s, p->seq, 1);
  p->used = 0;
  if (p->present < s->cfg.min_cameras) {
    s->st.dropped[why]++;
    for (int c = 0; c < n; c++)
      s->cams[c].dropped += p->have[c];
    return;
  }
  hc_sync_frame f = {p->seq,     n,        p->present,  p->present == n,
                     p->have,    p->masks, p->ts,       p->arrive,
                     p->cam_seq, now,      s->numbering};
  if (f.complete)
    s->st.complete++;
  else
    s->st.partial++;
  for (int c = 0; c < n; c++)
    s->cams[c].missing += !p->have[c];
  if (s->cb)
    s->cb(s->user, &f);
}

static pending *oldest(hc_sync *s) {
  pending *o = NULL;
  for (int i = 0; i < s->cfg.max_pending; i++)
    if (s->slots[i].used && (!o || s->slots[i].seq < o->seq))
      o = &s->slots[i];
  return o;
}

/* Moves the history window so that seq lies in its upper half; frames
 * that fall out of it are decided first. */
static void slide(hc_sync *s, uint64_t seq, uint64_t now) {
  uint64_t nl = seq - HC_SYNC_HISTORY / 2;
  for (pending *o; (o = oldest(s)) && o->seq < nl;)
    decide(s, o, now, HC_SYNC_DROP_SUPERSEDED);
  if (nl - s->low >= HC_SYNC_HISTORY)
    memset(s->decided, 0, HC_SYNC_HISTORY / 8);
  else
    for (uint64_t q = s->low; q < nl; q++)
      bit_put(s, q, 0);
  s->low = nl;
}

uint64_t hc_sync_timeout_ns(const hc_sync *s) {
  if (s->cfg.timeout_ns)
    return s->cfg.timeout_ns;
  if (s->period_ns <= 0)
    return FALLBACK_TIMEOUT_NS;
  double t = 1.5 * s->period_ns;
  if (t < (double)MIN_TIMEOUT_NS)
    return MIN_TIMEOUT_NS;
  return t > (double)MAX_TIMEOUT_NS ? MAX_TIMEOUT_NS : (uint64_t)t;
}

/* Frame period from new sequences: time between first arrivals over the
 * sequence step, smoothed (1/8) so one late frame moves it little. */
static void estimate_period(hc_sync *s, uint64_t seq, uint64_t now) {
  if (s->have_open && seq <= s->max_open_seq)
    return;
  if (s->have_open && now > s->last_open_ns && seq - s->max_open_seq <= 1000) {
    double dt =
        (double)(now - s->last_open_ns) / (double)(seq - s->max_open_seq);
    s->period_ns =
        s->period_ns > 0 ? s->period_ns + (dt - s->period_ns) / 8 : dt;
  }
  s->have_open = 1;
  s->max_open_seq = seq;
  s->last_open_ns = now;
}

static pending *open_frame(hc_sync *s, uint64_t seq, uint64_t now) {
  pending *p = NULL;
  for (int i = 0; i < s->cfg.max_pending && !p; i++)
    if (!s->slots[i].used)
      p = &s->slots[i];
  if (!p) {
    p = oldest(s);
    decide(s, p, now, HC_SYNC_DROP_OVERFLOW);
  }
  estimate_period(s, seq, now);
  if (seq > s->head)
    s->head = seq;
  p->used = 1;
  p->seq = seq;
  p->present = 0;
  p->deadline = now + hc_sync_timeout_ns(s);
  memset(p->have, 0, (size_t)s->cfg.ncameras);
  s->st.frames_seen++;
  return p;
}

static hc_sync_verdict count(hc_sync *s, int camera, hc_sync_verdict v) {
  if (v == HC_SYNC_LATE) {
    s->st.late++;
    s->cams[camera].late++;
  } else if (v == HC_SYNC_DUPLICATE) {
    s->st.duplicate++;
    s->cams[camera].duplicate++;
  } else if (v == HC_SYNC_STALE) {
    s->st.stale++;
    s->cams[camera].stale++;
  } else if (v == HC_SYNC_FAR_AHEAD) {
    s->st.far_ahead++;
    s->cams[camera].far_ahead++;
  }
  return v;
}

/* ---- Out-of-line packets and re-basing (sync.h explains the policy) ---- */

_Static_assert(HC_SYNC_REBASE_RUN >= 2, "a run starts with one packet");

static uint64_t gap(uint64_t a, uint64_t b) { return a > b ? a - b : b - a; }

static uint64_t far_bound(const hc_sync *s) {
  return (uint64_t)HC_SYNC_FAR_FACTOR * (uint64_t)s->cfg.max_pending;
}

static uint64_t rig_seq(const hc_sync *s, int c, uint64_t seq) {
  return seq + s->tracks[c].offset;
}

/* Far from the newest frame, or a jump back below the camera's own newest
 * sequence by more than the pending window (no node reorders that much). */
static int out_of_line(const hc_sync *s, int c, uint64_t seq) {
  const track *k = &s->tracks[c];
  if (gap(rig_seq(s, c, seq), s->head) > far_bound(s))
    return 1;
  return k->have_max && seq < k->max_seq &&
         k->max_seq - seq > (uint64_t)s->cfg.max_pending;
}

static hc_sync_verdict far_verdict(const hc_sync *s, int c, uint64_t seq) {
  uint64_t r = rig_seq(s, c, seq);
  return r > s->head && r - s->head > far_bound(s) ? HC_SYNC_FAR_AHEAD
                                                   : HC_SYNC_STALE;
}

/* The run that one more out-of-line packet seq makes: increasing, each
 * step at most the pending window (a node may skip frames). */
static int next_run(const hc_sync *s, const track *k, uint64_t seq) {
  return k->run && seq > k->run_last &&
                 seq - k->run_last <= (uint64_t)s->cfg.max_pending
             ? k->run + 1
             : 1;
}

/* Camera o's latest packets are out of line near rig sequence r. */
static int agrees(const hc_sync *s, int o, uint64_t r) {
  const track *t = &s->tracks[o];
  return t->run && gap(t->run_last + t->offset, r) <= far_bound(s);
}

/* Camera o follows the rig: its newest in-line packet is within reach of
 * the newest frame. Counted by where it is, not by when it last sent, so
 * that one camera's burst after a stall (three packets in a millisecond)
 * cannot outvote cameras that simply had no packet in that millisecond. */
static int following(const hc_sync *s, int o) {
  const track *t = &s->tracks[o];
  return !t->run && t->have_in && t->have_max &&
         gap(rig_seq(s, o, t->max_seq), s->head) <= far_bound(s);
}

typedef enum { KEEP, MOVE_CAMERA, MOVE_RIG } far_action;

/* What one more out-of-line packet of camera c does. Pure, so that
 * hc_sync_classify and hc_sync_commit agree. */
static far_action far_decision(const hc_sync *s, int c, uint64_t seq) {
  const track *k = &s->tracks[c];
  if (next_run(s, k, seq) < HC_SYNC_REBASE_RUN)
    return KEEP;
  uint64_t r = rig_seq(s, c, seq);
  int agree = 1, stay = 0;
  for (int o = 0; o < s->cfg.ncameras; o++) {
    if (o == c)
      continue;
    if (agrees(s, o, r))
      agree++;
    else if (following(s, o))
      stay++;
  }
  if (agree > stay)
    return MOVE_RIG;
  if (k->run_back || (!k->have_max && (r < s->head || k->left_behind)))
    return MOVE_CAMERA;
  return KEEP;
}

/* A run that begins below the camera's own newest sequence repeats
 * numbers it already sent: its node counts again (a restart), however few
 * frames it had sent before; a backlog after a stall continues above. */
static void note_out(hc_sync *s, int c, uint64_t seq) {
  track *k = &s->tracks[c];
  int run = next_run(s, k, seq);
  if (run == 1)
    k->run_back = k->have_max && seq < k->max_seq;
  k->run = run;
  k->run_last = seq;
}

static void note_in(hc_sync *s, int c, uint64_t seq, uint64_t now) {
  track *k = &s->tracks[c];
  k->run = 0;
  k->left_behind = 0;
  k->have_in = 1;
  k->last_in_ns = now;
  if (!k->have_max || seq > k->max_seq)
    k->max_seq = seq;
  k->have_max = 1;
}

/* The whole rig moved to r: pending frames are superseded and the window
 * starts over. The cameras that moved forget their newest sequence (the
 * rig may have restarted its numbering), and so do the cameras that were
 * following the old frames (outvoted: their numbering has no place in the
 * new range, and they are placed like nodes started late); the others
 * (stalled, or on another trigger) keep theirs. */
static void move_rig(hc_sync *s, int c, uint64_t seq, uint64_t now) {
  uint64_t r = rig_seq(s, c, seq);
  /* Movers that jumped back below their own sequences restarted their
   * counters: a camera that was in line with them and goes on counting
   * shares their trigger, whether it now lies behind or ahead. */
  int restart = s->tracks[c].run_back;
  for (int o = 0; o < s->cfg.ncameras; o++) { /* against the old head */
    int agree = agrees(s, o, r);
    int follows = o != c && !agree && following(s, o);
    if (o == c || agree || follows)
      s->tracks[o].have_max = 0;
    s->tracks[o].left_behind = follows && restart;
    s->tracks[o].run = 0;
  }
  for (pending *o; (o = oldest(s));)
    decide(s, o, now, HC_SYNC_DROP_SUPERSEDED);
  memset(s->decided, 0, HC_SYNC_HISTORY / 8);
  s->low = r >= HC_SYNC_HISTORY / 2 ? r - HC_SYNC_HISTORY / 2 : 0;
  s->head = r;
  s->have_open = 0;
  s->st.rebases++;
  s->numbering++;
}

/* Rig frame for camera c's packet captured at ts: the pending frame whose
 * other cameras were captured nearest to ts, moved by whole periods;
 * without one (or with clocks too far apart), the newest frame moved by
 * the periods since it opened. Kept in line. */
static uint64_t place(const hc_sync *s, int c, uint64_t ts, uint64_t now) {
  const pending *best = NULL;
  uint64_t bts = 0, bd = UINT64_MAX, far = far_bound(s);
  for (int i = 0; ts && i < s->cfg.max_pending; i++) {
    const pending *p = &s->slots[i];
    for (int o = 0; p->used && o < s->cfg.ncameras; o++)
      if (o != c && p->have[o] && p->ts[o] && gap(p->ts[o], ts) < bd) {
        bd = gap(p->ts[o], ts);
        best = p;
        bts = p->ts[o];
      }
  }
  double per = s->period_ns;
  if (best) {
    double d = ts >= bts ? (double)(ts - bts) : -(double)(bts - ts);
    double n = per > 0 ? round(d / per) : 0;
    uint64_t t =
        best->seq + (uint64_t)(int64_t)(fabs(n) <= (double)far ? n : 0);
    if (fabs(n) <= (double)far && gap(t, s->head) <= far / 2)
      return t;
  }
  uint64_t n = 0;
  if (per > 0 && s->have_open && now > s->last_open_ns)
    n = (uint64_t)round((double)(now - s->last_open_ns) / per);
  return s->head + (n < far / 2 ? n : far / 2);
}

static void move_camera(hc_sync *s, int c, uint64_t seq, uint64_t ts,
                        uint64_t now) {
  track *k = &s->tracks[c];
  k->offset = place(s, c, ts, now) - seq;
  k->have_max = 0;
  k->left_behind = 0;
  s->cams[c].offset = (int64_t)k->offset;
  s->cams[c].restarts++;
  s->st.restarts++;
}

hc_sync_verdict hc_sync_classify(const hc_sync *s, int camera, uint64_t seq) {
  if (!s->started)
    return HC_SYNC_ACCEPT;
  if (out_of_line(s, camera, seq))
    return far_decision(s, camera, seq) != KEEP ? HC_SYNC_ACCEPT
                                                : far_verdict(s, camera, seq);
  return in_line(s, camera, rig_seq(s, camera, seq));
}

/* Out of line: counted, or the evidence re-bases the rig or the camera. */
static int handle_out_of_line(hc_sync *s, int camera, uint64_t seq,
                              uint64_t ts_ns, uint64_t now_ns) {
  far_action a = far_decision(s, camera, seq);
  note_out(s, camera, seq);
  if (a == MOVE_RIG)
    move_rig(s, camera, seq, now_ns);
  else if (a == MOVE_CAMERA)
    move_camera(s, camera, seq, ts_ns, now_ns);
  return a != KEEP;
}

hc_sync_verdict hc_sync_commit(hc_sync *s, int camera, uint64_t seq,
                               uint64_t ts_ns, uint64_t now_ns) {
  if (!s->started) {
    s->started = 1;
    s->head = rig_seq(s, camera, seq);
    s->low = s->head >= HC_SYNC_HISTORY / 2 ? s->head - HC_SYNC_HISTORY / 2 : 0;
  } else if (out_of_line(s, camera, seq) &&
             !handle_out_of_line(s, camera, seq, ts_ns, now_ns)) {
    return count(s, camera, far_verdict(s, camera, seq));
  }
  note_in(s, camera, seq, now_ns);
  uint64_t r = rig_seq(s, camera, seq);
  if (past_window(s, r))
    slide(s, r, now_ns);
  hc_sync_verdict v = in_line(s, camera, r);
  if (v != HC_SYNC_ACCEPT)
    return count(s, camera, v);
  pending *p = find(s, r);
  if (!p)
    p = open_frame(s, r, now_ns);
  hc_image t = p->masks[camera];
  p->masks[camera] = s->scratch[camera];
  s->scratch[camera] = t;
  p->have[camera] = 1;
  p->ts[camera] = ts_ns;
  p->arrive[camera] = now_ns;
  p->cam_seq[camera] = seq;
  p->present++;
  s->cams[camera].accepted++;
  if (p->present == s->cfg.ncameras)
    decide(s, p, now_ns, HC_SYNC_DROP_TOO_FEW);
  return HC_SYNC_ACCEPT;
}

/* Due frames are decided in sequence order, so hand-offs are ordered. */
void hc_sync_poll(hc_sync *s, uint64_t now_ns) {
  for (;;) {
    pending *due = NULL;
    for (int i = 0; i < s->cfg.max_pending; i++) {
      pending *p = &s->slots[i];
      if (p->used && p->deadline <= now_ns && (!due || p->seq < due->seq))
        due = p;
    }
    if (!due)
      return;
    decide(s, due, now_ns, HC_SYNC_DROP_TOO_FEW);
  }
}

uint64_t hc_sync_next_deadline(const hc_sync *s) {
  uint64_t d = UINT64_MAX;
  for (int i = 0; i < s->cfg.max_pending; i++)
    if (s->slots[i].used && s->slots[i].deadline < d)
      d = s->slots[i].deadline;
  return d;
}

void hc_sync_flush(hc_sync *s, uint64_t now_ns) {
  for (pending *o; (o = oldest(s));)
    decide(s, o, now_ns, HC_SYNC_DROP_SHUTDOWN);
}

void hc_sync_reset(hc_sync *s, uint64_t now_ns) {
  hc_sync_flush(s, now_ns);
  memset(s->decided, 0, HC_SYNC_HISTORY / 8);
  memset(s->tracks, 0, (size_t)s->cfg.ncameras * sizeof *s->tracks);
  for (int c = 0; c < s->cfg.ncameras; c++)
    s->cams[c].offset = 0;
  s->started = s->have_open = 0;
  s->low = s->head = s->max_open_seq = s->last_open_ns = 0;
  s->period_ns = 0;
  s->numbering++;
}

int hc_sync_naming_suffix(hc_sync_naming *n, const hc_sync_frame *f, char *buf,
                          size_t len) {
  int fresh = 0;
  if (f->numbering != n->numbering) {
    n->numbering = f->numbering;
    if (n->wrote) { /* only a numbering with files before it needs one */
      n->run++;
      n->wrote = 0;
      fresh = 1;
    }
  }
  n->wrote = 1;
  if (n->run)
    snprintf(buf, len, "_r%u", n->run);
  else if (len)
    buf[0] = 0;
  return fresh;
}

int hc_sync_pending(const hc_sync *s) {
  int n = 0;
  for (int i = 0; i < s->cfg.max_pending; i++)
    n += s->slots[i].used;
  return n;
}

void hc_sync_get_stats(const hc_sync *s, hc_sync_stats *out) {
  *out = s->st;
  out->period_ms = s->period_ns / 1e6;
}

const hc_sync_camera_stats *hc_sync_camera(const hc_sync *s, int camera) {
  return camera >= 0 && camera < s->cfg.ncameras ? &s->cams[camera] : NULL;
}
