/* The image-space interval core (Matusik's image-based visual hull, after
 * the cones of cones.h): exact hull intervals without a ray tracer.
 *
 * All grid rays run along one world axis d. A ray and a camera centre C
 * span one plane; the planes of all rays form a pencil around the line
 * (C, d), so a ray is found by one angle: that of its column (u, w) seen
 * from C's (u, w) in the column plane. A silhouette edge (two camera rays
 * ra, rb from C, the edge's wedge of the cone) meets the ray's plane iff
 * ra and rb lie on opposite sides of it; the meeting point is a
 * line-line intersection in that plane and gives the ray parameter
 * exactly. Each camera bins its edges by the angular span of their wedge
 * (a cheap monotone "diamond" angle, no atan2), so a ray tests only the
 * edges of one bin. Cameras on the ray's axis or behind it need no special
 * case: wedges hold only points in front of the camera. A column through
 * C's (u, w) itself (a symmetric box with an odd node count has one below
 * an overhead camera) has no ray plane: its line projects to one point,
 * the axis direction's image, so the camera keeps it whole or only behind
 * its centre (im_axis_kept).
 *
 * State along a ray is even-odd (as hc_cone_keeps): the half-open side
 * test counts a crossing at a shared loop vertex once; the state at the
 * ray's start is the parity of the crossings between it and the image's
 * infinity (the part of the ray's line where it leaves the camera's view
 * sideways), then every crossing in the grid toggles it. Cameras are
 * intersected one after the other and a ray stops as soon as no interval
 * is left: most rays outside the hull end after a few cameras. */
#ifndef HC_HULL_IMAGE_H
#define HC_HULL_IMAGE_H

#include "cones.h"
#include "grid.h"
#include "hull.h"

/* Fills g (set up) from the cones' simplified loops (c->seg). */
hc_status hc_image_cast(const hc_view *v, const hc_cone *cones, int n,
                        int threads, hc_hull_grid *g, hc_hull_stats *st);

#endif
