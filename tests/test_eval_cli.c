/* hullcast-eval as a user runs it, on generated masks in a temporary
 * folder: what it reports for empty and odd folders and what it refuses.
 * The binary comes from $HC_BIN_DIR (default build/bin); the tests skip
 * when it is missing. */
#define _GNU_SOURCE
#include "testutil.h"

#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static char bin[1024], dir[] = "/tmp/hc_evalcli_XXXXXX";

static void make_dir(const char *name) {
  char path[1200];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  assert_int_equal(mkdir(path, 0700), 0);
}

static int setup(void **state) {
  (void)state;
  tu_bin_dir(bin, sizeof bin);
  return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state) {
  (void)state;
  return tu_rm_rf(dir);
}

/* Exit status of hullcast-eval ARGS (run in dir), stdout and stderr to
 * dir/stdout.txt and dir/stderr.txt; -1 when the binary is missing. */
static int eval(const char *args) {
  char exe[1100], cmd[4096];
  snprintf(exe, sizeof exe, "%s/hullcast-eval", bin);
  if (access(exe, X_OK) != 0) {
    fprintf(stderr, "SKIP: %s missing (set HC_BIN_DIR)\n", exe);
    return -1;
  }
  char *abs = realpath(exe, NULL);
  snprintf(cmd, sizeof cmd, "cd '%s' && '%s' %s > stdout.txt 2> stderr.txt",
           dir, abs, args);
  free(abs);
  int st = system(cmd);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

static int file_has(const char *name, const char *text) {
  char path[1200], buf[16384];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  FILE *f = fopen(path, "r");
  assert_non_null(f);
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = '\0';
  return strstr(buf, text) != NULL;
}

/* Two empty folders: nothing pairs up, which the summary says (status 1,
 * not a crash in the sort of an empty listing). */
static void test_empty_folders(void **state) {
  (void)state;
  make_dir("e1");
  make_dir("e2");
  int rc = eval("--json e1 e2");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_true(file_has("stdout.txt", "\"pairs\": 0, \"frames_scored\": 0"));
  assert_true(file_has("stderr.txt", "nothing scored"));
  assert_int_equal(eval("--map 'in%d.png:gt%d.png' e1 e2"), 1);
  assert_true(file_has("stdout.txt", "nothing scored: no pairs"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_empty_folders),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
