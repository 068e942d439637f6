/* hullcast-node's OpenCL choice as a user meets it: no platform stops the
 * node unless --cpu-fallback, and a --platform/--device that matches
 * nothing is a bad value (exit status 2) found before the node opens its
 * source; and --gen-key, whose printed public key is its only copy, fails
 * when stdout loses it. The binary comes from $HC_BIN_DIR (default build/bin);
 * the tests skip when it is missing. */
#define _GNU_SOURCE
#include "testutil.h"

#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../src/shim/opencv_shim.h"

static char dir[] = "/tmp/hc_nodecl_XXXXXX";

static void write_png(const char *name, int block) {
  hc_image im;
  uint32_t seed = 5;
  char path[1200];
  assert_int_equal(hc_image_new(&im, 32, 24, 3), HC_OK);
  tu_fill(&im, 55, 150, 65, 2, &seed);
  if (block)
    tu_rect(&im, 8, 4, 24, 20, 200, 60, 60);
  snprintf(path, sizeof path, "%s/%s", dir, name);
  assert_int_equal(hc_imwrite(path, &im), HC_OK);
  hc_image_release(&im);
}

static int setup(void **state) {
  (void)state;
  if (!mkdtemp(dir))
    return -1;
  char path[1200];
  snprintf(path, sizeof path, "%s/frames", dir);
  if (mkdir(path, 0700) != 0)
    return -1;
  snprintf(path, sizeof path, "%s/icd", dir); /* no ICD files: no platform */
  if (mkdir(path, 0700) != 0)
    return -1;
  write_png("plate.png", 0);
  write_png("frames/000000.png", 1);
  return 0;
}

static int teardown(void **state) {
  (void)state;
  return tu_rm_rf(dir);
}

/* Exit status of ENV hullcast-node (one frame of SOURCE, to a port where
 * no host listens) ARGS; stderr to dir/stderr.txt; -1: no binary. */
static int node(const char *env, const char *source, const char *args) {
  char exe[PATH_MAX];
  if (tu_tool_path(exe, sizeof exe, "hullcast-node") != 0)
    return -1;
  return tu_shell("%s timeout 60 '%s' --camera 0 --source '%s' --connect "
                  "tcp://127.0.0.1:1 --plate '%s/plate.png' --max-frames 1 "
                  "--drain-ms 0 %s 2> '%s/stderr.txt'",
                  env, exe, source, dir, args, dir);
}

static int stderr_has(const char *text) {
  return tu_file_has(dir, "stderr.txt", text);
}

/* No platform: the node stops (1) and names --cpu-fallback; with it, the
 * frame is segmented on the C path. */
static void test_no_platform(void **state) {
  (void)state;
  char env[1300], src[1300];
  snprintf(env, sizeof env, "OCL_ICD_VENDORS='%s/icd'", dir);
  snprintf(src, sizeof src, "files:%s/frames", dir);
  int rc = node(env, src, "");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_true(stderr_has("no OpenCL platform found"));
  assert_true(stderr_has("--cpu-fallback"));
  assert_int_equal(node(env, src, "--cpu-fallback"), 0);
  assert_true(stderr_has("using the C reference path"));
}

/* A selector that matches nothing: exit status 2, also with
 * --cpu-fallback, before the (missing) source is opened. */
static void test_bad_selector(void **state) {
  (void)state;
  const char *env = "HC_CL_PLATFORM= HC_CL_DEVICE="; /* the caller's unset */
  int rc = node(env, "files:/nonexistent", "--device nosuch --cpu-fallback");
  if (rc < 0)
    skip();
  if (rc == 1 && stderr_has("no OpenCL platform"))
    skip(); /* no OpenCL here: nothing to choose among */
  assert_int_equal(rc, 2);
  assert_true(stderr_has("no OpenCL device matches 'nosuch'"));
  assert_true(stderr_has("0: "));
  assert_int_equal(node(env, "files:/nonexistent", "--platform nosuch"), 2);
  assert_true(stderr_has("no OpenCL platform matches 'nosuch'"));
}

/* The public key printed into /dev/full is lost: exit status 1 (it was
 * 0), while the key pair file is written. */
static void test_gen_key_stdout_lost(void **state) {
  (void)state;
  char exe[PATH_MAX], key[1200];
  if (tu_tool_path(exe, sizeof exe, "hullcast-node") != 0)
    skip();
  snprintf(key, sizeof key, "%s/host.key", dir);
  assert_int_equal(
      tu_shell("'%s' --gen-key '%s' > /dev/full 2> '%s/stderr.txt'", exe, key,
               dir),
      1);
  assert_true(stderr_has("stdout: write failed"));
  assert_int_equal(access(key, R_OK), 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_gen_key_stdout_lost),
      cmocka_unit_test(test_no_platform),
      cmocka_unit_test(test_bad_selector),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
