/* Trigger dispatcher and the software triggers: "counter" (every wait is
 * an event, for replays paced by their source) and "clock:FPS" (events at
 * multiples of 1/FPS on CLOCK_REALTIME, sequence = time / period). The
 * clock trigger is this file's addition to trigger.h's specs: nodes that
 * replay on one host tick together and number frames alike, so a node that
 * restarts continues the common numbering and rejoins its frames, as a
 * hardware trigger line would give. */
#define _GNU_SOURCE
#include "trigger.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct {
  uint64_t next, period_ns; /* period 0: plain counter */
  int started;
} soft;

static uint64_t realtime_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

static hc_status counter_wait(hc_trigger *t, int timeout_ms, uint64_t *seq,
                              uint64_t *ts_ns, int *timed_out) {
  (void)timeout_ms;
  soft *c = t->impl;
  *timed_out = 0;
  *seq = c->next++;
  *ts_ns = realtime_ns();
  return HC_OK;
}

/* Sleeps to the next tick (or the timeout, or a signal: *timed_out). */
static hc_status clock_wait(hc_trigger *t, int timeout_ms, uint64_t *seq,
                            uint64_t *ts_ns, int *timed_out) {
  soft *c = t->impl;
  uint64_t now = realtime_ns(), k = now / c->period_ns + 1;
  if (c->started && k < c->next)
    k = c->next;
  uint64_t due = k * c->period_ns;
  *timed_out = 0;
  if (timeout_ms >= 0 && due - now > (uint64_t)timeout_ms * 1000000ull) {
    struct timespec d = {timeout_ms / 1000,
                         (long)(timeout_ms % 1000) * 1000000L};
    nanosleep(&d, NULL);
    *timed_out = 1;
    return HC_OK;
  }
  struct timespec at = {(time_t)(due / 1000000000ull),
                        (long)(due % 1000000000ull)};
  if (clock_nanosleep(CLOCK_REALTIME, TIMER_ABSTIME, &at, NULL) == EINTR) {
    *timed_out = 1;
    return HC_OK;
  }
  c->started = 1;
  c->next = k + 1;
  *seq = k;
  *ts_ns = due;
  return HC_OK;
}

static void soft_close(hc_trigger *t) {
  free(t->impl);
  free(t);
}

static const hc_trigger_ops counter_ops = {counter_wait, soft_close};
static const hc_trigger_ops clock_ops = {clock_wait, soft_close};

static hc_status open_soft(hc_trigger **out, uint64_t period_ns) {
  *out = NULL;
  hc_trigger *t = calloc(1, sizeof *t);
  soft *c = calloc(1, sizeof *c);
  if (!t || !c) {
    free(t);
    free(c);
    return hc_fail(HC_E_NOMEM, "trigger");
  }
  c->period_ns = period_ns;
  t->impl = c;
  t->ops = period_ns ? &clock_ops : &counter_ops;
  *out = t;
  return HC_OK;
}

hc_status hc_trigger_open_counter(hc_trigger **out) {
  return open_soft(out, 0);
}

static hc_status open_clock(hc_trigger **out, const char *fps_text) {
  char *end;
  double fps = strtod(fps_text, &end);
  if (end == fps_text || *end || !(fps > 0.01 && fps <= 10000))
    return hc_fail(HC_E_INVAL,
                   "trigger clock:FPS needs 0.01 < FPS <= 10000, "
                   "got '%s'",
                   fps_text);
  return open_soft(out, (uint64_t)(1e9 / fps + 0.5));
}

static hc_status open_gpiod(hc_trigger **out, const char *arg) {
  const char *colon = strrchr(arg, ':');
  char chip[256];
  char *end;
  if (!colon || colon == arg || (size_t)(colon - arg) >= sizeof chip)
    return hc_fail(HC_E_INVAL, "trigger 'gpiod:%s': expected gpiod:CHIP:LINE",
                   arg);
  unsigned long line = strtoul(colon + 1, &end, 10);
  if (end == colon + 1 || *end || line > 65535)
    return hc_fail(HC_E_INVAL, "trigger 'gpiod:%s': bad line number", arg);
  memcpy(chip, arg, (size_t)(colon - arg));
  chip[colon - arg] = '\0';
  return hc_trigger_open_gpiod(out, chip, (unsigned)line);
}

hc_status hc_trigger_open(hc_trigger **out, const char *spec) {
  *out = NULL;
  if (!strcmp(spec, "counter"))
    return hc_trigger_open_counter(out);
  if (!strncmp(spec, "clock:", 6))
    return open_clock(out, spec + 6);
  if (!strncmp(spec, "gpiod:", 6))
    return open_gpiod(out, spec + 6);
  return hc_fail(HC_E_INVAL,
                 "unknown trigger '%s' (counter, clock:FPS, gpiod:CHIP:LINE)",
                 spec);
}
