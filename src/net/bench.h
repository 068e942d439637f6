/* Transport benchmark for hullcast-bench: `nodes` sender threads replay
 * precomputed 1024x768 masks at `fps` on the clock to one receiving thread
 * (PULL, validation, decoding, synchroniser) over tcp 127.0.0.1, for
 * `seconds`. Prints p50/p99 latency from send to hand-off, frames lost and
 * the process's RSS slope. Returns 0, or 1 when the run could not start
 * or a sender failed to (message in hc_last_error()). */
#ifndef HC_NET_BENCH_H
#define HC_NET_BENCH_H

#include <stdio.h>

int hc_bench_transport(int nodes, int fps, int seconds, FILE *out);

#endif
