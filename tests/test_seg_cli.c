/* hullcast-seg as a user runs it, on generated frames in a temporary
 * folder: what it must refuse, what it must keep going past, and that it
 * never writes one mask over another or over an input. The binary comes
 * from $HC_BIN_DIR (default build/bin); the tests skip when it is
 * missing. */
#define _GNU_SOURCE
#include "testutil.h"

#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../src/shim/opencv_shim.h"

enum { W = 64, H = 48 };
static char dir[] = "/tmp/hc_segcli_XXXXXX";

/* A green plate, and frames with a red block at x0 (12 x 24 px: above
 * the default --min-area 200). */
static void write_frame(const char *name, int x0, int w, int h) {
  hc_image im;
  uint32_t seed = 9;
  char path[1200];
  assert_int_equal(hc_image_new(&im, w, h, 3), HC_OK);
  tu_fill(&im, 55, 150, 65, 3, &seed);
  if (x0 >= 0)
    tu_rect(&im, x0, 12, x0 + 12, 36, 200, 60, 60);
  snprintf(path, sizeof path, "%s/%s", dir, name);
  assert_int_equal(hc_imwrite(path, &im), HC_OK);
  hc_image_release(&im);
}

static void write_text(const char *name) {
  char path[1200];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  tu_write_text(path, "not an image\n");
}

static int setup(void **state) {
  (void)state;
  if (!mkdtemp(dir))
    return -1;
  const char *sub[] = {"a", "b", "c", "p"};
  for (int i = 0; i < 4; i++) {
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", dir, sub[i]);
    if (mkdir(path, 0700) != 0)
      return -1;
  }
  write_frame("plate.png", -1, W, H);
  write_frame("a/x.png", 10, W, H);     /* block left */
  write_frame("b/x.png", 40, W, H);     /* the same name, block right */
  write_frame("c/x.png", 10, W / 2, H); /* the same name, wrong size */
  for (int i = 0; i < 5; i++) {         /* plate frames: 5 good, 1 bad */
    char name[32];
    snprintf(name, sizeof name, "p/f%d.png", i);
    write_frame(name, i == 4 ? 30 : -1, W, H);
  }
  write_text("p/f2b.png");
  write_frame("p/a_small.png", -1, W / 2, H / 2); /* read first, odd size */
  return 0;
}

static int teardown(void **state) {
  (void)state;
  return tu_rm_rf(dir);
}

/* Exit status of ENV hullcast-seg --quiet ARGS (run in dir), stdout to
 * dir/stdout.txt; -1 when the binary is missing. */
static int seg_env(const char *env, const char *args) {
  char exe[PATH_MAX];
  if (tu_tool_path(exe, sizeof exe, "hullcast-seg") != 0)
    return -1;
  return tu_shell("cd '%s' && %s '%s' --quiet %s > stdout.txt 2> stderr.txt",
                  dir, env, exe, args);
}

/* The same on the C reference path (--cpu). */
static int seg(const char *args) {
  char with[3000];
  snprintf(with, sizeof with, "--cpu %s", args);
  return seg_env("", with);
}

static int exists(const char *name) {
  char path[1200];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  return access(path, F_OK) == 0;
}

/* Pixel (x, y) of a mask the run wrote. */
static int mask_at(const char *name, int x, int y) {
  char path[1200];
  hc_image m;
  snprintf(path, sizeof path, "%s/%s", dir, name);
  assert_int_equal(hc_imread(path, &m, 1), HC_OK);
  int v = *hc_image_px(&m, x, y);
  hc_image_release(&m);
  return v;
}

static int file_has(const char *name, const char *text) {
  return tu_file_has(dir, name, text);
}

/* a/x.png, c/x.png (too small: fails), b/x.png: the failed frame leaves
 * the name free, b's mask is written and a later a's refused; the mask
 * is b's block (right), never overwritten by a's (left). */
static void test_same_name_never_overwrites(void **state) {
  (void)state;
  int rc = seg("--plate plate.png --json --out o1 c/x.png b/x.png a/x.png");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_int_equal(mask_at("o1/x.png", 46, 24), 255);
  assert_int_equal(mask_at("o1/x.png", 16, 24), 0);
  assert_true(file_has("stdout.txt", "\"frames\":1,\"failed\":2"));
  assert_true(file_has("stdout.txt", "already written"));
}

/* Masks into a folder that holds an input, or overlays onto the masks,
 * are refused before anything is read or written. */
static void test_out_folder_refused(void **state) {
  (void)state;
  int rc = seg("--plate plate.png --out a a/x.png");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_true(file_has("stderr.txt", "holds the input"));
  assert_int_equal(seg("--plate plate.png --out o2 --overlay o2 b/x.png"), 1);
  assert_false(exists("o2/x.png"));
  assert_int_equal(seg("--plate plate.png --out plate.png b/x.png"), 1);
  assert_true(file_has("stderr.txt", "not a directory"));
}

/* Seven plate frames in name order: a_small (half size, read first), f0,
 * f1, f2, f2b (not an image), f3, f4 (a block). The first six are the
 * plate's: the odd-sized one is left out by the size most have (it used
 * to set the size and leave out all the others), f2b as unreadable, so
 * the plate is the median of four empty frames. Every good frame is
 * segmented, the two bad ones named and counted. */
static void test_plate_frames_skip_bad(void **state) {
  (void)state;
  int rc = seg("--plate-from-frames 6 --spread-k 0 --json --out o3 p");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_true(file_has("stderr.txt", "f2b.png"));
  assert_true(file_has("stderr.txt", "most plate frames are 64x48"));
  assert_true(file_has("stdout.txt", "\"frames\":5,\"failed\":2"));
  assert_int_equal(mask_at("o3/f4.png", 36, 24), 255);
  assert_int_equal(mask_at("o3/f0.png", 36, 24), 0);
}

/* With --estimate-plate every frame is its own plate, so frames of
 * another size are segmented too (a pipeline for each new size): both
 * masks are written at their own size with the block found. Before,
 * the first frame's size won and the other failed. */
static void test_estimate_plate_sizes(void **state) {
  (void)state;
  char path[1200];
  snprintf(path, sizeof path, "%s/e", dir);
  assert_int_equal(mkdir(path, 0700), 0);
  write_frame("e/one.png", 10, W, H);
  write_frame("e/two.png", 10, W / 2, H);
  int rc = seg("--estimate-plate --json --out o9 e");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 0);
  assert_true(file_has("stdout.txt", "\"frames\":2,\"failed\":0"));
  assert_int_equal(mask_at("o9/one.png", 16, 24), 255);
  assert_int_equal(mask_at("o9/one.png", 40, 24), 0);
  assert_int_equal(mask_at("o9/two.png", 16, 24), 255);
  assert_int_equal(mask_at("o9/two.png", 28, 24), 0);
  hc_image m;
  snprintf(path, sizeof path, "%s/o9/two.png", dir);
  assert_int_equal(hc_imread(path, &m, 1), HC_OK);
  assert_int_equal(m.width, W / 2);
  hc_image_release(&m);
}

/* A bad value stops the run with status 2 before any frame, also for a
 * parameter only another shadow model reads. */
static void test_bad_parameter_stops(void **state) {
  (void)state;
  int rc = seg("--plate plate.png --shadow hsv --tau-r nan --out o4 a/x.png");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 2);
  assert_false(exists("o4/x.png"));
  assert_int_equal(seg("--plate plate.png --seed-x 999 --out o4 a/x.png"), 2);
  assert_int_equal(seg("--plate-from-frames 2x --out o4 a/x.png"), 2);
  /* an empty folder name is a bad value too, named */
  assert_int_equal(seg("--plate plate.png --out '' a/x.png"), 2);
  assert_true(file_has("stderr.txt", "--out: an empty folder name"));
  assert_int_equal(seg("--plate plate.png --overlay '' --out o5 a/x.png"), 2);
  assert_true(file_has("stderr.txt", "--overlay: an empty folder name"));
  assert_false(exists("o5"));
}

/* No OpenCL platform (an empty ICD folder): the run stops (1) before it
 * makes --out, or with --cpu-fallback runs on the C path. A selector that
 * matches nothing is a bad value (2), with --cpu-fallback too, and
 * nothing is made; its message lists the devices there are. */
static void test_opencl_choice(void **state) {
  (void)state;
  char env[1300];
  snprintf(env, sizeof env, "OCL_ICD_VENDORS='%s/p'", dir);
  int rc = seg_env(env, "--plate plate.png --out o5 a/x.png");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_true(file_has("stderr.txt", "no OpenCL platform found"));
  assert_true(file_has("stderr.txt", "--cpu-fallback"));
  assert_false(exists("o5"));
  assert_int_equal(
      seg_env(env, "--cpu-fallback --plate plate.png --out o5 a/x.png"), 0);
  assert_true(exists("o5/x.png"));
  snprintf(env, sizeof env, "HC_CL_PLATFORM= HC_CL_DEVICE="); /* unset */
  rc = seg_env(env, "--cpu-fallback --device nosuch --plate plate.png "
                    "--out o6 --overlay v6 a/x.png");
  if (rc == 1 && file_has("stderr.txt", "no OpenCL platform"))
    skip(); /* no OpenCL here: nothing to choose among */
  assert_int_equal(rc, 2);
  assert_true(file_has("stderr.txt", "no OpenCL device matches 'nosuch'"));
  assert_true(file_has("stderr.txt", "0: "));
  assert_false(exists("o6"));
  assert_false(exists("v6"));
  assert_int_equal(seg_env(env, "--platform nosuch --plate plate.png --out o6 "
                                "a/x.png"),
                   2);
  assert_true(file_has("stderr.txt", "no OpenCL platform matches 'nosuch'"));
  assert_false(exists("o6"));
}

/* A folder with a FIFO named like an image (the read used to block until
 * a writer came: the run hung) and a JPEG cut short (decoded with grey
 * rows, it gave a wrong mask counted as written): both are named,
 * counted and skipped, no mask for them, and the good frame is written. */
static void test_fifo_and_truncated_jpeg_skipped(void **state) {
  (void)state;
  char path[1200];
  snprintf(path, sizeof path, "%s/j", dir);
  assert_int_equal(mkdir(path, 0700), 0);
  write_frame("j/g0.png", 10, W, H);
  write_frame("j/g1.jpg", 10, W, H);
  snprintf(path, sizeof path, "%s/j/g1.jpg", dir);
  struct stat st;
  assert_int_equal(stat(path, &st), 0);
  assert_int_equal(truncate(path, st.st_size * 2 / 3), 0);
  snprintf(path, sizeof path, "%s/j/g2.png", dir);
  assert_int_equal(mkfifo(path, 0600), 0);
  int rc = seg_env("timeout 60", "--cpu --plate plate.png --json --out o7 j");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_true(file_has("stdout.txt", "\"frames\":1,\"failed\":2"));
  assert_true(file_has("stderr.txt", "j/g1.jpg: the JPEG data ends before"));
  assert_true(file_has("stderr.txt", "j/g2.png: a FIFO"));
  assert_true(exists("o7/g0.png"));
  assert_false(exists("o7/g1.png"));
  assert_false(exists("o7/g2.png"));
}

/* --plate-from-frames 65535 over two 640x480 frames holds two frames,
 * not 65535: the memory check used to count the frames asked for (80 GB
 * here) and refuse the run. Skipped where 80 GB is under half the
 * machine's memory, where the old check passed too. */
static void test_plate_frames_more_than_inputs(void **state) {
  (void)state;
  double need = 65535.0 * 640 * 480 * 4;
  double have = (double)sysconf(_SC_PHYS_PAGES) * sysconf(_SC_PAGESIZE);
  char path[1200];
  snprintf(path, sizeof path, "%s/v", dir);
  assert_int_equal(mkdir(path, 0700), 0);
  write_frame("v/v0.png", -1, 640, 480);
  write_frame("v/v1.png", 10, 640, 480);
  int rc = seg("--plate-from-frames 65535 --spread-k 0 --out o8 v");
  if (rc < 0 || need <= have / 2)
    skip();
  assert_int_equal(rc, 0);
  assert_true(file_has("stderr.txt", "only 2 frames for --plate-from-frames"));
  assert_true(exists("o8/v1.png"));
}

/* An input that stat cannot follow is named with the reason (a link
 * loop was reported as "no such file or directory"). */
static void test_input_error_says_why(void **state) {
  (void)state;
  char path[1200];
  snprintf(path, sizeof path, "%s/loop.png", dir);
  assert_int_equal(symlink("loop.png", path), 0);
  int rc = seg("--plate plate.png --out o9 loop.png");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_true(file_has("stderr.txt", "loop.png: Too many levels of symbolic"));
  assert_int_equal(seg("--plate plate.png --out o9 nosuch.png"), 1);
  assert_true(file_has("stderr.txt", "nosuch.png: No such file or directory"));
}

/* Little-endian 32-bit value at p. */
static void le32(uint8_t *p, uint32_t v) {
  for (int i = 0; i < 4; i++)
    p[i] = (uint8_t)(v >> (8 * i));
}

/* An MJPEG AVI of W x H with no frame: RIFF 'AVI ', LIST hdrl (avih, LIST
 * strl: strh, strf), an empty LIST movi and an empty idx1 (232 bytes). */
static void write_empty_avi(const char *name) {
  uint8_t b[232] = {0};
  const struct {
    int at;
    const char *tag;
    uint32_t size;
  } ch[] = {{0, "RIFF", 224},  {12, "LIST", 192}, {24, "avih", 56},
            {88, "LIST", 116}, {100, "strh", 56}, {164, "strf", 40},
            {212, "LIST", 4},  {224, "idx1", 0}};
  for (size_t i = 0; i < sizeof ch / sizeof ch[0]; i++) {
    memcpy(b + ch[i].at, ch[i].tag, 4);
    le32(b + ch[i].at + 4, ch[i].size);
  }
  memcpy(b + 8, "AVI ", 4);
  memcpy(b + 20, "hdrl", 4);
  memcpy(b + 96, "strl", 4);
  memcpy(b + 220, "movi", 4);
  le32(b + 32, 100000); /* avih: us per frame, flags, streams, size */
  le32(b + 44, 0x10);
  le32(b + 56, 1);
  le32(b + 64, W);
  le32(b + 68, H);
  memcpy(b + 108, "vidsMJPG", 8); /* strh: type, handler, scale, rate */
  le32(b + 128, 1);
  le32(b + 132, 10);
  le32(b + 148, 0xFFFFFFFFu); /* quality: default */
  b[160] = W, b[162] = H;
  le32(b + 172, 40); /* strf: BITMAPINFOHEADER */
  le32(b + 176, W);
  le32(b + 180, H);
  b[184] = 1, b[186] = 24;
  memcpy(b + 188, "MJPG", 4);
  le32(b + 192, W * H * 3);
  char path[1200];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  FILE *f = fopen(path, "wb");
  assert_non_null(f);
  assert_int_equal(fwrite(b, 1, sizeof b, f), sizeof b);
  assert_int_equal(fclose(f), 0);
}

/* A video that gives no frame at all is a failed input, named and
 * counted: it used to end quietly, so a run over it alone exited 1
 * without a word, and next to other inputs it was never mentioned. */
static void test_empty_video_counted(void **state) {
  (void)state;
  write_empty_avi("empty.avi");
  int rc = seg("--plate plate.png --json --out o10 empty.avi");
  if (rc < 0)
    skip();
  if (file_has("stderr.txt", "cannot open as video"))
    skip(); /* an OpenCV without a backend that opens it */
  assert_int_equal(rc, 1);
  assert_true(file_has("stderr.txt", "empty.avi: no frame could be read"));
  assert_true(file_has("stdout.txt", "\"frames\":0,\"failed\":1"));
  assert_int_equal(seg("--plate plate.png --json --out o10 empty.avi a/x.png"),
                   1);
  assert_true(file_has("stdout.txt", "\"frames\":1,\"failed\":1"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_same_name_never_overwrites),
      cmocka_unit_test(test_out_folder_refused),
      cmocka_unit_test(test_plate_frames_skip_bad),
      cmocka_unit_test(test_estimate_plate_sizes),
      cmocka_unit_test(test_bad_parameter_stops),
      cmocka_unit_test(test_opencl_choice),
      cmocka_unit_test(test_fifo_and_truncated_jpeg_skipped),
      cmocka_unit_test(test_plate_frames_more_than_inputs),
      cmocka_unit_test(test_input_error_says_why),
      cmocka_unit_test(test_empty_video_counted),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
