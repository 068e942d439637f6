#define _GNU_SOURCE
#include "fuse.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "../core/log.h"
#include "../shim/opencv_shim.h"
#include "rx.h"
#include "take.h"
#include "transport.h"

/* Whatever the socket lets in can be recorded. */
_Static_assert(HC_MESSAGE_MAX_FRAME == HC_TAKE_MAX_PAYLOAD,
               "the take's payload bound is the socket's frame bound");

typedef struct {
  const hc_fuse_config *c;
  hc_rx *rx;
  hc_take *take;
  unsigned long long dump_errors, record_errors, control_errors;
  uint64_t refused; /* CURVE handshakes refused */
  uint64_t handed_off, jpeg_requests;
  uint64_t replayed, damaged, sessions; /* --replay */
  uint64_t in_session; /* packets replayed since the last session marker */
  hc_sync_naming dump_names; /* --dump-masks after a restarted numbering */
} fuse;

static uint64_t real_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

static void dump(fuse *f, const hc_sync_frame *fr) {
  char path[4400], run[16];
  if (hc_sync_naming_suffix(&f->dump_names, fr, run, sizeof run))
    hc_warn("frame %llu: the rig's numbering started again: --dump-masks "
            "names its masks %%06llu%s.png from here, the earlier ones are "
            "kept",
            (unsigned long long)fr->seq, run);
  for (int c = 0; c < fr->ncameras; c++) {
    if (!fr->have[c])
      continue;
    snprintf(path, sizeof path, "%s/cam%02d", f->c->dump_masks, c);
    mkdir(path, 0777);
    snprintf(path, sizeof path, "%s/cam%02d/%06llu%s.png", f->c->dump_masks, c,
             (unsigned long long)fr->seq, run);
    if (hc_imwrite(path, &fr->masks[c]) != HC_OK && !f->dump_errors++)
      hc_error("--dump-masks: %s", hc_last_error());
  }
}

/* --request-jpeg-every N: the colour frames of every Nth handed-off frame,
 * from every camera (for texturing that frame's hull). */
static void request_colour(fuse *f, const hc_sync_frame *fr) {
  int n = f->c->request_jpeg_every;
  if (!n || !f->c->control || ++f->handed_off % (uint64_t)n)
    return;
  int own = 0; /* a re-based camera numbers this frame its own way */
  for (int c = 0; c < fr->ncameras; c++)
    own |= fr->have[c] && fr->cam_seq[c] != fr->seq;
  for (int c = own ? 0 : -1; c < (own ? fr->ncameras : 0); c++) {
    if (c >= 0 && !fr->have[c])
      continue;
    if (hc_control_request_jpeg(f->c->control, c,
                                c < 0 ? fr->seq : fr->cam_seq[c]) == HC_OK)
      f->jpeg_requests++;
    else if (!f->control_errors++)
      hc_error("--control: %s", hc_last_error());
  }
}

static void handoff(void *user, const hc_sync_frame *fr) {
  fuse *f = user;
  request_colour(f, fr);
  if (f->c->dump_masks)
    dump(f, fr);
  if (f->c->handoff)
    f->c->handoff(f->c->handoff_user, fr);
  if (!fr->complete)
    hc_debug("frame %llu partial: %d of %d cameras",
             (unsigned long long)fr->seq, fr->present, fr->ncameras);
}

static void handle(fuse *f, const hc_message *m, uint64_t now) {
  int valid;
  hc_rx_handle(f->rx, m, now, &valid);
  if (valid && f->take &&
      hc_take_append(f->take, now, m->data[0], m->len[0], m->data[1],
                     m->len[1]) != HC_OK &&
      !f->record_errors++)
    hc_error("--record: %s", hc_last_error());
}

static hc_status live(fuse *f, volatile sig_atomic_t *stop) {
  hc_receiver *r;
  hc_receiver_options ro = {f->c->bind, 0, f->c->server_keys,
                            f->c->allowed_keys};
  HC_TRY(hc_receiver_new(&r, &ro));
  hc_info("listening on %s for %d cameras", hc_receiver_endpoint(r),
          f->c->cameras);
  uint64_t t0 = real_ns(), end = f->c->duration_s > 0
                                     ? t0 + (uint64_t)(f->c->duration_s * 1e9)
                                     : UINT64_MAX;
  hc_status s = HC_OK;
  uint64_t now = t0;
  while (!*stop && s == HC_OK && now < end) {
    uint64_t dl = hc_sync_next_deadline(hc_rx_sync(f->rx));
    int wait = 100;
    if (dl != UINT64_MAX)
      wait = dl <= now ? 0 : (int)((dl - now) / 1000000ull + 1);
    hc_message m;
    int got;
    s = hc_receiver_recv(r, wait < 100 ? wait : 100, &m, &got);
    now = real_ns();
    if (got)
      handle(f, &m, now);
    else
      hc_rx_poll(f->rx, now);
  }
  hc_rx_finish(f->rx, real_ns());
  f->refused = hc_receiver_refused(r);
  hc_receiver_free(r);
  if (f->refused)
    hc_warn("CURVE handshakes refused: %llu", (unsigned long long)f->refused);
  return s;
}

/* Sleeps until the record's place in the recorded timeline; gaps longer
 * than a second (a take appended over two sessions) are cut to one. */
static void pace(uint64_t *clock_ns, uint64_t *prev_rec, uint64_t rec) {
  if (*prev_rec && rec > *prev_rec) {
    uint64_t d = rec - *prev_rec;
    *clock_ns += d < 1000000000ull ? d : 1000000000ull;
  }
  *prev_rec = rec;
  struct timespec at = {(time_t)(*clock_ns / 1000000000ull),
                        (long)(*clock_ns % 1000000000ull)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, NULL) == EINTR)
    ;
}

/* The end of a session: its last frames time out as they did live. */
static void end_session(fuse *f, uint64_t last) {
  hc_rx_poll(f->rx, last + hc_sync_timeout_ns(hc_rx_sync(f->rx)) + 1);
  hc_rx_finish(f->rx, last);
}

/* One record: a packet, a session marker (a new host run: a fresh
 * synchroniser, as live) or damaged (skipped and counted). Fails only
 * when the take cannot be read on. */
static hc_status replay_one(fuse *f, hc_take *t, uint64_t i, uint64_t *clock,
                            uint64_t *prev, uint64_t *last) {
  hc_take_record rec;
  hc_status s = hc_take_read(t, i, &rec);
  if (s == HC_E_FORMAT) {
    if (f->damaged++ < 10)
      hc_warn("%s, skipped", hc_last_error());
    return HC_OK;
  }
  if (s != HC_OK)
    return s;
  if (rec.session) { /* a session with packets before it ends here: also
                      * the unmarked first one of a version 1 take that a
                      * later run appended to */
    if (f->in_session) {
      end_session(f, *last);
      hc_rx_new_session(f->rx, *last);
      f->sessions++;
    }
    f->in_session = 0;
    return HC_OK;
  }
  if (!f->c->as_fast_as_possible)
    pace(clock, prev, rec.recv_ns);
  hc_message m = {
      2, {rec.hdr, rec.payload, NULL}, {rec.hdr_len, rec.payload_len, 0}};
  /* The recorded arrival times drive the synchroniser, so the replay
   * decides every frame as the live run did, at any speed. */
  hc_rx_handle(f->rx, &m, rec.recv_ns, NULL);
  *last = rec.recv_ns;
  f->replayed++;
  f->in_session++;
  return HC_OK;
}

static hc_status replay(fuse *f, volatile sig_atomic_t *stop) {
  hc_take *t;
  hc_take_info info;
  HC_TRY(hc_take_open(&t, f->c->replay, HC_TAKE_READ, &info));
  if (info.index_bad || info.cut_bytes || info.damaged)
    hc_warn("%s: %llu bad index entries, %llu damaged regions, %llu bytes of "
            "torn tail ignored",
            f->c->replay, (unsigned long long)info.index_bad,
            (unsigned long long)info.damaged,
            (unsigned long long)info.cut_bytes);
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  uint64_t clock_ns =
               (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec,
           prev = 0, last = 0, i = 0;
  hc_status s = HC_OK;
  for (; i < hc_take_count(t) && !*stop && s == HC_OK; i++)
    s = replay_one(f, t, i, &clock_ns, &prev, &last);
  end_session(f, last);
  hc_take_close(t);
  f->sessions += f->in_session > 0; /* the last one (a version 1 take has
                                     * no markers at all) */
  if (s != HC_OK)
    hc_error("replay stopped at record %llu of %llu: %s",
             (unsigned long long)(i - 1), (unsigned long long)info.records,
             hc_last_error());
  hc_info("replayed %llu packet records of %s (%llu damaged, skipped; %llu "
          "sessions)",
          (unsigned long long)f->replayed, f->c->replay,
          (unsigned long long)f->damaged, (unsigned long long)f->sessions);
  return s;
}

static hc_status write_report(fuse *f) {
  FILE *to = strcmp(f->c->report, "-") ? fopen(f->c->report, "w") : stdout;
  if (!to)
    return hc_fail(HC_E_IO, "%s: %s", f->c->report, strerror(errno));
  const hc_fuse_handoff_counts *h = f->c->handoff_counts;
  hc_rx_report_extra x = {
      .curve_refused = f->refused,
      .jpeg_requests = f->jpeg_requests,
      .control_sent = f->c->control ? hc_control_pub_sent(f->c->control) : 0,
      .control_refused =
          f->c->control ? hc_control_pub_refused(f->c->control) : 0,
      .replay = f->c->replay != NULL,
      .replayed = f->replayed,
      .damaged = f->damaged,
      .sessions = f->sessions,
      .meshes = h ? h->meshes : 0,
      .recon_failed = h ? h->failed : 0,
      .write_failed = h ? h->write_failed : 0,
      .latency_skipped_clock = h ? h->latency_skipped_clock : 0,
      .dump_errors = f->dump_errors,
      .record_errors = f->record_errors};
  hc_rx_report_json(f->rx, to, &x);
  if (to != stdout && fclose(to) != 0)
    return hc_fail(HC_E_IO, "%s: write failed", f->c->report);
  return HC_OK;
}

static void summary(const fuse *f) {
  hc_sync_stats st;
  hc_sync_get_stats(hc_rx_sync(f->rx), &st);
  unsigned long long d = 0;
  for (int r = 0; r < HC_SYNC_DROP_COUNT; r++)
    d += st.dropped[r];
  hc_info("frames: %llu seen, %llu complete, %llu partial, %llu dropped; "
          "packets: %llu late, %llu duplicate, %llu stale, %llu far ahead; "
          "%llu camera restarts",
          (unsigned long long)st.frames_seen, (unsigned long long)st.complete,
          (unsigned long long)st.partial, d, (unsigned long long)st.late,
          (unsigned long long)st.duplicate, (unsigned long long)st.stale,
          (unsigned long long)st.far_ahead, (unsigned long long)st.restarts);
}

/* Lost output makes the exit status 1, not only a line in the log. */
static hc_status lost_outputs(const fuse *f) {
  if (!f->dump_errors && !f->record_errors)
    return HC_OK;
  return hc_fail(HC_E_IO, "%llu masks not dumped, %llu packets not recorded",
                 f->dump_errors, f->record_errors);
}

static hc_status open_outputs(fuse *f) {
  struct stat st;
  const char *d = f->c->dump_masks;
  if (d && mkdir(d, 0777) != 0 && errno != EEXIST)
    return hc_fail(HC_E_IO, "%s: %s", d, strerror(errno));
  if (d && (stat(d, &st) != 0 || !S_ISDIR(st.st_mode)))
    return hc_fail(HC_E_INVAL, "--dump-masks %s: not a folder", d);
  if (!f->c->record)
    return HC_OK;
  hc_take_info info;
  HC_TRY(hc_take_open(&f->take, f->c->record, HC_TAKE_APPEND, &info));
  /* This run is a session of its own for a later replay. */
  HC_TRY(hc_take_mark_session(f->take, real_ns()));
  if (info.index_bad || info.cut_bytes || info.reindexed)
    hc_warn("%s: repaired on open: %llu index entries bad, %llu records "
            "re-indexed, %llu bytes of torn tail cut",
            f->c->record, (unsigned long long)info.index_bad,
            (unsigned long long)info.reindexed,
            (unsigned long long)info.cut_bytes);
  return HC_OK;
}

hc_status hc_fuse_run(const hc_fuse_config *c, volatile sig_atomic_t *stop) {
  if (!c->bind == !c->replay)
    return hc_fail(HC_E_INVAL, "give --bind ENDPOINT or --replay FILE");
  if (c->sync_timeout_ms < 0 || c->sync_timeout_ms > 60000)
    return hc_fail(HC_E_INVAL, "--sync-timeout %g out of 0..60000 ms",
                   c->sync_timeout_ms);
  if (c->request_jpeg_every < 0 || (c->request_jpeg_every && !c->control))
    return hc_fail(HC_E_INVAL, "--request-jpeg-every N needs N >= 1 and "
                               "--control tcp://HOST:PORT");
  if (c->record && c->replay && !strcmp(c->record, c->replay))
    return hc_fail(HC_E_INVAL, "--record and --replay name the same file");
  fuse f = {.c = c};
  hc_rx_options ro = {{c->cameras, c->min_cameras ? c->min_cameras : c->cameras,
                       (uint64_t)(c->sync_timeout_ms * 1e6), 0},
                      0,
                      c->sizes};
  HC_TRY(hc_rx_new(&f.rx, &ro, handoff, &f));
  hc_status s = open_outputs(&f);
  if (s == HC_OK)
    s = c->replay ? replay(&f, stop) : live(&f, stop);
  summary(&f);
  hc_status r = c->report ? write_report(&f) : HC_OK;
  if (r == HC_OK)
    r = lost_outputs(&f);
  hc_take_close(f.take);
  hc_rx_free(f.rx);
  return s != HC_OK ? s : r;
}
