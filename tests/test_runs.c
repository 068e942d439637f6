/* Row run scans: hand-drawn rows, runs across the 8-byte steps, and every
 * start and end against a byte-by-byte scan on seeded random rows. */
#include "testutil.h"

#include <string.h>

#include "../src/core/runs.h"

static void test_hand_drawn(void **state) {
  (void)state;
  /* 0123456789012345678901 */
  const char *s = "..###.......#########.";
  uint8_t row[22];
  for (int i = 0; i < 22; i++)
    row[i] = s[i] == '#' ? 255 : 0;
  assert_int_equal(hc_run_start(row, 0, 22, 255), 2);
  assert_int_equal(hc_run_end(row, 2, 22, 255), 5);
  assert_int_equal(hc_run_start(row, 5, 22, 255), 12);
  assert_int_equal(hc_run_end(row, 12, 22, 255), 21); /* crosses 16 */
  assert_int_equal(hc_run_start(row, 21, 22, 255), 22);
  assert_int_equal(hc_run_end(row, 0, 22, 0), 2);
  assert_int_equal(hc_run_end(row, 21, 22, 0), 22); /* runs to the end */
  assert_int_equal(hc_run_start(row, 22, 22, 255), 22);
  assert_int_equal(hc_run_end(row, 22, 22, 255), 22);
}

static void test_random_rows(void **state) {
  (void)state;
  uint32_t seed = 4242;
  uint8_t row[203];
  for (int k = 0; k < 200; k++) {
    int w = tu_randi(&seed, 0, 203);
    for (int i = 0, v = 0; i < w; i++) {
      if (tu_randi(&seed, 0, 9) == 0)
        v = v ? 0 : 255;
      row[i] = (uint8_t)(tu_randi(&seed, 0, 30) == 0 ? 50 : v);
    }
    for (int x = 0; x <= w; x++)
      for (int v = 0; v < 256; v += 255) {
        int s = x, e = x;
        while (s < w && row[s] != v)
          s++;
        while (e < w && row[e] == v)
          e++;
        assert_int_equal(hc_run_start(row, x, w, (uint8_t)v), s);
        assert_int_equal(hc_run_end(row, x, w, (uint8_t)v), e);
      }
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_hand_drawn),
      cmocka_unit_test(test_random_rows),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
