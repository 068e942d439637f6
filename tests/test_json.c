/* JSON strings as the tools print them: escapes worked out by hand from
 * RFC 8259, and bytes that are not UTF-8 replaced so the line stays JSON. */
#include "testutil.h"

#include <string.h>

#include "../src/core/json.h"

static void expect_json(const char *in, const char *want) {
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  assert_non_null(f);
  hc_json_str(f, in);
  fclose(f);
  assert_string_equal(buf, want);
  free(buf);
}

static void test_escapes(void **state) {
  (void)state;
  expect_json("", "\"\"");
  expect_json("in000001", "\"in000001\"");
  expect_json("a\"b\\c", "\"a\\\"b\\\\c\"");
  expect_json("tab\tx\n\x01", "\"tab\\u0009x\\u000a\\u0001\"");
  expect_json("/", "\"/\"");
}

/* UTF-8 passes as it is (2-, 3- and 4-byte forms); a lone Latin-1 byte,
 * a cut sequence, an overlong form and a surrogate do not. */
static void test_utf8(void **state) {
  (void)state;
  expect_json("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x8e\xa5",
              "\"caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x8e\xa5\"");
  expect_json("caf\xe9.png", "\"caf\\ufffd.png\"");
  expect_json("x\xe2\x82", "\"x\\ufffd\\ufffd\"");
  expect_json("\xc0\xaf", "\"\\ufffd\\ufffd\"");
  expect_json("\xed\xa0\x80", "\"\\ufffd\\ufffd\\ufffd\"");
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_escapes),
      cmocka_unit_test(test_utf8),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
