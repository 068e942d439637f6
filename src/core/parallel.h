/* Fork-join over a few worker threads: the one pattern every parallel
 * stage here uses (per-camera cones, ray casting, carving, meshing, the
 * renderer's rows). Workers that can fail keep their failure in an
 * hc_error_note (status.h) for the joining thread to raise. */
#ifndef HC_CORE_PARALLEL_H
#define HC_CORE_PARALLEL_H

#include <stddef.h>

#define HC_PARALLEL_MAX 64

/* A requested thread count clamped to 1 .. max. */
static inline int hc_threads_clamp(int threads, int max) {
  return threads < 1 ? 1 : (threads > max ? max : threads);
}

/* Runs fn on each of n jobs, job i at (char *)jobs + i * size: job 0 on
 * the calling thread, the others on threads of their own, and returns
 * when all are done. A thread that cannot be started runs its job here
 * afterwards, so the result never depends on threads being available.
 * n is clamped to 1 .. HC_PARALLEL_MAX. */
void hc_parallel(void *(*fn)(void *), void *jobs, size_t size, int n);

/* Runs fn(ctx, row) once for each row 0 .. n-1, rows handed out one at a
 * time to `threads` threads (the calling one among them), and returns
 * when all are done. A thread that cannot be started just means fewer
 * threads. threads is clamped to 1 .. HC_PARALLEL_MAX. */
void hc_parallel_rows(int threads, int n, void (*fn)(void *ctx, int row),
                      void *ctx);

#endif
