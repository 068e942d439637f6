/* Frame trigger from the rising edges of a GPIO line (libgpiod 1.6 API).
 *
 * Every rising edge is one frame: the sequence counts edges from 0 and the
 * timestamp is the kernel's stamp of the edge. The kernel keeps only 16
 * events per line; when a stalled node loses some, the gap between two
 * stamps tells how many edges went by, so the sequence stays in step with
 * the other nodes on the same trigger. */
#include "trigger.h"

#include <errno.h>
#include <gpiod.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../core/log.h"
#include "hwutil.h"

#define GPIOD_CONSUMER "hullcast-node"
/* Intervals averaged before the trigger period is trusted. */
#define GPIOD_LEARN 8
/* A gap of more periods than this is a stopped trigger, not lost edges. */
#define GPIOD_MAX_GAP 64

typedef struct {
  struct gpiod_chip *chip;
  struct gpiod_line *line;
  char name[96]; /* chip:line, for messages */
  uint64_t seq;  /* sequence of the next edge */
  uint64_t last_ns;
  int have_last;
  double period_ns; /* estimate of the trigger period */
  int intervals;    /* intervals in the estimate, up to GPIOD_LEARN */
  uint64_t missed;
} gpiod_trig;

static uint64_t gpiod_absdiff(uint64_t a, uint64_t b) {
  return a > b ? a - b : b - a;
}

/* Line events are stamped CLOCK_MONOTONIC since Linux 5.7 and
 * CLOCK_REALTIME before: the stamp belongs to the clock it is nearer to. */
static uint64_t gpiod_event_ns(const struct timespec *ts) {
  uint64_t t = (uint64_t)ts->tv_sec * 1000000000u + (uint64_t)ts->tv_nsec;
  uint64_t mono = hc_clock_ns(CLOCK_MONOTONIC);
  uint64_t real = hc_clock_ns(CLOCK_REALTIME);
  return gpiod_absdiff(t, mono) < gpiod_absdiff(t, real)
             ? hc_mono_to_realtime_ns(t)
             : t;
}

/* Learns the period: a plain mean over the first intervals, then a slow
 * running mean over intervals near the estimate. */
static void gpiod_learn(gpiod_trig *g, double dt) {
  if (g->intervals < GPIOD_LEARN) {
    g->period_ns = (g->period_ns * g->intervals + dt) / (g->intervals + 1);
    g->intervals++;
  } else if (dt > 0.5 * g->period_ns && dt < 1.5 * g->period_ns) {
    g->period_ns += (dt - g->period_ns) / 16.0;
  }
}

/* Sequence of an edge stamped ts: one more than the last, plus the edges
 * a gap of k periods shows were lost. */
static uint64_t gpiod_sequence(gpiod_trig *g, uint64_t ts) {
  if (!g->have_last) {
    g->have_last = 1;
    g->last_ns = ts;
    return g->seq++;
  }
  double dt = ts > g->last_ns ? (double)(ts - g->last_ns) : 0.0;
  g->last_ns = ts;
  if (g->intervals >= GPIOD_LEARN && dt > 1.5 * g->period_ns) {
    double k = dt / g->period_ns;
    if (k <= GPIOD_MAX_GAP) {
      uint64_t lost = (uint64_t)(k + 0.5) - 1;
      g->seq += lost;
      g->missed += lost;
      hc_warn("%s: %llu trigger edges lost (%.1f ms gap)", g->name,
              (unsigned long long)lost, dt * 1e-6);
    } else {
      hc_info("%s: trigger resumed after %.2f s", g->name, dt * 1e-9);
    }
    return g->seq++;
  }
  gpiod_learn(g, dt);
  return g->seq++;
}

static struct timespec gpiod_span(uint64_t ns) {
  struct timespec ts = {.tv_sec = (time_t)(ns / 1000000000u),
                        .tv_nsec = (long)(ns % 1000000000u)};
  return ts;
}

/* Waits for one event; 0: timed out, 1: ready. Signals restart the wait
 * with the time that is left. */
static hc_status gpiod_wait_event(gpiod_trig *g, int timeout_ms, int *ready) {
  uint64_t deadline = hc_clock_ns(CLOCK_MONOTONIC) +
                      (uint64_t)(timeout_ms > 0 ? timeout_ms : 0) * 1000000u;
  for (;;) {
    struct timespec left, *tp = NULL;
    if (timeout_ms >= 0) {
      uint64_t now = hc_clock_ns(CLOCK_MONOTONIC);
      left = gpiod_span(deadline > now ? deadline - now : 0);
      tp = &left;
    }
    int r = gpiod_line_event_wait(g->line, tp);
    if (r < 0 && errno == EINTR)
      continue;
    if (r < 0)
      return hc_fail(HC_E_IO, "%s: waiting for a trigger edge: %s", g->name,
                     strerror(errno));
    *ready = r > 0;
    return HC_OK;
  }
}

static hc_status gpiod_trig_wait(hc_trigger *t, int timeout_ms, uint64_t *seq,
                                 uint64_t *ts_ns, int *timed_out) {
  gpiod_trig *g = t->impl;
  *timed_out = 0;
  for (;;) {
    int ready = 0;
    HC_TRY(gpiod_wait_event(g, timeout_ms, &ready));
    if (!ready) {
      *timed_out = 1;
      return HC_OK;
    }
    struct gpiod_line_event ev;
    memset(&ev, 0, sizeof ev);
    if (gpiod_line_event_read(g->line, &ev) < 0) {
      if (errno == EINTR || errno == EAGAIN)
        continue;
      return hc_fail(HC_E_IO, "%s: reading a trigger edge: %s", g->name,
                     strerror(errno));
    }
    /* Only rising edges are requested; anything else is not a frame. */
    if (ev.event_type != GPIOD_LINE_EVENT_RISING_EDGE)
      continue;
    *ts_ns = gpiod_event_ns(&ev.ts);
    *seq = gpiod_sequence(g, *ts_ns);
    return HC_OK;
  }
}

static void gpiod_trig_free(gpiod_trig *g) {
  if (!g)
    return;
  if (g->line)
    gpiod_line_release(g->line);
  if (g->chip)
    gpiod_chip_close(g->chip);
  free(g);
}

static void gpiod_trig_close(hc_trigger *t) {
  if (!t)
    return;
  gpiod_trig *g = t->impl;
  if (g && g->missed)
    hc_warn("%s: %llu edges lost in all", g->name,
            (unsigned long long)g->missed);
  gpiod_trig_free(g);
  free(t);
}

static const hc_trigger_ops gpiod_trig_ops = {.wait = gpiod_trig_wait,
                                              .close = gpiod_trig_close};

static hc_status gpiod_trig_setup(gpiod_trig *g, const char *chip,
                                  unsigned line) {
  g->chip = gpiod_chip_open_lookup(chip);
  if (!g->chip)
    return hc_fail(HC_E_IO, "gpio chip %s: %s", chip,
                   errno ? strerror(errno) : "not found");
  g->line = gpiod_chip_get_line(g->chip, line);
  if (!g->line)
    return hc_fail(HC_E_INVAL, "gpio chip %s has no line %u (%u lines)", chip,
                   line, gpiod_chip_num_lines(g->chip));
  if (gpiod_line_request_rising_edge_events(g->line, GPIOD_CONSUMER) < 0) {
    hc_status st =
        hc_fail(HC_E_IO, "%s: cannot request edge events: %s%s", g->name,
                strerror(errno),
                errno == EBUSY ? " (line used by another program)" : "");
    g->line = NULL; /* not requested: nothing to release */
    return st;
  }
  return HC_OK;
}

hc_status hc_trigger_open_gpiod(hc_trigger **out, const char *chip,
                                unsigned line) {
  *out = NULL;
  if (!chip || !chip[0] || strlen(chip) > 64)
    return hc_fail(HC_E_INVAL, "gpiod trigger: bad chip name");
  gpiod_trig *g = calloc(1, sizeof *g);
  hc_trigger *t = calloc(1, sizeof *t);
  if (!g || !t) {
    free(g);
    free(t);
    return hc_fail(HC_E_NOMEM, "gpiod trigger");
  }
  snprintf(g->name, sizeof g->name, "%s:%u", chip, line);
  errno = 0;
  hc_status st = gpiod_trig_setup(g, chip, line);
  if (st != HC_OK) {
    gpiod_trig_free(g);
    free(t);
    return st;
  }
  t->ops = &gpiod_trig_ops;
  t->impl = g;
  *out = t;
  return HC_OK;
}
