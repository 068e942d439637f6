/* hullcast-eval as a user runs it, on generated masks in a temporary
 * folder: what it reports for empty and odd folders and what it refuses.
 * The binary comes from $HC_BIN_DIR (default build/bin); the tests skip
 * when it is missing. */
#define _GNU_SOURCE
#include "testutil.h"

#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../src/shim/opencv_shim.h"

static char dir[] = "/tmp/hc_evalcli_XXXXXX";

static void make_dir(const char *name) {
  char path[1200];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  assert_int_equal(mkdir(path, 0700), 0);
}

/* An 8x6 mask (or RGB image), foreground from column x0 on. */
static void write_mask(const char *name, int channels, int x0) {
  hc_image m;
  char path[1200];
  assert_int_equal(hc_image_new(&m, 8, 6, channels), HC_OK);
  tu_rect(&m, x0, 1, 8, 5, 255, 0, 0);
  snprintf(path, sizeof path, "%s/%s", dir, name);
  assert_int_equal(hc_imwrite(path, &m), HC_OK);
  hc_image_release(&m);
}

static int setup(void **state) {
  (void)state;
  return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state) {
  (void)state;
  return tu_rm_rf(dir);
}

/* Exit status of hullcast-eval ARGS (run in dir), stdout and stderr to
 * dir/stdout.txt and dir/stderr.txt; -1 when the binary is missing, 124
 * when it hangs past a minute. */
static int eval(const char *args) {
  char exe[PATH_MAX];
  if (tu_tool_path(exe, sizeof exe, "hullcast-eval") != 0)
    return -1;
  return tu_shell("cd '%s' && timeout 60 '%s' %s > stdout.txt 2> stderr.txt",
                  dir, exe, args);
}

static int file_has(const char *name, const char *text) {
  return tu_file_has(dir, name, text);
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

/* Stray names: 2147483647 overflows with --offset 1, -1 is no frame
 * number; both are skipped and counted, the good pair still scores, and
 * every listed frame has its number. */
static void test_stray_frame_numbers(void **state) {
  (void)state;
  make_dir("s");
  write_mask("s/in000001.png", 1, 4);
  write_mask("s/in2147483647.png", 1, 4);
  write_mask("s/in-00001.png", 1, 4);
  write_mask("s/gt000002.png", 1, 4);
  write_mask("s/gt000005.png", 1, 4);
  int rc = eval("--json --map 'in%06d.png:gt%06d.png' --offset 1 s s");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 0);
  assert_true(file_has("stdout.txt", "\"frames_scored\": 1"));
  assert_true(file_has("stdout.txt", "\"out_of_range\": 2"));
  assert_true(file_has("stdout.txt", "\"unmatched_gt\": 1"));
  assert_false(file_has("stdout.txt", "\"frame\": null"));
  assert_true(file_has("stderr.txt", "in2147483647.png"));
  assert_int_equal(eval("--map 'in%06d.png:gt%06d.png' --offset 1 s s"), 0);
  assert_true(file_has("stdout.txt", "0 predictions, 1 ground truths"));
}

/* A pattern with a folder finds its files without --range too. */
static void test_pattern_with_folder(void **state) {
  (void)state;
  make_dir("f");
  make_dir("f/sub");
  write_mask("f/sub/in3.png", 1, 4);
  write_mask("f/gt3.png", 1, 4);
  int rc = eval("--map 'sub/in%d.png:gt%d.png' f f");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 0);
  assert_true(file_has("stdout.txt", "frames scored 1;"));
}

/* A missing option argument is named as such (getopt's own message and
 * "unknown option" used to follow each other), status 2. */
static void test_option_errors(void **state) {
  (void)state;
  int rc = eval("--map");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 2);
  assert_true(file_has("stderr.txt", "--map needs an argument"));
  assert_false(file_has("stderr.txt", "unknown option"));
  assert_false(file_has("stderr.txt", "requires an argument"));
  assert_int_equal(eval("--json --offset"), 2);
  assert_true(file_has("stderr.txt", "--offset needs an argument"));
  assert_int_equal(eval("--bogus a b"), 2);
  assert_true(file_has("stderr.txt", "unknown option '--bogus'"));
  assert_int_equal(eval("--json=1 a b"), 2);
  assert_true(file_has("stderr.txt", "--json takes no argument"));
}

/* A red-on-black RGB prediction is no mask: refused and named, not read
 * as grey 76 (all background). */
static void test_colour_mask_refused(void **state) {
  (void)state;
  make_dir("c");
  make_dir("c/p");
  make_dir("c/g");
  write_mask("c/p/x.png", 3, 4);
  write_mask("c/g/x.png", 1, 4);
  int rc = eval("--json c/p c/g");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_true(file_has("stdout.txt", "\"status\": \"unreadable\""));
  assert_true(file_has("stdout.txt", "c/p/x.png: not a mask: 8-bit, 3"));
}

/* Scores that cannot be written (stdout is /dev/full) are lost output:
 * exit status 1 with a message, where it used to be 0. */
static void test_stdout_lost(void **state) {
  (void)state;
  make_dir("o");
  write_mask("o/a.png", 1, 4);
  make_dir("og");
  write_mask("og/a.png", 1, 3);
  char exe[PATH_MAX];
  if (tu_tool_path(exe, sizeof exe, "hullcast-eval") != 0)
    skip();
  assert_int_equal(
      tu_shell("cd '%s' && '%s' --json o og > /dev/full 2> stderr.txt", dir,
               exe),
      1);
  assert_true(file_has("stderr.txt", "stdout: write failed"));
  assert_int_equal(eval("--json o og"), 0);
}

/* A ground truth that is a FIFO (the read used to block: the run hung)
 * or a directory is counted as unreadable, named, and the good pair
 * still scores. */
static void test_special_files_unreadable(void **state) {
  (void)state;
  make_dir("q");
  write_mask("q/in1.png", 1, 4);
  write_mask("q/gt1.png", 1, 4);
  write_mask("q/in2.png", 1, 4);
  write_mask("q/in3.png", 1, 4);
  make_dir("q/gt3.png");
  char path[1200];
  snprintf(path, sizeof path, "%s/q/gt2.png", dir);
  assert_int_equal(mkfifo(path, 0600), 0);
  int rc = eval("--json --map 'in%d.png:gt%d.png' q q");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 0);
  assert_true(file_has("stdout.txt", "\"frames_scored\": 1"));
  assert_true(file_has("stdout.txt", "\"unreadable\": 2"));
  assert_true(file_has("stdout.txt", "q/gt2.png: a FIFO"));
  assert_true(file_has("stdout.txt", "q/gt3.png: a directory"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_stdout_lost),
      cmocka_unit_test(test_empty_folders),
      cmocka_unit_test(test_stray_frame_numbers),
      cmocka_unit_test(test_pattern_with_folder),
      cmocka_unit_test(test_option_errors),
      cmocka_unit_test(test_colour_mask_refused),
      cmocka_unit_test(test_special_files_unreadable),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
