/* hullcast-trigger's option checks, as a user meets them: every bad value
 * is bad usage (exit status 2) with a message naming it, before any GPIO
 * chip is opened (so no chip is needed here). The binary comes from
 * $HC_BIN_DIR (default build/bin); the tests skip when it is missing. */
#define _GNU_SOURCE
#include "testutil.h"

#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

static char bin[1024], err[] = "/tmp/hc_trigcli_XXXXXX";

/* Exit status of hullcast-trigger ARGS (at most 20 s), stderr to err;
 * -1 when the binary is missing. */
static int trig(const char *args) {
  char exe[1100], cmd[4096];
  snprintf(exe, sizeof exe, "%s/hullcast-trigger", bin);
  if (access(exe, X_OK) != 0) {
    fprintf(stderr, "SKIP: %s missing (set HC_BIN_DIR)\n", exe);
    return -1;
  }
  snprintf(cmd, sizeof cmd, "timeout 20 '%s' %s 2> '%s'", exe, args, err);
  int st = system(cmd);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

static int err_has(const char *text) {
  char buf[8192];
  FILE *f = fopen(err, "r");
  assert_non_null(f);
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = '\0';
  return strstr(buf, text) != NULL;
}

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
  assert_int_equal(trig("--chip '' --line 1"), 2);
  assert_true(err_has("--chip"));
  char args[256], name[80];
  memset(name, 'c', 65);
  name[65] = '\0';
  snprintf(args, sizeof args, "--chip %s --line 1", name);
  assert_int_equal(trig(args), 2);
  assert_true(err_has("--chip"));
  static const char *const rates[] = {"1e-12", "0.005", "0", "20000", "nan"};
  for (size_t i = 0; i < sizeof rates / sizeof rates[0]; i++) {
    snprintf(args, sizeof args, "--chip gpiochip0 --line 1 --rate %s",
             rates[i]);
    if (trig(args) != 2)
      fail_msg("--rate %s not refused", rates[i]);
    assert_true(err_has("rate"));
  }
}

static int setup(void **state) {
  (void)state;
  tu_bin_dir(bin, sizeof bin);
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
