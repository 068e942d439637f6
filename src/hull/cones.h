/* Silhouette cones: the boundary of what a camera carves, as a closed
 * lateral surface of triangles from the camera centre.
 *
 * What a camera carves (view.h): background pixels inside its image. The
 * boundary of that region is traced on the pixel grid (cracks between
 * pixels, image border included: outside the image counts as kept), as
 * closed loops - outer boundaries and holes alike, each directed with the
 * carved side on its left in OpenCV's y-down frame. The loops are
 * undistorted and simplified (Douglas-Peucker) within tol_px pixels, and
 * every loop edge becomes one triangle (centre, far end of its two rays),
 * far enough to pass the box. A silhouette touching the border, an empty
 * silhouette (the loop is the image border: the camera carves its whole
 * view) and a full frame (no loop: it carves nothing) need no special
 * case. Each triangle keeps its normal towards the carved side, so a ray
 * crossing it knows whether it enters or leaves the camera's cone. */
#ifndef HC_HULL_CONES_H
#define HC_HULL_CONES_H

#include "view.h"

typedef struct hc_cone {
  float *vtx;    /* 3 per vertex, world minus org; vertex 0: the centre */
  double org[3]; /* the box's centre: floats near 0 keep their precision
                    when the rig lies far from the world origin */
  unsigned *idx; /* 3 per triangle */
  float *normal; /* 3 per triangle, world, towards the carved side */
  int nvtx, ntri;
  int loops, raw_points; /* before simplification */
  int sees;              /* 0: the box lies behind the camera (no triangles) */
  /* The simplified loops as 2D edges in undistorted normalised
   * coordinates (the cone's cross-section at depth 1), bucketed into
   * horizontal bands, for hc_cone_keeps. */
  double *seg; /* 4 per edge: x0 y0 x1 y1 */
  int nseg, nband;
  /* seg[border0 .. border1): the image-border loop when it is a loop of
   * its own (the silhouette keeps clear of the border); else empty. */
  int border0, border1;
  double band_y0, band_h;
  int *band_start; /* nband + 1 offsets into band_seg */
  int *band_seg;
} hc_cone;

/* The most outline a camera may have, as traced (before simplification):
 * a real actor at 1080p traces a few thousand points in a few dozen
 * loops, so 200k points / 20k loops is ample; a noise-like mask (a pixel
 * checkerboard at 320x240: 153600 points in 38400 loops) would cost the
 * cores gigabytes, and its camera fails the frame instead. */
#define HC_CONE_MAX_POINTS 200000
#define HC_CONE_MAX_LOOPS 20000

/* Builds camera v's cone over the box lo..hi (world); HC_E_INVAL when the
 * silhouette's outline exceeds HC_CONE_MAX_POINTS or HC_CONE_MAX_LOOPS. */
hc_status hc_cone_build(hc_cone *c, const hc_view *v, const double lo[3],
                        const double hi[3], double tol_px);
void hc_cone_release(hc_cone *c);
/* What hc_cone_build_from makes beyond the outline (seg, border0/1),
 * which is all the image core (image.h) reads. */
enum { HC_CONE_OUTLINE = 0, HC_CONE_TRIANGLES = 1 /* and the bands */ };
/* hc_cone_build with the silhouette's rectangle already known (rect: x0
 * x1 y0 y1 of the foreground as hc_image_value_rect gives, x1 < x0 when
 * empty; NULL: found here) and only the parts asked for. */
hc_status hc_cone_build_from(hc_cone *c, const hc_view *v, const int *rect,
                             const double lo[3], const double hi[3],
                             double tol_px, int parts);
/* 1: camera v keeps world point X by the cone's own geometry (inside no
 * carved loop of the simplified cross-section, or not in front), 0: it
 * carves it. Agrees with the cone's triangles where the pixel lookup of
 * hc_view_vote may not (within tol_px of the silhouette's outline): the
 * state of a camera whose cone a ray never crosses. */
int hc_cone_keeps(const hc_cone *c, const hc_view *v, const double X[3]);
/* 1 when the even-odd rule on all of c's 2D edges (its loops, the image
 * border's too; unbanded, not clipped to the front) carves the normalised
 * image point (x, y): hc_cone_keeps's test for a point given in the image. */
int hc_cone_outline_carves(const hc_cone *c, double x, double y);
/* 1 when the whole box lo..hi lies in front of camera v and projects
 * inside its image-border loop (border0 < border1): then that loop cannot
 * decide anything inside the box. */
int hc_cone_box_in_view(const hc_cone *c, const hc_view *v, const double lo[3],
                        const double hi[3]);

/* Traced loops in pixel coordinates (corner points, pixel centres at
 * integers), before undistortion: pts holds 2 per point, loop_end[i] is
 * one past loop i's last point. For tests. */
typedef struct hc_loops {
  double *pts;
  int *loop_end;
  int npts, nloops, cap_pts, cap_loops;
} hc_loops;
hc_status hc_trace_loops(const hc_image *mask, hc_loops *out);
/* The same with the foreground rectangle known (as hc_cone_build_from). */
hc_status hc_trace_loops_in(const hc_image *mask, const int *rect,
                            hc_loops *out);
void hc_loops_release(hc_loops *l);
/* Signed area of the carved region enclosed by the loops (pixels). */
double hc_loops_area(const hc_loops *l);

#endif
