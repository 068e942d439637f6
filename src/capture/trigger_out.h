/* Trigger generator: drives a GPIO output line with a square wave, for
 * rigs without an external sync generator (hullcast-trigger). */
#ifndef HC_CAPTURE_TRIGGER_OUT_H
#define HC_CAPTURE_TRIGGER_OUT_H

#include <signal.h>
#include <stdint.h>

#include "../core/status.h"
#include "trigger.h" /* hc_frame_rate_ok */

typedef struct hc_pulse_config {
  double rate_hz; /* pulses per second */
  double duty;    /* high fraction of each period, (0, 1) */
  uint64_t count; /* pulses to send; 0: until stopped */
} hc_pulse_config;

/* Longest gpio chip name (gpiochip0, a path or a label). */
#define HC_PULSE_CHIP_MAX 64

/* Rejects rates the node cannot pace at (hc_frame_rate_ok), duties
 * outside (0, 1) and pulses (high or low) shorter than 10 us, which a
 * sleeping loop cannot time. */
hc_status hc_pulse_check(const hc_pulse_config *c);
/* 1 when chip is a name hc_pulse_open takes: not empty, at most
 * HC_PULSE_CHIP_MAX characters. */
int hc_pulse_chip_ok(const char *chip);

/* Deadline (ns on start's clock) of pulse k's rising (falling = 0) or
 * falling edge: start + k / rate (+ duty / rate). Absolute deadlines keep
 * late wake-ups from adding up into drift. */
uint64_t hc_pulse_edge_ns(const hc_pulse_config *c, uint64_t start_ns,
                          uint64_t k, int falling);

typedef struct hc_pulse_out hc_pulse_out;

/* Requests the line as an output, driven low. */
hc_status hc_pulse_open(hc_pulse_out **out, const char *chip, unsigned line);
/* Sends pulses from start_ns (CLOCK_MONOTONIC) until c->count are sent or
 * *stop becomes non-zero (a signal handler sets it): a stop while high
 * drives the line low at once. The line is left low. *sent counts pulses
 * whose rising edge went out, *late the pulses with an edge set more than
 * half a period after its deadline. */
hc_status hc_pulse_run(hc_pulse_out *o, const hc_pulse_config *c,
                       uint64_t start_ns, volatile sig_atomic_t *stop,
                       uint64_t *sent, uint64_t *late);
/* Drives the line low and releases it. */
void hc_pulse_close(hc_pulse_out *o);

#endif
