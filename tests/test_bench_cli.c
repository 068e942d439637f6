/* hullcast-bench as a user runs it: what it must refuse before it starts
 * and that it says why it stopped. Timings are never checked. The binary
 * comes from $HC_BIN_DIR (default build/bin); the tests skip when it is
 * missing. */
#define _GNU_SOURCE
#include "testutil.h"

#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char dir[] = "/tmp/hc_benchcli_XXXXXX";

static int setup(void **state) {
  (void)state;
  if (!mkdtemp(dir))
    return -1;
  char path[1200];
  snprintf(path, sizeof path, "%s/icd", dir); /* no ICD files: no platform */
  return mkdir(path, 0700);
}

static int teardown(void **state) {
  (void)state;
  return tu_rm_rf(dir);
}

/* Exit status of ENV hullcast-bench ARGS; stdout and stderr to dir/out.txt
 * and dir/err.txt; -1 when the binary is missing. */
static int bench(const char *env, const char *args) {
  char exe[PATH_MAX];
  if (tu_tool_path(exe, sizeof exe, "hullcast-bench") != 0)
    return -1;
  return tu_shell("%s timeout 300 '%s' %s > '%s/out.txt' 2> '%s/err.txt'", env,
                  exe, args, dir, dir);
}

static int file_has(const char *name, const char *text) {
  return tu_file_has(dir, name, text);
}

/* Numbers with trailing junk, signs, fractions or out of range: exit
 * status 2 before anything runs, with the option named. */
static void test_bad_numbers(void **state) {
  (void)state;
  static const char *const bad[][2] = {
      {"seg --size 64x48junk", "--size"},
      {"seg --size 64x", "--size"},
      {"seg --size 8x8", "--size"},
      {"seg --frames 2x", "--frames"},
      {"seg --frames ' 3'", "--frames"},
      {"seg --threads abc", "--threads"},
      {"seg --threads -5", "--threads"},
      {"seg --threads 0", "--threads"},
      {"transport --fps 30.9", "--fps"},
      {"transport --seconds 1e3", "--seconds"},
      {"transport --nodes 1junk", "--nodes"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    int rc = bench("", bad[i][0]);
    if (rc < 0)
      skip();
    if (rc != 2)
      fail_msg("%s: exit status %d", bad[i][0], rc);
    if (!file_has("err.txt", bad[i][1]))
      fail_msg("%s: the message does not name %s", bad[i][0], bad[i][1]);
  }
}

/* Generated frames smaller than the moving block's path: the block wraps
 * round inside the image (it ran past the buffer at 16x16). */
static void test_generated_small(void **state) {
  (void)state;
  char args[1300];
  snprintf(args, sizeof args, "seg --data '%s/none' --size 16x16 --frames 20",
           dir);
  int rc = bench("", args);
  if (rc < 0)
    skip();
  if (rc == 1 && file_has("err.txt", "no OpenCL platform"))
    skip();
  assert_int_equal(rc, 0);
  assert_true(file_has("out.txt", "seg 16x16, 20 frames"));
}

/* No platform: seg stops (1) naming --cpu-fallback; with it, the device
 * line says the C path ran. A selector that matches nothing: 2, also
 * with --cpu-fallback. */
static void test_opencl_choice(void **state) {
  (void)state;
  char env[1300], args[1300];
  snprintf(env, sizeof env, "OCL_ICD_VENDORS='%s/icd'", dir);
  snprintf(args, sizeof args, "seg --data '%s/none' --size 32x32 --frames 3",
           dir);
  int rc = bench(env, args);
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_true(file_has("err.txt", "no OpenCL platform found"));
  assert_true(file_has("err.txt", "--cpu-fallback"));
  snprintf(args, sizeof args,
           "seg --data '%s/none' --size 32x32 --frames 3 --cpu-fallback", dir);
  assert_int_equal(bench(env, args), 0);
  assert_true(file_has("out.txt", "device C reference path"));
  snprintf(args, sizeof args,
           "seg --data '%s/none' --size 32x32 --frames 3 --cpu-fallback "
           "--device nosuch",
           dir);
  rc = bench("HC_CL_PLATFORM= HC_CL_DEVICE=", args);
  if (rc == 1 && file_has("err.txt", "no OpenCL platform"))
    skip(); /* no OpenCL here: nothing to choose among */
  assert_int_equal(rc, 2);
  assert_true(file_has("err.txt", "no OpenCL device matches 'nosuch'"));
}

/* Frames that do not fit: refused up front when they exceed half the
 * memory (2), reported as out of memory when an allocation fails (1). */
static void test_frames_memory(void **state) {
  (void)state;
  int rc = bench("", "seg --data /nonexistent --size 8192x8192 --frames 1000");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 2);
  assert_true(file_has("err.txt", "--frames 1000 x --size 8192x8192"));
  char args[1300];
  snprintf(args, sizeof args,
           "seg --data '%s/none' --size 4096x4096 --frames 40", dir);
  rc = bench("ulimit -v 1000000;", args);
  if (file_has("err.txt", "AddressSanitizer"))
    skip(); /* a sanitizer build cannot start under ulimit -v */
  assert_int_equal(rc, 1);
  assert_true(file_has("err.txt", "out of memory"));
}

/* A bench that cannot run says why: hull without its data, transport
 * with senders that cannot open a socket (too few descriptors). */
static void test_failures_reported(void **state) {
  (void)state;
  char args[1300];
  snprintf(args, sizeof args, "hull --data '%s/none'", dir);
  int rc = bench("", args);
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_true(file_has("err.txt", "hullcast-bench: hull: "));
  assert_true(file_has("err.txt", "CalibParamsB.txt"));
  rc = bench("ulimit -n 30;", "transport --nodes 20 --fps 10 --seconds 1");
  assert_int_equal(rc, 1);
  assert_true(file_has("err.txt", "senders did not start"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_bad_numbers),
      cmocka_unit_test(test_generated_small),
      cmocka_unit_test(test_frames_memory),
      cmocka_unit_test(test_opencl_choice),
      cmocka_unit_test(test_failures_reported),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
