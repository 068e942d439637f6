/* Monotonic time for stage and frame timing. */
#ifndef HC_TIMING_H
#define HC_TIMING_H

#include <stdint.h>

uint64_t hc_now_ns(void);
/* Peak resident set size of this process in bytes (0 if unknown). */
uint64_t hc_peak_rss_bytes(void);

#endif
