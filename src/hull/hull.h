/* The visual hull with Embree: silhouette cones (cones.h) as one Embree
 * geometry per camera, a regular grid of parallel rays (rtcIntersect16,
 * coherent) through the box, an intersection filter that records every
 * hit with its camera and sense (entering or leaving that camera's cone,
 * from the face normal), then per ray: sort, each camera's state, and the
 * intervals where every camera keeps the point: exact hull intervals on
 * the grid of grid.h. Hits a ray takes on an edge shared by two triangles
 * come twice with the same sense; the state is set, not toggled, so they
 * count once. A camera without hits on a ray is constant along it: the
 * cone's own cross-section at the ray's start decides (hc_cone_keeps, the
 * view.h policy on the simplified outline; the pixel lookup of
 * hc_view_vote can disagree within tol_px of the outline and would drop
 * or add whole columns). */
#ifndef HC_HULL_HULL_H
#define HC_HULL_HULL_H

#include "cones.h"
#include "grid.h"
#include "view.h"

/* How a frame's hull is found. HC_CORE_IMAGE (image.h: each camera's
 * loop edges binned by angle around its centre, line-line intersections
 * in each ray's plane, cameras intersected in turn with early exit) and
 * HC_CORE_EMBREE (above) give the same exact intervals from the same
 * simplified cones (test_hull: equal within float precision); carving is
 * the reference (carve.h; hc_hull_frame only). The image core is the
 * default: hullcast-bench hull, tsinghua-lkB, 20 cameras, 2 threads, both
 * in one run on a shared 2-core machine: grid 128 103-114 fps (Embree
 * 19-21), 256 48-55 fps (Embree 8.4-9.3; cast 10 ms against 97-108 ms;
 * 11-16x carving), 384 24-28 fps (Embree 5.2-5.7). Same accuracy at 256
 * (mean view IoU 0.9793, min 0.9729, all vertices within 2 px). */
typedef enum { HC_CORE_EMBREE, HC_CORE_CARVE, HC_CORE_IMAGE } hc_hull_core;

typedef struct hc_hull_opts {
  int cells;    /* cells on the longest side (when voxel <= 0) */
  double voxel; /* voxel edge, world units; > 0 wins over cells */
  int have_box; /* box given; else hc_hull_common_view */
  double lo[3], hi[3];
  double tol_px;      /* simplification tolerance, pixels (default 0.5) */
  int threads;        /* ray casting threads (default 2) */
  int box_each_frame; /* derive the box from every frame (hull.h) */
  hc_hull_core core;  /* HC_CORE_IMAGE (default), HC_CORE_EMBREE, or
                         HC_CORE_CARVE (hc_hull_frame only) */
} hc_hull_opts;

void hc_hull_opts_default(hc_hull_opts *o);

typedef struct hc_hull_stats {
  double box_ms, cones_ms, build_ms, cast_ms;
  long rays, hits, intervals;
  int triangles, cone_edges, cameras; /* triangles: Embree core only */
} hc_hull_stats;

typedef struct hc_hull hc_hull; /* the Embree device, reused per frame */
hc_status hc_hull_new(hc_hull **h);
void hc_hull_free(hc_hull *h);

/* Box of the cameras' common view of their silhouettes: the intersection
 * of the frusta through each silhouette's bounding rectangle (plus 1 px),
 * a convex polytope clipped by one half-space at a time (polynomial in the
 * cameras). A side where the silhouette touches the image border gives no
 * plane: the camera cannot bound the actor there. A camera whose view
 * misses the others' common region (one looking away) is left out with a
 * warning; HC_E_EMPTY when a camera that sees the region has an empty
 * silhouette or the remaining frusta do not meet; HC_E_INVAL when the
 * region is unbounded (fewer than two cameras in general position). */
hc_status hc_hull_common_view(const hc_view *v, int n, double lo[3],
                              double hi[3]);

/* The hull of n cameras into g (set up here; hc_grid_release it). An
 * empty common view gives an empty grid, not an error.
 *
 * Box cache: without a given box, h keeps the common view and the
 * silhouette rectangles it came from, and reuses it while every camera's
 * silhouette stays inside its rectangle: the hull then lies inside the
 * cached box, so the result is only coarser (voxels of the old box), never
 * cut. A camera left out stays out while the cache holds (it does not see
 * the cached box); its being left out is logged when it changes.
 * o->box_each_frame derives it from every frame. */
hc_status hc_hull_compute(hc_hull *h, const hc_view *v, int n,
                          const hc_hull_opts *o, hc_hull_grid *g,
                          hc_hull_stats *st);

#endif
