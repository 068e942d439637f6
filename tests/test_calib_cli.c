/* hullcast-calib as a user runs it, on small files in a temporary folder:
 * NeRF image names, --image-size values and rigs it must not write. The
 * binary comes from $HC_BIN_DIR (default build/bin); the tests skip when
 * it is missing. */
#define _GNU_SOURCE
#include "testutil.h"

#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../src/geom/rig_read.h"
#include "../src/shim/opencv_shim.h"

static char dir[] = "/tmp/hc_calibcli_XXXXXX";

static void in_dir(char *out, size_t len, const char *name) {
  snprintf(out, len, "%s/%s", dir, name);
}

/* Exit status of hullcast-calib ARGS run in dir (at most 60 s), stderr to
 * dir/stderr.txt; -1 when the binary is missing. */
static int calib(const char *args) {
  char exe[PATH_MAX];
  if (tu_tool_path(exe, sizeof exe, "hullcast-calib") != 0)
    return -1;
  return tu_shell(
      "cd '%s' && rm -f out.yml && timeout 60 '%s' %s 2> stderr.txt", dir, exe,
      args);
}

static int stderr_has(const char *text) {
  return tu_file_has(dir, "stderr.txt", text);
}

static int out_exists(void) {
  char path[1200];
  in_dir(path, sizeof path, "out.yml");
  return access(path, F_OK) == 0;
}

/* NeRF names frames "./train/r_0": the '.' is in the folder, not an
 * extension, so ".png" is appended and the image's size read. */
static void test_nerf_images(void **state) {
  (void)state;
  char path[1200];
  in_dir(path, sizeof path, "train");
  assert_int_equal(mkdir(path, 0700), 0);
  in_dir(path, sizeof path, "train/r_0.png");
  hc_image im;
  assert_int_equal(hc_image_new(&im, 40, 30, 4), HC_OK);
  memset(im.data, 128, im.stride * 30);
  assert_int_equal(hc_imwrite(path, &im), HC_OK);
  hc_image_release(&im);
  in_dir(path, sizeof path, "t.json");
  tu_write_text(path, "{\"camera_angle_x\": 0.69, \"frames\": [{\"file_path\": "
                      "\"./train/r_0\", \"transform_matrix\": [[1,0,0,0],"
                      "[0,0,-1,-4],[0,1,0,0],[0,0,0,1]]}]}");
  int rc = calib("nerf t.json --images . --out out.yml");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 0);
  hc_rig_camera *c;
  int n;
  in_dir(path, sizeof path, "out.yml");
  assert_int_equal(hc_rig_load(path, &c, &n), HC_OK);
  assert_int_equal(c[0].width, 40);
  assert_int_equal(c[0].height, 30);
  free(c);
}

/* sscanf("%dx%d") took "640x480junk" and wrapped huge numbers. */
static void test_image_size(void **state) {
  (void)state;
  char path[1200];
  in_dir(path, sizeof path, "P.txt");
  tu_write_text(path, "500 0 320 0  0 500 240 0  0 0 1 3\n");
  int rc = calib("pmatrix P.txt --image-size 640x480 --out out.yml");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 0);
  const char *bad[] = {"640x480junk", "4294967936x480", "640x",    "x480",
                       "0x480",       "640x-1",         " 640x480"};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    char args[256];
    snprintf(args, sizeof args, "pmatrix P.txt --image-size '%s' --out out.yml",
             bad[i]);
    if (calib(args) != 2)
      fail_msg("--image-size '%s' not refused", bad[i]);
    assert_true(stderr_has("--image-size"));
    assert_false(out_exists());
  }
}

/* Two Tsinghua cameras both numbered 7: every reader refuses the rig, so
 * it is not written. */
static void test_duplicate_ids(void **state) {
  (void)state;
  char path[1200];
  in_dir(path, sizeof path, "C.txt");
  const char *cam = "7\n800 0 500\n0 800 400\n0 0 1\n0 0\n"
                    "1 0 0 0\n0 1 0 0\n0 0 1 3\n";
  char text[512];
  snprintf(text, sizeof text, "%s%s", cam, cam);
  tu_write_text(path, text);
  int rc = calib("tsinghua C.txt --image-size 1000x800 --out out.yml");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_true(stderr_has("camera id 7 used twice"));
  assert_false(out_exists());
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
      cmocka_unit_test(test_nerf_images),
      cmocka_unit_test(test_image_size),
      cmocka_unit_test(test_duplicate_ids),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
