/* One uniform interface for every segmentation stage (after darktable's
 * process()/process_cl() and libvips' operations). Each stage file keeps its
 * C reference and its OpenCL path side by side and exports one hc_stage.
 * Adding a stage touches its own file and the list in pipeline.c. */
#ifndef HC_SEG_STAGE_H
#define HC_SEG_STAGE_H

#include "config.h"
#include "planes.h"

typedef struct hc_stage {
  const char *name;
  /* Nonzero when the configuration switches this stage on. */
  int (*enabled)(const hc_seg_config *cfg);
  /* C reference on the host planes. */
  hc_status (*process)(hc_planes *p, const hc_seg_config *cfg);
  /* OpenCL path on the device planes; NULL for CPU-only stages, which the
   * pipeline runs on the host label after fetching it. */
  hc_status (*process_cl)(hc_planes *p, const hc_seg_config *cfg);
} hc_stage;

#endif
