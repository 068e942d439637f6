/* Voxel carving, the reference: a node is inside when every camera keeps
 * it (hc_view_vote: its centre projects onto foreground, or the camera
 * does not see it). Test oracle and benchmark baseline. */
#ifndef HC_HULL_CARVE_H
#define HC_HULL_CARVE_H

#include "grid.h"
#include "view.h"

/* Fills g (set up by hc_grid_setup) with runs of inside nodes as
 * intervals [k0 - 0.5, k1 + 0.5]: the crossing is put halfway between
 * nodes. threads >= 1 share the columns. */
hc_status hc_carve(const hc_view *views, int n, hc_hull_grid *g, int threads);

#endif
