/* The studio segmentation pipeline: a list of stages over the planes.
 * With an OpenCL runtime the planes live on the device and only the final
 * mask comes back (CPU-only stages fetch the label first); without one, or
 * after an OpenCL failure, the C references run instead. */
#ifndef HC_SEG_PIPELINE_H
#define HC_SEG_PIPELINE_H

#include "config.h"
#include "planes.h"
#include "stage.h"

typedef struct hc_pipeline hc_pipeline;

/* cl may be NULL (reference path). The config is copied and validated. */
hc_status hc_pipeline_new(hc_pipeline **out, hc_cl *cl, int width, int height,
                          const hc_seg_config *cfg);
void hc_pipeline_release(hc_pipeline *pl);

/* Sets the empty-studio plate and computes the ground region (once). */
hc_status hc_pipeline_set_plate(hc_pipeline *pl, const hc_image *plate);
/* Per-pixel bgsub spread learned with the plate (hc_plate_spread); NULL
 * clears it. */
hc_status hc_pipeline_set_spread(hc_pipeline *pl, const hc_image *spread);
/* Builds the plate from a frame (estimated clean plate), then as above.
 * On failure the pipeline has no plate (runs fail) until a plate is set
 * or estimated again: a half-keyed plate is never used. */
hc_status hc_pipeline_estimate_plate(hc_pipeline *pl, const hc_image *frame);

/* Segments one RGB/RGBA frame into mask (1 channel, allocated by the caller
 * at the pipeline's size): 255 foreground, 0 background, and 50 for removed
 * shadow when cfg.shadow_label is set. */
hc_status hc_pipeline_run(hc_pipeline *pl, const hc_image *frame,
                          hc_image *mask);

/* Frames in flight: with lanes > 1, hc_pipeline_run_many segments that
 * many frames at once, each lane on a thread of its own with its own
 * command queue and per-frame planes, all reading this pipeline's plate,
 * spread, ground region and plate cache (each lane costs a label and a
 * scratch plane, about 6 MB at 1080p). On PoCL's CPU device the stages
 * leave cores idle between launches and while the host works (components,
 * the threshold); a second frame fills them. Results are the same as one
 * frame at a time. 1 (the default) releases the lanes. On failure the
 * lanes stay as they were. Profiling, the debug capture and the planes
 * for overlays describe the calling thread's lane (frames 0, L, 2L, ...)
 * only. */
#define HC_PIPELINE_MAX_LANES 4
hc_status hc_pipeline_set_lanes(hc_pipeline *pl, int lanes);
int hc_pipeline_lanes(const hc_pipeline *pl);
/* Segments frames[0..n-1] into masks[0..n-1] (as hc_pipeline_run each),
 * frame i in lane i % lanes. status (NULL or n entries) gets each frame's
 * result; the return value is the earliest failed frame's (HC_OK when none
 * failed), and every other frame is still segmented. Set the plate and
 * spread before, never during, a call. */
hc_status hc_pipeline_run_many(hc_pipeline *pl, const hc_image *frames,
                               hc_image *masks, int n, hc_status *status);
/* Host bytes of the pipeline's planes and device bytes of its runtime (all
 * that runtime's buffers: the caller's runtime may hold others too), its
 * lanes' included. */
size_t hc_pipeline_buffer_bytes(const hc_pipeline *pl);

/* The planes of the last frame (ground region, plate) for overlays. Host
 * planes are current after hc_pipeline_fetch_debug(). */
hc_planes *hc_pipeline_planes(hc_pipeline *pl);
hc_status hc_pipeline_fetch_debug(hc_pipeline *pl);

/* Debug capture (costs two downloads per frame): a mask of the pixels the
 * green filter removed from the foreground, for overlays. NULL when off or
 * when the green filter did not run. */
void hc_pipeline_set_debug(hc_pipeline *pl, int on);
const hc_image *hc_pipeline_green_removed(const hc_pipeline *pl);

/* 1 while the OpenCL path is in use (by every lane); 0 once the pipeline,
 * or one of its lanes, went on on the reference path. */
int hc_pipeline_uses_cl(const hc_pipeline *pl);

/* Wall time per stage (ms, summed over frames) when profiling is on;
 * also "cleanplate" (hc_pipeline_estimate_plate) and "ground" (the ground
 * region, per plate set or estimated), summed over their calls. */
typedef struct hc_stage_time {
  const char *stage;
  double ms;
  int calls;
} hc_stage_time;
void hc_pipeline_set_profile(hc_pipeline *pl, int on);
int hc_pipeline_times(const hc_pipeline *pl, const hc_stage_time **times);

/* The per-frame stages in order (for --help and tests). */
int hc_pipeline_stages(const hc_stage *const **stages);

/* For tests of the fallback: the next OpenCL run of the stage named
 * `stage` fails with HC_E_CL, as a device error would, and the pipeline
 * goes on on the C path for good. HC_E_INVAL for an unknown name. */
hc_status hc_pipeline_fail_next_cl(hc_pipeline *pl, const char *stage);

#endif
