/* Frame triggers: each trigger event advances the frame sequence and gives
 * its timestamp. libgpiod line events on a rig, a counter in replay. */
#ifndef HC_CAPTURE_TRIGGER_H
#define HC_CAPTURE_TRIGGER_H

#include <stdint.h>

#include "../core/status.h"

/* Frame rates a rig paces at, one range for every place that takes one
 * (clock:FPS, a replay's --fps, hullcast-trigger --rate): one frame per
 * 100 s (far below, deadlines overflow) up to 10 kHz. */
#define HC_FRAME_RATE_MIN 0.01
#define HC_FRAME_RATE_MAX 10000.0
static inline int hc_frame_rate_ok(double hz) {
  return hz >= HC_FRAME_RATE_MIN && hz <= HC_FRAME_RATE_MAX;
}

typedef struct hc_trigger hc_trigger;

typedef struct hc_trigger_ops {
  /* Waits up to timeout_ms (-1: forever) for the next event; *seq counts
   * events from 0, *ts_ns is the event time (CLOCK_REALTIME ns).
   * *timed_out when nothing came. */
  hc_status (*wait)(hc_trigger *t, int timeout_ms, uint64_t *seq,
                    uint64_t *ts_ns, int *timed_out);
  void (*close)(hc_trigger *t);
} hc_trigger_ops;

struct hc_trigger {
  const hc_trigger_ops *ops;
  void *impl;
};

/* spec: "counter" (every wait is an event) | "gpiod:CHIP:LINE" (rising
 * edges of a line, e.g. gpiod:gpiochip0:17) */
hc_status hc_trigger_open(hc_trigger **out, const char *spec);
/* Checks a spec as hc_trigger_open would, without opening anything (no
 * GPIO chip is touched): for option checks before a run. */
hc_status hc_trigger_check_spec(const char *spec);
hc_status hc_trigger_open_counter(hc_trigger **out);
hc_status hc_trigger_open_gpiod(hc_trigger **out, const char *chip,
                                unsigned line);

static inline hc_status hc_trigger_wait(hc_trigger *t, int timeout_ms,
                                        uint64_t *seq, uint64_t *ts_ns,
                                        int *timed_out) {
  return t->ops->wait(t, timeout_ms, seq, ts_ns, timed_out);
}
static inline void hc_trigger_close(hc_trigger *t) {
  if (t)
    t->ops->close(t);
}

#endif
