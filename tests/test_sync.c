/* Frame synchroniser: hand-worked timelines (times in ms, timeout fixed
 * at 100 ms unless said), then a random stream whose counts must add up. */
#include "testutil.h"

#include <string.h>

#include "../src/net/sync.h"

#define MS 1000000ull

typedef struct {
  int calls, complete, partial;
  uint64_t seq[256];
  int present[256];
  uint8_t have[256][8];
  uint8_t pixel[256][8]; /* first pixel of each camera's mask */
  uint64_t decided[256];
  uint64_t numbering[256];
} rec;

static void on_frame(void *user, const hc_sync_frame *f) {
  rec *r = user;
  int i = r->calls++;
  assert_true(i < 256);
  r->seq[i] = f->seq;
  r->present[i] = f->present;
  r->decided[i] = f->decided_ns;
  r->numbering[i] = f->numbering;
  f->complete ? r->complete++ : r->partial++;
  for (int c = 0; c < f->ncameras && c < 8; c++) {
    r->have[i][c] = f->have[c];
    r->pixel[i][c] = f->have[c] ? f->masks[c].data[0] : 0;
  }
}

static hc_sync *make(int n, int min, uint64_t timeout_ms, int pending, rec *r) {
  hc_sync_config cfg = {n, min, timeout_ms * MS, pending};
  hc_sync *s;
  assert_int_equal(hc_sync_new(&s, &cfg, on_frame, r), HC_OK);
  return s;
}

/* Commits, checking that hc_sync_classify's answer holds: any verdict but
 * ACCEPT is final. */
static hc_sync_verdict commit(hc_sync *s, int c, uint64_t seq, uint64_t ts,
                              uint64_t now) {
  hc_sync_verdict v0 = hc_sync_classify(s, c, seq);
  hc_sync_verdict v = hc_sync_commit(s, c, seq, ts, now);
  if (v0 != HC_SYNC_ACCEPT)
    assert_int_equal(v, v0);
  return v;
}

/* Puts a 2x2 mask with value v in camera c's scratch and commits it. */
static hc_sync_verdict put(hc_sync *s, int c, uint64_t seq, uint64_t t_ms,
                           uint8_t v) {
  hc_image *m = hc_sync_scratch(s, c);
  if (!m->data)
    assert_int_equal(hc_image_new(m, 2, 2, 1), HC_OK);
  m->data[0] = v;
  return commit(s, c, seq, 1000 + seq, t_ms * MS);
}

/* A mask of value seq % 256, committed with capture time ts. */
static hc_sync_verdict commit_mask(hc_sync *s, int c, uint64_t seq, uint64_t ts,
                                   uint64_t now) {
  hc_image *m = hc_sync_scratch(s, c);
  if (!m->data)
    assert_int_equal(hc_image_new(m, 2, 2, 1), HC_OK);
  m->data[0] = (uint8_t)seq;
  return commit(s, c, seq, ts, now);
}

static void check_sum(hc_sync *s) {
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  uint64_t d = 0;
  for (int i = 0; i < HC_SYNC_DROP_COUNT; i++)
    d += st.dropped[i];
  assert_int_equal(st.frames_seen,
                   st.complete + st.partial + d + (uint64_t)hc_sync_pending(s));
}

/* 3 cameras at 0, 10, 20 ms: handed off at the third, complete, each
 * camera's own mask in its slot (values 10, 11, 12). */
static void test_complete(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(3, 2, 100, 0, &r);
  assert_int_equal(put(s, 0, 5, 0, 10), HC_SYNC_ACCEPT);
  assert_int_equal(put(s, 1, 5, 10, 11), HC_SYNC_ACCEPT);
  assert_int_equal(r.calls, 0);
  assert_int_equal(put(s, 2, 5, 20, 12), HC_SYNC_ACCEPT);
  assert_int_equal(r.calls, 1);
  assert_int_equal(r.complete, 1);
  assert_int_equal(r.seq[0], 5);
  assert_int_equal(r.present[0], 3);
  assert_int_equal(r.pixel[0][0], 10);
  assert_int_equal(r.pixel[0][1], 11);
  assert_int_equal(r.pixel[0][2], 12);
  assert_int_equal(r.decided[0], 20 * MS);
  assert_int_equal(hc_sync_pending(s), 0);
  check_sum(s);
  hc_sync_free(s);
}

/* Cameras 0 and 1 at 0 and 1 ms, deadline 0 + 100 ms: nothing at 99 ms,
 * a partial frame at 100 ms with camera 2 missing. */
static void test_partial(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(3, 2, 100, 0, &r);
  put(s, 0, 7, 0, 1);
  put(s, 1, 7, 1, 2);
  assert_int_equal(hc_sync_next_deadline(s), 100 * MS);
  hc_sync_poll(s, 99 * MS);
  assert_int_equal(r.calls, 0);
  hc_sync_poll(s, 100 * MS);
  assert_int_equal(r.calls, 1);
  assert_int_equal(r.partial, 1);
  assert_int_equal(r.present[0], 2);
  assert_int_equal(r.have[0][2], 0);
  assert_int_equal(hc_sync_camera(s, 2)->missing, 1);
  assert_int_equal(hc_sync_camera(s, 0)->missing, 0);
  check_sum(s);
  hc_sync_free(s);
}

/* One camera of 3 with min 2: dropped at the deadline, no hand-off; its
 * packet counts as dropped for camera 0; a packet after that is late. */
static void test_dropped_and_late(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(3, 2, 100, 0, &r);
  put(s, 0, 9, 0, 1);
  hc_sync_poll(s, 150 * MS);
  assert_int_equal(r.calls, 0);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.dropped[HC_SYNC_DROP_TOO_FEW], 1);
  assert_int_equal(hc_sync_camera(s, 0)->dropped, 1);
  assert_int_equal(hc_sync_classify(s, 1, 9), HC_SYNC_LATE);
  assert_int_equal(put(s, 1, 9, 160, 1), HC_SYNC_LATE);
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.late, 1);
  assert_int_equal(st.frames_seen, 1);
  assert_int_equal(hc_sync_camera(s, 1)->late, 1);
  check_sum(s);
  hc_sync_free(s);
}

/* The same camera twice for one pending frame: the second is a duplicate
 * and does not replace the first mask (value 1 stays). */
static void test_duplicate(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(2, 1, 100, 0, &r);
  assert_int_equal(put(s, 0, 11, 0, 1), HC_SYNC_ACCEPT);
  assert_int_equal(put(s, 0, 11, 5, 2), HC_SYNC_DUPLICATE);
  assert_int_equal(put(s, 1, 11, 6, 3), HC_SYNC_ACCEPT);
  assert_int_equal(r.calls, 1);
  assert_int_equal(r.pixel[0][0], 1);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.duplicate, 1);
  assert_int_equal(hc_sync_camera(s, 0)->duplicate, 1);
  check_sum(s);
  hc_sync_free(s);
}

/* The same near the top of the sequence range (a packet numbered within
 * the history window of 2^64): the window's end overflowed, so every
 * packet there was taken as new, and a camera's second copy of a frame
 * counted as a second camera, handing a frame off as complete with one
 * camera missing. Late packets there must be late too. */
static void test_duplicate_near_top(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(2, 1, 100, 0, &r);
  uint64_t top = UINT64_MAX - 5;
  assert_int_equal(put(s, 0, top, 0, 1), HC_SYNC_ACCEPT);
  assert_int_equal(put(s, 0, top, 5, 2), HC_SYNC_DUPLICATE);
  assert_int_equal(r.calls, 0);
  assert_int_equal(put(s, 1, top, 6, 3), HC_SYNC_ACCEPT);
  assert_int_equal(r.calls, 1);
  assert_int_equal(r.complete, 1);
  assert_int_equal(r.pixel[0][0], 1);
  assert_int_equal(put(s, 1, top, 7, 4), HC_SYNC_LATE);
  assert_int_equal(put(s, 0, top + 1, 8, 5), HC_SYNC_ACCEPT);
  assert_int_equal(put(s, 1, top + 1, 9, 6), HC_SYNC_ACCEPT);
  assert_int_equal(r.calls, 2);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.duplicate, 1);
  assert_int_equal(st.late, 1);
  check_sum(s);
  hc_sync_free(s);
}

/* Sequences 3, 1, 2 interleaved: complete frames go at once (order of
 * completion 1, 3); the timeouts of 2 and 4 come in sequence order. */
static void test_out_of_order(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(2, 1, 100, 0, &r);
  put(s, 0, 3, 0, 0);
  put(s, 1, 1, 1, 0);
  put(s, 0, 2, 2, 0);
  put(s, 0, 4, 3, 0);
  put(s, 0, 1, 4, 0); /* completes 1 */
  put(s, 1, 3, 5, 0); /* completes 3 */
  assert_int_equal(r.calls, 2);
  assert_int_equal(r.seq[0], 1);
  assert_int_equal(r.seq[1], 3);
  hc_sync_poll(s, 1000 * MS);
  assert_int_equal(r.calls, 4);
  assert_int_equal(r.seq[2], 2);
  assert_int_equal(r.seq[3], 4);
  assert_int_equal(r.partial, 2);
  check_sum(s);
  hc_sync_free(s);
}

/* Frames every 40 ms (camera 0 only, min 1 of 2): the period estimate
 * converges to 40 ms, so the automatic timeout is 1.5 * 40 = 60 ms. Before
 * any estimate the timeout is the 50 ms fallback. */
static void test_period_estimate(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(2, 1, 0, 0, &r);
  assert_int_equal(hc_sync_timeout_ns(s), 50 * MS);
  for (int i = 0; i < 50; i++) {
    put(s, 0, (uint64_t)i, (uint64_t)(40 * i), 0);
    hc_sync_poll(s, (uint64_t)(40 * i) * MS);
  }
  uint64_t t = hc_sync_timeout_ns(s);
  assert_true(t > 59 * MS && t < 61 * MS);
  hc_sync_free(s);
}

/* A full pending table (2 slots) decides its oldest frame to make room;
 * with 1 of 2 cameras and min 2 that is an overflow drop. */
static void test_overflow(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(2, 2, 100, 2, &r);
  put(s, 0, 1, 0, 0);
  put(s, 0, 2, 1, 0);
  put(s, 0, 3, 2, 0);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.dropped[HC_SYNC_DROP_OVERFLOW], 1);
  assert_int_equal(hc_sync_classify(s, 1, 1), HC_SYNC_LATE);
  assert_int_equal(hc_sync_pending(s), 2);
  hc_sync_flush(s, 10 * MS);
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.dropped[HC_SYNC_DROP_SHUTDOWN], 2);
  check_sum(s);
  hc_sync_free(s);
}

/* A single sequence a whole window ahead is far ahead: it moves nothing
 * (it used to slide the window, superseding frame 0 and making the rest
 * stale); frame 0 still completes. */
static void test_window(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(2, 2, 100, 0, &r);
  put(s, 0, 0, 0, 0);
  assert_int_equal(put(s, 0, HC_SYNC_HISTORY + 10, 1, 0), HC_SYNC_FAR_AHEAD);
  assert_int_equal(put(s, 1, 0, 2, 0), HC_SYNC_ACCEPT);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.dropped[HC_SYNC_DROP_SUPERSEDED], 0);
  assert_int_equal(st.complete, 1);
  assert_int_equal(st.far_ahead, 1);
  assert_int_equal(hc_sync_camera(s, 0)->far_ahead, 1);
  check_sum(s);
  hc_sync_free(s);
}

/* Polls, then puts (the receiving loop's order). */
static hc_sync_verdict tick(hc_sync *s, int c, uint64_t seq, uint64_t t_ms) {
  hc_sync_poll(s, t_ms * MS);
  return put(s, c, seq, t_ms, 0);
}

/* The review's repro: camera 0 at 1000..1004, one packet of camera 2 at
 * 10^9, camera 0 goes on at 1005..1024: every packet of camera 0 is
 * accepted, the outlier is counted far ahead. */
static void test_far_outlier(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(3, 1, 100, 0, &r);
  for (uint64_t i = 0; i < 5; i++)
    assert_int_equal(tick(s, 0, 1000 + i, 20 * i), HC_SYNC_ACCEPT);
  assert_int_equal(tick(s, 2, 1000000000, 100), HC_SYNC_FAR_AHEAD);
  for (uint64_t i = 0; i < 20; i++)
    assert_int_equal(tick(s, 0, 1005 + i, 100 + 20 * i), HC_SYNC_ACCEPT);
  hc_sync_flush(s, 1000 * MS);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.stale, 0);
  assert_int_equal(st.far_ahead, 1);
  assert_int_equal(st.rebases, 0);
  assert_int_equal(st.partial, 25);
  assert_int_equal(r.seq[24], 1024);
  assert_int_equal(hc_sync_camera(s, 0)->accepted, 25);
  check_sum(s);
  hc_sync_free(s);
}

/* Cameras 0 and 1 on a counter trigger (0..29), camera 2 on a clock
 * trigger (10^9 + f), every 33 ms, camera 2 first unless cam2_first is 0
 * (then camera 0 is first). */
static void mixed(hc_sync *s, int cam2_first) {
  for (uint64_t f = 0; f < 30; f++) {
    uint64_t t = 33 * f;
    if (cam2_first)
      tick(s, 2, 1000000000 + f, t);
    tick(s, 0, f, t + 1);
    tick(s, 1, f, t + 2);
    if (!cam2_first)
      tick(s, 2, 1000000000 + f, t + 3);
  }
  hc_sync_flush(s, 10000 * MS);
}

/* The counter cameras' frames all go on (partial, camera 2 missing), camera
 * 2 is far ahead throughout: one camera alone never moves the rig. */
static void test_other_trigger(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(3, 2, 100, 0, &r);
  mixed(s, 0);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.partial, 30);
  assert_int_equal(st.far_ahead, 30);
  assert_int_equal(st.rebases + st.restarts + st.stale, 0);
  assert_int_equal(hc_sync_camera(s, 2)->missing, 30);
  check_sum(s);
  hc_sync_free(s);
}

/* Camera 2's packet comes first, so the synchroniser starts on its
 * numbering; at the third frame the two counter cameras outnumber it and
 * the rig moves to theirs: frames 2..29 partial, the three of camera 2
 * pending superseded, camera 2 far ahead from then on. */
static void test_other_trigger_first(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(3, 2, 100, 0, &r);
  mixed(s, 1);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.rebases, 1);
  assert_int_equal(st.partial, 28);
  assert_int_equal(r.seq[0], 2);
  assert_int_equal(st.dropped[HC_SYNC_DROP_SUPERSEDED], 3);
  assert_int_equal(st.stale, 4);
  assert_int_equal(st.far_ahead, 27);
  check_sum(s);
  hc_sync_free(s);
}

/* Both cameras jump from 9 to 500 (the rig went on while the host heard
 * nothing): 2 packets each are far ahead, the third of camera 0 moves the
 * rig; 10 + 8 frames complete. */
static void test_rig_moves(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(2, 2, 100, 0, &r);
  for (uint64_t f = 0; f < 20; f++) {
    uint64_t seq = f < 10 ? f : 490 + f;
    tick(s, 0, seq, 33 * f);
    tick(s, 1, seq, 33 * f + 1);
  }
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.rebases, 1);
  assert_int_equal(st.far_ahead, 4);
  assert_int_equal(st.complete, 18);
  assert_int_equal(r.seq[17], 509);
  /* Frames before the move under numbering 0, those after under 1. */
  assert_int_equal(r.numbering[9], 0);
  assert_int_equal(r.numbering[10], 1);
  assert_int_equal(r.numbering[17], 1);
  check_sum(s);
  hc_sync_free(s);
}

/* A host (re)started while the nodes run, one of them restarted before
 * (its counter is 1000 behind the others') and its packet first: the rig
 * starts on its numbering, and at the others' third frame moves to
 * theirs. That camera was then neither re-based (it had sequences of its
 * own, and it did not jump back below them) nor ever in line again:
 * stale for the whole session. It is placed like a node started late:
 * re-based at its third packet after the move (sequence 5), by capture
 * time onto frame 1005. */
static void test_rig_moves_away_from_first(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(3, 2, 100, 0, &r);
  for (uint64_t f = 0; f < 40; f++) {
    uint64_t t = 33 * f, ts = 5000000 * MS + t * MS;
    hc_sync_poll(s, t * MS);
    commit_mask(s, 2, f, ts, t * MS);
    commit_mask(s, 0, 1000 + f, ts, (t + 1) * MS);
    commit_mask(s, 1, 1000 + f, ts, (t + 2) * MS);
  }
  hc_sync_flush(s, 100000 * MS);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.rebases, 1);
  const hc_sync_camera_stats *c2 = hc_sync_camera(s, 2);
  assert_int_equal(c2->restarts, 1);
  assert_int_equal(c2->offset, 1000);
  assert_int_equal(c2->stale, 2);
  int i = 0;
  while (i < r.calls && r.seq[i] != 1039)
    i++;
  assert_true(i < r.calls);
  assert_int_equal(r.have[i][2], 1);
  assert_int_equal(r.pixel[i][2], 39); /* its own mask, its sequence 39 */
  assert_int_equal(st.complete, 35);   /* 1005..1039; 1002..1004 partial */
  assert_int_equal(st.partial, 3);
  assert_int_equal(st.dropped[HC_SYNC_DROP_SUPERSEDED], 3); /* its 0..2 */
  check_sum(s);
  hc_sync_free(s);
}

/* Cameras 0 and 1 restart (their counters go from 1019 back to 0) while
 * camera 2, on the same trigger, counts on: at camera 0's third packet of
 * the new run (sequence 2) the rig moves to their numbering, and camera 2
 * is re-based by capture time at its third packet past the move (its
 * 1024 onto frame 4). Before, it stayed far ahead and missing from every
 * frame after the restart. 1000..1019 and 4..59 complete; 2 and 3
 * partial (camera 2's 1022, 1023 far ahead); 1020 and 1021 (camera 2
 * alone) superseded; the restarted cameras' 0 and 1 stale. */
static void test_peers_restart(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(3, 2, 100, 0, &r);
  for (uint64_t f = 0; f < 80; f++) {
    uint64_t t = 33 * f, ts = 5000000 * MS + t * MS;
    uint64_t q = f < 20 ? 1000 + f : f - 20;
    hc_sync_poll(s, t * MS);
    commit_mask(s, 0, q, ts, (t + 1) * MS);
    commit_mask(s, 1, q, ts, (t + 2) * MS);
    commit_mask(s, 2, 1000 + f, ts, (t + 3) * MS);
  }
  hc_sync_flush(s, 100000 * MS);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.rebases, 1);
  assert_int_equal(st.complete, 76);
  assert_int_equal(st.partial, 2);
  assert_int_equal(st.dropped[HC_SYNC_DROP_SUPERSEDED], 2);
  const hc_sync_camera_stats *c2 = hc_sync_camera(s, 2);
  assert_int_equal(c2->restarts, 1);
  assert_int_equal(c2->offset, -1020);
  assert_int_equal(c2->far_ahead, 2);
  assert_int_equal(hc_sync_camera(s, 0)->stale, 2);
  assert_int_equal(r.seq[r.calls - 1], 59);
  assert_int_equal(r.pixel[r.calls - 1][2], (uint8_t)1079);
  check_sum(s);
  hc_sync_free(s);
}

/* Camera 2's link stalls for 100 frames (3.3 s, beyond the 64-frame far
 * bound) and then delivers its backlog in one burst, in order, before it
 * goes on: the burst is late or stale, the rig stays where it is, and
 * every frame number is handed off once (moving the rig to the backlog
 * reopened the decided frames). 3 cameras every 33 ms, 150 frames: 0..19
 * and 120..149 complete, and 118 and 119 too (opened 68 and 35 ms before
 * the burst, under the 100 ms timeout, so the burst completes them);
 * 20..117 partial, their packets of camera 2 late or stale. */
static void test_stall_burst(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(3, 2, 100, 0, &r);
  for (uint64_t f = 0; f < 150; f++) {
    uint64_t t = 33 * f;
    tick(s, 0, f, t);
    tick(s, 1, f, t + 1);
    if (f == 120)
      for (uint64_t b = 20; b < 120; b++)
        tick(s, 2, b, t + 2);
    if (f < 20 || f >= 120)
      tick(s, 2, f, t + 2);
  }
  hc_sync_flush(s, 10000 * MS);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.rebases, 0);
  assert_int_equal(r.calls, 150);
  for (int i = 0; i < r.calls; i++)
    assert_int_equal(r.seq[i], (uint64_t)i);
  assert_int_equal(st.complete, 52);
  assert_int_equal(st.partial, 98);
  const hc_sync_camera_stats *c2 = hc_sync_camera(s, 2);
  assert_int_equal(c2->accepted, 52);
  assert_int_equal(c2->late + c2->stale, 98);
  check_sum(s);
  hc_sync_free(s);
}

/* 3 cameras every 33 ms (camera 1 first, 0 and 2 1 and 2 ms later) for
 * nframes; camera 1 is off for frames [off, on) and numbers from 0 again
 * at on (a restarted node). Capture times 5000 s + 33 ms x frame (0 with
 * no_ts). */
static void restart_run(hc_sync *s, uint64_t nframes, uint64_t off, uint64_t on,
                        int no_ts) {
  for (uint64_t f = 0; f < nframes; f++) {
    uint64_t t = 33 * f, ts = no_ts ? 0 : 5000000 * MS + t * MS;
    hc_sync_poll(s, t * MS);
    if (f < off || f >= on)
      commit_mask(s, 1, f < off ? f : f - on, ts, t * MS);
    hc_sync_poll(s, (t + 1) * MS);
    commit_mask(s, 0, f, ts, (t + 1) * MS);
    commit_mask(s, 2, f, ts, (t + 2) * MS);
  }
}

/* Camera 1 off for frames 60..79, then 0, 1, 2, ...: 0 and 1 are stale
 * (a jump back), 2 re-bases it by capture time onto frame 82 (the nearest
 * pending frame is 81, one period earlier): frames 82..99 complete. Before,
 * it was late for ever and no frame after 59 was complete. */
static void test_restart(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(3, 2, 100, 0, &r);
  restart_run(s, 100, 60, 80, 0);
  hc_sync_flush(s, 100000 * MS);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.complete, 60 + 18);
  assert_int_equal(st.partial, 22);
  assert_int_equal(st.restarts, 1);
  const hc_sync_camera_stats *c1 = hc_sync_camera(s, 1);
  assert_int_equal(c1->restarts, 1);
  assert_int_equal(c1->offset, 80);
  assert_int_equal(c1->stale, 2);
  assert_int_equal(c1->late, 0);
  int i = 0;
  while (i < r.calls && r.seq[i] != 99)
    i++;
  assert_int_equal(r.pixel[i][1], 99 - 80); /* its own mask, seq 19 */
  check_sum(s);
  hc_sync_free(s);
}

/* A node that dies after 10 frames (fewer than the pending window) and
 * comes back numbering from 0 at frame 100: far behind the rig, and below
 * its own sequences (9), so its third packet re-bases it; before, the jump
 * back of 9 was too short to count as a restart and the camera stayed
 * stale for the rest of the session. */
static void test_restart_after_few_frames(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(3, 2, 100, 0, &r);
  restart_run(s, 160, 10, 100, 0);
  hc_sync_flush(s, 100000 * MS);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  const hc_sync_camera_stats *c1 = hc_sync_camera(s, 1);
  assert_int_equal(c1->restarts, 1);
  assert_int_equal(c1->offset, 100);
  assert_int_equal(c1->stale, 2);
  assert_int_equal(st.complete, 10 + 58);
  check_sum(s);
  hc_sync_free(s);
}

/* Without capture times the newest frame (81, opened 32 ms before) moved
 * by the periods since it opened (1) gives the same frame 82. */
static void test_restart_no_timestamps(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(3, 2, 100, 0, &r);
  restart_run(s, 100, 60, 80, 1);
  hc_sync_flush(s, 100000 * MS);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.complete, 60 + 18);
  assert_int_equal(hc_sync_camera(s, 1)->offset, 80);
  hc_sync_free(s);
}

/* A restart 25 frames into the take (closer than the far bound): the jump
 * back from 19 to 0 is still a restart; frames 27..39 complete. */
static void test_restart_early(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(3, 2, 100, 0, &r);
  restart_run(s, 40, 20, 25, 0);
  hc_sync_flush(s, 100000 * MS);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.complete, 20 + 13);
  assert_int_equal(hc_sync_camera(s, 1)->offset, 25);
  assert_int_equal(hc_sync_camera(s, 1)->late, 0);
  hc_sync_free(s);
}

/* Camera 1's node starts at frame 100 numbering from 0: far behind, no
 * sequence of its own yet; re-based at its third packet. */
static void test_late_start(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(3, 2, 100, 0, &r);
  restart_run(s, 130, 0, 100, 0);
  hc_sync_flush(s, 100000 * MS);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.complete, 28);
  assert_int_equal(hc_sync_camera(s, 1)->restarts, 1);
  assert_int_equal(hc_sync_camera(s, 1)->offset, 100);
  hc_sync_free(s);
}

/* A new session numbers from 0 again: after hc_sync_reset its frames are
 * new (not late); the counters go on. */
static void test_reset(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(2, 2, 100, 0, &r);
  for (int run = 0; run < 2; run++) {
    for (uint64_t f = 0; f < 10; f++) {
      assert_int_equal(tick(s, 0, f, 1000 * run + 33 * f), HC_SYNC_ACCEPT);
      assert_int_equal(tick(s, 1, f, 1000 * run + 33 * f + 1), HC_SYNC_ACCEPT);
    }
    put(s, 0, 10, 1000 * run + 340, 0); /* pending at the end */
    hc_sync_reset(s, (1000 * run + 400) * MS);
  }
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.complete, 20);
  assert_int_equal(st.dropped[HC_SYNC_DROP_SHUTDOWN], 2);
  assert_int_equal(st.late, 0);
  assert_int_equal(hc_sync_pending(s), 0);
  /* Each session hands off frames 0..9 under a numbering of its own. */
  assert_int_equal(r.calls, 20);
  assert_int_equal(r.seq[10], 0);
  assert_int_equal(r.numbering[9], 0);
  assert_int_equal(r.numbering[10], 1);
  check_sum(s);
  hc_sync_free(s);
}

/* Output names: no suffix until a numbering change follows written
 * files, then _r1, _r2; a change before anything was written (the first
 * frame already under numbering 3) needs none. */
static void test_naming(void **state) {
  (void)state;
  static const struct {
    uint64_t seq;
    int numbering, changed;
    const char *suffix;
  } step[] = {{5, 3, 0, ""},
              {6, 3, 0, ""},
              {0, 4, 1, "_r1"},
              {1, 4, 0, "_r1"},
              {1, 5, 1, "_r2"}};
  hc_sync_naming n = {0};
  for (size_t i = 0; i < sizeof step / sizeof step[0]; i++) {
    hc_sync_frame f = {.seq = step[i].seq, .numbering = step[i].numbering};
    char b[16];
    assert_int_equal(hc_sync_naming_suffix(&n, &f, b, sizeof b),
                     step[i].changed);
    assert_string_equal(b, step[i].suffix);
  }
}

/* Random stream: 4 cameras, 300 frames, each packet lost with p = 1/5,
 * duplicated with p = 1/10, delayed by 0..150 ms; timeout 60 ms. Every
 * sequence that opened a frame is decided (seen = complete + partial +
 * dropped, none pending); per camera every commit has one verdict. */
static void test_random_counts(void **state) {
  (void)state;
  enum { NC = 4, NF = 300, MAXP = NF * NC * 2 };
  static struct {
    uint64_t t, seq;
    int cam;
  } ev[MAXP];
  int n = 0;
  uint32_t seed = 12345;
  for (int f = 0; f < NF; f++)
    for (int c = 0; c < NC; c++) {
      if (tu_randi(&seed, 0, 4) == 0)
        continue;
      for (int k = 0; k < 1 + (tu_randi(&seed, 0, 9) == 0); k++)
        ev[n++] = (typeof(ev[0])){(uint64_t)(f * 33 + tu_randi(&seed, 0, 150)),
                                  (uint64_t)f, c};
    }
  for (int i = 1; i < n; i++) /* insertion sort by time */
    for (int j = i; j > 0 && ev[j].t < ev[j - 1].t; j--) {
      typeof(ev[0]) t = ev[j];
      ev[j] = ev[j - 1];
      ev[j - 1] = t;
    }
  hc_sync_config cfg = {NC, 2, 60 * MS, 0};
  hc_sync *s;
  int commits[NC] = {0};
  assert_int_equal(hc_sync_new(&s, &cfg, NULL, NULL), HC_OK);
  for (int i = 0; i < n; i++) {
    hc_sync_poll(s, ev[i].t * MS);
    hc_image *m = hc_sync_scratch(s, ev[i].cam);
    if (!m->data)
      assert_int_equal(hc_image_new(m, 1, 1, 1), HC_OK);
    commit(s, ev[i].cam, ev[i].seq, 0, ev[i].t * MS);
    commits[ev[i].cam]++;
  }
  hc_sync_flush(s, 1000000 * MS);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  uint64_t d = 0;
  for (int i = 0; i < HC_SYNC_DROP_COUNT; i++)
    d += st.dropped[i];
  assert_int_equal(hc_sync_pending(s), 0);
  assert_int_equal(st.frames_seen, st.complete + st.partial + d);
  assert_true(st.frames_seen <= NF);
  assert_true(st.partial > 0 && st.late > 0 && st.duplicate > 0);
  for (int c = 0; c < NC; c++) {
    const hc_sync_camera_stats *cs = hc_sync_camera(s, c);
    assert_int_equal(cs->accepted + cs->late + cs->duplicate + cs->stale +
                         cs->far_ahead,
                     commits[c]);
    assert_int_equal(cs->stale + cs->far_ahead + cs->restarts, 0);
  }
  hc_sync_free(s);
}

static void test_bad_config(void **state) {
  (void)state;
  hc_sync *s;
  hc_sync_config c0 = {0, 1, 0, 0}, c1 = {3, 4, 0, 0}, c2 = {3, 0, 0, 0},
                 c3 = {300, 1, 0, 0}, c4 = {3, 1, 0, -1};
  assert_int_equal(hc_sync_new(&s, &c0, NULL, NULL), HC_E_INVAL);
  assert_int_equal(hc_sync_new(&s, &c1, NULL, NULL), HC_E_INVAL);
  assert_int_equal(hc_sync_new(&s, &c2, NULL, NULL), HC_E_INVAL);
  assert_int_equal(hc_sync_new(&s, &c3, NULL, NULL), HC_E_INVAL);
  assert_int_equal(hc_sync_new(&s, &c4, NULL, NULL), HC_E_INVAL);
  assert_null(s);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_complete),
      cmocka_unit_test(test_partial),
      cmocka_unit_test(test_dropped_and_late),
      cmocka_unit_test(test_duplicate),
      cmocka_unit_test(test_duplicate_near_top),
      cmocka_unit_test(test_out_of_order),
      cmocka_unit_test(test_period_estimate),
      cmocka_unit_test(test_overflow),
      cmocka_unit_test(test_window),
      cmocka_unit_test(test_far_outlier),
      cmocka_unit_test(test_other_trigger),
      cmocka_unit_test(test_other_trigger_first),
      cmocka_unit_test(test_rig_moves),
      cmocka_unit_test(test_rig_moves_away_from_first),
      cmocka_unit_test(test_stall_burst),
      cmocka_unit_test(test_restart),
      cmocka_unit_test(test_restart_no_timestamps),
      cmocka_unit_test(test_restart_after_few_frames),
      cmocka_unit_test(test_restart_early),
      cmocka_unit_test(test_late_start),
      cmocka_unit_test(test_peers_restart),
      cmocka_unit_test(test_reset),
      cmocka_unit_test(test_naming),
      cmocka_unit_test(test_random_counts),
      cmocka_unit_test(test_bad_config),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
