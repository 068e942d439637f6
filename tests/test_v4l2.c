/* V4L2 source against a fake device: libv4l2 and poll are wrapped at link
 * time (-Wl,--wrap=v4l2_open,--wrap=v4l2_ioctl,--wrap=v4l2_mmap,
 * --wrap=v4l2_munmap,--wrap=v4l2_close,--wrap=poll), and the __wrap_
 * functions below behave like a driver: formats it offers, buffers in a
 * FIFO, frames with known pixels, scripted failures. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <errno.h>
#include <linux/videodev2.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "../src/capture/hwutil.h"
#include "../src/capture/source.h"
#include "../src/core/log.h"
#include "testutil.h"

#define FAKE_FD 42
#define FAKE_MAXBUF 8

/* Scripted events, one per poll or dequeue; an empty script means "a good
 * frame is ready". */
enum {
  EV_FRAME = 1,
  EV_TIMEOUT,
  EV_POLL_EINTR,
  EV_POLLERR,
  EV_DQ_EAGAIN,
  EV_DQ_EIO,
  EV_ERRFLAG,
  EV_SHORT
};

static struct fake {
  int open_errno, querycap_errno, sfmt_errno;
  uint32_t caps;
  uint32_t fmts[8], fmt_flags[8];
  int nfmts;
  int accept_any; /* libv4l2 converting: any requested format is taken */
  int fixed_w, fixed_h;
  int cur_w, cur_h;
  uint32_t pad; /* extra bytes at the end of each row */
  uint32_t parm_caps;
  double set_fps;
  uint32_t req_fourcc, req_w, req_h;
  uint32_t fourcc, w, h, bpl, size;
  unsigned give_bufs, nbufs;
  unsigned raise_bufs; /* REQBUFS answers with this many, more than asked */
  uint8_t *mem[FAKE_MAXBUF];
  int queue[64], qhead, qtail, queued[FAKE_MAXBUF];
  int qlog[64], nqlog, dqlog[64], ndqlog;
  int streaming, streamoff_calls, open_fds, maps;
  int script[32], nscript, pos;
  const uint8_t *frame; /* copied into the buffer at each dequeue */
  size_t frame_len;
  int stamp; /* byte 0 of each frame = dequeue count */
  unsigned dq_count;
  uint64_t ts_age_ns;
  uint32_t ts_flags;
} F;

static uint32_t fake_row(uint32_t fourcc, uint32_t w) {
  switch (fourcc) {
  case V4L2_PIX_FMT_RGB24:
  case V4L2_PIX_FMT_BGR24:
    return w * 3;
  case V4L2_PIX_FMT_YUYV:
    return (w + 1) / 2 * 4;
  default:
    return 0; /* compressed */
  }
}

static void fake_free_bufs(void) {
  for (unsigned i = 0; i < FAKE_MAXBUF; i++) {
    free(F.mem[i]);
    F.mem[i] = NULL;
  }
  F.nbufs = 0;
  F.qhead = F.qtail = 0;
  memset(F.queued, 0, sizeof F.queued);
}

static void fake_reset(void) {
  fake_free_bufs();
  memset(&F, 0, sizeof F);
  F.caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
  F.fmts[0] = V4L2_PIX_FMT_YUYV;
  F.nfmts = 1;
  F.cur_w = 8;
  F.cur_h = 2;
  F.give_bufs = 4;
  F.ts_flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
}

static int fake_offered(uint32_t f) {
  for (int i = 0; i < F.nfmts; i++)
    if (F.fmts[i] == f)
      return 1;
  return 0;
}

static int peek(void) { return F.pos < F.nscript ? F.script[F.pos] : EV_FRAME; }

int __wrap_v4l2_open(const char *file, int oflag, ...) {
  (void)file;
  (void)oflag;
  if (F.open_errno) {
    errno = F.open_errno;
    return -1;
  }
  F.open_fds++;
  return FAKE_FD;
}

int __wrap_v4l2_close(int fd) {
  assert_int_equal(fd, FAKE_FD);
  F.open_fds--;
  return 0;
}

void *__wrap_v4l2_mmap(void *start, size_t length, int prot, int flags, int fd,
                       int64_t offset) {
  (void)start;
  (void)prot;
  (void)flags;
  assert_int_equal(fd, FAKE_FD);
  unsigned i = (unsigned)(offset / 4096);
  if (i >= F.nbufs || length != F.size) {
    errno = EINVAL;
    return MAP_FAILED;
  }
  F.maps++;
  return F.mem[i];
}

int __wrap_v4l2_munmap(void *start, size_t length) {
  assert_int_equal(length, F.size);
  for (unsigned i = 0; i < F.nbufs; i++)
    if (F.mem[i] == start) {
      F.maps--;
      return 0;
    }
  fail_msg("munmap of an unknown address");
  return -1;
}

int __wrap_poll(struct pollfd *fds, nfds_t n, int timeout) {
  (void)timeout;
  assert_int_equal(n, 1);
  assert_int_equal(fds[0].fd, FAKE_FD);
  int ev = peek();
  fds[0].revents = 0;
  if (ev == EV_TIMEOUT || ev == EV_POLL_EINTR || ev == EV_POLLERR)
    F.pos++;
  if (ev == EV_TIMEOUT)
    return 0;
  if (ev == EV_POLL_EINTR) {
    errno = EINTR;
    return -1;
  }
  /* As vb2 does: nothing queued (or not streaming) is an error. */
  fds[0].revents =
      ev == EV_POLLERR || F.qhead == F.qtail || !F.streaming ? POLLERR : POLLIN;
  return 1;
}

static int fake_fail(int e) {
  errno = e;
  return -1;
}

static int fake_s_fmt(struct v4l2_format *f) {
  if (F.sfmt_errno)
    return fake_fail(F.sfmt_errno);
  struct v4l2_pix_format *p = &f->fmt.pix;
  F.req_fourcc = p->pixelformat;
  F.req_w = p->width;
  F.req_h = p->height;
  if (!F.accept_any && !fake_offered(p->pixelformat))
    p->pixelformat = F.fmts[0]; /* drivers fall back to a format they have */
  if (F.fixed_w) {
    p->width = (uint32_t)F.fixed_w;
    p->height = (uint32_t)F.fixed_h;
  }
  uint32_t row = fake_row(p->pixelformat, p->width);
  p->bytesperline = row ? row + F.pad : 0;
  p->sizeimage = row ? p->bytesperline * p->height : p->width * p->height;
  F.fourcc = p->pixelformat;
  F.w = p->width;
  F.h = p->height;
  F.bpl = p->bytesperline;
  F.size = p->sizeimage;
  return 0;
}

static int fake_reqbufs(struct v4l2_requestbuffers *rb) {
  assert_int_equal(rb->memory, V4L2_MEMORY_MMAP);
  fake_free_bufs();
  if (rb->count == 0)
    return 0;
  rb->count = F.raise_bufs              ? F.raise_bufs
              : F.give_bufs < rb->count ? F.give_bufs
                                        : rb->count;
  F.nbufs = rb->count;
  for (unsigned i = 0; i < F.nbufs; i++)
    F.mem[i] = calloc(1, F.size);
  return 0;
}

static int fake_qbuf(struct v4l2_buffer *b) {
  if (b->index >= F.nbufs || F.queued[b->index])
    return fake_fail(EINVAL);
  F.queued[b->index] = 1;
  F.queue[F.qtail++ % 64] = (int)b->index;
  F.qlog[F.nqlog++ % 64] = (int)b->index;
  return 0;
}

static int fake_dqbuf(struct v4l2_buffer *b) {
  int ev = peek();
  if (ev >= EV_DQ_EAGAIN || ev == EV_FRAME)
    F.pos += F.pos < F.nscript;
  if (ev == EV_DQ_EAGAIN || (F.qhead == F.qtail && F.streaming))
    return fake_fail(EAGAIN);
  if (ev == EV_DQ_EIO || !F.streaming)
    return fake_fail(EIO);
  int i = F.queue[F.qhead++ % 64];
  F.queued[i] = 0;
  F.dqlog[F.ndqlog++ % 64] = i;
  memset(b, 0, sizeof *b);
  b->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b->memory = V4L2_MEMORY_MMAP;
  b->index = (uint32_t)i;
  b->sequence = F.dq_count;
  if (F.frame)
    memcpy(F.mem[i], F.frame, F.frame_len < F.size ? F.frame_len : F.size);
  if (F.stamp)
    F.mem[i][0] = (uint8_t)F.dq_count;
  F.dq_count++;
  b->bytesused = ev == EV_SHORT ? F.size / 2 : F.size;
  b->flags = F.ts_flags | (ev == EV_ERRFLAG ? V4L2_BUF_FLAG_ERROR : 0);
  uint64_t t = hc_clock_ns(CLOCK_MONOTONIC) - F.ts_age_ns;
  b->timestamp.tv_sec = (time_t)(t / 1000000000u);
  b->timestamp.tv_usec = (suseconds_t)(t % 1000000000u / 1000u);
  return 0;
}

static int fake_enum_fmt(struct v4l2_fmtdesc *d) {
  if (d->index >= (uint32_t)F.nfmts)
    return fake_fail(EINVAL);
  d->pixelformat = F.fmts[d->index];
  d->flags = F.fmt_flags[d->index];
  return 0;
}

static int fake_querycap(struct v4l2_capability *c) {
  if (F.querycap_errno)
    return fake_fail(F.querycap_errno);
  memset(c, 0, sizeof *c);
  strcpy((char *)c->card, "fake cam");
  c->capabilities = F.caps | V4L2_CAP_DEVICE_CAPS;
  c->device_caps = F.caps;
  return 0;
}

static int fake_g_fmt(struct v4l2_format *f) {
  f->fmt.pix.width = (uint32_t)F.cur_w;
  f->fmt.pix.height = (uint32_t)F.cur_h;
  f->fmt.pix.pixelformat = F.fmts[0];
  return 0;
}

static int fake_parm(unsigned long req, struct v4l2_streamparm *p) {
  if (req == VIDIOC_G_PARM) {
    p->parm.capture.capability = F.parm_caps;
    return 0;
  }
  const struct v4l2_fract *t = &p->parm.capture.timeperframe;
  F.set_fps = (double)t->denominator / t->numerator;
  return 0;
}

static int fake_querybuf(struct v4l2_buffer *b) {
  if (b->index >= F.nbufs)
    return fake_fail(EINVAL);
  b->length = F.size;
  b->m.offset = b->index * 4096;
  return 0;
}

int __wrap_v4l2_ioctl(int fd, unsigned long req, ...) {
  va_list ap;
  va_start(ap, req);
  void *arg = va_arg(ap, void *);
  va_end(ap);
  assert_int_equal(fd, FAKE_FD);
  switch (req) {
  case VIDIOC_QUERYCAP:
    return fake_querycap(arg);
  case VIDIOC_ENUM_FMT:
    return fake_enum_fmt(arg);
  case VIDIOC_G_FMT:
    return fake_g_fmt(arg);
  case VIDIOC_S_FMT:
    return fake_s_fmt(arg);
  case VIDIOC_G_PARM:
  case VIDIOC_S_PARM:
    return fake_parm(req, arg);
  case VIDIOC_REQBUFS:
    return fake_reqbufs(arg);
  case VIDIOC_QUERYBUF:
    return fake_querybuf(arg);
  case VIDIOC_QBUF:
    return fake_qbuf(arg);
  case VIDIOC_DQBUF:
    return fake_dqbuf(arg);
  case VIDIOC_STREAMON:
    F.streaming = 1;
    return 0;
  case VIDIOC_STREAMOFF:
    F.streaming = 0;
    F.streamoff_calls++;
    return 0;
  default:
    return fake_fail(ENOTTY);
  }
}

/* ---- helpers ---- */

static hc_source_options opts(int w, int h) {
  hc_source_options o;
  memset(&o, 0, sizeof o);
  o.width = w;
  o.height = h;
  return o;
}

static hc_source *open_ok(const hc_source_options *o) {
  hc_source *s = NULL;
  hc_status st = hc_source_open_v4l2(&s, "/dev/video7", o);
  if (st != HC_OK)
    fail_msg("open: %s", hc_last_error());
  assert_non_null(s);
  return s;
}

static hc_status open_st(void) {
  hc_source_options o = opts(0, 0);
  hc_source *s = (hc_source *)1;
  hc_status st = hc_source_open_v4l2(&s, "/dev/video7", &o);
  assert_null(s);
  /* A failed open leaves nothing behind. */
  assert_int_equal(F.open_fds, 0);
  assert_int_equal(F.maps, 0);
  return st;
}

static void assert_px(const hc_image *im, int x, int y, int r, int g, int b) {
  const uint8_t *p = hc_image_px(im, x, y);
  if (p[0] != r || p[1] != g || p[2] != b || p[3] != 255)
    fail_msg("pixel (%d,%d) = %d %d %d %d, want %d %d %d 255", x, y, p[0], p[1],
             p[2], p[3], r, g, b);
}

static void assert_closed(void) {
  assert_int_equal(F.open_fds, 0);
  assert_int_equal(F.maps, 0);
  assert_int_equal(F.nbufs, 0); /* REQBUFS 0 gave the buffers back */
  assert_false(F.streaming);
}

static int setup(void **state) {
  (void)state;
  fake_reset();
  return 0;
}

/* ---- tests ---- */

/* A YUYV-only camera: YUYV is asked for and converted with BT.601 limited
 * range in 8-bit fixed point (hwutil.h). Expected values by hand:
 *  Y=16 U=V=128: C = 0, all terms 0 -> black.
 *  Y=235 U=V=128: C = 298*219 = 65262; (65262+128)>>8 = 255 -> white.
 *  Y=81 U=90 V=240 (BT.601 red): C = 19370, D = -38, E = 112;
 *    R = (19370 + 45808 + 128)>>8 = 255; G = (19370 + 3800 - 23296 + 128)
 *    = 2 -> 0; B = 19370 - 19608 + 128 = -110 -> 0.
 *  Y=100 U=150 V=110: C = 25032, D = 22, E = -18;
 *    R = (25032 - 7362 + 128) = 17798 -> 69; G = (25032 - 2200 + 3744 +
 *    128) = 26704 -> 104; B = (25032 + 11352 + 128) = 36512 -> 142
 *    (float formula: 69.05, 103.8, 142.2).
 *  Y=145 U=54 V=34: C = 38442, D = -74, E = -94;
 *    R = 38442 - 38446 + 128 = 124 -> 0; G = 38442 + 7400 + 19552 + 128 =
 *    65522 -> 255; B = 38442 - 38184 + 128 = 386 -> 1. */
static void test_yuyv_only_hand_values(void **state) {
  (void)state;
  static const uint8_t row[16] = {16,  128, 235, 128, 81,  90, 81,  240,
                                  100, 150, 100, 110, 145, 54, 145, 34};
  uint8_t frame[2 * 20];
  F.pad = 4; /* rows 20 bytes apart */
  memset(frame, 0x55, sizeof frame);
  memcpy(frame, row, 16);
  memcpy(frame + 20, row, 16);
  F.frame = frame;
  F.frame_len = sizeof frame;
  hc_source_options o = opts(0, 0);
  hc_source *s = open_ok(&o);
  assert_int_equal(F.req_fourcc, V4L2_PIX_FMT_YUYV);
  assert_int_equal(F.req_w, 8); /* the camera's current size */
  assert_int_equal(F.req_h, 2);
  assert_string_equal(s->spec, "v4l2:/dev/video7");
  hc_image im = {0};
  uint64_t ts;
  int eof = 1;
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
  assert_false(eof);
  assert_int_equal(im.width, 8);
  assert_int_equal(im.height, 2);
  assert_int_equal(im.channels, 4);
  for (int y = 0; y < 2; y++) {
    assert_px(&im, 0, y, 0, 0, 0);
    assert_px(&im, 1, y, 255, 255, 255);
    assert_px(&im, 2, y, 255, 0, 0);
    assert_px(&im, 3, y, 255, 0, 0);
    assert_px(&im, 4, y, 69, 104, 142);
    assert_px(&im, 5, y, 69, 104, 142);
    assert_px(&im, 6, y, 0, 255, 1);
    assert_px(&im, 7, y, 0, 255, 1);
  }
  hc_image_release(&im);
  hc_source_close(s);
  assert_closed();
}

/* Odd width: the last pair carries one pixel. Y=126 U=V=128: C = 32780;
 * (32780+128)>>8 = 128 -> grey 128. */
static void test_yuyv_odd_width(void **state) {
  (void)state;
  static const uint8_t frame[8] = {16, 128, 235, 128, 126, 128, 200, 128};
  F.cur_w = 3;
  F.cur_h = 1;
  F.frame = frame;
  F.frame_len = sizeof frame;
  hc_source_options o = opts(0, 0);
  hc_source *s = open_ok(&o);
  hc_image im = {0};
  uint64_t ts;
  int eof;
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
  assert_int_equal(im.width, 3);
  assert_px(&im, 0, 0, 0, 0, 0);
  assert_px(&im, 1, 0, 255, 255, 255);
  assert_px(&im, 2, 0, 128, 128, 128);
  hc_image_release(&im);
  hc_source_close(s);
}

static int float_chan(double v) {
  return v < 0 ? 0 : (v > 255 ? 255 : (int)lround(v));
}

/* Seeded YUYV frame, 37x23: the fixed-point conversion stays within 1 of
 * the BT.601 float formula (its coefficients are rounded to 1/256). */
static void test_yuyv_random_vs_float(void **state) {
  (void)state;
  enum { W = 37, H = 23, BPL = (W + 1) / 2 * 4 + 6 };
  static uint8_t frame[BPL * H];
  uint32_t seed = 1234;
  for (size_t i = 0; i < sizeof frame; i++)
    frame[i] = (uint8_t)tu_randi(&seed, 16, i % 2 ? 240 : 235);
  F.cur_w = W;
  F.cur_h = H;
  F.pad = 6;
  F.frame = frame;
  F.frame_len = sizeof frame;
  hc_source_options o = opts(0, 0);
  hc_source *s = open_ok(&o);
  hc_image im = {0};
  uint64_t ts;
  int eof;
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      const uint8_t *q = frame + y * BPL + x / 2 * 4;
      double c = 1.164 * (q[x % 2 ? 2 : 0] - 16), d = q[1] - 128.0,
             e = q[3] - 128.0;
      int want[3] = {float_chan(c + 1.596 * e),
                     float_chan(c - 0.391 * d - 0.813 * e),
                     float_chan(c + 2.018 * d)};
      const uint8_t *p = hc_image_px(&im, x, y);
      for (int k = 0; k < 3; k++)
        if (abs(p[k] - want[k]) > 1)
          fail_msg("(%d,%d)[%d] = %d, float formula %d", x, y, k, p[k],
                   want[k]);
      assert_int_equal(p[3], 255);
    }
  hc_image_release(&im);
  hc_source_close(s);
}

typedef struct {
  uint32_t fmts[4], flags[4];
  int n, accept_any;
  uint32_t want; /* 0: the open must fail */
} nego_case;

#define EMU V4L2_FMT_FLAG_EMULATED
static void test_negotiation_preference(void **state) {
  (void)state;
  const nego_case cases[] = {
      {{V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_BGR24,
        V4L2_PIX_FMT_RGB24},
       {0},
       4,
       0,
       V4L2_PIX_FMT_RGB24},
      {{V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_BGR24},
       {0},
       3,
       0,
       V4L2_PIX_FMT_BGR24},
      {{V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV}, {0}, 2, 0, V4L2_PIX_FMT_YUYV},
      /* libv4l2's emulated RGB loses to native YUYV (one pass here). */
      {{V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_RGB24, V4L2_PIX_FMT_BGR24},
       {0, EMU, EMU},
       3,
       1,
       V4L2_PIX_FMT_YUYV},
      /* MJPEG camera: libv4l2's RGB24 is taken. */
      {{V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_RGB24},
       {0, EMU},
       2,
       1,
       V4L2_PIX_FMT_RGB24},
      /* MJPEG only, listed without emulation but converted: RGB24. */
      {{V4L2_PIX_FMT_MJPEG}, {0}, 1, 1, V4L2_PIX_FMT_RGB24},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    fake_reset();
    memcpy(F.fmts, cases[i].fmts, sizeof cases[i].fmts);
    memcpy(F.fmt_flags, cases[i].flags, sizeof cases[i].flags);
    F.nfmts = cases[i].n;
    F.accept_any = cases[i].accept_any;
    hc_source_options o = opts(0, 0);
    hc_source *s = open_ok(&o);
    if (F.req_fourcc != cases[i].want || F.fourcc != cases[i].want)
      fail_msg("case %zu: asked for %.4s", i, (const char *)&F.req_fourcc);
    hc_source_close(s);
    assert_closed();
  }
}

/* MJPEG-only camera whose driver keeps MJPEG (no libv4l2 conversion): the
 * open fails naming both formats; a camera with nothing usable fails
 * listing what it offers. */
static void test_negotiation_failures(void **state) {
  (void)state;
  F.fmts[0] = V4L2_PIX_FMT_MJPEG;
  assert_int_equal(open_st(), HC_E_UNSUPPORTED);
  assert_non_null(strstr(hc_last_error(), "/dev/video7"));
  assert_non_null(strstr(hc_last_error(), "MJPG"));
  assert_non_null(strstr(hc_last_error(), "RGB3"));
  fake_reset();
  F.fmts[0] = V4L2_PIX_FMT_NV12;
  F.fmts[1] = V4L2_PIX_FMT_GREY;
  F.nfmts = 2;
  assert_int_equal(open_st(), HC_E_UNSUPPORTED);
  assert_non_null(strstr(hc_last_error(), "NV12 GREY"));
  fake_reset();
  F.nfmts = 0;
  assert_int_equal(open_st(), HC_E_UNSUPPORTED);
}

/* RGB24 and BGR24 at 37x23 with 5 bytes of row padding: exact copies. */
static void test_rgb_layouts_padded(void **state) {
  (void)state;
  enum { W = 37, H = 23, BPL = W * 3 + 5 };
  static uint8_t frame[BPL * H];
  const uint32_t fourccs[2] = {V4L2_PIX_FMT_RGB24, V4L2_PIX_FMT_BGR24};
  for (int k = 0; k < 2; k++) {
    fake_reset();
    uint32_t seed = 99u + (uint32_t)k;
    for (size_t i = 0; i < sizeof frame; i++)
      frame[i] = (uint8_t)tu_rand(&seed);
    F.fmts[0] = fourccs[k];
    F.cur_w = W;
    F.cur_h = H;
    F.pad = 5;
    F.frame = frame;
    F.frame_len = sizeof frame;
    hc_source_options o = opts(0, 0);
    hc_source *s = open_ok(&o);
    hc_image im = {0};
    uint64_t ts;
    int eof;
    assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
    for (int y = 0; y < H; y++)
      for (int x = 0; x < W; x++) {
        const uint8_t *q = frame + y * BPL + x * 3;
        if (k == 0)
          assert_px(&im, x, y, q[0], q[1], q[2]);
        else
          assert_px(&im, x, y, q[2], q[1], q[0]);
      }
    hc_image_release(&im);
    hc_source_close(s);
  }
}

/* Four buffers are queued 0..3 before STREAMON; frames come back in queue
 * order and each buffer is queued again after its conversion. */
static void test_buffer_order(void **state) {
  (void)state;
  F.fmts[0] = V4L2_PIX_FMT_RGB24;
  F.stamp = 1;
  hc_source_options o = opts(0, 0);
  hc_source *s = open_ok(&o);
  assert_true(F.streaming);
  assert_int_equal(F.nqlog, 4);
  for (int i = 0; i < 4; i++)
    assert_int_equal(F.qlog[i], i);
  hc_image im = {0};
  for (int n = 0; n < 10; n++) {
    uint64_t ts;
    int eof;
    assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
    assert_int_equal(hc_image_px(&im, 0, 0)[0], n); /* frame n's stamp */
    assert_int_equal(F.dqlog[n], n % 4);
    assert_int_equal(F.qlog[4 + n], n % 4); /* requeued at once */
  }
  uint8_t *kept = im.data;
  uint64_t ts;
  int eof;
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
  assert_ptr_equal(im.data, kept); /* right shape: reused */
  hc_image_release(&im);
  hc_source_close(s);
  assert_int_equal(F.streamoff_calls, 1);
  assert_closed();
}

/* Opens the fake, reads `frames` frames and checks that they came from
 * the driver's `nbufs` buffers in turn. */
static void reads_in_turn(int frames, unsigned nbufs) {
  hc_source_options o = opts(0, 0);
  hc_source *s = open_ok(&o);
  hc_image im = {0};
  for (int n = 0; n < frames; n++) {
    uint64_t ts;
    int eof;
    assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
    assert_int_equal(F.dqlog[n], n % (int)nbufs);
  }
  hc_image_release(&im);
  hc_source_close(s);
}

/* A driver with memory for 3 buffers works with 3; one is too few; one
 * that raises the 4 asked (a driver's minimum) to 6 was refused as "need
 * 2 to 4", and all 6 are used now. */
static void test_buffer_counts(void **state) {
  (void)state;
  F.give_bufs = 3;
  reads_in_turn(5, 3);
  fake_reset();
  F.give_bufs = 1;
  assert_int_equal(open_st(), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "1 buffers"));
  fake_reset();
  F.raise_bufs = 6;
  reads_in_turn(8, 6);
}

/* EINTR from poll and EAGAIN from DQBUF are retried; a frame flagged
 * V4L2_BUF_FLAG_ERROR and a short frame are given back and skipped. */
static void test_retries_and_bad_frames(void **state) {
  (void)state;
  F.fmts[0] = V4L2_PIX_FMT_RGB24;
  F.stamp = 1;
  const int script[] = {EV_POLL_EINTR, EV_DQ_EAGAIN, EV_ERRFLAG, EV_SHORT};
  memcpy(F.script, script, sizeof script);
  F.nscript = 4;
  hc_source_options o = opts(0, 0);
  hc_source *s = open_ok(&o);
  hc_image im = {0};
  uint64_t ts;
  int eof;
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
  assert_int_equal(F.ndqlog, 3); /* flagged, short, good */
  assert_int_equal(hc_image_px(&im, 0, 0)[0], 2);
  assert_int_equal(F.nqlog, 4 + 3); /* all three requeued */
  assert_int_equal(F.qlog[4], 0);
  assert_int_equal(F.qlog[5], 1);
  assert_int_equal(F.qlog[6], 2);
  hc_image_release(&im);
  hc_source_close(s);
  assert_closed();
}

static void test_open_errors(void **state) {
  (void)state;
  F.open_errno = ENOENT;
  assert_int_equal(open_st(), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "/dev/video7"));
  assert_non_null(strstr(hc_last_error(), strerror(ENOENT)));

  fake_reset();
  F.querycap_errno = ENOTTY;
  assert_int_equal(open_st(), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "VIDIOC_QUERYCAP"));

  fake_reset();
  F.caps = V4L2_CAP_VIDEO_OUTPUT | V4L2_CAP_STREAMING;
  assert_int_equal(open_st(), HC_E_UNSUPPORTED);
  assert_non_null(strstr(hc_last_error(), "not a video capture device"));

  fake_reset();
  F.caps = V4L2_CAP_VIDEO_CAPTURE_MPLANE | V4L2_CAP_STREAMING;
  assert_int_equal(open_st(), HC_E_UNSUPPORTED);
  assert_non_null(strstr(hc_last_error(), "multi-planar"));

  fake_reset();
  F.caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_READWRITE;
  assert_int_equal(open_st(), HC_E_UNSUPPORTED);
  assert_non_null(strstr(hc_last_error(), "streaming"));

  fake_reset();
  F.sfmt_errno = EBUSY;
  assert_int_equal(open_st(), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "VIDIOC_S_FMT"));
  assert_non_null(strstr(hc_last_error(), strerror(EBUSY)));
}

static void test_stream_errors(void **state) {
  (void)state;
  const struct {
    int ev;
    const char *msg;
  } cases[] = {{EV_DQ_EIO, "VIDIOC_DQBUF"},
               {EV_TIMEOUT, "no frame within"},
               {EV_POLLERR, "poll reports an error"}};
  for (size_t i = 0; i < 3; i++) {
    fake_reset();
    F.script[0] = cases[i].ev;
    F.nscript = 1;
    hc_source_options o = opts(0, 0);
    hc_source *s = open_ok(&o);
    hc_image im = {0};
    uint64_t ts;
    int eof;
    assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_E_IO);
    assert_non_null(strstr(hc_last_error(), cases[i].msg));
    assert_non_null(strstr(hc_last_error(), "/dev/video7"));
    /* The source goes on after a failure. */
    assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
    hc_image_release(&im);
    hc_source_close(s);
    assert_closed();
  }
}

/* Frames that all arrive short end in a timeout that says so: it read
 * "camera stalled or trigger stopped" while the camera streamed. */
static void test_timeout_names_bad_frames(void **state) {
  (void)state;
  const int script[] = {EV_SHORT, EV_SHORT, EV_TIMEOUT};
  memcpy(F.script, script, sizeof script);
  F.nscript = 3;
  hc_source_options o = opts(0, 0);
  hc_source *s = open_ok(&o);
  hc_image im = {0};
  uint64_t ts;
  int eof;
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "no usable frame"));
  assert_non_null(strstr(hc_last_error(), "2 arrived short"));
  /* A good frame clears the count: the next timeout is a plain one. */
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
  F.script[F.nscript++] = EV_TIMEOUT;
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "camera stalled"));
  hc_image_release(&im);
  hc_source_close(s);
  assert_closed();
}

/* Monotonic driver stamps come back as CLOCK_REALTIME: a frame stamped 3 s
 * ago on the monotonic clock is 3 s before the realtime now. Without a
 * usable stamp the arrival time is used. */
static void test_timestamps(void **state) {
  (void)state;
  const uint64_t age = 3000000000u, slack = 100000000u;
  F.ts_age_ns = age;
  hc_source_options o = opts(0, 0);
  hc_source *s = open_ok(&o);
  hc_image im = {0};
  uint64_t ts;
  int eof;
  uint64_t before = hc_clock_ns(CLOCK_REALTIME);
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
  uint64_t after = hc_clock_ns(CLOCK_REALTIME);
  assert_true(ts + slack >= before - age);
  assert_true(ts <= after - age + slack);
  F.ts_flags = V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN;
  before = hc_clock_ns(CLOCK_REALTIME);
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
  after = hc_clock_ns(CLOCK_REALTIME);
  assert_true(ts >= before && ts <= after);
  hc_image_release(&im);
  hc_source_close(s);
}

/* The requested size goes to S_FMT; the driver's answer wins. The frame
 * rate is set where the driver allows it. */
static void test_size_and_fps(void **state) {
  (void)state;
  F.fixed_w = 6;
  F.fixed_h = 4;
  F.parm_caps = V4L2_CAP_TIMEPERFRAME;
  hc_source_options o = opts(640, 480);
  o.fps = 30;
  hc_source *s = open_ok(&o);
  assert_int_equal(F.req_w, 640);
  assert_int_equal(F.req_h, 480);
  assert_true(fabs(F.set_fps - 30.0) < 1e-9);
  hc_image im = {0};
  uint64_t ts;
  int eof;
  assert_int_equal(hc_source_next(s, &im, &ts, &eof), HC_OK);
  assert_int_equal(im.width, 6);
  assert_int_equal(im.height, 4);
  hc_image_release(&im);
  hc_source_close(s);
  fake_reset();
  o.fps = 25; /* no TIMEPERFRAME: a warning, not an error */
  s = open_ok(&o);
  assert_true(F.set_fps == 0);
  hc_source_close(s);
}

static void test_bad_arguments(void **state) {
  (void)state;
  hc_source *s = NULL;
  hc_source_options o = opts(0, 0);
  assert_int_equal(hc_source_open_v4l2(&s, "", &o), HC_E_INVAL);
  assert_int_equal(hc_source_open_v4l2(&s, NULL, &o), HC_E_INVAL);
  o.masks = 1;
  assert_int_equal(hc_source_open_v4l2(&s, "/dev/video0", &o), HC_E_INVAL);
  o = opts(-1, 10);
  assert_int_equal(hc_source_open_v4l2(&s, "/dev/video0", &o), HC_E_INVAL);
  assert_null(s);
  assert_int_equal(F.open_fds, 0);
}

int main(void) {
  hc_log_set_level(HC_LOG_ERROR);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test_setup(test_yuyv_only_hand_values, setup),
      cmocka_unit_test_setup(test_yuyv_odd_width, setup),
      cmocka_unit_test_setup(test_yuyv_random_vs_float, setup),
      cmocka_unit_test_setup(test_negotiation_preference, setup),
      cmocka_unit_test_setup(test_negotiation_failures, setup),
      cmocka_unit_test_setup(test_rgb_layouts_padded, setup),
      cmocka_unit_test_setup(test_buffer_order, setup),
      cmocka_unit_test_setup(test_buffer_counts, setup),
      cmocka_unit_test_setup(test_retries_and_bad_frames, setup),
      cmocka_unit_test_setup(test_open_errors, setup),
      cmocka_unit_test_setup(test_stream_errors, setup),
      cmocka_unit_test_setup(test_timeout_names_bad_frames, setup),
      cmocka_unit_test_setup(test_timestamps, setup),
      cmocka_unit_test_setup(test_size_and_fps, setup),
      cmocka_unit_test_setup(test_bad_arguments, setup),
  };
  int r = cmocka_run_group_tests(tests, NULL, NULL);
  fake_free_bufs();
  return r;
}
