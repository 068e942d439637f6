/* Morphological clean-up and component filtering of the label (studio paper
 * section 2: "the morphological post-processing cleans noise and removes
 * small holes"; holes in silhouettes become holes in the visual hull).
 *
 * Morphology: binary opening, then closing, of the foreground set
 * (label == 255) with (2r + 1) x (2r + 1) squares, r = open_radius and
 * close_radius (0 skips that operation). Border rule: pixels outside the
 * image are ignored (the window is cut at the border), so neither opening
 * nor closing shrinks or grows a silhouette where it meets the image edge:
 * a silhouette cut by the border stays cut there, which the visual hull's
 * border policy relies on. Afterwards label = 255 where the result is
 * foreground, else 50 where it was 50, else 0. Both radii 0: label
 * unchanged. Radii 0..15.
 *
 * Components (host only): removes 8-connected foreground components of
 * fewer than min_area pixels; then fills 4-connected non-foreground regions
 * (background or shadow) that do not touch the image border and have fewer
 * than hole_area pixels (they become 255); then, if keep_largest > 0, keeps
 * only that many largest 8-connected components (ties: the one met first in
 * raster order). Run-length labelling with union-find, linear time; the
 * pixels are read once (the later steps' runs are the gaps between the
 * runs that survived the step before). */
#ifndef HC_SEG_MORPH_H
#define HC_SEG_MORPH_H

#include "stage.h"

#define HC_MORPH_MAX_RADIUS 15

/* 64-bit words per row of the OpenCL path's bit planes: whole groups of
 * HC_MORPH_VW words, so a narrow image still takes 4 words (256 px) a row. */
static inline int hc_morph_stride(int width) {
  return (width + 64 * HC_MORPH_VW - 1) / (64 * HC_MORPH_VW) * HC_MORPH_VW;
}
/* Scratch bytes the OpenCL path's three bit planes take. */
static inline size_t hc_morph_scratch_bytes(int width, int height) {
  return 3 * (size_t)hc_morph_stride(width) * (size_t)height * 8;
}

hc_status hc_morph_ref(hc_planes *p, const hc_morph_params *m);
/* On bit-packed masks: three bit planes in scratch, 3 x 32 x
 * ceil(width / 256) bytes per row (hc_morph_scratch_bytes). */
hc_status hc_morph_cl(hc_planes *p, const hc_morph_params *m);

/* On the host label p->label. */
hc_status hc_components_ref(hc_planes *p, const hc_morph_params *m);

extern const hc_stage hc_stage_morph;
/* process_cl is NULL: the pipeline runs it on the fetched label. */
extern const hc_stage hc_stage_components;

#endif
