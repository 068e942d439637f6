/* Frames read ahead on a thread: the same frames, names, errors and end as
 * hc_frames_next, in order, for every depth; stopping early frees what
 * was read ahead. */
#include "testutil.h"

#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../src/capture/frames.h"
#include "../src/capture/prefetch.h"
#include "../src/shim/opencv_shim.h"

enum { NF = 7, BAD = 3 };
static char dir[] = "/tmp/hc_prefetch_XXXXXX";

/* Frame k: 9x5, every pixel (10k, 20, 30); frame BAD a truncated file. */
static int setup(void **state) {
  (void)state;
  if (!mkdtemp(dir))
    return -1;
  for (int k = 0; k < NF; k++) {
    char p[256];
    snprintf(p, sizeof p, "%s/f%02d.png", dir, k);
    hc_image im;
    if (hc_image_new(&im, 9, 5, 3) != HC_OK)
      return -1;
    tu_rect(&im, 0, 0, 9, 5, 10 * k, 20, 30);
    hc_status s = hc_imwrite(p, &im);
    hc_image_release(&im);
    if (s != HC_OK || (k == BAD && truncate(p, 30) != 0))
      return -1;
  }
  return 0;
}

static int teardown(void **state) {
  (void)state;
  for (int k = 0; k < NF; k++) {
    char p[256];
    snprintf(p, sizeof p, "%s/f%02d.png", dir, k);
    unlink(p);
  }
  rmdir(dir);
  return 0;
}

static hc_frames *open_dir(void) {
  hc_frames *f;
  char *paths[] = {dir};
  assert_int_equal(hc_frames_open(&f, paths, 1), HC_OK);
  return f;
}

static void read_all(int depth) {
  hc_frames *f = open_dir();
  hc_prefetch *p;
  assert_int_equal(hc_prefetch_start(&p, f, depth), HC_OK);
  for (int k = 0; k <= NF; k++) {
    hc_image im = {0};
    char name[64], path[512], want[64];
    int done = -1;
    hc_status s =
        hc_prefetch_next(p, &im, name, sizeof name, path, sizeof path, &done);
    if (k == NF) { /* the end, and again the end */
      assert_int_equal(s, HC_OK);
      assert_int_equal(done, 1);
      assert_int_equal(
          hc_prefetch_next(p, &im, name, sizeof name, path, sizeof path, &done),
          HC_OK);
      assert_int_equal(done, 1);
      break;
    }
    assert_int_equal(done, 0);
    snprintf(want, sizeof want, "f%02d", k);
    assert_string_equal(name, want);
    assert_non_null(strstr(path, want));
    if (k == BAD) {
      assert_int_not_equal(s, HC_OK);
      assert_non_null(strstr(hc_last_error(), want)); /* names the file */
    } else {
      assert_int_equal(s, HC_OK);
      assert_int_equal(im.width, 9);
      assert_int_equal(hc_image_px(&im, 4, 2)[0], 10 * k);
    }
    hc_image_release(&im);
  }
  hc_prefetch_stop(p);
  hc_frames_close(f);
}

static void test_same_frames_in_order(void **state) {
  (void)state;
  for (int depth = 1; depth <= HC_PREFETCH_MAX; depth *= 2)
    read_all(depth);
}

/* Stopped after one frame, with more read ahead (ASan: nothing leaks),
 * and stopped before any. */
static void test_stop_early(void **state) {
  (void)state;
  hc_frames *f = open_dir();
  hc_prefetch *p;
  assert_int_equal(hc_prefetch_start(&p, f, 4), HC_OK);
  hc_image im;
  char name[64], path[512];
  int done;
  assert_int_equal(
      hc_prefetch_next(p, &im, name, sizeof name, path, sizeof path, &done),
      HC_OK);
  hc_image_release(&im);
  usleep(20000); /* let it read ahead */
  hc_prefetch_stop(p);
  hc_frames_close(f);
  f = open_dir();
  assert_int_equal(hc_prefetch_start(&p, f, 2), HC_OK);
  hc_prefetch_stop(p);
  hc_frames_close(f);
  hc_prefetch_stop(NULL);
}

static void test_bad_depth(void **state) {
  (void)state;
  hc_frames *f = open_dir();
  hc_prefetch *p = (hc_prefetch *)1;
  assert_int_equal(hc_prefetch_start(&p, f, 0), HC_E_INVAL);
  assert_null(p);
  assert_int_equal(hc_prefetch_start(&p, f, HC_PREFETCH_MAX + 1), HC_E_INVAL);
  hc_frames_close(f);
}

/* A file that goes away (or turns unreadable) after the listing is one
 * bad frame, as a corrupt file is, so a node skips it: it was HC_E_IO,
 * the status a node stops on. */
static void test_vanished_file(void **state) {
  (void)state;
  hc_frames *f = open_dir();
  char gone[256];
  snprintf(gone, sizeof gone, "%s/f01.png", dir);
  hc_image keep;
  assert_int_equal(hc_imread(gone, &keep, 3), HC_OK);
  assert_int_equal(unlink(gone), 0);
  char name[64];
  hc_image im = {0};
  int done = 0;
  assert_int_equal(hc_frames_next(f, &im, name, sizeof name, &done), HC_OK);
  hc_image_release(&im);
  hc_status s = hc_frames_next(f, &im, name, sizeof name, &done);
  assert_int_equal(s, HC_E_FORMAT);
  assert_non_null(strstr(hc_last_error(), "f01.png"));
  assert_int_equal(hc_frames_next(f, &im, name, sizeof name, &done), HC_OK);
  assert_string_equal(name, "f02");
  hc_image_release(&im);
  hc_frames_close(f);
  assert_int_equal(hc_imwrite(gone, &keep), HC_OK); /* for the others */
  hc_image_release(&keep);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_same_frames_in_order),
      cmocka_unit_test(test_vanished_file),
      cmocka_unit_test(test_stop_early),
      cmocka_unit_test(test_bad_depth),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
