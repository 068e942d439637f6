/* V4L2 frame source through libv4l2: capability checks, format negotiation,
 * mmap streaming with poll and timeouts, conversion to RGBA.
 *
 * Format preference: native RGB24/BGR24 (one copy), then YUYV (converted
 * here in one pass), then RGB24 that libv4l2 converts itself from whatever
 * the camera sends (MJPEG, Bayer, YUV 4:2:0), since that costs libv4l2's
 * decode plus our copy. */
#include "source.h"

#include <errno.h>
#include <math.h>
#include <fcntl.h>
#include <libv4l2.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "../core/log.h"
#include "hwutil.h"

#define V4L2_WANT_BUFFERS 4
#define V4L2_MIN_BUFFERS 2
#define V4L2_MAX_FORMATS 64

typedef struct {
  void *start;
  size_t length;
} v4l2_map;

typedef struct {
  int fd;
  char dev[200];
  uint32_t fourcc;
  hc_pixlayout layout;
  int width, height;
  size_t stride, min_bytes;
  v4l2_map bufs[VIDEO_MAX_FRAME]; /* REQBUFS may raise the count asked */
  unsigned nbufs;
  int streaming;
  uint64_t frames, bad_frames;
  uint64_t bad_waiting; /* bad frames since the last good one */
} v4l2_src;

static const hc_source_ops v4l2_ops;

/* Retries ioctls interrupted by a signal. */
static int v4l2_xioctl(int fd, unsigned long req, void *arg) {
  int r;
  do
    r = v4l2_ioctl(fd, req, arg);
  while (r < 0 && errno == EINTR);
  return r;
}

static void v4l2_fourcc_str(uint32_t f, char out[5]) {
  for (int i = 0; i < 4; i++) {
    char c = (char)((f >> (8 * i)) & 0xff);
    out[i] = c >= 32 && c < 127 ? c : '?';
  }
  out[4] = 0;
}

static hc_status v4l2_err(const v4l2_src *v, const char *what) {
  return hc_fail(HC_E_IO, "%s: %s: %s", v->dev, what, strerror(errno));
}

static hc_status v4l2_check_caps(v4l2_src *v) {
  struct v4l2_capability cap;
  memset(&cap, 0, sizeof cap);
  if (v4l2_xioctl(v->fd, VIDIOC_QUERYCAP, &cap) < 0)
    return hc_fail(HC_E_IO, "%s: VIDIOC_QUERYCAP: %s (not a V4L2 device?)",
                   v->dev, strerror(errno));
  /* device_caps describe this node; capabilities the whole device. */
  uint32_t caps = cap.capabilities & V4L2_CAP_DEVICE_CAPS ? cap.device_caps
                                                          : cap.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE))
    return hc_fail(HC_E_UNSUPPORTED, "%s (%.32s): not a video capture device%s",
                   v->dev, (const char *)cap.card,
                   caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE
                       ? " (multi-planar only; use libcamera:)"
                       : "");
  if (!(caps & V4L2_CAP_STREAMING))
    return hc_fail(HC_E_UNSUPPORTED, "%s (%.32s): no streaming I/O", v->dev,
                   (const char *)cap.card);
  return HC_OK;
}

/* Lower is better; -1: unusable. */
static int v4l2_rank(const struct v4l2_fmtdesc *d) {
  int emulated = (d->flags & V4L2_FMT_FLAG_EMULATED) != 0;
  switch (d->pixelformat) {
  case V4L2_PIX_FMT_RGB24:
    return emulated ? 3 : 0;
  case V4L2_PIX_FMT_BGR24:
    return emulated ? 4 : 1;
  case V4L2_PIX_FMT_YUYV:
    return emulated ? 5 : 2;
  case V4L2_PIX_FMT_MJPEG:
  case V4L2_PIX_FMT_JPEG:
    return 6; /* asked for as RGB24: libv4l2 decodes it */
  default:
    return -1;
  }
}

/* Picks the pixel format to ask S_FMT for. */
static hc_status v4l2_choose_format(v4l2_src *v, uint32_t *want) {
  int best = -1;
  char offered[V4L2_MAX_FORMATS * 5 + 1] = "";
  for (unsigned i = 0; i < V4L2_MAX_FORMATS; i++) {
    struct v4l2_fmtdesc d;
    memset(&d, 0, sizeof d);
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (v4l2_xioctl(v->fd, VIDIOC_ENUM_FMT, &d) < 0)
      break; /* EINVAL ends the list */
    char name[5];
    v4l2_fourcc_str(d.pixelformat, name);
    strcat(offered, " ");
    strcat(offered, name);
    int r = v4l2_rank(&d);
    if (r >= 0 && (best < 0 || r < best)) {
      best = r;
      *want = r == 6 ? V4L2_PIX_FMT_RGB24 : d.pixelformat;
    }
  }
  if (best < 0)
    return hc_fail(HC_E_UNSUPPORTED,
                   "%s: no usable pixel format (offers:%s; want RGB24, "
                   "BGR24, YUYV or MJPEG)",
                   v->dev, offered[0] ? offered : " none");
  return HC_OK;
}

static int v4l2_layout(uint32_t fourcc, hc_pixlayout *l) {
  switch (fourcc) {
  case V4L2_PIX_FMT_RGB24:
    *l = HC_PIX_RGB24;
    return 1;
  case V4L2_PIX_FMT_BGR24:
    *l = HC_PIX_BGR24;
    return 1;
  case V4L2_PIX_FMT_YUYV:
    *l = HC_PIX_YUYV;
    return 1;
  default:
    return 0;
  }
}

/* The driver may change what S_FMT asked for: take any format and size we
 * can convert, and refuse the rest by name. */
static hc_status v4l2_accept_format(v4l2_src *v, const struct v4l2_format *f,
                                    uint32_t want) {
  const struct v4l2_pix_format *p = &f->fmt.pix;
  char got[5], asked[5];
  v4l2_fourcc_str(p->pixelformat, got);
  v4l2_fourcc_str(want, asked);
  if (!v4l2_layout(p->pixelformat, &v->layout))
    return hc_fail(HC_E_UNSUPPORTED,
                   "%s: asked for %s, the driver set %s, which cannot be "
                   "converted (is libv4l2's conversion disabled?)",
                   v->dev, asked, got);
  if (p->width == 0 || p->height == 0 || p->width > HC_IMAGE_MAX_SIDE ||
      p->height > HC_IMAGE_MAX_SIDE)
    return hc_fail(HC_E_FORMAT, "%s: driver gave an absurd size %ux%u", v->dev,
                   p->width, p->height);
  v->fourcc = p->pixelformat;
  v->width = (int)p->width;
  v->height = (int)p->height;
  size_t row = hc_pix_row_bytes(v->layout, v->width);
  v->stride = p->bytesperline ? p->bytesperline : row;
  if (v->stride < row)
    return hc_fail(HC_E_FORMAT, "%s: %s rows of %zu bytes for width %d", v->dev,
                   got, v->stride, v->width);
  v->min_bytes = hc_pix_frame_bytes(v->layout, v->width, v->height, v->stride);
  return HC_OK;
}

static hc_status v4l2_set_format(v4l2_src *v, const hc_source_options *opt) {
  uint32_t want = 0;
  HC_TRY(v4l2_choose_format(v, &want));
  struct v4l2_format f;
  memset(&f, 0, sizeof f);
  f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (v4l2_xioctl(v->fd, VIDIOC_G_FMT, &f) < 0)
    return v4l2_err(v, "VIDIOC_G_FMT");
  if (opt->width > 0 && opt->height > 0) {
    f.fmt.pix.width = (uint32_t)opt->width;
    f.fmt.pix.height = (uint32_t)opt->height;
  }
  f.fmt.pix.pixelformat = want;
  f.fmt.pix.field = V4L2_FIELD_NONE;
  f.fmt.pix.bytesperline = 0; /* let the driver choose the stride */
  f.fmt.pix.sizeimage = 0;
  if (v4l2_xioctl(v->fd, VIDIOC_S_FMT, &f) < 0)
    return v4l2_err(v, "VIDIOC_S_FMT");
  HC_TRY(v4l2_accept_format(v, &f, want));
  if (opt->width > 0 && (v->width != opt->width || v->height != opt->height))
    hc_info("%s: asked for %dx%d, camera gives %dx%d", v->dev, opt->width,
            opt->height, v->width, v->height);
  return HC_OK;
}

/* Frame rate is a request: cameras on an external trigger ignore it. */
static void v4l2_set_fps(v4l2_src *v, double fps) {
  if (fps <= 0)
    return;
  struct v4l2_streamparm p;
  memset(&p, 0, sizeof p);
  p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (v4l2_xioctl(v->fd, VIDIOC_G_PARM, &p) < 0 ||
      !(p.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
    hc_warn("%s: frame rate cannot be set; it stays the camera's", v->dev);
    return;
  }
  p.parm.capture.timeperframe.numerator = 1000;
  p.parm.capture.timeperframe.denominator = (uint32_t)(fps * 1000.0 + 0.5);
  if (v4l2_xioctl(v->fd, VIDIOC_S_PARM, &p) < 0) {
    hc_warn("%s: VIDIOC_S_PARM %.3g fps: %s", v->dev, fps, strerror(errno));
    return;
  }
  /* The driver answers with the rate it grants (a UVC camera may give 5
   * fps in YUYV at 1080p for 30 asked): say so when it is not the one
   * asked for. */
  const struct v4l2_fract *t = &p.parm.capture.timeperframe;
  double got = t->numerator ? (double)t->denominator / t->numerator : 0;
  if (got > 0 && fabs(got - fps) > 0.01 * fps)
    hc_warn("%s: asked for %.3g fps, the camera gives %.3g", v->dev, fps, got);
}

static hc_status v4l2_queue(v4l2_src *v, unsigned index) {
  struct v4l2_buffer b;
  memset(&b, 0, sizeof b);
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  b.index = index;
  if (v4l2_xioctl(v->fd, VIDIOC_QBUF, &b) < 0)
    return v4l2_err(v, "VIDIOC_QBUF");
  return HC_OK;
}

static hc_status v4l2_map_buffers(v4l2_src *v) {
  struct v4l2_requestbuffers rb;
  memset(&rb, 0, sizeof rb);
  rb.count = V4L2_WANT_BUFFERS;
  rb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  rb.memory = V4L2_MEMORY_MMAP;
  if (v4l2_xioctl(v->fd, VIDIOC_REQBUFS, &rb) < 0)
    return v4l2_err(v, "VIDIOC_REQBUFS (mmap)");
  if (rb.count < V4L2_MIN_BUFFERS || rb.count > VIDEO_MAX_FRAME)
    return hc_fail(HC_E_IO, "%s: driver gave %u buffers (need %d to %d)",
                   v->dev, rb.count, V4L2_MIN_BUFFERS, VIDEO_MAX_FRAME);
  for (unsigned i = 0; i < rb.count; i++) {
    struct v4l2_buffer b;
    memset(&b, 0, sizeof b);
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (v4l2_xioctl(v->fd, VIDIOC_QUERYBUF, &b) < 0)
      return v4l2_err(v, "VIDIOC_QUERYBUF");
    if (b.length < v->min_bytes)
      return hc_fail(HC_E_IO, "%s: buffer of %u bytes for frames of %zu",
                     v->dev, b.length, v->min_bytes);
    void *m = v4l2_mmap(NULL, b.length, PROT_READ | PROT_WRITE, MAP_SHARED,
                        v->fd, b.m.offset);
    if (m == MAP_FAILED)
      return v4l2_err(v, "mmap of a capture buffer");
    v->bufs[i].start = m;
    v->bufs[i].length = b.length;
    v->nbufs = i + 1;
  }
  return HC_OK;
}

static hc_status v4l2_start(v4l2_src *v) {
  HC_TRY(v4l2_map_buffers(v));
  for (unsigned i = 0; i < v->nbufs; i++)
    HC_TRY(v4l2_queue(v, i));
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (v4l2_xioctl(v->fd, VIDIOC_STREAMON, &type) < 0)
    return v4l2_err(v, "VIDIOC_STREAMON");
  v->streaming = 1;
  return HC_OK;
}

/* Undoes whatever of open succeeded; safe on a partly opened source. */
static void v4l2_free(v4l2_src *v) {
  if (!v)
    return;
  if (v->streaming) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    v4l2_xioctl(v->fd, VIDIOC_STREAMOFF, &type);
  }
  for (unsigned i = 0; i < v->nbufs; i++)
    v4l2_munmap(v->bufs[i].start, v->bufs[i].length);
  if (v->nbufs) { /* give the driver's buffers back */
    struct v4l2_requestbuffers rb;
    memset(&rb, 0, sizeof rb);
    rb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    rb.memory = V4L2_MEMORY_MMAP;
    v4l2_xioctl(v->fd, VIDIOC_REQBUFS, &rb);
  }
  if (v->fd >= 0)
    v4l2_close(v->fd);
  free(v);
}

/* Waits until a buffer can be dequeued or the deadline (monotonic ns). */
static hc_status v4l2_wait(v4l2_src *v, uint64_t deadline) {
  for (;;) {
    uint64_t now = hc_clock_ns(CLOCK_MONOTONIC);
    if (now >= deadline)
      break;
    struct pollfd pfd = {.fd = v->fd, .events = POLLIN};
    int ms = (int)((deadline - now + 999999) / 1000000);
    int r = poll(&pfd, 1, ms);
    if (r < 0 && errno == EINTR)
      continue;
    if (r < 0)
      return v4l2_err(v, "poll");
    if (r == 0)
      break;
    if (pfd.revents & (POLLERR | POLLHUP | POLLNVAL))
      return hc_fail(HC_E_IO, "%s: poll reports an error (device gone?)",
                     v->dev);
    if (pfd.revents & POLLIN)
      return HC_OK;
  }
  if (v->bad_waiting) /* frames came, but none that could be used */
    return hc_fail(HC_E_IO,
                   "%s: no usable frame within %d ms: %llu arrived short "
                   "or flagged as errors (size or format not the camera's?)",
                   v->dev, hc_capture_frame_timeout_ms(),
                   (unsigned long long)v->bad_waiting);
  return hc_fail(HC_E_IO,
                 "%s: no frame within %d ms (camera stalled or "
                 "trigger stopped)",
                 v->dev, hc_capture_frame_timeout_ms());
}

static uint64_t v4l2_timestamp(const struct v4l2_buffer *b) {
  uint64_t t = (uint64_t)b->timestamp.tv_sec * 1000000000u +
               (uint64_t)b->timestamp.tv_usec * 1000u;
  if ((b->flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) ==
          V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC &&
      t)
    return hc_mono_to_realtime_ns(t);
  return hc_clock_ns(CLOCK_REALTIME); /* no usable stamp: arrival time */
}

/* A dequeued buffer is usable unless flagged or short. */
static int v4l2_frame_ok(const v4l2_src *v, const struct v4l2_buffer *b) {
  return !(b->flags & V4L2_BUF_FLAG_ERROR) && b->bytesused >= v->min_bytes;
}

static hc_status v4l2_next(hc_source *s, hc_image *img, uint64_t *ts_ns,
                           int *eof) {
  v4l2_src *v = s->impl;
  *eof = 0;
  uint64_t deadline = hc_clock_ns(CLOCK_MONOTONIC) +
                      (uint64_t)hc_capture_frame_timeout_ms() * 1000000u;
  for (;;) {
    HC_TRY(v4l2_wait(v, deadline));
    struct v4l2_buffer b;
    memset(&b, 0, sizeof b);
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (v4l2_xioctl(v->fd, VIDIOC_DQBUF, &b) < 0) {
      if (errno == EAGAIN) /* woken without a frame: wait again */
        continue;
      return v4l2_err(v, "VIDIOC_DQBUF");
    }
    if (b.index >= v->nbufs)
      return hc_fail(HC_E_IO, "%s: driver returned buffer %u of %u", v->dev,
                     b.index, v->nbufs);
    if (!v4l2_frame_ok(v, &b)) {
      /* Corrupt or short frame: give it back and wait for the next. */
      v->bad_frames++;
      v->bad_waiting++;
      hc_debug("%s: dropped a bad frame (%u bytes, flags %#x)", v->dev,
               b.bytesused, b.flags);
      HC_TRY(v4l2_queue(v, b.index));
      continue;
    }
    hc_status st = hc_image_ensure(img, v->width, v->height, 4);
    if (st == HC_OK)
      st = hc_pix_to_rgba(v->layout, v->bufs[b.index].start, v->stride,
                          b.bytesused, img);
    *ts_ns = v4l2_timestamp(&b);
    hc_status q = v4l2_queue(v, b.index);
    v->frames++;
    v->bad_waiting = 0;
    return st != HC_OK ? st : q;
  }
}

static void v4l2_close_source(hc_source *s) {
  if (!s)
    return;
  v4l2_src *v = s->impl;
  if (v && v->bad_frames)
    hc_info("%s: %llu frames, %llu dropped as bad", v->dev,
            (unsigned long long)v->frames, (unsigned long long)v->bad_frames);
  v4l2_free(v);
  free(s);
}

static const hc_source_ops v4l2_ops = {
    .next = v4l2_next, .plate = NULL, .close = v4l2_close_source};

static hc_status v4l2_setup(v4l2_src *v, const hc_source_options *opt) {
  /* Non-blocking: DQBUF must never sleep past the poll's timeout. */
  v->fd = v4l2_open(v->dev, O_RDWR | O_NONBLOCK);
  if (v->fd < 0)
    return hc_fail(HC_E_IO, "%s: cannot open: %s", v->dev, strerror(errno));
  HC_TRY(v4l2_check_caps(v));
  HC_TRY(v4l2_set_format(v, opt));
  v4l2_set_fps(v, opt->fps);
  return v4l2_start(v);
}

hc_status hc_source_open_v4l2(hc_source **out, const char *device,
                              const hc_source_options *opt) {
  *out = NULL;
  if (!device || !device[0] || strlen(device) >= sizeof((v4l2_src *)0)->dev)
    return hc_fail(HC_E_INVAL, "v4l2: bad device path");
  if (!opt || opt->masks)
    return hc_fail(HC_E_INVAL,
                   "%s: a camera gives colour frames "
                   "(--passthrough needs a replay source)",
                   device);
  if (opt->width < 0 || opt->height < 0 || opt->width > HC_IMAGE_MAX_SIDE ||
      opt->height > HC_IMAGE_MAX_SIDE)
    return hc_fail(HC_E_INVAL, "%s: bad size %dx%d", device, opt->width,
                   opt->height);
  v4l2_src *v = calloc(1, sizeof *v);
  hc_source *s = calloc(1, sizeof *s);
  if (!v || !s) {
    free(v);
    free(s);
    return hc_fail(HC_E_NOMEM, "%s: source", device);
  }
  v->fd = -1;
  snprintf(v->dev, sizeof v->dev, "%s", device);
  hc_status st = v4l2_setup(v, opt);
  if (st != HC_OK) {
    v4l2_free(v);
    free(s);
    return st;
  }
  char fmt[5];
  v4l2_fourcc_str(v->fourcc, fmt);
  hc_info("%s: %dx%d %s, %u buffers", v->dev, v->width, v->height, fmt,
          v->nbufs);
  s->ops = &v4l2_ops;
  s->impl = v;
  snprintf(s->spec, sizeof s->spec, "v4l2:%s", device);
  *out = s;
  return HC_OK;
}
