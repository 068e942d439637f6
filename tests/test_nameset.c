/* The set of output names that keeps hullcast-seg from writing two masks
 * under one name. */
#include "testutil.h"

#include <string.h>

#include "../src/core/nameset.h"

static void test_add_and_find(void **state) {
  (void)state;
  hc_nameset s = {0};
  assert_false(hc_nameset_has(&s, "x"));
  assert_int_equal(hc_nameset_add(&s, "x"), 0);
  assert_int_equal(hc_nameset_add(&s, "x"), 1);
  assert_int_equal(hc_nameset_add(&s, "X"), 0); /* names are case-exact */
  assert_int_equal(hc_nameset_add(&s, ""), 0);
  assert_int_equal(hc_nameset_add(&s, ""), 1);
  assert_true(hc_nameset_has(&s, "x"));
  assert_false(hc_nameset_has(&s, "x "));
  assert_int_equal(s.n, 3);
  hc_nameset_free(&s);
  assert_int_equal(s.n, 0);
  assert_false(hc_nameset_has(&s, "x"));
}

/* 5000 names (several growths) each added once, then each found and
 * refused again; names that differ in one character stay distinct. */
static void test_many_names(void **state) {
  (void)state;
  hc_nameset s = {0};
  char name[32];
  for (int i = 0; i < 5000; i++) {
    snprintf(name, sizeof name, "in%06d", i);
    assert_int_equal(hc_nameset_add(&s, name), 0);
  }
  assert_int_equal(s.n, 5000);
  for (int i = 0; i < 5000; i++) {
    snprintf(name, sizeof name, "in%06d", i);
    assert_int_equal(hc_nameset_add(&s, name), 1);
  }
  assert_false(hc_nameset_has(&s, "in005000"));
  assert_int_equal(s.n, 5000);
  hc_nameset_free(&s);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_add_and_find),
      cmocka_unit_test(test_many_names),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
