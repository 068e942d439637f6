/* Accuracy of a mesh against the masks it came from: project the mesh
 * into every camera (triangles filled by pixel centres) and compare with
 * the foreground (255); and the share of vertices that fall on the
 * foreground within a pixel radius. */
#ifndef HC_HULL_ACCURACY_H
#define HC_HULL_ACCURACY_H

#include "grid.h"
#include "mesh.h"
#include "view.h"

typedef struct hc_view_accuracy {
  int id;
  double iou;
  long mesh_px, mask_px, both_px;
  long vertices, vertices_in; /* projected in the image; within radius */
} hc_view_accuracy;

/* Largest vertex radius: each vertex looks at (2r + 1)^2 mask pixels. */
#define HC_ACCURACY_MAX_RADIUS 50

/* One entry per view (out[n]). radius: pixels (2 in issue 5), 0 up to
 * HC_ACCURACY_MAX_RADIUS (HC_E_INVAL otherwise, NaN included). */
hc_status hc_accuracy_views(const hc_mesh *m, const hc_view *v, int n,
                            double radius, hc_view_accuracy *out);
/* Renders the mesh's silhouette in view v into im (1 channel, 255 on). */
hc_status hc_accuracy_raster(const hc_mesh *m, const hc_view *v, hc_image *im);
#endif
