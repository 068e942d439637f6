/* libcamera source against a fake camera: the shim's C entry points are
 * wrapped at link time (-Wl,--wrap=hc_lc_open,--wrap=hc_lc_start,
 * --wrap=hc_lc_requeue,--wrap=hc_lc_close), so this checks the C side:
 * the completion queue (also fed from a second thread, as libcamera does),
 * requeueing, bad frames, timeouts, pixel layouts and error paths. The
 * C++ shim itself needs a camera and is not exercised here. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../src/capture/hwutil.h"
#include "../src/capture/source.h"
#include "../src/core/log.h"
#include "../src/shim/libcamera_shim.h"
#include "testutil.h"

#define NBUF 4
#define MAXBYTES (64 * 48 * 4)

static struct fake {
  hc_status open_status, start_status;
  hc_lc_info info;
  char id[128];
  int req_w, req_h;
  int opened, started, closed;
  hc_lc_complete_fn fn;
  void *ctx;
  uint8_t mem[NBUF][MAXBYTES];
  uint64_t requeued[512];
  int nrequeued;
  /* camera thread: delivers a buffer only once it was requeued */
  pthread_t thread;
  int threaded, stop, free_list[NBUF], nfree, frames_to_send;
  pthread_mutex_t mu;
  pthread_cond_t cv;
} F;
static int fake_handle;

hc_status __wrap_hc_lc_open(hc_lc **out, const char *id,
                            const hc_lc_config *cfg, hc_lc_info *info) {
  snprintf(F.id, sizeof F.id, "%s", id);
  F.req_w = cfg->width;
  F.req_h = cfg->height;
  *out = NULL;
  if (F.open_status != HC_OK)
    return hc_fail(F.open_status, "libcamera:%s: fake open failure", id);
  *info = F.info;
  F.opened++;
  *out = (hc_lc *)&fake_handle;
  return HC_OK;
}

static void deliver(uint64_t cookie, int status, size_t bytes, uint64_t ts_ns) {
  hc_lc_frame f = {.cookie = cookie,
                   .data = F.mem[cookie],
                   .bytes = bytes,
                   .ts_ns = ts_ns,
                   .sequence = 0,
                   .status = status};
  F.fn(F.ctx, &f);
}

static size_t full_bytes(void) { return F.info.stride * (size_t)F.info.height; }

/* Stamps byte 0 of each frame with its number, like a counter overlay. */
static void *camera_thread(void *arg) {
  (void)arg;
  pthread_mutex_lock(&F.mu);
  for (int n = 0; n < F.frames_to_send && !F.stop; n++) {
    while (F.nfree == 0 && !F.stop)
      pthread_cond_wait(&F.cv, &F.mu);
    if (F.stop)
      break;
    int b = F.free_list[--F.nfree];
    F.mem[b][0] = (uint8_t)n;
    pthread_mutex_unlock(&F.mu);
    deliver((uint64_t)b, HC_LC_FRAME_OK, full_bytes(),
            hc_clock_ns(CLOCK_MONOTONIC));
    pthread_mutex_lock(&F.mu);
  }
  pthread_mutex_unlock(&F.mu);
  return NULL;
}

hc_status __wrap_hc_lc_start(hc_lc *c, hc_lc_complete_fn fn, void *ctx) {
  assert_ptr_equal(c, &fake_handle);
  F.fn = fn;
  F.ctx = ctx;
  if (F.start_status != HC_OK)
    return hc_fail(F.start_status, "fake start failure");
  F.started = 1;
  if (F.threaded) {
    F.nfree = NBUF;
    for (int i = 0; i < NBUF; i++)
      F.free_list[i] = NBUF - 1 - i; /* buffer 0 first */
    assert_int_equal(pthread_create(&F.thread, NULL, camera_thread, NULL), 0);
  }
  return HC_OK;
}

hc_status __wrap_hc_lc_requeue(hc_lc *c, uint64_t cookie) {
  assert_ptr_equal(c, &fake_handle);
  assert_true(cookie < (uint64_t)F.info.buffers);
  pthread_mutex_lock(&F.mu);
  if (F.nrequeued < 512)
    F.requeued[F.nrequeued++] = cookie;
  if (F.threaded) {
    F.free_list[F.nfree++] = (int)cookie;
    pthread_cond_signal(&F.cv);
  }
  pthread_mutex_unlock(&F.mu);
  return HC_OK;
}

void __wrap_hc_lc_close(hc_lc *c) {
  if (!c)
    return;
  assert_ptr_equal(c, &fake_handle);
  if (F.threaded && F.started) { /* as camera->stop(): no callback after */
    pthread_mutex_lock(&F.mu);
    F.stop = 1;
    pthread_cond_signal(&F.cv);
    pthread_mutex_unlock(&F.mu);
    pthread_join(F.thread, NULL);
  }
  F.closed++;
}

static void fake_reset(int w, int h, size_t stride, hc_lc_layout l) {
  memset(&F, 0, sizeof F);
  pthread_mutex_init(&F.mu, NULL);
  pthread_cond_init(&F.cv, NULL);
  F.info.width = w;
  F.info.height = h;
  F.info.stride = stride;
  F.info.layout = l;
  F.info.buffers = NBUF;
  strcpy(F.info.camera_id, "/base/soc/i2c0mux/i2c@1/imx477@1a");
}

static int setup(void **state) {
  (void)state;
  fake_reset(5, 3, 5 * 3 + 1, HC_LC_BGR24);
  hc_capture_set_frame_timeout_ms(0);
  return 0;
}

static hc_source *open_ok(int w, int h) {
  hc_source_options o = {0};
  o.width = w;
  o.height = h;
  hc_source *s = NULL;
  if (hc_source_open_libcamera(&s, "0", &o) != HC_OK)
    fail_msg("open: %s", hc_last_error());
  assert_string_equal(s->spec, "libcamera:0");
  assert_true(F.started);
  return s;
}

static void close_and_check(hc_source *s) {
  hc_source_close(s);
  assert_int_equal(F.closed, 1);
}

/* libcamera's RGB888 is B,G,R in memory: bytes 10 20 30 are R=30 G=20
 * B=10. XRGB8888 is B,G,R,X; BGR888 R,G,B; XBGR8888 R,G,B,X. */
static void test_layouts_by_hand(void **state) {
  (void)state;
  const struct {
    hc_lc_layout l;
    size_t bpp;
  } cases[] = {
      {HC_LC_BGR24, 3}, {HC_LC_RGB24, 3}, {HC_LC_BGRX32, 4}, {HC_LC_RGBX32, 4}};
  for (int k = 0; k < 4; k++) {
    fake_reset(2, 1, 2 * cases[k].bpp, cases[k].l);
    const uint8_t px[8] = {10, 20, 30, 99, 40, 50, 60, 99};
    for (int i = 0, j = 0; i < 2; i++, j += (int)cases[k].bpp)
      memcpy(F.mem[1] + j, px + 4 * i, cases[k].bpp);
    hc_source *s = open_ok(0, 0);
    deliver(1, HC_LC_FRAME_OK, full_bytes(), 0);
    hc_image im = {0};
    uint64_t ts;
    int eof = 1;
    assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
    assert_false(eof);
    const uint8_t *p = hc_image_px(&im, 0, 0), *q = hc_image_px(&im, 1, 0);
    int bgr = cases[k].l == HC_LC_BGR24 || cases[k].l == HC_LC_BGRX32;
    assert_int_equal(p[0], bgr ? 30 : 10);
    assert_int_equal(p[1], 20);
    assert_int_equal(p[2], bgr ? 10 : 30);
    assert_int_equal(p[3], 255);
    assert_int_equal(q[0], bgr ? 60 : 40);
    assert_int_equal(q[2], bgr ? 40 : 60);
    assert_int_equal(q[3], 255);
    hc_image_release(&im);
    close_and_check(s);
  }
}

/* 37x23 BGRX32 with 12 bytes of row padding, seeded pixels: exact. */
static void test_padded_frame(void **state) {
  (void)state;
  enum { W = 37, H = 23, STRIDE = W * 4 + 12 };
  fake_reset(W, H, STRIDE, HC_LC_BGRX32);
  uint32_t seed = 4242;
  for (int i = 0; i < STRIDE * H; i++)
    F.mem[2][i] = (uint8_t)tu_rand(&seed);
  hc_source *s = open_ok(0, 0);
  deliver(2, HC_LC_FRAME_OK, full_bytes(), 0);
  hc_image im = {0};
  uint64_t ts;
  int eof;
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
  assert_int_equal(im.width, W);
  assert_int_equal(im.height, H);
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      const uint8_t *q = F.mem[2] + y * STRIDE + x * 4;
      const uint8_t *p = hc_image_px(&im, x, y);
      if (p[0] != q[2] || p[1] != q[1] || p[2] != q[0] || p[3] != 255)
        fail_msg("pixel (%d,%d)", x, y);
    }
  hc_image_release(&im);
  close_and_check(s);
}

/* Frames come out in completion order (cookies 2, 0, 3) and each request
 * is handed back after its conversion; the image is reused. */
static void test_order_and_requeue(void **state) {
  (void)state;
  F.mem[2][2] = 2; /* R of pixel 0 in B,G,R memory order */
  F.mem[0][2] = 0;
  F.mem[3][2] = 3;
  hc_source *s = open_ok(640, 480);
  assert_string_equal(F.id, "0");
  assert_int_equal(F.req_w, 640);
  assert_int_equal(F.req_h, 480);
  deliver(2, HC_LC_FRAME_OK, full_bytes(), 0);
  deliver(0, HC_LC_FRAME_OK, full_bytes(), 0);
  deliver(3, HC_LC_FRAME_OK, full_bytes(), 0);
  hc_image im = {0};
  uint8_t *kept = NULL;
  const uint64_t order[3] = {2, 0, 3};
  for (int i = 0; i < 3; i++) {
    uint64_t ts;
    int eof;
    assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
    assert_int_equal(hc_image_px(&im, 0, 0)[0], order[i]);
    assert_int_equal(F.nrequeued, i + 1);
    assert_int_equal(F.requeued[i], order[i]);
    if (i == 0)
      kept = im.data;
    assert_ptr_equal(im.data, kept);
  }
  hc_image_release(&im);
  close_and_check(s);
}

/* Cancelled, failed and short frames go back to the camera unread. */
static void test_bad_frames_skipped(void **state) {
  (void)state;
  F.mem[3][2] = 77;
  hc_source *s = open_ok(0, 0);
  deliver(0, HC_LC_FRAME_CANCELLED, 0, 0);
  deliver(1, HC_LC_FRAME_ERROR, full_bytes(), 0);
  deliver(2, HC_LC_FRAME_OK, full_bytes() - F.info.stride, 0); /* 1 row short */
  deliver(3, HC_LC_FRAME_OK, full_bytes(), 0);
  hc_image im = {0};
  uint64_t ts;
  int eof;
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
  assert_int_equal(hc_image_px(&im, 0, 0)[0], 77);
  assert_int_equal(F.nrequeued, 4);
  for (int i = 0; i < 4; i++)
    assert_int_equal(F.requeued[i], (uint64_t)i);
  hc_image_release(&im);
  close_and_check(s);
}

/* Nothing completes: next() fails after the frame timeout (50 ms here),
 * naming the camera, and works again once a frame arrives. */
static void test_timeout(void **state) {
  (void)state;
  hc_capture_set_frame_timeout_ms(50);
  hc_source *s = open_ok(0, 0);
  hc_image im = {0};
  uint64_t ts;
  int eof;
  uint64_t t0 = hc_clock_ns(CLOCK_MONOTONIC);
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_E_IO);
  uint64_t waited = hc_clock_ns(CLOCK_MONOTONIC) - t0;
  assert_true(waited >= 49000000u && waited < 2000000000u);
  assert_non_null(strstr(hc_last_error(), "libcamera:0"));
  assert_non_null(strstr(hc_last_error(), "no frame within 50 ms"));
  deliver(1, HC_LC_FRAME_OK, full_bytes(), 0);
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
  hc_image_release(&im);
  close_and_check(s);
  hc_capture_set_frame_timeout_ms(0);
  assert_int_equal(hc_capture_frame_timeout_ms(), 3000);
}

/* A sensor stamp 2 s old on the monotonic clock is 2 s before the
 * realtime now; no stamp: the arrival time. */
static void test_timestamps(void **state) {
  (void)state;
  const uint64_t age = 2000000000u, slack = 100000000u;
  hc_source *s = open_ok(0, 0);
  deliver(0, HC_LC_FRAME_OK, full_bytes(), hc_clock_ns(CLOCK_MONOTONIC) - age);
  hc_image im = {0};
  uint64_t ts;
  int eof;
  uint64_t real = hc_clock_ns(CLOCK_REALTIME);
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
  assert_true(ts + slack > real - age && ts < real - age + slack);
  deliver(1, HC_LC_FRAME_OK, full_bytes(), 0);
  real = hc_clock_ns(CLOCK_REALTIME);
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
  assert_true(ts >= real && ts < real + slack);
  hc_image_release(&im);
  close_and_check(s);
}

/* libcamera's thread delivers 300 frames through 4 buffers, each only
 * after it came back: every frame arrives once, in order, and the reader
 * never sees a buffer the camera is writing. */
static void test_threaded_camera(void **state) {
  (void)state;
  F.threaded = 1;
  F.frames_to_send = 300;
  hc_source *s = open_ok(0, 0);
  hc_image im = {0};
  for (int n = 0; n < 300; n++) {
    uint64_t ts;
    int eof;
    assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
    /* byte 0 is B of pixel 0, shown as RGBA channel 2 */
    if (hc_image_px(&im, 0, 0)[2] != (uint8_t)n)
      fail_msg("frame %d: got stamp %d", n, hc_image_px(&im, 0, 0)[2]);
  }
  assert_int_equal(F.nrequeued, 300);
  hc_image_release(&im);
  close_and_check(s);
}

static void test_open_errors(void **state) {
  (void)state;
  hc_source_options o = {0};
  hc_source *s = (hc_source *)1;
  F.open_status = HC_E_IO;
  assert_int_equal(hc_source_open_libcamera(&s, "0", &o), HC_E_IO);
  assert_null(s);
  assert_non_null(strstr(hc_last_error(), "fake open failure"));

  /* What the shim configured must be readable; the camera is closed. */
  const hc_lc_info bad[] = {
      {5, 3, 14, HC_LC_BGR24, NBUF, "x"},     /* stride below 5 * 3 */
      {0, 3, 15, HC_LC_BGR24, NBUF, "x"},     /* no width */
      {5, 3, 20, (hc_lc_layout)9, NBUF, "x"}, /* unknown layout */
      {5, 3, 20, HC_LC_RGBX32, 0, "x"},       /* no requests */
      {5, 3, 20, HC_LC_RGBX32, 17, "x"},      /* more than the queue */
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    fake_reset(5, 3, 15, HC_LC_BGR24);
    F.info = bad[i];
    assert_int_equal(hc_source_open_libcamera(&s, "0", &o), HC_E_FORMAT);
    assert_int_equal(F.closed, 1);
  }

  fake_reset(5, 3, 15, HC_LC_BGR24);
  F.start_status = HC_E_IO;
  assert_int_equal(hc_source_open_libcamera(&s, "0", &o), HC_E_IO);
  assert_int_equal(F.closed, 1);

  fake_reset(5, 3, 15, HC_LC_BGR24);
  assert_int_equal(hc_source_open_libcamera(&s, "", &o), HC_E_INVAL);
  assert_int_equal(hc_source_open_libcamera(&s, NULL, &o), HC_E_INVAL);
  o.masks = 1;
  assert_int_equal(hc_source_open_libcamera(&s, "0", &o), HC_E_INVAL);
  o.masks = 0;
  o.width = -4;
  assert_int_equal(hc_source_open_libcamera(&s, "0", &o), HC_E_INVAL);
  assert_int_equal(F.opened, 0);
}

int main(void) {
  hc_log_set_level(HC_LOG_ERROR);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test_setup(test_layouts_by_hand, setup),
      cmocka_unit_test_setup(test_padded_frame, setup),
      cmocka_unit_test_setup(test_order_and_requeue, setup),
      cmocka_unit_test_setup(test_bad_frames_skipped, setup),
      cmocka_unit_test_setup(test_timeout, setup),
      cmocka_unit_test_setup(test_timestamps, setup),
      cmocka_unit_test_setup(test_threaded_camera, setup),
      cmocka_unit_test_setup(test_open_errors, setup),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
