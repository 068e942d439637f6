#include "trigger_out.h"

#include <errno.h>
#include <gpiod.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hwutil.h"

#define PULSE_CONSUMER "hullcast-trigger"
#define PULSE_MIN_NS 10000.0 /* shortest high or low time: 10 us */

struct hc_pulse_out {
  struct gpiod_chip *chip;
  struct gpiod_line *line;
  char name[96];
};

hc_status hc_pulse_check(const hc_pulse_config *c) {
  if (!hc_frame_rate_ok(c->rate_hz))
    return hc_fail(HC_E_INVAL, "trigger rate %g Hz outside [%g, %g]",
                   c->rate_hz, HC_FRAME_RATE_MIN, HC_FRAME_RATE_MAX);
  if (!(c->duty > 0 && c->duty < 1))
    return hc_fail(HC_E_INVAL, "duty %g outside (0, 1)", c->duty);
  double period = 1e9 / c->rate_hz;
  if (c->duty * period < PULSE_MIN_NS || (1 - c->duty) * period < PULSE_MIN_NS)
    return hc_fail(HC_E_INVAL,
                   "pulses of %.1f us high / %.1f us low are too "
                   "short to time",
                   c->duty * period * 1e-3, (1 - c->duty) * period * 1e-3);
  return HC_OK;
}

uint64_t hc_pulse_edge_ns(const hc_pulse_config *c, uint64_t start_ns,
                          uint64_t k, int falling) {
  double t = ((double)k + (falling ? c->duty : 0.0)) * 1e9 / c->rate_hz;
  return start_ns + (uint64_t)llround(t);
}

int hc_pulse_chip_ok(const char *chip) {
  return chip && chip[0] && strlen(chip) <= HC_PULSE_CHIP_MAX;
}

hc_status hc_pulse_open(hc_pulse_out **out, const char *chip, unsigned line) {
  *out = NULL;
  if (!hc_pulse_chip_ok(chip))
    return hc_fail(HC_E_INVAL,
                   "trigger output: chip name empty or over %d "
                   "characters",
                   HC_PULSE_CHIP_MAX);
  hc_pulse_out *o = calloc(1, sizeof *o);
  if (!o)
    return hc_fail(HC_E_NOMEM, "trigger output");
  snprintf(o->name, sizeof o->name, "%s:%u", chip, line);
  errno = 0;
  hc_status st = HC_OK;
  o->chip = gpiod_chip_open_lookup(chip);
  if (!o->chip)
    st = hc_fail(HC_E_IO, "gpio chip %s: %s", chip,
                 errno ? strerror(errno) : "not found");
  else if (!(o->line = gpiod_chip_get_line(o->chip, line)))
    st = hc_fail(HC_E_INVAL, "gpio chip %s has no line %u (%u lines)", chip,
                 line, gpiod_chip_num_lines(o->chip));
  else if (gpiod_line_request_output(o->line, PULSE_CONSUMER, 0) < 0) {
    st = hc_fail(HC_E_IO, "%s: cannot drive the line: %s", o->name,
                 strerror(errno));
    o->line = NULL;
  }
  if (st != HC_OK) {
    hc_pulse_close(o);
    return st;
  }
  *out = o;
  return HC_OK;
}

/* Sleeps until deadline (CLOCK_MONOTONIC ns); 1 when *stop ended it. */
static int pulse_sleep_until(uint64_t deadline, volatile sig_atomic_t *stop) {
  struct timespec ts = {.tv_sec = (time_t)(deadline / 1000000000u),
                        .tv_nsec = (long)(deadline % 1000000000u)};
  for (;;) {
    if (stop && *stop)
      return 1;
    int r = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
    if (r != EINTR)
      return stop && *stop;
  }
}

static hc_status pulse_set(hc_pulse_out *o, int value) {
  if (gpiod_line_set_value(o->line, value) < 0)
    return hc_fail(HC_E_IO, "%s: setting the line %s: %s", o->name,
                   value ? "high" : "low", strerror(errno));
  return HC_OK;
}

/* One edge at its deadline; *late when set more than half a period
 * after it. */
static hc_status pulse_edge(hc_pulse_out *o, uint64_t deadline, int value,
                            double half_period, int *late, int *stopped,
                            volatile sig_atomic_t *stop) {
  if ((*stopped = pulse_sleep_until(deadline, stop)))
    return HC_OK;
  HC_TRY(pulse_set(o, value));
  uint64_t now = hc_clock_ns(CLOCK_MONOTONIC);
  *late |= now > deadline && (double)(now - deadline) > half_period;
  return HC_OK;
}

hc_status hc_pulse_run(hc_pulse_out *o, const hc_pulse_config *c,
                       uint64_t start_ns, volatile sig_atomic_t *stop,
                       uint64_t *sent, uint64_t *late) {
  *sent = *late = 0;
  HC_TRY(hc_pulse_check(c));
  double half = 0.5e9 / c->rate_hz;
  hc_status st = HC_OK;
  int stopped = 0;
  for (uint64_t k = 0; st == HC_OK && (!c->count || k < c->count); k++) {
    int is_late = 0;
    st = pulse_edge(o, hc_pulse_edge_ns(c, start_ns, k, 0), 1, half, &is_late,
                    &stopped, stop);
    if (st != HC_OK || stopped)
      break;
    ++*sent; /* the rising edge is the frame: it went out */
    /* A stop while high ends the pulse at once (a slow rate would keep
     * the program for most of a period); the line goes low below. */
    st = pulse_edge(o, hc_pulse_edge_ns(c, start_ns, k, 1), 0, half, &is_late,
                    &stopped, stop);
    *late += (uint64_t)is_late;
    if (stopped)
      break;
  }
  hc_status low = pulse_set(o, 0);
  return st != HC_OK ? st : low;
}

void hc_pulse_close(hc_pulse_out *o) {
  if (!o)
    return;
  if (o->line) {
    gpiod_line_set_value(o->line, 0);
    gpiod_line_release(o->line);
  }
  if (o->chip)
    gpiod_chip_close(o->chip);
  free(o);
}
