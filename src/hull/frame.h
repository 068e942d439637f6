/* One reconstruction from masks: the glue that hullcast-fuse (offline and
 * network) calls per frame. Masks use CDnet codes; 255 is foreground. */
#ifndef HC_HULL_FRAME_H
#define HC_HULL_FRAME_H

#include "../core/image.h"
#include "../core/pattern.h"
#include "../geom/rig.h"
#include "hull.h"
#include "mesh.h"

typedef struct hc_frame_result {
  hc_mesh mesh;
  hc_hull_stats stats;
  double mesh_ms, total_ms;
  int cameras;
} hc_frame_result;

/* masks[i] belongs to cams[i] (NULL: that camera did not deliver). */
hc_status hc_hull_frame(hc_hull *h, const hc_rig_camera *cams,
                        const hc_image *masks, int n, const hc_hull_opts *o,
                        hc_frame_result *r);
void hc_frame_result_release(hc_frame_result *r);

#endif
