/* Config file lines (src/net/conf.h): where a comment starts, quoted
 * values, and files that are no config. */
#define _GNU_SOURCE
#include "testutil.h"

#include <string.h>
#include <unistd.h>

#include "../src/net/conf.h"

static char dir[] = "/tmp/hc_conf_XXXXXX";

typedef struct {
  char keys[16][64], values[16][256];
  int bare[16], n;
} seen;

static hc_status record(void *user, const char *key, const char *value) {
  seen *s = user;
  assert_true(s->n < 16);
  snprintf(s->keys[s->n], sizeof s->keys[0], "%s", key);
  snprintf(s->values[s->n], sizeof s->values[0], "%s", value ? value : "");
  s->bare[s->n++] = value == NULL;
  return HC_OK;
}

static hc_status read_text(const char *text, seen *s) {
  char path[300];
  snprintf(path, sizeof path, "%s/c.conf", dir);
  tu_write_text(path, text);
  memset(s, 0, sizeof *s);
  return hc_conf_read(path, record, s);
}

/* '#' ended the value anywhere ("rep#1.json" -> "rep"); now only at a
 * line's start or after a space or tab. */
static void test_comments(void **state) {
  (void)state;
  seen s;
  assert_int_equal(read_text("report = /tmp/x/rep#1.json\n"
                             "fps = 30 # frames\n"
                             "queue = 8\t#tab\n"
                             "  # indented comment = 1\n"
                             "#plate = x\n"
                             "loop # a flag\n"
                             "cpu #x = y\n"
                             "tag=#7\n"
                             "note = #gone\n",
                             &s),
                   HC_OK);
  assert_int_equal(s.n, 7);
  /* Straight after '=' a '#' is the value's own; after a blank, a
   * comment (which leaves the setting empty). */
  assert_string_equal(s.values[5], "#7");
  assert_string_equal(s.values[6], "");
  assert_string_equal(s.values[0], "/tmp/x/rep#1.json");
  assert_string_equal(s.values[1], "30");
  assert_string_equal(s.values[2], "8");
  assert_string_equal(s.keys[3], "loop");
  assert_true(s.bare[3]);
  assert_string_equal(s.keys[4], "cpu");
  assert_true(s.bare[4]);
}

/* Quotes were kept as part of the value; matching ones are removed now,
 * and what is inside is taken as it is. */
static void test_quotes(void **state) {
  (void)state;
  seen s;
  assert_int_equal(read_text("a = \"x y # z\"\n"
                             "b = 'q'   # comment\n"
                             "c = \"\"\n"
                             "d = it's\n",
                             &s),
                   HC_OK);
  assert_int_equal(s.n, 4);
  assert_string_equal(s.values[0], "x y # z");
  assert_string_equal(s.values[1], "q");
  assert_string_equal(s.values[2], "");
  assert_false(s.bare[2]);
  assert_string_equal(s.values[3], "it's");
  static const char *const bad[][2] = {
      {"a = 1\nb = \"open\n", ":2: unterminated quote"},
      {"a = \"x\" y\n", ":1: text after the closing quote"},
      {"a = 'x'#c\n", ":1: text after the closing quote"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    assert_int_equal(read_text(bad[i][0], &s), HC_E_FORMAT);
    if (!strstr(hc_last_error(), bad[i][1]))
      fail_msg("'%s': '%s'", bad[i][0], hc_last_error());
  }
}

/* --config DIR read as an empty file (no settings, no error). */
static void test_not_a_file(void **state) {
  (void)state;
  seen s = {0};
  assert_int_equal(hc_conf_read(dir, record, &s), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "directory"));
  assert_int_equal(hc_conf_read("/nonexistent/x.conf", record, &s), HC_E_IO);
}

static int setup(void **state) {
  (void)state;
  return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state) {
  (void)state;
  return tu_rm_rf(dir);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_comments),
      cmocka_unit_test(test_quotes),
      cmocka_unit_test(test_not_a_file),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
