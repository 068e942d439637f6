/* hullcast-node settings and the replay source's pacing: numbers that are
 * not finite or do not fit are refused when set, --fps is checked against
 * what the node can pace (with a message about --fps), and a paced replay
 * wait ends when the stop flag is set, also from another thread. */
#define _GNU_SOURCE
#include "testutil.h"

#include <math.h>
#include <pthread.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "../src/capture/source.h"
#include "../src/net/node.h"
#include "../src/shim/opencv_shim.h"

static char dir[] = "/tmp/hc_nodeopts_XXXXXX";

static void base(hc_node_config *c) {
  hc_node_config_defaults(c);
  c->camera = 0;
  c->source = "files:/nonexistent";
  c->connect = "tcp://127.0.0.1:1";
  c->passthrough = 1;
}

/* strtod reads "nan" and "inf": refused as numbers. An integer option
 * takes no value its type cannot hold. */
static void test_numbers(void **state) {
  (void)state;
  static const char *const bad[][2] = {
      {"fps", "nan"},    {"fps", "-nan"},         {"fps", "inf"},
      {"camera", "nan"}, {"camera", "1e30"},      {"queue", "3000000000"},
      {"camera", "2.5"}, {"max-frames", "1e300"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    hc_node_config c;
    base(&c);
    if (hc_node_option(&c, bad[i][0], bad[i][1]) != HC_E_INVAL)
      fail_msg("--%s %s accepted", bad[i][0], bad[i][1]);
    assert_non_null(strstr(hc_last_error(), bad[i][0]));
  }
  hc_node_config c;
  base(&c);
  assert_int_equal(hc_node_option(&c, "queue", "2147483647"), HC_OK);
  assert_int_equal(c.queue, 2147483647);
  assert_int_equal(hc_node_option(&c, "camera", "-1"), HC_OK);
  assert_int_equal(hc_node_check(&c), HC_E_INVAL); /* range: the check */
}

/* --fps 0 or 0.01 <= F <= 10000, the clock trigger's range (and
 * hullcast-trigger's); the message names --fps, not the trigger the node
 * would pick. */
static void test_fps_range(void **state) {
  (void)state;
  static const double bad[] = {-1, 0.005, 0.0099, 10001};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    hc_node_config c;
    base(&c);
    c.fps = bad[i];
    assert_int_equal(hc_node_check(&c), HC_E_INVAL);
    assert_non_null(strstr(hc_last_error(), "--fps"));
    assert_null(strstr(hc_last_error(), "clock"));
  }
  static const double good[] = {0, 0.01, 0.02, 30, 10000};
  for (size_t i = 0; i < sizeof good / sizeof good[0]; i++) {
    hc_node_config c;
    base(&c);
    c.fps = good[i];
    assert_int_equal(hc_node_check(&c), HC_OK);
  }
}

/* A bad --trigger, --source or --connect was found only when the node
 * opened it (exit status 1, after the source was open): hc_node_check
 * refuses them now, before anything is opened, and takes good ones
 * whether or not the device exists. */
static void test_specs_checked(void **state) {
  (void)state;
  static const char *const bad[][2] = {
      {"trigger", "bogus"},
      {"trigger", "clock:nan"},
      {"trigger", "clock:0"},
      {"trigger", "clock:0.0099"},
      {"trigger", "clock:10001"},
      {"trigger", "gpiod:gpiochip0:x"},
      {"trigger", "gpiod:gpiochip0:"},
      {"trigger", "gpiod::17"},
      {"trigger", "gpiod:gpiochip0:-1"},
      {"source", "x"},
      {"source", "files:"},
      {"source", "webcam:/dev/video0"},
      {"connect", "bogus"},
      {"connect", "tcp://host"},
      {"connect", "tcp://host:x"},
      {"connect", "tcp://host:0"},
      {"connect", "tcp://host:65536"},
      {"connect", "tcp://:5555"},
      {"control", "tcp://host"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    hc_node_config c;
    base(&c);
    assert_int_equal(hc_node_option(&c, bad[i][0], bad[i][1]), HC_OK);
    if (!strcmp(bad[i][0], "control"))
      c.jpeg_request = 1; /* --control goes with --jpeg request */
    if (hc_node_check(&c) != HC_E_INVAL)
      fail_msg("--%s %s passed the check", bad[i][0], bad[i][1]);
    if (!strstr(hc_last_error(), bad[i][1]))
      fail_msg("--%s %s: '%s'", bad[i][0], bad[i][1], hc_last_error());
  }
  static const char *const good[][2] = {
      {"trigger", "counter"},
      {"trigger", "clock:30"},
      {"trigger", "clock:0.01"}, /* hullcast-trigger's slowest rate too */
      {"trigger", "clock:10000"},
      {"trigger", "gpiod:gpiochip9:17"},
      {"source", "v4l2:/dev/nonexistent"},
      {"source", "libcamera:0"},
      {"source", "synth:/nonexistent"},
      {"connect", "tcp://fusion-host:5555"},
      {"connect", "tcp://[::1]:5555"},
      {"connect", "inproc://test"},
  };
  for (size_t i = 0; i < sizeof good / sizeof good[0]; i++) {
    hc_node_config c;
    base(&c);
    assert_int_equal(hc_node_option(&c, good[i][0], good[i][1]), HC_OK);
    if (hc_node_check(&c) != HC_OK)
      fail_msg("--%s %s: %s", good[i][0], good[i][1], hc_last_error());
  }
}

/* Whole text of a repository file (run from the repository root, as
 * make test does); NULL when missing. */
static char *read_text(const char *path) {
  FILE *f = fopen(path, "r");
  if (!f)
    return NULL;
  char *b = calloc(1, 65536);
  assert_non_null(b);
  size_t n = fread(b, 1, 65535, f);
  fclose(f);
  b[n] = '\0';
  return b;
}

/* The node unit named groups in SupplementaryGroups=, which fails every
 * node (216/GROUP) on a system without a gpio group; a bad setting (exit
 * 2) restarted the daemons every 2 s. The node example config passes the
 * node's checks. */
static void test_units(void **state) {
  (void)state;
  static const char *const units[] = {"firmware/hullcast-node@.service",
                                      "firmware/hullcast-fuse.service"};
  for (size_t i = 0; i < 2; i++) {
    char *u = read_text(units[i]);
    if (!u)
      fail_msg("%s missing (run from the repository root)", units[i]);
    assert_non_null(strstr(u, "\nRestartPreventExitStatus=2\n"));
    assert_null(strstr(u, "\nSupplementaryGroups="));
    free(u);
  }
  hc_node_config c;
  hc_node_config_defaults(&c);
  assert_int_equal(hc_node_read_config(&c, "firmware/node-0.conf.example"),
                   HC_OK);
  assert_string_equal(c.trigger, "gpiod:gpiochip0:17");
  assert_int_equal(c.plate_frames, 30);
  assert_int_equal(hc_node_check(&c), HC_OK);
  /* String settings are kept for the process: the test lets them go. */
  free((char *)c.source);
  free((char *)c.trigger);
  free((char *)c.connect);
}

static volatile sig_atomic_t stop_flag;

static void *set_stop(void *arg) {
  (void)arg;
  usleep(200000);
  stop_flag = 1;
  return NULL;
}

static double mono_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + (double)ts.tv_nsec / 1e9;
}

/* Two masks at 0.05 fps (20 s apart): the second frame's wait ends within
 * a fraction of a second of the stop flag, set by another thread (where a
 * signal may land without interrupting the sleep). */
static void test_replay_stop(void **state) {
  (void)state;
  char p[300], src[300];
  for (int i = 0; i < 2; i++) {
    hc_image m;
    assert_int_equal(hc_image_new(&m, 8, 6, 1), HC_OK);
    memset(m.data, 0, m.stride * 6);
    snprintf(p, sizeof p, "%s/%06d.png", dir, i);
    assert_int_equal(hc_imwrite(p, &m), HC_OK);
    hc_image_release(&m);
  }
  snprintf(src, sizeof src, "files:%s", dir);
  stop_flag = 0;
  hc_source_options o = {0, 0.05, 0, 0, 0, 1, &stop_flag};
  hc_source *s;
  assert_int_equal(hc_source_open(&s, src, &o), HC_OK);
  hc_image img = {0};
  uint64_t ts;
  int eof;
  assert_int_equal(hc_source_next(s, &img, &ts, &eof), HC_OK);
  pthread_t t;
  assert_int_equal(pthread_create(&t, NULL, set_stop, NULL), 0);
  double t0 = mono_s();
  assert_int_equal(hc_source_next(s, &img, &ts, &eof), HC_OK);
  double waited = mono_s() - t0;
  pthread_join(t, NULL);
  if (waited > 1.0)
    fail_msg("the paced wait went on %.1f s after the stop", waited - 0.2);
  hc_image_release(&img);
  hc_source_close(s);
  o.fps = (double)NAN;
  assert_int_equal(hc_source_open(&s, src, &o), HC_E_INVAL);
  /* The slowest pacing the node's --fps takes opens a replay too (it
   * was refused there as "fps 0.01 ... out of range"); below, not. */
  o.fps = 0.01;
  assert_int_equal(hc_source_open(&s, src, &o), HC_OK);
  hc_source_close(s);
  o.fps = 0.0099;
  assert_int_equal(hc_source_open(&s, src, &o), HC_E_INVAL);
}

/* A synth take whose camera lacks frame 2 of 0..3 ended its replay after
 * frame 1 in silence; it still ends there (the frames must stay in step
 * with the other cameras'), with a warning that names the gap. */
static void test_synth_gap(void **state) {
  (void)state;
  char take[300], cam[320], p[340];
  snprintf(take, sizeof take, "%s/take", dir);
  snprintf(cam, sizeof cam, "%s/cam00", take);
  assert_int_equal(mkdir(take, 0700), 0);
  assert_int_equal(mkdir(cam, 0700), 0);
  const int have[] = {0, 1, 3};
  hc_image m;
  assert_int_equal(hc_image_new(&m, 8, 6, 3), HC_OK);
  memset(m.data, 90, m.stride * 6);
  for (int i = 0; i < 3; i++) {
    snprintf(p, sizeof p, "%s/%06d.png", cam, have[i]);
    assert_int_equal(hc_imwrite(p, &m), HC_OK);
  }
  snprintf(p, sizeof p, "%s/plate.png", cam);
  assert_int_equal(hc_imwrite(p, &m), HC_OK);
  hc_image_release(&m);
  hc_source_options o = {0, 0, 0, 0, 0, 0, NULL};
  hc_source *s;
  snprintf(p, sizeof p, "synth:%s", take);
  tu_capture cap;
  tu_capture_start(&cap);
  hc_status st = hc_source_open(&s, p, &o);
  char *err = tu_capture_end(&cap);
  assert_int_equal(st, HC_OK);
  assert_non_null(strstr(err, "000002.png missing"));
  assert_non_null(strstr(err, "before 1 later frames"));
  free(err);
  hc_image img = {0};
  uint64_t ts;
  int eof = 0, n = 0;
  while (hc_source_next(s, &img, &ts, &eof) == HC_OK && !eof)
    n++;
  assert_int_equal(n, 2);
  hc_image_release(&img);
  hc_source_close(s);
  tu_rm_rf(take);
}

static int setup(void **state) {
  (void)state;
  return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state) {
  (void)state;
  char p[300];
  for (int i = 0; i < 2; i++) {
    snprintf(p, sizeof p, "%s/%06d.png", dir, i);
    unlink(p);
  }
  rmdir(dir);
  return 0;
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_numbers),       cmocka_unit_test(test_fps_range),
      cmocka_unit_test(test_specs_checked), cmocka_unit_test(test_units),
      cmocka_unit_test(test_replay_stop),   cmocka_unit_test(test_synth_gap),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
