/* hullcast-trigger's option checks, as a user meets them: every bad value
 * is bad usage (exit status 2) with a message naming it, before any GPIO
 * chip is opened (so no chip is needed here). The binary comes from
 * $HC_BIN_DIR (default build/bin); the tests skip when it is missing. */
#define _GNU_SOURCE
#include "testutil.h"

#include <string.h>
#include <unistd.h>

static char err[] = "/tmp/hc_trigcli_XXXXXX";

/* Exit status of hullcast-trigger ARGS (at most 20 s), stderr to err;
 * -1 when the binary is missing. */
static int trig(const char *args) {
  char exe[PATH_MAX];
  if (tu_tool_path(exe, sizeof exe, "hullcast-trigger") != 0)
    return -1;
  return tu_shell("timeout 20 '%s' %s 2> '%s'", exe, args, err);
}

static int err_has(const char *text) { return tu_file_has(NULL, err, text); }

/* --log bogus printed only the usage; --chip "" and a name over 64
 * characters exited 1 after trying to open the chip; a rate of 1e-12 Hz
 * overflowed the deadlines. */
static void test_bad_options(void **state) {
  (void)state;
  int rc = trig("--chip gpiochip0 --line 1 --log bogus");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 2);
  assert_true(err_has("unknown level 'bogus'"));
  /* The usage printed after a bad option names every option: the checks
   * look for the reason itself. */
  assert_int_equal(trig("--chip '' --line 1"), 2);
  assert_true(err_has("--chip: empty or over 64 characters"));
  char args[256], name[80];
  memset(name, 'c', 65);
  name[65] = '\0';
  snprintf(args, sizeof args, "--chip %s --line 1", name);
  assert_int_equal(trig(args), 2);
  assert_true(err_has("--chip: empty or over 64 characters"));
  static const char *const rates[] = {"1e-12", "0.005", "0", "20000", "nan"};
  for (size_t i = 0; i < sizeof rates / sizeof rates[0]; i++) {
    snprintf(args, sizeof args, "--chip gpiochip0 --line 1 --rate %s",
             rates[i]);
    if (trig(args) != 2)
      fail_msg("--rate %s not refused", rates[i]);
    if (!err_has("trigger rate") || !err_has("Hz outside [0.01, 10000]"))
      fail_msg("--rate %s: the message does not say why", rates[i]);
  }
}

static int setup(void **state) {
  (void)state;
  int fd = mkstemp(err);
  if (fd < 0)
    return -1;
  close(fd);
  return 0;
}

static int teardown(void **state) {
  (void)state;
  unlink(err);
  return 0;
}

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_bad_options)};
  return cmocka_run_group_tests(tests, setup, teardown);
}
