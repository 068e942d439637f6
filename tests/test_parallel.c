/* hc_parallel: every job runs exactly once, on any thread count;
 * hc_parallel_rows: every row once; a worker's failure reaches the
 * joining thread with its message. */
#include "testutil.h"

#include <pthread.h>
#include <stdatomic.h>
#include <string.h>

#include "../src/core/heap.h"
#include "../src/core/parallel.h"
#include "../src/core/status.h"

typedef struct {
  int in, out, runs;
} square_job;

static void *square(void *arg) {
  square_job *j = arg;
  j->out = j->in * j->in;
  j->runs++;
  return NULL;
}

static void test_each_job_once(void **state) {
  (void)state;
  for (int n = 1; n <= 9; n++) {
    square_job jobs[9] = {{0}};
    for (int i = 0; i < n; i++)
      jobs[i].in = i + 3;
    hc_parallel(square, jobs, sizeof jobs[0], n);
    for (int i = 0; i < n; i++) {
      assert_int_equal(jobs[i].runs, 1);
      assert_int_equal(jobs[i].out, (i + 3) * (i + 3));
    }
    for (int i = n; i < 9; i++)
      assert_int_equal(jobs[i].runs, 0); /* beyond n: untouched */
  }
}

static void test_count_clamped(void **state) {
  (void)state;
  square_job j = {5, 0, 0};
  hc_parallel(square, &j, sizeof j, 0); /* 0 and below: one job */
  assert_int_equal(j.runs, 1);
  assert_int_equal(j.out, 25);
  hc_parallel(square, &j, sizeof j, -4);
  assert_int_equal(j.runs, 2);
}

typedef struct {
  int id, elsewhere; /* ran on a thread other than the caller's */
  pthread_t caller;
  hc_status s;
  hc_error_note note;
} fail_job;

/* Job 3 fails the way library workers do: hc_fail on its own thread. */
static void *maybe_fail(void *arg) {
  fail_job *j = arg;
  j->elsewhere = !pthread_equal(pthread_self(), j->caller);
  if (j->id == 3)
    j->s = hc_fail(HC_E_NOMEM, "worker %d: no room for %d widgets", j->id, 42);
  hc_note_keep(&j->note, j->s);
  return NULL;
}

static void test_worker_error_reaches_caller(void **state) {
  (void)state;
  fail_job jobs[6] = {{0}};
  for (int i = 0; i < 6; i++)
    jobs[i].id = i, jobs[i].caller = pthread_self();
  hc_fail(HC_E_INVAL, "stale message"); /* what the caller would show */
  hc_parallel(maybe_fail, jobs, sizeof jobs[0], 6);
  if (jobs[3].elsewhere) /* the message is not here without the note */
    assert_string_equal(hc_last_error(), "stale message");
  hc_status s = HC_OK;
  for (int i = 0; i < 6 && s == HC_OK; i++)
    s = hc_note_raise(&jobs[i].note);
  assert_int_equal(s, HC_E_NOMEM);
  assert_string_equal(hc_last_error(), "worker 3: no room for 42 widgets");
}

static void test_note_keeps_first(void **state) {
  (void)state;
  hc_error_note n = {0};
  hc_fail(HC_E_IO, "untouched");
  assert_int_equal(hc_note_keep(&n, HC_OK), HC_OK);
  assert_int_equal(hc_note_raise(&n), HC_OK); /* nothing noted */
  assert_string_equal(hc_last_error(), "untouched");
  hc_note_keep(&n, hc_fail(HC_E_FORMAT, "first"));
  assert_int_equal(hc_note_keep(&n, hc_fail(HC_E_IO, "second")), HC_E_IO);
  assert_int_equal(hc_note_raise(&n), HC_E_FORMAT);
  assert_string_equal(hc_last_error(), "first");
  char big[2 * HC_NOTE_LEN]; /* longer than a note: cut, terminated */
  memset(big, 'x', sizeof big - 1);
  big[sizeof big - 1] = 0;
  hc_error_note m = {0};
  hc_note_keep(&m, hc_fail(HC_E_IO, "%s", big));
  hc_fail(HC_E_INVAL, "overwritten");
  assert_int_equal(hc_note_raise(&m), HC_E_IO);
  big[HC_NOTE_LEN - 1] = 0;
  assert_string_equal(hc_last_error(), big);
}

typedef struct {
  atomic_int visits[1000];
} rows_seen;

static void count_row(void *ctx, int row) {
  rows_seen *r = ctx;
  atomic_fetch_add(&r->visits[row], 1);
}

static void test_rows_each_once(void **state) {
  (void)state;
  static rows_seen seen; /* 4 KB: off the stack */
  const int threads[] = {1, 2, 5, 0, HC_PARALLEL_MAX + 6}; /* last: clamped */
  const int rows[] = {0, 1, 7, 1000};
  for (size_t t = 0; t < sizeof threads / sizeof *threads; t++)
    for (size_t k = 0; k < sizeof rows / sizeof *rows; k++) {
      for (int i = 0; i < 1000; i++)
        atomic_store(&seen.visits[i], 0);
      hc_parallel_rows(threads[t], rows[k], count_row, &seen);
      for (int i = 0; i < 1000; i++)
        assert_int_equal(atomic_load(&seen.visits[i]), i < rows[k]);
    }
}

/* glibc takes both settings; AddressSanitizer's allocator (check-asan)
 * and other C libraries have no such knobs and say so. */
static void test_heap_retain(void **state) {
  (void)state;
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
  assert_int_equal(hc_heap_retain(), 1);
#else
  assert_int_equal(hc_heap_retain(), 0);
#endif
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_each_job_once),
      cmocka_unit_test(test_count_clamped),
      cmocka_unit_test(test_worker_error_reaches_caller),
      cmocka_unit_test(test_note_keeps_first),
      cmocka_unit_test(test_rows_each_once),
      cmocka_unit_test(test_heap_retain)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
