/* Trigger dispatcher and the software triggers: "counter" (every wait is
 * an event, for replays paced by their source) and "clock:FPS" (events at
 * multiples of 1/FPS on CLOCK_REALTIME, sequence = time / period). The
 * clock trigger is this file's addition to trigger.h's specs: nodes that
 * replay on one host tick together and number frames alike, so a node that
 * restarts continues the common numbering and rejoins its frames, as a
 * hardware trigger line would give. A sequence never repeats while the
 * clock runs on; when the system clock steps back by more than 16 periods
 * (a time correction), the trigger warns and numbers by the clock again
 * from then on (its next sequences are lower, as a restarted node's are),
 * rather than waiting, without frames, for the clock to reach its last
 * tick. A step forward skips the ticks in between, as a stall does;
 * neither gives a burst of frames. */
#define _GNU_SOURCE
#include "trigger.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../core/log.h"

/* Periods a clock step back may last before the trigger re-arms: the
 * host's pending window (src/net/sync.h, 16 frames), past which lower
 * sequences read as a restart rather than as repeats. */
#define HC_TRIGGER_STEP_BACK 16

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

/* Sleeps to the next tick (or the timeout, or a signal: *timed_out). The
 * sleep is a duration on the monotonic clock: a sleep to an absolute
 * CLOCK_REALTIME time lasts as long again as the clock steps back while
 * it sleeps. */
static hc_status clock_wait(hc_trigger *t, int timeout_ms, uint64_t *seq,
                            uint64_t *ts_ns, int *timed_out) {
  soft *c = t->impl;
  uint64_t now = realtime_ns(), k = now / c->period_ns + 1;
  if (c->started && k < c->next) {
    /* The last tick, next - 1, went out once the clock had reached it:
     * the clock is behind it now. Up to HC_TRIGGER_STEP_BACK periods the
     * next tick waits for the clock (no sequence twice: the host would
     * count repeats as late or duplicate); more is a step back, re-armed,
     * whose lower numbers the host takes as a restarted node's. */
    uint64_t last = (c->next - 1) * c->period_ns;
    if (last - now <= HC_TRIGGER_STEP_BACK * c->period_ns)
      k = c->next;
    else {
      c->started = 0; /* re-armed: the ticks from now on are the clock's */
      hc_warn("clock trigger (%.6g fps): the system clock stepped back "
              "%.3f s; frames are numbered by the clock again, from %llu "
              "(the last was %llu)",
              1e9 / (double)c->period_ns, (double)(last - now) / 1e9,
              (unsigned long long)k, (unsigned long long)(c->next - 1));
    }
  }
  uint64_t due = k * c->period_ns;
  *timed_out = 0;
  if (timeout_ms >= 0 && due - now > (uint64_t)timeout_ms * 1000000ull) {
    struct timespec d = {timeout_ms / 1000,
                         (long)(timeout_ms % 1000) * 1000000L};
    nanosleep(&d, NULL);
    *timed_out = 1;
    return HC_OK;
  }
  struct timespec left = {(time_t)((due - now) / 1000000000ull),
                          (long)((due - now) % 1000000000ull)};
  if (clock_nanosleep(CLOCK_MONOTONIC, 0, &left, NULL) == EINTR) {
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

/* A trigger spec taken apart, without opening anything. */
typedef struct {
  enum { SPEC_COUNTER, SPEC_CLOCK, SPEC_GPIOD } kind;
  uint64_t period_ns;
  char chip[65];
  unsigned line;
} trig_spec;

static hc_status parse_clock(const char *fps_text, trig_spec *t) {
  char *end;
  double fps = strtod(fps_text, &end);
  if (end == fps_text || *end || !hc_frame_rate_ok(fps))
    return hc_fail(HC_E_INVAL,
                   "trigger 'clock:%s': clock:FPS needs %g <= FPS <= %g",
                   fps_text, HC_FRAME_RATE_MIN, HC_FRAME_RATE_MAX);
  t->period_ns = (uint64_t)(1e9 / fps + 0.5);
  return HC_OK;
}

static hc_status parse_gpiod(const char *arg, trig_spec *t) {
  const char *colon = strrchr(arg, ':');
  char *end;
  if (!colon || colon == arg)
    return hc_fail(HC_E_INVAL, "trigger 'gpiod:%s': expected gpiod:CHIP:LINE",
                   arg);
  if ((size_t)(colon - arg) >= sizeof t->chip)
    return hc_fail(HC_E_INVAL,
                   "trigger 'gpiod:%s': chip name over %d "
                   "characters",
                   arg, (int)sizeof t->chip - 1);
  unsigned long line = strtoul(colon + 1, &end, 10);
  if (colon[1] < '0' || colon[1] > '9' || *end || line > 65535)
    return hc_fail(HC_E_INVAL, "trigger 'gpiod:%s': bad line number", arg);
  memcpy(t->chip, arg, (size_t)(colon - arg));
  t->chip[colon - arg] = '\0';
  t->line = (unsigned)line;
  return HC_OK;
}

static hc_status parse_spec(const char *spec, trig_spec *t) {
  memset(t, 0, sizeof *t);
  if (!spec)
    return hc_fail(HC_E_INVAL, "no trigger");
  if (!strcmp(spec, "counter"))
    return HC_OK; /* SPEC_COUNTER: the memset's 0 */
  if (!strncmp(spec, "clock:", 6)) {
    t->kind = SPEC_CLOCK;
    return parse_clock(spec + 6, t);
  }
  if (!strncmp(spec, "gpiod:", 6)) {
    t->kind = SPEC_GPIOD;
    return parse_gpiod(spec + 6, t);
  }
  return hc_fail(HC_E_INVAL,
                 "unknown trigger '%s' (counter, clock:FPS, gpiod:CHIP:LINE)",
                 spec);
}

hc_status hc_trigger_check_spec(const char *spec) {
  trig_spec t;
  return parse_spec(spec, &t);
}

hc_status hc_trigger_open(hc_trigger **out, const char *spec) {
  *out = NULL;
  trig_spec t;
  HC_TRY(parse_spec(spec, &t));
  if (t.kind == SPEC_COUNTER)
    return hc_trigger_open_counter(out);
  if (t.kind == SPEC_CLOCK)
    return open_soft(out, t.period_ns);
  return hc_trigger_open_gpiod(out, t.chip, t.line);
}
