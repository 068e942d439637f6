/* Frame synchroniser: hand-worked timelines (times in ms, timeout fixed
 * at 100 ms unless said), then a random stream whose counts must add up. */
#include "testutil.h"

#include <string.h>

#include "../src/net/sync.h"

#define MS 1000000ull

typedef struct {
  int calls, complete, partial;
  uint64_t seq[64];
  int present[64];
  uint8_t have[64][8];
  uint8_t pixel[64][8]; /* first pixel of each camera's mask */
  uint64_t decided[64];
} rec;

static void on_frame(void *user, const hc_sync_frame *f) {
  rec *r = user;
  int i = r->calls++;
  assert_true(i < 64);
  r->seq[i] = f->seq;
  r->present[i] = f->present;
  r->decided[i] = f->decided_ns;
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

/* Puts a 2x2 mask with value v in camera c's scratch and commits it. */
static hc_sync_verdict put(hc_sync *s, int c, uint64_t seq, uint64_t t_ms,
                           uint8_t v) {
  hc_image *m = hc_sync_scratch(s, c);
  if (!m->data)
    assert_int_equal(hc_image_new(m, 2, 2, 1), HC_OK);
  m->data[0] = v;
  return hc_sync_commit(s, c, seq, 1000 + seq, t_ms * MS);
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

/* A sequence a whole window ahead moves the window: the pending frame 0
 * is superseded (dropped with 1 of 2, min 2); sequences below the new
 * window are stale. */
static void test_window(void **state) {
  (void)state;
  rec r = {0};
  hc_sync *s = make(2, 2, 100, 0, &r);
  put(s, 0, 0, 0, 0);
  put(s, 0, HC_SYNC_HISTORY + 10, 1, 0);
  hc_sync_stats st;
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.dropped[HC_SYNC_DROP_SUPERSEDED], 1);
  assert_int_equal(put(s, 1, 1, 2, 0), HC_SYNC_STALE);
  hc_sync_get_stats(s, &st);
  assert_int_equal(st.stale, 1);
  check_sum(s);
  hc_sync_free(s);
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
    hc_sync_commit(s, ev[i].cam, ev[i].seq, 0, ev[i].t * MS);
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
    assert_int_equal(cs->accepted + cs->late + cs->duplicate + cs->stale,
                     commits[c]);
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
      cmocka_unit_test(test_out_of_order),
      cmocka_unit_test(test_period_estimate),
      cmocka_unit_test(test_overflow),
      cmocka_unit_test(test_window),
      cmocka_unit_test(test_random_counts),
      cmocka_unit_test(test_bad_config),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
