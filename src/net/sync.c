#include "sync.h"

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
  uint64_t *ts, *arrive;
} pending;

struct hc_sync {
  hc_sync_config cfg;
  hc_sync_handoff cb;
  void *user;
  pending *slots;
  hc_image *scratch;
  hc_sync_camera_stats *cams;
  hc_sync_stats st;
  /* Decided sequences: bit (seq % HISTORY) for seq in [low, low + HISTORY). */
  uint8_t *decided;
  uint64_t low;
  int started;
  /* Period estimate from the arrival of new, higher sequences. */
  uint64_t max_open_seq, last_open_ns;
  int have_open;
  double period_ns;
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
  s->decided = calloc(HC_SYNC_HISTORY / 8, 1);
  if (!s->slots || !s->scratch || !s->cams || !s->decided)
    return hc_fail(HC_E_NOMEM, "synchroniser");
  for (int i = 0; i < s->cfg.max_pending; i++) {
    pending *p = &s->slots[i];
    p->have = calloc((size_t)n, 1);
    p->masks = calloc((size_t)n, sizeof *p->masks);
    p->ts = calloc((size_t)n, sizeof *p->ts);
    p->arrive = calloc((size_t)n, sizeof *p->arrive);
    if (!p->have || !p->masks || !p->ts || !p->arrive)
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
  }
  for (int c = 0; s->scratch && c < s->cfg.ncameras; c++)
    hc_image_release(&s->scratch[c]);
  free(s->slots);
  free(s->scratch);
  free(s->cams);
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

hc_sync_verdict hc_sync_classify(const hc_sync *s, int camera, uint64_t seq) {
  if (!s->started || seq >= s->low + HC_SYNC_HISTORY)
    return HC_SYNC_ACCEPT;
  if (seq < s->low)
    return HC_SYNC_STALE;
  if (bit_get(s, seq))
    return HC_SYNC_LATE;
  const pending *p = find(s, seq);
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
  hc_sync_frame f = {p->seq,          n,         p->present,
                     p->present == n, p->have,   p->masks,
                     p->ts,           p->arrive, now};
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
  }
  return v;
}

hc_sync_verdict hc_sync_commit(hc_sync *s, int camera, uint64_t seq,
                               uint64_t ts_ns, uint64_t now_ns) {
  if (!s->started) {
    s->started = 1;
    s->low = seq >= HC_SYNC_HISTORY / 2 ? seq - HC_SYNC_HISTORY / 2 : 0;
  } else if (seq >= s->low + HC_SYNC_HISTORY) {
    slide(s, seq, now_ns);
  }
  hc_sync_verdict v = hc_sync_classify(s, camera, seq);
  if (v != HC_SYNC_ACCEPT)
    return count(s, camera, v);
  pending *p = find(s, seq);
  if (!p)
    p = open_frame(s, seq, now_ns);
  hc_image t = p->masks[camera];
  p->masks[camera] = s->scratch[camera];
  s->scratch[camera] = t;
  p->have[camera] = 1;
  p->ts[camera] = ts_ns;
  p->arrive[camera] = now_ns;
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
