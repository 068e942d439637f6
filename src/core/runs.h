/* Runs of one byte value along a row of a mask: the scans the silhouette
 * coder and the component filter both make, memchr over the rest (at the
 * C library's vector speed) and eight bytes per step along a run. */
#ifndef HC_CORE_RUNS_H
#define HC_CORE_RUNS_H

#include <stdint.h>

/* First x' >= x with row[x'] != v, or w. */
int hc_run_end(const uint8_t *row, int x, int w, uint8_t v);

/* First x' >= x with row[x'] == v, or w. */
int hc_run_start(const uint8_t *row, int x, int w, uint8_t v);

#endif
