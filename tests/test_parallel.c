/* hc_parallel: every job runs exactly once, on any thread count. */
#include "testutil.h"

#include "../src/core/heap.h"
#include "../src/core/parallel.h"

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
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_each_job_once),
                                     cmocka_unit_test(test_count_clamped),
                                     cmocka_unit_test(test_heap_retain)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
