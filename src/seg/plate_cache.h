/* Values that stages derive from the plate alone, worked out on first use
 * and kept until the plate changes: the plate is fixed for a whole take,
 * so per-frame kernels need not redo its part of the work. The planes own
 * the cache (planes.plate_cache); whatever writes the device plate
 * (hc_planes_set_plate, the device-side estimate hc_cleanplate_cl) drops
 * it, so a stage never reads values of an older plate. */
#ifndef HC_SEG_PLATE_CACHE_H
#define HC_SEG_PLATE_CACHE_H

#include "planes.h"

typedef struct hc_plate_cache {
  /* Green (AGF): one byte per 8 pixels of a device row, (y * pitch + x) / 8;
   * bit j set when pixel x + j passes eq. 3 on the plate's side for both
   * factors (5x5 mean phi1 > alpha1 and phi2 > alpha2). No other pixel can
   * be green screen, so green_agf skips the rest. NULL until built. */
  cl_mem green_pass_d;
  /* The plate's 5x5 mean factors phi1 and phi2 (eq. 2) as floats, two
   * planes indexed like the label, built with the pass mask: per frame
   * green_agf then works out the frame's half of eq. 4 only. */
  cl_mem green_means_d;
  int green_valid;  /* green_pass_d holds the mask for these alphas */
  int green_frames; /* frames green ran on this plate with these alphas */
  float green_alpha1, green_alpha2;
} hc_plate_cache;

/* Bytes of the green pass mask of p (device rows, one bit per pixel). */
static inline size_t hc_plate_cache_green_bytes(const hc_planes *p) {
  return hc_planes_bytes(p, 1) / 8;
}

/* Bytes of the two plate mean planes. */
static inline size_t hc_plate_cache_means_bytes(const hc_planes *p) {
  return hc_planes_bytes(p, 2 * (int)sizeof(float));
}

/* The cache of p, allocated (empty, no buffers) on first use. */
hc_status hc_plate_cache_get(hc_planes *p, hc_plate_cache **out);
/* Frees the cache and its buffers; the next stage that needs it rebuilds.
 * A no-op on lane planes (planes.h), whose cache is their lender's. */
void hc_plate_cache_drop(hc_planes *p);

#endif
