/* libcamera frame source on top of the C++ shim (src/shim/libcamera_shim.h).
 *
 * The shim calls lc_on_complete on libcamera's thread for each completed
 * request; it only appends the frame to a bounded queue under a mutex and
 * signals. next() takes frames in completion order on the caller's thread,
 * converts them to RGBA and gives each request back to the camera. The
 * queue holds at most one entry per request, so it never overflows. */
#include "source.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../core/log.h"
#include "../shim/libcamera_shim.h"
#include "hwutil.h"

#define LC_MAX_REQUESTS 16

typedef struct {
  pthread_mutex_t mu;
  pthread_cond_t cv; /* on CLOCK_MONOTONIC */
  hc_lc_frame items[LC_MAX_REQUESTS];
  int head, count;
  uint64_t overflow; /* more completions than requests: a shim bug */
} lc_queue;

typedef struct {
  hc_lc *cam;
  hc_lc_info info;
  hc_pixlayout layout;
  lc_queue q;
  int q_ready;
  char id[128];
  uint64_t frames, bad_frames;
} lc_src;

static hc_status lc_queue_init(lc_queue *q) {
  memset(q, 0, sizeof *q);
  pthread_condattr_t a;
  if (pthread_condattr_init(&a))
    return hc_fail(HC_E_NOMEM, "libcamera: frame queue");
  pthread_condattr_setclock(&a, CLOCK_MONOTONIC);
  int r = pthread_cond_init(&q->cv, &a);
  pthread_condattr_destroy(&a);
  if (r)
    return hc_fail(HC_E_NOMEM, "libcamera: frame queue");
  if (pthread_mutex_init(&q->mu, NULL)) {
    pthread_cond_destroy(&q->cv);
    return hc_fail(HC_E_NOMEM, "libcamera: frame queue");
  }
  return HC_OK;
}

static void lc_queue_destroy(lc_queue *q) {
  pthread_mutex_destroy(&q->mu);
  pthread_cond_destroy(&q->cv);
}

/* On libcamera's thread: append and wake the reader, never block. */
static void lc_on_complete(void *ctx, const hc_lc_frame *f) {
  lc_queue *q = &((lc_src *)ctx)->q;
  pthread_mutex_lock(&q->mu);
  if (q->count < LC_MAX_REQUESTS) {
    q->items[(q->head + q->count) % LC_MAX_REQUESTS] = *f;
    q->count++;
    pthread_cond_signal(&q->cv);
  } else {
    q->overflow++;
  }
  pthread_mutex_unlock(&q->mu);
}

/* Oldest frame, waiting until deadline (CLOCK_MONOTONIC); 0: timed out. */
static int lc_queue_pop(lc_queue *q, const struct timespec *deadline,
                        hc_lc_frame *f) {
  pthread_mutex_lock(&q->mu);
  int r = 0;
  while (q->count == 0 && r == 0)
    r = pthread_cond_timedwait(&q->cv, &q->mu, deadline);
  int got = q->count > 0;
  if (got) {
    *f = q->items[q->head];
    q->head = (q->head + 1) % LC_MAX_REQUESTS;
    q->count--;
  }
  pthread_mutex_unlock(&q->mu);
  return got;
}

static struct timespec lc_deadline(int ms) {
  uint64_t t = hc_clock_ns(CLOCK_MONOTONIC) + (uint64_t)ms * 1000000u;
  struct timespec ts = {.tv_sec = (time_t)(t / 1000000000u),
                        .tv_nsec = (long)(t % 1000000000u)};
  return ts;
}

static hc_status lc_convert(lc_src *c, const hc_lc_frame *f, hc_image *img,
                            uint64_t *ts_ns) {
  HC_TRY(hc_image_ensure(img, c->info.width, c->info.height, 4));
  HC_TRY(hc_pix_to_rgba(c->layout, f->data, c->info.stride, f->bytes, img));
  /* Sensor stamps are CLOCK_MONOTONIC; without one, the arrival time. */
  *ts_ns =
      f->ts_ns ? hc_mono_to_realtime_ns(f->ts_ns) : hc_clock_ns(CLOCK_REALTIME);
  return HC_OK;
}

static hc_status lc_next(hc_source *s, hc_image *img, uint64_t *ts_ns,
                         int *eof) {
  lc_src *c = s->impl;
  *eof = 0;
  int ms = hc_capture_frame_timeout_ms();
  struct timespec deadline = lc_deadline(ms);
  size_t need = hc_pix_frame_bytes(c->layout, c->info.width, c->info.height,
                                   c->info.stride);
  for (;;) {
    hc_lc_frame f;
    if (!lc_queue_pop(&c->q, &deadline, &f))
      return hc_fail(HC_E_IO,
                     "libcamera:%s: no frame within %d ms (camera "
                     "stalled or trigger stopped)",
                     c->id, ms);
    if (f.status != HC_LC_FRAME_OK || !f.data || f.bytes < need) {
      /* Failed, cancelled or short frame: back to the camera, wait on. */
      c->bad_frames++;
      hc_debug("libcamera:%s: dropped a bad frame (status %d, %zu bytes)",
               c->id, f.status, f.bytes);
      HC_TRY(hc_lc_requeue(c->cam, f.cookie));
      continue;
    }
    hc_status st = lc_convert(c, &f, img, ts_ns);
    hc_status q = hc_lc_requeue(c->cam, f.cookie);
    c->frames++;
    return st != HC_OK ? st : q;
  }
}

static void lc_free(lc_src *c) {
  if (!c)
    return;
  hc_lc_close(c->cam); /* no callback runs after this */
  if (c->q_ready) {
    if (c->q.overflow)
      hc_warn("libcamera:%s: %llu completions beyond the request count", c->id,
              (unsigned long long)c->q.overflow);
    lc_queue_destroy(&c->q);
  }
  free(c);
}

static void lc_close(hc_source *s) {
  if (!s)
    return;
  lc_src *c = s->impl;
  if (c && c->bad_frames)
    hc_info("libcamera:%s: %llu frames, %llu dropped as bad", c->id,
            (unsigned long long)c->frames, (unsigned long long)c->bad_frames);
  lc_free(c);
  free(s);
}

static const hc_source_ops lc_ops = {
    .next = lc_next, .plate = NULL, .close = lc_close};

static hc_status lc_layout(const lc_src *c, hc_pixlayout *l) {
  switch (c->info.layout) {
  case HC_LC_BGR24:
    *l = HC_PIX_BGR24;
    break;
  case HC_LC_RGB24:
    *l = HC_PIX_RGB24;
    break;
  case HC_LC_BGRX32:
    *l = HC_PIX_BGRX32;
    break;
  case HC_LC_RGBX32:
    *l = HC_PIX_RGBX32;
    break;
  default:
    return hc_fail(HC_E_FORMAT, "libcamera:%s: unknown pixel layout %d", c->id,
                   (int)c->info.layout);
  }
  return HC_OK;
}

/* What the shim configured must be something next() can read. */
static hc_status lc_check_info(lc_src *c) {
  HC_TRY(lc_layout(c, &c->layout));
  const hc_lc_info *i = &c->info;
  if (i->width <= 0 || i->height <= 0 || i->width > HC_IMAGE_MAX_SIDE ||
      i->height > HC_IMAGE_MAX_SIDE)
    return hc_fail(HC_E_FORMAT, "libcamera:%s: absurd size %dx%d", c->id,
                   i->width, i->height);
  if (i->stride < hc_pix_row_bytes(c->layout, i->width))
    return hc_fail(HC_E_FORMAT, "libcamera:%s: stride %zu for %d %s pixels",
                   c->id, i->stride, i->width, hc_pix_name(c->layout));
  if (i->buffers < 1 || i->buffers > LC_MAX_REQUESTS)
    return hc_fail(HC_E_FORMAT, "libcamera:%s: %d requests (1 to %d)", c->id,
                   i->buffers, LC_MAX_REQUESTS);
  return HC_OK;
}

static hc_status lc_setup(lc_src *c, const hc_source_options *opt) {
  hc_lc_config cfg = {.width = opt->width, .height = opt->height};
  HC_TRY(hc_lc_open(&c->cam, c->id, &cfg, &c->info));
  HC_TRY(lc_check_info(c));
  HC_TRY(lc_queue_init(&c->q));
  c->q_ready = 1;
  return hc_lc_start(c->cam, lc_on_complete, c);
}

hc_status hc_source_open_libcamera(hc_source **out, const char *id,
                                   const hc_source_options *opt) {
  *out = NULL;
  if (!id || !id[0] || strlen(id) >= sizeof((lc_src *)0)->id)
    return hc_fail(HC_E_INVAL, "libcamera: bad camera id");
  if (!opt || opt->masks)
    return hc_fail(HC_E_INVAL,
                   "libcamera:%s: a camera gives colour frames "
                   "(--passthrough needs a replay source)",
                   id);
  if (opt->width < 0 || opt->height < 0 || opt->width > HC_IMAGE_MAX_SIDE ||
      opt->height > HC_IMAGE_MAX_SIDE)
    return hc_fail(HC_E_INVAL, "libcamera:%s: bad size %dx%d", id, opt->width,
                   opt->height);
  lc_src *c = calloc(1, sizeof *c);
  hc_source *s = calloc(1, sizeof *s);
  if (!c || !s) {
    free(c);
    free(s);
    return hc_fail(HC_E_NOMEM, "libcamera:%s: source", id);
  }
  snprintf(c->id, sizeof c->id, "%s", id);
  hc_status st = lc_setup(c, opt);
  if (st != HC_OK) {
    lc_free(c);
    free(s);
    return st;
  }
  hc_info("libcamera:%s (%s): %dx%d %s, %d requests", c->id, c->info.camera_id,
          c->info.width, c->info.height, hc_pix_name(c->layout),
          c->info.buffers);
  s->ops = &lc_ops;
  s->impl = c;
  snprintf(s->spec, sizeof s->spec, "libcamera:%s", id);
  *out = s;
  return HC_OK;
}
