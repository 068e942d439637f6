/* The shell scripts as a user runs them, from another folder: run_tests.sh
 * and install.sh find the repository themselves, and demo.sh reports a
 * failing program instead of "demo: done" (on fake programs that fail,
 * so no real rig runs here). Run from the repository root (make test);
 * the tests skip elsewhere. */
#define _GNU_SOURCE
#include "testutil.h"

#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char root[1024], dir[] = "/tmp/hc_scripts_XXXXXX";

/* Exit status of sh -c cmd, stdout and stderr into dir/out.txt. */
static int run(const char *cmd) {
  return tu_shell("(%s) > '%s/out.txt' 2>&1", cmd, dir);
}

static int out_has(const char *text) {
  return tu_file_has(dir, "out.txt", text);
}

/* An executable shell script dir/name. */
static void script(const char *name, const char *body) {
  char path[1200], text[2048];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  snprintf(text, sizeof text, "#!/bin/sh\n%s\n", body);
  tu_write_text(path, text);
  assert_int_equal(chmod(path, 0755), 0);
}

static int have_repo(void) {
  char p[1100];
  snprintf(p, sizeof p, "%s/scripts/demo.sh", root);
  return access(p, R_OK) == 0;
}

/* run_tests.sh /nonexistent said "0 test programs, 0 failed" and exited
 * 0; from another folder a test reading firmware/ failed. */
static void test_run_tests(void **state) {
  (void)state;
  if (!have_repo())
    skip();
  char cmd[3000];
  snprintf(cmd, sizeof cmd, "cd / && '%s/scripts/run_tests.sh' /nonexistent",
           root);
  assert_int_not_equal(run(cmd), 0);
  snprintf(cmd, sizeof cmd,
           "mkdir -p '%s/none' && cd / && "
           "'%s/scripts/run_tests.sh' '%s/none'",
           dir, root, dir);
  assert_int_not_equal(run(cmd), 0);
  assert_true(out_has("no test programs"));
  script("t/test_fake", "[ -f firmware/fuse.conf.example ] && "
                        "[ -f tests/testutil.h ]");
  snprintf(cmd, sizeof cmd, "cd / && '%s/scripts/run_tests.sh' '%s/t'", root,
           dir);
  assert_int_equal(run(cmd), 0);
  assert_true(out_has("1 test programs, 0 failed"));
}

/* install.sh looked for build/bin in the caller's folder. */
static void test_install(void **state) {
  (void)state;
  char cmd[3000], p[1200];
  snprintf(p, sizeof p, "%s/build/bin/hullcast-node", root);
  if (!have_repo() || access(p, X_OK) != 0)
    skip();
  snprintf(cmd, sizeof cmd,
           "cd / && DESTDIR='%s/stage' PREFIX=/usr '%s/scripts/install.sh' "
           "build",
           dir, root);
  assert_int_equal(run(cmd), 0);
  snprintf(p, sizeof p, "%s/stage/usr/bin/hullcast-node", dir);
  assert_int_equal(access(p, X_OK), 0);
  snprintf(p, sizeof p, "%s/stage/etc/hullcast/node-0.conf.example", dir);
  assert_int_equal(access(p, R_OK), 0);
}

/* demo.sh with fake programs in BIN (dir/bin): exit status, and whether
 * the output names what failed. */
static int demo(const char *extra) {
  char cmd[3000];
  snprintf(cmd, sizeof cmd,
           "cd / && BIN='%s/bin' OUT='%s/demo' CAMS=2 FRAMES=1 %s timeout 60 "
           "'%s/scripts/demo.sh'",
           dir, dir, extra, root);
  return run(cmd);
}

/* Fakes: a synth that makes the take folder, a host that writes a report
 * and lives 2 s, a node that fails. */
static void fakes(void) {
  char d[1100];
  snprintf(d, sizeof d, "%s/bin", dir);
  mkdir(d, 0700);
  script("bin/hullcast-synth",
         "while [ $# -gt 0 ]; do [ \"$1\" = --out ] && mkdir -p \"$2\"; "
         "shift; done");
  script("bin/hullcast-fuse",
         "while [ $# -gt 0 ]; do [ \"$1\" = --report ] && echo '{}' > \"$2\"; "
         "shift; done; exec sleep 2");
  script("bin/hullcast-node", "echo 'node: cannot open the camera' >&2; "
                              "exit 1");
}

/* A failing synth exited 2 without a word; a host that failed at start
 * left the demo going (only "kill: No such process"); failing nodes
 * still ended in "demo: done" and exit status 0. */
static void test_demo_failures(void **state) {
  (void)state;
  if (!have_repo())
    skip();
  fakes();
  assert_int_equal(demo(""), 1);
  assert_true(out_has("node 0 exited with an error"));
  assert_true(out_has("cannot open the camera"));
  assert_false(out_has("demo: done"));

  script("bin/hullcast-fuse", "echo 'fuse: cannot bind' >&2; exit 2");
  assert_int_equal(demo(""), 1);
  assert_true(out_has("did not start"));
  assert_true(out_has("cannot bind"));
  assert_false(out_has("No such process"));

  script("bin/hullcast-synth", "echo 'synth: no space left' >&2; exit 3");
  assert_int_equal(demo(""), 1);
  assert_true(out_has("hullcast-synth failed"));
  assert_true(out_has("no space left"));
}

/* SIGTERM ran the cleanup and then the demo went on; it ends now. */
static void test_demo_stop(void **state) {
  (void)state;
  if (!have_repo())
    skip();
  fakes();
  script("bin/hullcast-fuse", "exec sleep 20");
  script("bin/hullcast-node", "exec sleep 20");
  char cmd[3000];
  snprintf(cmd, sizeof cmd,
           "cd / && BIN='%s/bin' OUT='%s/demo' CAMS=2 FRAMES=1 "
           "'%s/scripts/demo.sh' & pid=$!; sleep 2; kill -TERM $pid; "
           "wait $pid",
           dir, dir, root);
  assert_int_equal(run(cmd), 143);
  assert_false(out_has("demo: done"));
}

static int setup(void **state) {
  (void)state;
  if (!getcwd(root, sizeof root))
    return -1;
  if (!mkdtemp(dir))
    return -1;
  char t[1100];
  snprintf(t, sizeof t, "%s/t", dir);
  return mkdir(t, 0700);
}

static int teardown(void **state) {
  (void)state;
  return tu_rm_rf(dir);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_run_tests),
      cmocka_unit_test(test_install),
      cmocka_unit_test(test_demo_failures),
      cmocka_unit_test(test_demo_stop),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
